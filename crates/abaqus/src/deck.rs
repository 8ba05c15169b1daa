//! An Abaqus deck as keywords and their data lines, files and all.
//!
//! A line starting `**` is a comment; one starting `*` is a keyword line: its name
//! (case, spaces and a `*` aside) and its `KEY=value` parameters, continued on the
//! next line when it ends with a comma. Every other line is a data line of the
//! last keyword. `*INCLUDE, INPUT=file` is read where it stands (relative to the
//! including file, 16 deep at most, no cycle), its keywords following the
//! `*INCLUDE` in the one list.
//!
//! The scanner hands keywords and data lines to a [`DeckSink`] as it meets them, so
//! that a read streams a file in blocks and never holds its text: the model reader
//! is one sink, and [`Deck`] (the text and every line's place, for a rewrite in
//! place) is another.

use std::io::Read;
use std::path::{Path, PathBuf};

use meshmorph_core::FormatError;

/// One file of a deck: its path (none for standard input) and text (empty when the
/// deck was streamed).
#[derive(Debug, Clone, PartialEq)]
pub struct DeckFile {
    pub path: Option<PathBuf>,
    pub text: String,
    /// The keyword whose `INPUT=` brought it in (index into [`Deck::keywords`]);
    /// `None` for the main file.
    pub included_by: Option<usize>,
}

/// Where a line is: its file (index into [`Deck::files`]), 1-based line number and
/// byte range in the file's text (without its line end).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LineAt {
    pub file: usize,
    pub line: usize,
    pub start: usize,
    pub end: usize,
}

/// One keyword with its data lines.
#[derive(Debug, Clone, PartialEq)]
pub struct Keyword {
    pub at: LineAt,
    /// Upper case, without `*` and spaces (`ELEMENT`, `ENDPART`).
    pub name: String,
    /// `(KEY, value)`: keys upper case, values as written (trimmed); a key without
    /// `=` has an empty value (`GENERATE`).
    pub params: Vec<(String, String)>,
    /// Its data lines (kept by [`Deck`]; the scanner hands them on one by one).
    pub data: Vec<LineAt>,
}

impl Keyword {
    pub fn param(&self, key: &str) -> Option<&str> {
        self.params
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    pub fn has(&self, key: &str) -> bool {
        self.params.iter().any(|(k, _)| k == key)
    }
}

/// The paths of a deck's files, by index, for errors that name them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Files(pub Vec<Option<PathBuf>>);

impl Files {
    /// A parse error at a line, naming its file and the keyword.
    pub fn error(&self, at: LineAt, keyword: &str, message: impl Into<String>) -> FormatError {
        let e = FormatError::at_line(at.line as u64, Some(format!("*{keyword}")), message);
        match self.0.get(at.file).and_then(Option::as_ref) {
            Some(p) => e.in_file(p),
            None => e,
        }
    }
}

/// What the scanner hands on, in the deck's order.
pub trait DeckSink {
    /// A file begins (its index is the count of files before it); `text` is its
    /// whole text when the deck is read whole, `None` when it is streamed.
    fn file(
        &mut self,
        path: Option<&Path>,
        text: Option<&str>,
        included_by: Option<usize>,
    ) -> Result<(), FormatError>;
    /// A keyword (its index is the count of keywords before it), without data.
    fn keyword(&mut self, files: &Files, keyword: &Keyword) -> Result<(), FormatError>;
    /// A data line of the last keyword that is not an `*INCLUDE`.
    fn data(&mut self, files: &Files, at: LineAt, line: &str) -> Result<(), FormatError>;
}

/// A deck: its files (the main one first) and its keywords in reading order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Deck {
    pub files: Vec<DeckFile>,
    pub keywords: Vec<Keyword>,
    current: Option<usize>,
}

impl Deck {
    /// The text of a line.
    pub fn text(&self, at: LineAt) -> &str {
        &self.files[at.file].text[at.start..at.end]
    }

    /// A parse error at a line, naming its file and the keyword.
    pub fn error(&self, at: LineAt, keyword: &str, message: impl Into<String>) -> FormatError {
        let files = Files(self.files.iter().map(|f| f.path.clone()).collect());
        files.error(at, keyword, message)
    }
}

impl DeckSink for Deck {
    fn file(
        &mut self,
        path: Option<&Path>,
        text: Option<&str>,
        included_by: Option<usize>,
    ) -> Result<(), FormatError> {
        self.files.push(DeckFile {
            path: path.map(Path::to_path_buf),
            text: text.unwrap_or_default().to_string(),
            included_by,
        });
        Ok(())
    }

    fn keyword(&mut self, _: &Files, keyword: &Keyword) -> Result<(), FormatError> {
        self.keywords.push(keyword.clone());
        if keyword.name != "INCLUDE" {
            self.current = Some(self.keywords.len() - 1);
        }
        Ok(())
    }

    fn data(&mut self, _: &Files, at: LineAt, _: &str) -> Result<(), FormatError> {
        if let Some(k) = self.current {
            self.keywords[k].data.push(at);
        }
        Ok(())
    }
}

/// Both sinks at once: a deck kept for a rewrite and its model read.
pub struct Both<'a, A: DeckSink, B: DeckSink>(pub &'a mut A, pub &'a mut B);

impl<A: DeckSink, B: DeckSink> DeckSink for Both<'_, A, B> {
    fn file(
        &mut self,
        path: Option<&Path>,
        text: Option<&str>,
        included_by: Option<usize>,
    ) -> Result<(), FormatError> {
        self.0.file(path, text, included_by)?;
        self.1.file(path, text, included_by)
    }

    fn keyword(&mut self, files: &Files, keyword: &Keyword) -> Result<(), FormatError> {
        self.0.keyword(files, keyword)?;
        self.1.keyword(files, keyword)
    }

    fn data(&mut self, files: &Files, at: LineAt, line: &str) -> Result<(), FormatError> {
        self.0.data(files, at, line)?;
        self.1.data(files, at, line)
    }
}

/// How deep `*INCLUDE`s may nest.
const MAX_DEPTH: usize = 16;

fn split_param(p: &str) -> (String, String) {
    match p.split_once('=') {
        Some((k, v)) => (
            k.trim().to_ascii_uppercase(),
            v.trim().trim_matches('"').to_string(),
        ),
        None => (p.trim().to_ascii_uppercase(), String::new()),
    }
}

/// Parse a deck from its main file (`path` for includes and errors; `None` for
/// standard input, whose includes resolve against the working folder), its text
/// and its includes' kept whole.
pub fn parse_deck(path: Option<&Path>, data: Vec<u8>) -> Result<Deck, FormatError> {
    let mut deck = Deck::default();
    scan_bytes(path, data, &mut deck)?;
    Ok(deck)
}

/// Scan a deck held in memory into `sink`; included files are read whole too. The
/// paths of the files read, the main one first.
pub fn scan_bytes(
    path: Option<&Path>,
    data: Vec<u8>,
    sink: &mut dyn DeckSink,
) -> Result<Files, FormatError> {
    let mut scan = Scan::new(true);
    scan.file_bytes(path.map(Path::to_path_buf), data, None, sink)?;
    Ok(scan.files)
}

/// Scan a deck file into `sink` as a stream: the file and its includes are read a
/// block at a time, and no text is kept. The paths of the files read.
pub fn scan_file(path: &Path, sink: &mut dyn DeckSink) -> Result<Files, FormatError> {
    let mut scan = Scan::new(false);
    let file = meshmorph_core::files::open_format_input(path)?;
    scan.file_stream(path.to_path_buf(), file, None, sink)?;
    Ok(scan.files)
}

/// The scanner's state across files.
struct Scan {
    /// Whether included files are read whole (and their text handed on).
    whole: bool,
    files: Files,
    /// Canonical paths of the files being read, for cycles.
    stack: Vec<PathBuf>,
    keywords: usize,
    /// Whether a keyword (not an `*INCLUDE`) has been met, to take data lines.
    current: bool,
}

/// One file's scan: its index, folder, and the keyword line being continued.
struct FileScan {
    file: usize,
    folder: PathBuf,
    line: usize,
    /// A keyword line ending in a comma, waiting for its continuation: its place
    /// and text so far.
    pending: Option<(LineAt, String)>,
}

impl Scan {
    fn new(whole: bool) -> Scan {
        Scan {
            whole,
            files: Files::default(),
            stack: Vec::new(),
            keywords: 0,
            current: false,
        }
    }

    fn begin(
        &mut self,
        path: Option<PathBuf>,
        text: Option<&str>,
        included_by: Option<usize>,
        sink: &mut dyn DeckSink,
    ) -> Result<FileScan, FormatError> {
        sink.file(path.as_deref(), text, included_by)?;
        let folder = path
            .as_deref()
            .and_then(Path::parent)
            .map(Path::to_path_buf)
            .unwrap_or_default();
        self.files.0.push(path);
        Ok(FileScan {
            file: self.files.0.len() - 1,
            folder,
            line: 0,
            pending: None,
        })
    }

    fn utf8_error(&self, file: usize, at: usize) -> FormatError {
        let err = FormatError::at_byte(at as u64, None, "not UTF-8 text");
        match &self.files.0[file] {
            Some(p) => err.in_file(p),
            None => err,
        }
    }

    fn file_bytes(
        &mut self,
        path: Option<PathBuf>,
        data: Vec<u8>,
        included_by: Option<usize>,
        sink: &mut dyn DeckSink,
    ) -> Result<(), FormatError> {
        let text = match String::from_utf8(data) {
            Ok(t) => t,
            Err(e) => {
                let at = e.utf8_error().valid_up_to();
                let err = FormatError::at_byte(at as u64, None, "not UTF-8 text");
                return Err(match &path {
                    Some(p) => err.in_file(p),
                    None => err,
                });
            }
        };
        let mut f = self.begin(path, Some(&text), included_by, sink)?;
        self.lines(&mut f, &text, 0, sink)?;
        self.end(&mut f, sink)
    }

    fn file_stream(
        &mut self,
        path: PathBuf,
        reader: impl Read,
        included_by: Option<usize>,
        sink: &mut dyn DeckSink,
    ) -> Result<(), FormatError> {
        let io = |e| meshmorph_core::files::format_io_error(&path, e);
        let mut f = self.begin(Some(path.clone()), None, included_by, sink)?;
        meshmorph_core::files::read_line_blocks(reader, io, |bytes, base| {
            // Whole lines only: a character's bytes never hold a line end.
            let text = std::str::from_utf8(bytes)
                .map_err(|e| self.utf8_error(f.file, base + e.valid_up_to()))?;
            self.lines(&mut f, text, base, sink)
        })?;
        self.end(&mut f, sink)
    }

    /// The lines of `text` (whole lines; at `base` in the file).
    fn lines(
        &mut self,
        f: &mut FileScan,
        text: &str,
        base: usize,
        sink: &mut dyn DeckSink,
    ) -> Result<(), FormatError> {
        let mut start = 0;
        for piece in text.split_inclusive('\n') {
            let body = piece.trim_end_matches(['\n', '\r']);
            f.line += 1;
            let at = LineAt {
                file: f.file,
                line: f.line,
                start: base + start,
                end: base + start + body.len(),
            };
            start += piece.len();
            self.line(f, at, body, sink)?;
        }
        Ok(())
    }

    fn line(
        &mut self,
        f: &mut FileScan,
        at: LineAt,
        body: &str,
        sink: &mut dyn DeckSink,
    ) -> Result<(), FormatError> {
        let line = body.trim();
        if let Some((_, full)) = &mut f.pending {
            if !line.starts_with('*') {
                full.push_str(line);
                if !full.trim_end().ends_with(',') {
                    self.finish_keyword(f, sink)?;
                }
                return Ok(());
            }
            self.finish_keyword(f, sink)?;
        }
        if line.is_empty() || line.starts_with("**") {
            return Ok(());
        }
        if let Some(rest) = line.strip_prefix('*') {
            f.pending = Some((at, rest.to_string()));
            if !rest.trim_end().ends_with(',') {
                self.finish_keyword(f, sink)?;
            }
            return Ok(());
        }
        if !self.current {
            let e =
                FormatError::at_line(at.line as u64, None, "a data line before the first keyword");
            return Err(match &self.files.0[f.file] {
                Some(p) => e.in_file(p),
                None => e,
            });
        }
        sink.data(&self.files, at, body)
    }

    /// The file's end: a keyword line still waiting for its continuation ends.
    fn end(&mut self, f: &mut FileScan, sink: &mut dyn DeckSink) -> Result<(), FormatError> {
        self.finish_keyword(f, sink)
    }

    /// The pending keyword line, whole: handed on, and its `INPUT=` file read.
    fn finish_keyword(
        &mut self,
        f: &mut FileScan,
        sink: &mut dyn DeckSink,
    ) -> Result<(), FormatError> {
        let Some((at, full)) = f.pending.take() else {
            return Ok(());
        };
        let mut parts = full.split(',');
        let name: String = parts
            .next()
            .unwrap_or("")
            .chars()
            .filter(|c| !c.is_whitespace())
            .collect::<String>()
            .to_ascii_uppercase();
        let params: Vec<(String, String)> = parts
            .filter(|p| !p.trim().is_empty())
            .map(split_param)
            .collect();
        let keyword = Keyword {
            at,
            name,
            params,
            data: Vec::new(),
        };
        // `*INCLUDE, INPUT=f` reads f in place; any other keyword with INPUT=
        // (`*NODE, INPUT=nodes.inp`) reads its data lines from f.
        let is_include = keyword.name == "INCLUDE";
        sink.keyword(&self.files, &keyword)?;
        let by = self.keywords;
        self.keywords += 1;
        if !is_include {
            self.current = true;
        }
        let input = keyword.param("INPUT");
        if is_include && input.is_none() {
            return Err(self.files.error(at, "INCLUDE", "no INPUT= file named"));
        }
        let Some(input) = input else {
            return Ok(());
        };
        let target = f.folder.join(input);
        let canonical = target.canonicalize().unwrap_or_else(|_| target.clone());
        if self.stack.contains(&canonical) {
            return Err(self
                .files
                .error(at, "INCLUDE", format!("{input} includes itself")));
        }
        if self.stack.len() >= MAX_DEPTH {
            return Err(self.files.error(
                at,
                "INCLUDE",
                format!("includes nest more than {MAX_DEPTH} deep"),
            ));
        }
        let unreadable = |files: &Files, e: std::io::Error| {
            files.error(at, "INCLUDE", format!("{}: {e}", target.display()))
        };
        self.stack.push(canonical);
        let before = self.keywords;
        if self.whole {
            let bytes = meshmorph_core::files::read_input(&target)
                .map_err(|e| unreadable(&self.files, e))?;
            self.file_bytes(Some(target.clone()), bytes, Some(by), sink)?;
        } else {
            let file = meshmorph_core::files::open_input(&target)
                .map_err(|e| unreadable(&self.files, e))?;
            self.file_stream(target.clone(), file, Some(by), sink)?;
        }
        self.stack.pop();
        if !is_include && self.keywords != before {
            return Err(self.files.error(
                at,
                &keyword.name,
                format!(
                    "{}: an INPUT= file holds data lines, not keywords",
                    target.display()
                ),
            ));
        }
        Ok(())
    }
}
