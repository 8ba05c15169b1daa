//! An Abaqus deck as keywords and their data lines, files and all.
//!
//! A line starting `**` is a comment; one starting `*` is a keyword line: its name
//! (case, spaces and a `*` aside) and its `KEY=value` parameters, continued on the
//! next line when it ends with a comma. Every other line is a data line of the
//! last keyword. `*INCLUDE, INPUT=file` is read where it stands (relative to the
//! including file, 16 deep at most, no cycle), its keywords following the
//! `*INCLUDE` in the one list.

use std::path::{Path, PathBuf};

use meshmorph_core::FormatError;

/// One file of a deck: its path (none for standard input) and text.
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

/// A deck: its files (the main one first) and its keywords in reading order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Deck {
    pub files: Vec<DeckFile>,
    pub keywords: Vec<Keyword>,
}

impl Deck {
    /// The text of a line.
    pub fn text(&self, at: LineAt) -> &str {
        &self.files[at.file].text[at.start..at.end]
    }

    /// A parse error at a line, naming its file and the keyword.
    pub fn error(&self, at: LineAt, keyword: &str, message: impl Into<String>) -> FormatError {
        let e = FormatError::at_line(at.line as u64, Some(format!("*{keyword}")), message);
        match &self.files[at.file].path {
            Some(p) => e.in_file(p),
            None => e,
        }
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
/// standard input, whose includes resolve against the working folder).
pub fn parse_deck(path: Option<&Path>, data: Vec<u8>) -> Result<Deck, FormatError> {
    let mut deck = Deck::default();
    let mut stack: Vec<PathBuf> = Vec::new();
    add_file(
        &mut deck,
        path.map(Path::to_path_buf),
        data,
        &mut stack,
        &mut None,
    )?;
    Ok(deck)
}

/// Add a file's keywords and data lines; `current` is the keyword that takes data
/// lines (an included file's first lines, before any keyword of its own, belong to
/// the keyword before the `*INCLUDE`, as in Abaqus).
fn add_file(
    deck: &mut Deck,
    path: Option<PathBuf>,
    data: Vec<u8>,
    stack: &mut Vec<PathBuf>,
    current: &mut Option<usize>,
) -> Result<(), FormatError> {
    let text = String::from_utf8(data).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let err = FormatError::at_byte(at as u64, None, "not UTF-8 text");
        match &path {
            Some(p) => err.in_file(p),
            None => err,
        }
    })?;
    let file = deck.files.len();
    deck.files.push(DeckFile {
        path: path.clone(),
        text,
        included_by: None,
    });
    let folder = path
        .as_deref()
        .and_then(Path::parent)
        .map(Path::to_path_buf)
        .unwrap_or_default();
    // Line ranges first: the text moves into the deck, and includes add files.
    let mut lines: Vec<LineAt> = Vec::new();
    let text = &deck.files[file].text;
    let mut start = 0;
    for (n, piece) in text.split_inclusive('\n').enumerate() {
        let body = piece.trim_end_matches(['\n', '\r']);
        lines.push(LineAt {
            file,
            line: n + 1,
            start,
            end: start + body.len(),
        });
        start += piece.len();
    }
    let mut i = 0;
    while i < lines.len() {
        let at = lines[i];
        let line = deck.files[file].text[at.start..at.end].trim();
        i += 1;
        if line.is_empty() || line.starts_with("**") {
            continue;
        }
        if let Some(rest) = line.strip_prefix('*') {
            // A keyword line ending in a comma continues on the next.
            let mut full = rest.to_string();
            while full.trim_end().ends_with(',') && i < lines.len() {
                let next = deck.files[file].text[lines[i].start..lines[i].end]
                    .trim()
                    .to_string();
                if next.starts_with('*') {
                    break;
                }
                full.push_str(&next);
                i += 1;
            }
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
            let input = keyword.param("INPUT").map(str::to_string);
            let name = keyword.name.clone();
            deck.keywords.push(keyword);
            if !is_include {
                *current = Some(deck.keywords.len() - 1);
            }
            if is_include && input.is_none() {
                return Err(deck.error(at, "INCLUDE", "no INPUT= file named"));
            }
            if let Some(input) = input {
                let target = folder.join(&input);
                let canonical = target.canonicalize().unwrap_or_else(|_| target.clone());
                if stack.contains(&canonical) {
                    return Err(deck.error(at, "INCLUDE", format!("{input} includes itself")));
                }
                if stack.len() >= MAX_DEPTH {
                    return Err(deck.error(
                        at,
                        "INCLUDE",
                        format!("includes nest more than {MAX_DEPTH} deep"),
                    ));
                }
                let bytes = meshmorph_core::files::read_input(&target)
                    .map_err(|e| deck.error(at, "INCLUDE", format!("{}: {e}", target.display())))?;
                stack.push(canonical);
                let by = deck.keywords.len() - 1;
                let new_file = deck.files.len();
                if is_include {
                    add_file(deck, Some(target), bytes, stack, current)?;
                } else {
                    // Data lines only: a file of them for this keyword.
                    let before = deck.keywords.len();
                    add_file(deck, Some(target.clone()), bytes, stack, current)?;
                    if deck.keywords.len() != before {
                        return Err(deck.error(
                            at,
                            &name,
                            format!(
                                "{}: an INPUT= file holds data lines, not keywords",
                                target.display()
                            ),
                        ));
                    }
                }
                deck.files[new_file].included_by = Some(by);
                stack.pop();
            }
            continue;
        }
        match *current {
            Some(k) => deck.keywords[k].data.push(at),
            None => {
                let e = FormatError::at_line(
                    at.line as u64,
                    None,
                    "a data line before the first keyword",
                );
                return Err(match &deck.files[file].path {
                    Some(p) => e.in_file(p),
                    None => e,
                });
            }
        }
    }
    Ok(())
}
