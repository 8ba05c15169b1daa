//! From deck text to cards, and cards to the card model.
//!
//! Lines are streamed from the file (never the whole file in memory), sliced by
//! column (small field: 8 columns, large field: 16, columns past 72 ignored), split at
//! commas (free field), or tab-expanded to 8-column stops, then assembled into cards:
//! a line whose first field is blank or starts with `+` or `*` continues the card
//! before it. Each complete card goes to a [`CardSink`]: [`ModelSink`] builds the
//! full card model, the mesh reader (`crate::mesh_reader`) only what a mesh needs.
//! Field values go through the nom grammar in [`crate::value`]. Positional slicing is
//! done by hand because fixed-column fields are not a grammar: nom would add nothing
//! there but overhead on the hot path.
//!
//! Memory: one reusable buffer holds the card being assembled, and one the line, so
//! a deck is read in one pass with no allocation per field.

use std::io::{BufRead, BufReader};
use std::ops::Range;
use std::path::{Path, PathBuf};

use rustc_hash::FxHashMap;

use crate::error::{ErrorKind, NastranError};
use crate::model::*;
use crate::value::{parse_value, OwnedValue, Value};

const MAX_INCLUDE_DEPTH: usize = 32;
pub(crate) const READ_BUFFER: usize = 1 << 16;

/// Where complete cards go.
pub(crate) trait CardSink {
    fn card(&mut self, card: &Card<'_>) -> Result<(), NastranError>;
    /// A line of executive or case control, verbatim.
    fn header(&mut self, _line: &str) {}
    /// Whether the sink wants the verbatim text of cards (unmodelled ones).
    fn wants_text(&self) -> bool {
        false
    }
}

/// Read a deck from a file, following INCLUDEs relative to it.
pub fn read_bulk_data_file(path: &Path) -> Result<BulkData, NastranError> {
    let mut sink = ModelSink::default();
    let deck = read_deck_file(path, &mut sink)?;
    sink.model.files.0 = deck.files;
    sink.model.begin_bulk = deck.begin_bulk;
    sink.model.warnings.0 = deck.warnings;
    Ok(sink.model)
}

/// Read a deck from bytes. `path` names the file in errors and is where relative
/// INCLUDEs are resolved (the working directory when `None`).
pub fn read_bulk_data(data: &[u8], path: Option<&Path>) -> Result<BulkData, NastranError> {
    let mut sink = ModelSink::default();
    let deck = read_deck_bytes(data, path, &mut sink)?;
    sink.model.files.0 = deck.files;
    sink.model.begin_bulk = deck.begin_bulk;
    sink.model.warnings.0 = deck.warnings;
    Ok(sink.model)
}

fn open_error(path: &Path, e: std::io::Error) -> NastranError {
    NastranError {
        file: Some(path.to_path_buf()),
        line: 0,
        card: None,
        field: None,
        kind: ErrorKind::Include {
            path: path.display().to_string(),
            message: e.to_string(),
        },
    }
}

/// What the lexer learnt of a deck besides its cards.
pub(crate) struct DeckInfo {
    /// The files read: the main file first, then INCLUDEs in the order met.
    pub(crate) files: Vec<PathBuf>,
    pub(crate) begin_bulk: bool,
    /// Whether the main file's ENDDATA was met.
    pub(crate) ended: bool,
    pub(crate) warnings: Vec<String>,
}

/// The warning for a deck whose bulk data runs to the end of the file without
/// ENDDATA (pyNastran and real decks allow it).
pub(crate) const NO_ENDDATA: &str =
    "the deck has BEGIN BULK but no ENDDATA: read to the end of the file";

/// Stream a deck file into `sink`.
pub(crate) fn read_deck_file<S: CardSink>(
    path: &Path,
    sink: &mut S,
) -> Result<DeckInfo, NastranError> {
    let open = || meshmorph_core::files::open_input(path).map_err(|e| open_error(path, e));
    let has_header = find_begin_bulk(BufReader::with_capacity(READ_BUFFER, open()?))
        .map_err(|(line, e)| NastranError {
            line,
            ..open_error(path, e)
        })?
        .is_some();
    let mut lexer = Lexer::new(sink, Some(path));
    lexer.read(
        BufReader::with_capacity(READ_BUFFER, open()?),
        0,
        has_header,
        0,
    )?;
    Ok(lexer.info())
}

/// Read a deck held in memory into `sink`.
pub(crate) fn read_deck_bytes<S: CardSink>(
    data: &[u8],
    path: Option<&Path>,
    sink: &mut S,
) -> Result<DeckInfo, NastranError> {
    let has_header = find_begin_bulk(data).ok().flatten().is_some();
    let mut lexer = Lexer::new(sink, path);
    lexer.read(data, 0, has_header, 0)?;
    Ok(lexer.info())
}

/// Read bytes `start..start + len` of a deck file into `sink`: one piece of a deck
/// read in parallel. The range must begin at a card's first line (or at 0, with
/// `header` when the deck has executive and case control). The ENDDATA check is the
/// caller's, who sees every piece.
pub(crate) fn read_deck_range<S: CardSink>(
    path: &Path,
    sink: &mut S,
    start: u64,
    len: u64,
    header: bool,
) -> Result<DeckInfo, NastranError> {
    use std::io::{Read, Seek, SeekFrom};
    let mut file = meshmorph_core::files::open_input(path).map_err(|e| open_error(path, e))?;
    file.seek(SeekFrom::Start(start))
        .map_err(|e| open_error(path, e))?;
    let mut lexer = Lexer::new(sink, Some(path));
    lexer.check_enddata = false;
    lexer.read(
        BufReader::with_capacity(READ_BUFFER, file.take(len)),
        0,
        header,
        0,
    )?;
    Ok(lexer.info())
}

/// Where bulk data starts: just past a line `BEGIN BULK` (or `BEGIN SUPER`), when
/// there is one; everything before it is executive and case control.
/// A read error carries the 1-based line it happened on.
pub(crate) fn find_begin_bulk<R: BufRead>(mut r: R) -> Result<Option<u64>, (u64, std::io::Error)> {
    let mut line = Vec::with_capacity(256);
    let mut offset = 0u64;
    let mut number = 0u64;
    loop {
        line.clear();
        number += 1;
        let n = read_line(&mut r, &mut line).map_err(|e| (number, e))?;
        if n == 0 {
            return Ok(None);
        }
        offset += n as u64;
        let text = String::from_utf8_lossy(&line);
        let t = text.trim_start();
        if starts_with_ignore_case(t, "BEGIN") && is_begin_bulk(t) {
            return Ok(Some(offset));
        }
    }
}

/// The longest line a deck may have. Card lines are 80 columns, free-field ones a
/// few hundred bytes; a longer line means the file is not a deck, and reading it
/// whole (a 2 GB file without a newline) would only exhaust memory.
pub(crate) const MAX_LINE: usize = 1 << 20;

/// Append the next line (with its newline) to `out`; the bytes read, 0 at the end.
/// `BufRead::read_until` scans byte by byte; this uses the SIMD `memchr`. A line
/// longer than [`MAX_LINE`] is an error of kind `InvalidData`.
pub(crate) fn read_line<R: BufRead>(reader: &mut R, out: &mut Vec<u8>) -> std::io::Result<usize> {
    let mut total = 0;
    loop {
        if total > MAX_LINE {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("a line longer than {MAX_LINE} bytes: is this a Nastran deck?"),
            ));
        }
        let buf = reader.fill_buf()?;
        if buf.is_empty() {
            return Ok(total);
        }
        match memchr::memchr(b'\n', buf) {
            Some(i) => {
                out.extend_from_slice(&buf[..=i]);
                reader.consume(i + 1);
                return Ok(total + i + 1);
            }
            None => {
                let n = buf.len();
                out.extend_from_slice(buf);
                reader.consume(n);
                total += n;
            }
        }
    }
}

/// The card being assembled: its fields' text in one buffer.
#[derive(Default)]
pub(crate) struct CardBuf {
    active: bool,
    name: String,
    text: String,
    /// Field 1.. as ranges into `text`, with the line each came from.
    fields: Vec<(Range<usize>, u64)>,
    first_line: u64,
    file: u32,
    /// The card's lines verbatim (comment lines between them included), kept only
    /// when the sink wants them.
    raw: String,
    /// Comment lines met inside the card, kept until a continuation shows they
    /// belong to it.
    stash: String,
    /// Whether the card's last line was in large field.
    large: bool,
    /// The continuation marker (field 10) of the card's last line, if it has one:
    /// a line must follow that continues the card.
    /// (Kept as a line number and a reused buffer: most card lines of a long deck
    /// carry one, and they must not cost an allocation each.)
    pending: Option<u64>,
    pending_marker: String,
}

struct Lexer<'s, S: CardSink> {
    sink: &'s mut S,
    card: CardBuf,
    files: Vec<PathBuf>,
    /// Each file's canonical path (when it has one), to find INCLUDE cycles and
    /// files included twice.
    canonical: Vec<Option<PathBuf>>,
    /// The files being read, outermost first: the chain of INCLUDEs.
    chain: Vec<u32>,
    begin_bulk: bool,
    keep_text: bool,
    check_enddata: bool,
    ended: bool,
    warnings: Vec<String>,
}

/// A view of one complete card for the card parsers.
pub(crate) struct Card<'a> {
    pub(crate) name: &'a str,
    buf: &'a CardBuf,
    file: Option<&'a Path>,
}

impl<'s, S: CardSink> Lexer<'s, S> {
    fn new(sink: &'s mut S, path: Option<&Path>) -> Self {
        let keep_text = sink.wants_text();
        Lexer {
            sink,
            card: CardBuf::default(),
            files: vec![path.map(Path::to_path_buf).unwrap_or_default()],
            canonical: vec![path.and_then(|p| p.canonicalize().ok())],
            chain: vec![0],
            begin_bulk: false,
            keep_text,
            check_enddata: true,
            ended: false,
            warnings: Vec::new(),
        }
    }

    fn info(self) -> DeckInfo {
        DeckInfo {
            files: self.files,
            begin_bulk: self.begin_bulk,
            ended: self.ended,
            warnings: self.warnings,
        }
    }

    fn file_path(&self, file: u32) -> Option<PathBuf> {
        self.files
            .get(file as usize)
            .filter(|p| !p.as_os_str().is_empty())
            .cloned()
    }

    fn error(&self, file: u32, line: u64, kind: ErrorKind) -> NastranError {
        NastranError {
            file: self.file_path(file),
            line,
            card: None,
            field: None,
            kind,
        }
    }

    /// Read one file. `header` says that the file has executive and case control
    /// before `BEGIN BULK` (only ever true for the main file).
    fn read<R: BufRead>(
        &mut self,
        mut reader: R,
        file: u32,
        header: bool,
        depth: usize,
    ) -> Result<(), NastranError> {
        let mut in_bulk = !header;
        let mut offset = 0u64;
        let mut line_no = 0u64;
        let mut bytes = Vec::with_capacity(256);
        let mut expanded = String::new();
        let mut ended = false;
        // Whether the last line read ended with its newline.
        let mut whole_line = true;
        let io = |s: &Self, e: std::io::Error, line: u64| {
            s.error(
                file,
                line,
                ErrorKind::Include {
                    path: s
                        .file_path(file)
                        .map(|p| p.display().to_string())
                        .unwrap_or_default(),
                    message: e.to_string(),
                },
            )
        };
        loop {
            bytes.clear();
            let n = read_line(&mut reader, &mut bytes).map_err(|e| io(self, e, line_no + 1))?;
            if n == 0 {
                break;
            }
            whole_line = bytes.last() == Some(&b'\n');
            line_no += 1;
            if let Some(at) = memchr::memchr(0, &bytes) {
                return Err(self.error(file, line_no, ErrorKind::Binary(offset + at as u64)));
            }
            offset += n as u64;
            let text = match std::str::from_utf8(&bytes) {
                Ok(t) => std::borrow::Cow::Borrowed(t),
                Err(_) => String::from_utf8_lossy(&bytes),
            };
            let line = text.trim_end_matches(['\n', '\r']);
            if !in_bulk {
                let t = line.trim_start();
                if starts_with_ignore_case(t, "BEGIN") && is_begin_bulk(t) {
                    in_bulk = true;
                    self.begin_bulk = true;
                } else {
                    self.sink.header(line);
                }
                continue;
            }
            // One pass finds the comment, commas and tabs.
            let (mut comma, mut tab, mut cut) = (false, false, line.len());
            for i in memchr::memchr3_iter(b'$', b',', b'\t', line.as_bytes()) {
                match line.as_bytes()[i] {
                    b'$' => {
                        cut = i;
                        break;
                    }
                    b',' => comma = true,
                    _ => tab = true,
                }
            }
            let content = &line[..cut];
            if content.bytes().all(|b| b.is_ascii_whitespace()) {
                if self.keep_text && self.card.active {
                    self.card.stash.push('\n');
                    self.card.stash.push_str(line);
                }
                continue;
            }
            let lead = content.trim_start();
            if starts_with_ignore_case(lead, "ENDDATA") {
                ended = true;
                break;
            }
            if starts_with_ignore_case(lead, "INCLUDE")
                && lead[7..].starts_with([' ', '\t', '\'', '"'])
            {
                self.finish_card()?;
                let include_line = line_no;
                let mut spec = lead[7..].trim().to_string();
                if let Some(quote) = spec.chars().next().filter(|c| *c == '\'' || *c == '"') {
                    while spec[1..].find(quote).is_none() {
                        bytes.clear();
                        let n =
                            read_line(&mut reader, &mut bytes).map_err(|e| io(self, e, line_no))?;
                        if n == 0 {
                            return Err(self.error(
                                file,
                                include_line,
                                ErrorKind::UnterminatedInclude,
                            ));
                        }
                        line_no += 1;
                        offset += n as u64;
                        let next = String::from_utf8_lossy(&bytes);
                        let next = next.trim_end_matches(['\n', '\r']);
                        let next = match memchr::memchr(b'$', next.as_bytes()) {
                            Some(i) => &next[..i],
                            None => next,
                        };
                        spec.push_str(next.trim());
                    }
                    let end = spec[1..].find(quote).map_or(spec.len(), |i| i + 1);
                    spec = spec[1..end].to_string();
                }
                self.include(&spec, file, include_line, depth)?;
                continue;
            }
            let content = if tab && !comma {
                expand_tabs(content, &mut expanded);
                expanded.as_str()
            } else {
                content
            };
            self.add_line(content, line, comma, file, line_no)?;
        }
        self.finish_card()?;
        // A deck with executive and case control closes its bulk data with ENDDATA.
        // Real decks omit it: one that ends with a whole line is read, with a
        // warning; one that ends mid-line was cut short.
        if file == 0 {
            self.ended = ended;
            if self.check_enddata && self.begin_bulk && !ended {
                if !whole_line {
                    return Err(self.error(file, line_no, ErrorKind::NoEnddata));
                }
                self.warnings.push(NO_ENDDATA.to_string());
            }
        }
        Ok(())
    }

    fn include(
        &mut self,
        spec: &str,
        file: u32,
        line: u64,
        depth: usize,
    ) -> Result<(), NastranError> {
        if depth + 1 > MAX_INCLUDE_DEPTH {
            return Err(self.error(file, line, ErrorKind::IncludeDepth(MAX_INCLUDE_DEPTH)));
        }
        let base = self
            .file_path(file)
            .and_then(|p| p.parent().map(Path::to_path_buf))
            .unwrap_or_default();
        let target = base.join(spec);
        let reader = meshmorph_core::files::open_input(&target).map_err(|e| {
            let mut err = self.error(
                file,
                line,
                ErrorKind::Include {
                    path: spec.to_string(),
                    message: e.to_string(),
                },
            );
            err.card = Some("INCLUDE".into());
            err
        })?;
        let canonical = target.canonicalize().ok();
        if let Some(c) = &canonical {
            if let Some(k) = self.canonical.iter().position(|p| p.as_ref() == Some(c)) {
                let name = |f: u32| {
                    self.file_path(f)
                        .map_or("<input>".to_string(), |p| p.display().to_string())
                };
                let kind = match self.chain.iter().position(|&f| f as usize == k) {
                    Some(at) => {
                        let mut names: Vec<String> =
                            self.chain[at..].iter().map(|&f| name(f)).collect();
                        names.push(target.display().to_string());
                        ErrorKind::IncludeCycle(names.join(" -> "))
                    }
                    None => ErrorKind::IncludedTwice(target.display().to_string()),
                };
                let mut err = self.error(file, line, kind);
                err.card = Some("INCLUDE".into());
                return Err(err);
            }
        }
        let index = self.files.len() as u32;
        self.files.push(target);
        self.canonical.push(canonical);
        self.chain.push(index);
        let read = self.read(
            BufReader::with_capacity(READ_BUFFER, reader),
            index,
            false,
            depth + 1,
        );
        self.chain.pop();
        read
    }

    /// One card line: `line` is its content (comment cut, tabs expanded), `raw` the
    /// line as written, `free` whether it has a comma (free field).
    fn add_line(
        &mut self,
        line: &str,
        raw: &str,
        free: bool,
        file: u32,
        line_no: u64,
    ) -> Result<(), NastranError> {
        let first: &str = if free {
            line.split(',').next().unwrap_or("")
        } else {
            line.get(..8).unwrap_or(line)
        };
        let first = first.trim_ascii();
        let continuation = first.is_empty() || first.starts_with('+') || first.starts_with('*');
        // `*` continues in large field and `+` in small; a blank first field keeps
        // the format of the line before.
        let large = if !continuation {
            first.ends_with('*')
        } else if first.is_empty() {
            self.card.large
        } else {
            first.starts_with('*')
        };
        self.card.large = large;
        if continuation {
            if !self.card.active {
                return Err(self.error(file, line_no, ErrorKind::OrphanContinuation));
            }
            self.card.pending = None;
            if self.keep_text {
                let card = &mut self.card;
                card.raw.push_str(&card.stash);
                card.stash.clear();
                card.raw.push('\n');
                card.raw.push_str(raw);
            }
        } else {
            self.finish_card()?;
            let card = &mut self.card;
            card.active = true;
            card.name.clear();
            card.name.extend(
                first
                    .trim_end_matches('*')
                    .chars()
                    .map(|c| c.to_ascii_uppercase()),
            );
            card.text.clear();
            card.fields.clear();
            card.first_line = line_no;
            card.file = file;
            card.stash.clear();
            card.raw.clear();
            if self.keep_text {
                card.raw.push_str(raw);
            }
        }
        let per_line = if large { 4 } else { 8 };
        let card = &mut self.card;
        if free {
            // The name (or continuation marker), the fields, and one continuation
            // marker at the end.
            let fields = line.split(',').count();
            if fields > per_line + 2 {
                let most = per_line + 2;
                return Err(self.error(
                    file,
                    line_no,
                    ErrorKind::FreeFieldTooLong { fields, most },
                ));
            }
            let mut tokens = line.split(',');
            tokens.next();
            let mut count = 0;
            for token in tokens {
                count += 1;
                if count <= per_line {
                    push_field(card, token, line_no);
                } else {
                    card.set_pending(token, line_no);
                }
            }
            for _ in count..per_line {
                push_field(card, "", line_no);
            }
        } else {
            let width = if large { 16 } else { 8 };
            match line.get(72..) {
                Some(field10) => card.set_pending(field10, line_no),
                None => card.pending = None,
            }
            let body = line.get(..72).unwrap_or(line);
            // One copy of the line; the fields are trimmed ranges of it.
            let base = card.text.len();
            card.text.push_str(body);
            let bytes = body.as_bytes();
            for i in 0..per_line {
                let mut a = (8 + i * width).min(bytes.len());
                let mut b = (8 + (i + 1) * width).min(bytes.len());
                // A column may fall inside a multi-byte character (bad bytes read
                // lossily become U+FFFD): keep whole characters.
                while !body.is_char_boundary(a) {
                    a -= 1;
                }
                while !body.is_char_boundary(b) {
                    b -= 1;
                }
                b = b.max(a);
                while a < b && bytes[a].is_ascii_whitespace() {
                    a += 1;
                }
                while b > a && bytes[b - 1].is_ascii_whitespace() {
                    b -= 1;
                }
                card.fields.push((base + a..base + b, line_no));
            }
        }
        Ok(())
    }

    fn finish_card(&mut self) -> Result<(), NastranError> {
        if !self.card.active {
            return Ok(());
        }
        self.card.active = false;
        if let Some(line) = self.card.pending.take() {
            let file = self.card.file;
            let marker = self.card.pending_marker.clone();
            let mut e = self.error(file, line, ErrorKind::UnterminatedContinuation(marker));
            e.card = Some(self.card.name.clone());
            return Err(e);
        }
        // Trailing blank fields carry no meaning; drop them so "given" counts work.
        while let Some((r, _)) = self.card.fields.last() {
            if r.is_empty() {
                self.card.fields.pop();
            } else {
                break;
            }
        }
        // Borrowed, not cloned: this runs once per card.
        let file = self
            .files
            .get(self.card.file as usize)
            .filter(|p| !p.as_os_str().is_empty())
            .map(PathBuf::as_path);
        let card = Card {
            name: &self.card.name,
            buf: &self.card,
            file,
        };
        self.sink.card(&card)
    }
}

/// Builds the full card model.
#[derive(Default)]
pub(crate) struct ModelSink {
    pub(crate) model: BulkData,
    // Ids to the line that gave them, for duplicates' errors: Fx hashing (one
    // lookup per card; SipHash's guard against chosen keys buys nothing here).
    grid_lines: FxHashMap<u64, u64>,
    element_lines: FxHashMap<u64, u64>,
    /// CONM2 ids: their own id space.
    mass_lines: FxHashMap<u64, u64>,
    /// How many cards of each list `model.order` holds.
    ordered: [usize; 10],
}

impl CardSink for ModelSink {
    fn wants_text(&self) -> bool {
        true
    }

    fn header(&mut self, line: &str) {
        self.model.header.push(line.to_string());
    }

    fn card(&mut self, card: &Card<'_>) -> Result<(), NastranError> {
        self.model_card(card)?;
        // The lists that grew hold this card (a CORD1 card may add two systems).
        let m = &mut self.model;
        let lengths = [
            (CardList::Grid, m.grids.len()),
            (CardList::Coord, m.coords.len()),
            (CardList::Element, m.elements.len()),
            (CardList::Pshell, m.pshells.len()),
            (CardList::Psolid, m.psolids.len()),
            (CardList::Mat1, m.mat1s.len()),
            (CardList::Spc, m.spcs.len()),
            (CardList::Spcd, m.spcds.len()),
            (CardList::Spc1, m.spc1s.len()),
            (CardList::Unsupported, m.unsupported.len()),
        ];
        for (seen, (list, len)) in self.ordered.iter_mut().zip(lengths) {
            m.order.0.extend((*seen..len).map(|k| (list, k as u32)));
            *seen = len;
        }
        Ok(())
    }
}

impl ModelSink {
    fn model_card(&mut self, card: &Card<'_>) -> Result<(), NastranError> {
        let origin = card.origin();
        let m = &mut self.model;
        match card.name {
            "GRID" => {
                let grid = parse_grid(card, origin)?;
                if let Some(&first_line) = self.grid_lines.get(&grid.id) {
                    return Err(card.error(
                        None,
                        ErrorKind::DuplicateGrid {
                            id: grid.id,
                            first_line,
                        },
                    ));
                }
                self.grid_lines.insert(grid.id, origin.line);
                m.grids.push(grid);
            }
            "CORD2R" | "CORD2C" | "CORD2S" => m.coords.push(parse_cord2(card, origin)?),
            "CORD1R" | "CORD1C" | "CORD1S" => m.coords.extend(parse_cord1(card, origin)?),
            "PSHELL" => m.pshells.push(Pshell {
                pid: card.id(1)?,
                mid1: card.opt_id(2)?,
                thickness: card.opt_real(3)?,
                extra: card.rest(4),
                origin,
            }),
            "PSOLID" => m.psolids.push(Psolid {
                pid: card.id(1)?,
                mid: card.id(2)?,
                extra: card.rest(3),
                origin,
            }),
            "MAT1" => m.mat1s.push(Mat1 {
                mid: card.id(1)?,
                e: card.opt_real(2)?,
                g: card.opt_real(3)?,
                nu: card.opt_real(4)?,
                extra: card.rest(5),
                origin,
            }),
            "SPC" => m.spcs.push(Spc {
                sid: card.id(1)?,
                constraints: card.constraints()?,
                origin,
            }),
            "SPCD" => m.spcds.push(Spcd {
                sid: card.id(1)?,
                constraints: card.constraints()?,
                origin,
            }),
            "SPC1" => m.spc1s.push(parse_spc1(card, origin)?),
            name => match ElementKind::from_name(name) {
                Some(kind) => {
                    for &shift in element_starts(card, kind)? {
                        let (id, pid, nodes) = parse_element_nodes(card, kind, shift)?;
                        let lines = if kind.is_mass() {
                            &mut self.mass_lines
                        } else {
                            &mut self.element_lines
                        };
                        if let Some(&first_line) = lines.get(&id) {
                            return Err(
                                card.error(None, ErrorKind::DuplicateElement { id, first_line })
                            );
                        }
                        lines.insert(id, origin.line);
                        let first_node = if kind.has_pid() { 3 } else { 2 };
                        // A card of two elements has nothing after their nodes.
                        let extra = if kind.two_per_card() {
                            Vec::new()
                        } else {
                            card.rest(first_node + kind.max_nodes())
                        };
                        m.elements.push(Element {
                            kind,
                            id,
                            pid,
                            nodes: nodes[..kind.max_nodes()].to_vec(),
                            extra,
                            origin,
                        });
                    }
                }
                None => m.unsupported.push(RawCard {
                    name: name.to_string(),
                    text: card.buf.raw.clone(),
                    origin,
                }),
            },
        }
        Ok(())
    }
}

impl CardBuf {
    /// Field 10 of a line: a `+` or `*` there announces a continuation.
    fn set_pending(&mut self, field10: &str, line: u64) {
        let f = field10.trim_ascii();
        if f.starts_with('+') || f.starts_with('*') {
            self.pending = Some(line);
            self.pending_marker.clear();
            self.pending_marker.push_str(f);
        } else {
            self.pending = None;
        }
    }
}

fn push_field(card: &mut CardBuf, text: &str, line: u64) {
    let text = text.trim_ascii();
    let start = card.text.len();
    card.text.push_str(text);
    card.fields.push((start..card.text.len(), line));
}

fn starts_with_ignore_case(s: &str, prefix: &str) -> bool {
    s.len() >= prefix.len() && s.as_bytes()[..prefix.len()].eq_ignore_ascii_case(prefix.as_bytes())
}

fn is_begin_bulk(line: &str) -> bool {
    let words: Vec<&str> = line.split_whitespace().take(2).collect();
    words.len() == 2
        && words[0].eq_ignore_ascii_case("BEGIN")
        && (starts_with_ignore_case(words[1], "BULK") || starts_with_ignore_case(words[1], "SUPER"))
}

fn expand_tabs(line: &str, out: &mut String) {
    out.clear();
    let mut col = 0;
    for ch in line.chars() {
        if ch == '\t' {
            let next = (col / 8 + 1) * 8;
            while col < next {
                out.push(' ');
                col += 1;
            }
        } else {
            out.push(ch);
            col += 1;
        }
    }
}

impl Card<'_> {
    pub(crate) fn origin(&self) -> Origin {
        Origin {
            file: self.buf.file,
            line: self.buf.first_line,
        }
    }

    #[inline]
    fn text(&self, i: usize) -> &str {
        match i.checked_sub(1).and_then(|k| self.buf.fields.get(k)) {
            Some((r, _)) => self.buf.text.get(r.clone()).unwrap_or(""),
            None => "",
        }
    }

    #[inline]
    pub(crate) fn value(&self, i: usize) -> Value<'_> {
        parse_value(self.text(i))
    }

    pub(crate) fn len(&self) -> usize {
        self.buf.fields.len() + 1
    }

    pub(crate) fn label(&self) -> String {
        match self.value(1) {
            Value::Int(id) => format!("{} {id}", self.name),
            _ => self.name.to_string(),
        }
    }

    pub(crate) fn error(&self, field: Option<usize>, kind: ErrorKind) -> NastranError {
        let line = field
            .and_then(|i| i.checked_sub(1))
            .and_then(|k| self.buf.fields.get(k))
            .map_or(self.buf.first_line, |(_, l)| *l);
        NastranError {
            file: self.file.map(Path::to_path_buf),
            line,
            card: Some(self.label()),
            field,
            kind,
        }
    }

    #[inline]
    pub(crate) fn opt_int(&self, i: usize) -> Result<Option<i64>, NastranError> {
        match self.value(i) {
            Value::Blank => Ok(None),
            Value::Int(v) => Ok(Some(v)),
            _ => Err(self.error(Some(i), ErrorKind::ExpectedInteger(self.text(i).into()))),
        }
    }

    pub(crate) fn int(&self, i: usize) -> Result<i64, NastranError> {
        self.opt_int(i)?
            .ok_or_else(|| self.error(Some(i), ErrorKind::Missing))
    }

    #[inline]
    pub(crate) fn opt_id(&self, i: usize) -> Result<Option<u64>, NastranError> {
        match self.opt_int(i)? {
            None => Ok(None),
            Some(v) if v > 0 => Ok(Some(v as u64)),
            Some(_) => Err(self.error(Some(i), ErrorKind::ExpectedId(self.text(i).into()))),
        }
    }

    #[inline]
    pub(crate) fn id(&self, i: usize) -> Result<u64, NastranError> {
        self.opt_id(i)?
            .ok_or_else(|| self.error(Some(i), ErrorKind::Missing))
    }

    /// A non-negative id where 0 or blank means "basic" / "none".
    #[inline]
    pub(crate) fn id_or_zero(&self, i: usize) -> Result<u64, NastranError> {
        match self.opt_int(i)? {
            None => Ok(0),
            Some(v) if v >= 0 => Ok(v as u64),
            Some(_) => Err(self.error(Some(i), ErrorKind::ExpectedId(self.text(i).into()))),
        }
    }

    /// A real; integers are accepted where a real is expected (hand-written decks
    /// often write `0` for `0.`).
    #[inline]
    pub(crate) fn opt_real(&self, i: usize) -> Result<Option<f64>, NastranError> {
        let v = match self.value(i) {
            Value::Blank => return Ok(None),
            Value::Real(v) => v,
            Value::Int(v) => v as f64,
            Value::Text(_) => {
                return Err(self.error(Some(i), ErrorKind::ExpectedReal(self.text(i).into())))
            }
        };
        if !v.is_finite() {
            return Err(self.error(Some(i), ErrorKind::NonFinite(self.text(i).into())));
        }
        Ok(Some(v))
    }

    #[inline]
    pub(crate) fn real_or(&self, i: usize, default: f64) -> Result<f64, NastranError> {
        Ok(self.opt_real(i)?.unwrap_or(default))
    }

    /// Fields from `i` on, as read (trailing blanks were dropped already).
    pub(crate) fn rest(&self, i: usize) -> Vec<OwnedValue> {
        (i..self.len())
            .map(|k| self.value(k).to_owned_value())
            .collect()
    }

    pub(crate) fn constraints(&self) -> Result<Vec<Constraint>, NastranError> {
        let mut out = Vec::new();
        for start in [2, 5] {
            if let Some(grid) = self.opt_id(start)? {
                out.push(Constraint {
                    grid,
                    components: self.opt_int(start + 1)?.unwrap_or(0),
                    value: self.real_or(start + 2, 0.0)?,
                });
            }
        }
        Ok(out)
    }
}

pub(crate) fn parse_grid(card: &Card, origin: Origin) -> Result<Grid, NastranError> {
    Ok(Grid {
        id: card.id(1)?,
        cp: card.id_or_zero(2)?,
        position: [
            card.real_or(3, 0.0)?,
            card.real_or(4, 0.0)?,
            card.real_or(5, 0.0)?,
        ],
        cd: card.id_or_zero(6)?,
        ps: card.opt_int(7)?,
        seid: card.opt_int(8)?,
        origin,
    })
}

fn coord_kind(name: &str) -> CoordKind {
    match name.as_bytes().last() {
        Some(b'C') => CoordKind::Cylindrical,
        Some(b'S') => CoordKind::Spherical,
        _ => CoordKind::Rectangular,
    }
}

pub(crate) fn parse_cord2(card: &Card, origin: Origin) -> Result<Coord, NastranError> {
    let p = |i: usize| -> Result<[f64; 3], NastranError> {
        Ok([
            card.real_or(i, 0.0)?,
            card.real_or(i + 1, 0.0)?,
            card.real_or(i + 2, 0.0)?,
        ])
    };
    Ok(Coord {
        id: card.id(1)?,
        kind: coord_kind(card.name),
        definition: CoordDefinition::Points {
            rid: card.id_or_zero(2)?,
            a: p(3)?,
            b: p(6)?,
            c: p(9)?,
        },
        origin,
    })
}

pub(crate) fn parse_cord1(card: &Card, origin: Origin) -> Result<Vec<Coord>, NastranError> {
    let mut out = Vec::new();
    for start in [1, 5] {
        if let Some(id) = card.opt_id(start)? {
            out.push(Coord {
                id,
                kind: coord_kind(card.name),
                definition: CoordDefinition::Grids {
                    g1: card.id(start + 1)?,
                    g2: card.id(start + 2)?,
                    g3: card.id(start + 3)?,
                },
                origin,
            });
        }
    }
    Ok(out)
}

pub(crate) fn parse_spc1(card: &Card, origin: Origin) -> Result<Spc1, NastranError> {
    let sid = card.id(1)?;
    let components = card.int(2)?;
    let mut grids = Vec::new();
    let mut i = 3;
    while i < card.len() {
        match card.value(i) {
            Value::Blank => {}
            Value::Text(t) if t.eq_ignore_ascii_case("THRU") => {
                let from = card.int(i - 1)?;
                let to = card.int(i + 1)?;
                // Ten million grids: beyond any real range, and a hostile one cannot
                // expand to gigabytes.
                if to < from || to - from > 10_000_000 {
                    return Err(card.error(Some(i), ErrorKind::BadThru(from, to)));
                }
                grids.extend((from + 1..=to).map(|g| g as u64));
                i += 1;
            }
            _ => grids.push(card.id(i)?),
        }
        i += 1;
    }
    Ok(Spc1 {
        sid,
        components,
        grids,
        origin,
    })
}

/// Where the elements of a card start: field 1, and field 5 too when a card that
/// may hold two elements has a second one there.
pub(crate) fn element_starts(
    card: &Card,
    kind: ElementKind,
) -> Result<&'static [usize], NastranError> {
    Ok(if kind.two_per_card() && card.opt_id(5)?.is_some() {
        &[0, 4]
    } else {
        &[0]
    })
}

/// EID, PID and the node fields (0 where blank) of the element whose EID is in
/// field `1 + shift` of a card, without allocating; corner nodes are required,
/// Nastran lets any midside node be left out.
pub(crate) fn parse_element_nodes(
    card: &Card,
    kind: ElementKind,
    shift: usize,
) -> Result<(u64, Option<u64>, [u64; 20]), NastranError> {
    let id = card.id(1 + shift)?;
    let (pid, first_node) = if kind.has_pid() {
        // A blank PID defaults to the EID (MSC's rule for elements).
        (Some(card.opt_id(2 + shift)?.unwrap_or(id)), 3 + shift)
    } else {
        (None, 2 + shift)
    };
    let mut nodes = [0u64; 20];
    // Fields past the card's last are blank: stop there (a CHEXA8 has 12 fewer).
    let given = kind.max_nodes().min(card.len().saturating_sub(first_node));
    for (k, slot) in nodes.iter_mut().enumerate().take(given) {
        *slot = card.id_or_zero(first_node + k)?;
    }
    let corners = kind.allowed_nodes()[0];
    if nodes[..corners].contains(&0) {
        return Err(card.error(
            None,
            ErrorKind::NodeCount {
                kind: kind.name(),
                given: nodes[..corners].iter().filter(|&&n| n != 0).count(),
                allowed: "all its corner nodes",
            },
        ));
    }
    Ok((id, pid, nodes))
}

#[cfg(test)]
mod tests {
    /// Found by cargo fuzz: a 0xff byte in a fixed-field line (read lossily as the
    /// three-byte U+FFFD) put a field boundary inside a character.
    #[test]
    fn regression_fuzz_field_boundary_inside_a_character() {
        let deck = b"BEGIN BULK\nGRID  2.      0.\nCQUAD4   1    \xffD   1       1      \n";
        assert!(super::read_bulk_data(deck, None).is_err());
        assert!(crate::read_mesh(deck, None).is_err());
    }
}
