//! From deck text to the card model.
//!
//! Lines are sliced by column (small field: 8 columns, large field: 16, columns past
//! 72 ignored), split at commas (free field), or tab-expanded to 8-column stops, then
//! assembled into cards: a line whose first field is blank or starts with `+` or `*`
//! continues the card before it. Field values go through the nom grammar in
//! [`crate::value`]. Positional slicing is done by hand because fixed-column fields
//! are not a grammar: nom would add nothing there but overhead on the hot path.
//!
//! Memory: one reusable buffer holds the card being assembled, so a deck is read in
//! one pass with no allocation per field.

use std::borrow::Cow;
use std::collections::HashMap;
use std::ops::Range;
use std::path::{Path, PathBuf};

use crate::error::{ErrorKind, NastranError};
use crate::model::*;
use crate::value::{parse_value, OwnedValue, Value};

const MAX_INCLUDE_DEPTH: usize = 32;

/// Read a deck from a file, following INCLUDEs relative to it.
pub fn read_bulk_data_file(path: &Path) -> Result<BulkData, NastranError> {
    let data = std::fs::read(path).map_err(|e| NastranError {
        file: Some(path.to_path_buf()),
        line: 0,
        card: None,
        field: None,
        kind: ErrorKind::Include {
            path: path.display().to_string(),
            message: e.to_string(),
        },
    })?;
    read_bulk_data(&data, Some(path))
}

/// Read a deck from bytes. `path` names the file in errors and is where relative
/// INCLUDEs are resolved (the working directory when `None`).
pub fn read_bulk_data(data: &[u8], path: Option<&Path>) -> Result<BulkData, NastranError> {
    let mut reader = Reader {
        model: BulkData::default(),
        card: CardBuf::default(),
        grid_lines: HashMap::new(),
        element_lines: HashMap::new(),
    };
    reader
        .model
        .files
        .0
        .push(path.map(Path::to_path_buf).unwrap_or_default());
    reader.read_file(data, 0, true, 0)?;
    Ok(reader.model)
}

/// The card being assembled: its fields' text in one buffer.
#[derive(Default)]
struct CardBuf {
    active: bool,
    name: String,
    text: String,
    /// Field 1.. as ranges into `text`, with the line each came from.
    fields: Vec<(Range<usize>, u64)>,
    first_line: u64,
    file: u32,
    /// Byte range of the card's lines in its file, for verbatim copies.
    bytes: Range<usize>,
    /// The continuation marker (field 10) of the card's last line, if it has one:
    /// a line must follow that continues the card.
    pending: Option<(String, u64)>,
}

struct Reader {
    model: BulkData,
    card: CardBuf,
    grid_lines: HashMap<u64, u64>,
    element_lines: HashMap<u64, u64>,
}

/// A view of one complete card for the card parsers.
struct Card<'a> {
    name: &'a str,
    buf: &'a CardBuf,
    file: Option<&'a Path>,
}

impl Reader {
    fn file_path(&self, file: u32) -> Option<PathBuf> {
        self.model
            .files
            .0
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

    fn read_file(
        &mut self,
        data: &[u8],
        file: u32,
        top: bool,
        depth: usize,
    ) -> Result<(), NastranError> {
        if let Some(at) = memchr::memchr(0, data) {
            let line = 1 + data[..at].iter().filter(|&&b| b == b'\n').count() as u64;
            return Err(self.error(file, line, ErrorKind::Binary(at as u64)));
        }
        let text: Cow<str> = String::from_utf8_lossy(data);
        let text = text.as_ref();
        let mut in_bulk = !top || !has_begin_bulk(text);
        let mut offset = 0usize;
        let mut line_no = 0u64;
        let mut expanded = String::new();
        let mut ended = false;
        let mut lines = text.split_inclusive('\n');
        while let Some(raw) = lines.next() {
            line_no += 1;
            let start = offset;
            offset += raw.len();
            let line = raw.trim_end_matches(['\n', '\r']);
            if !in_bulk {
                let upper = line.trim_start();
                if starts_with_ignore_case(upper, "BEGIN") && is_begin_bulk(upper) {
                    in_bulk = true;
                    self.model.begin_bulk = true;
                } else {
                    self.model.header.push(line.to_string());
                }
                continue;
            }
            let content = match memchr::memchr(b'$', line.as_bytes()) {
                Some(i) => &line[..i],
                None => line,
            };
            if content.trim().is_empty() {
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
                self.finish_card(text)?;
                let include_line = line_no;
                let mut spec = lead[7..].trim().to_string();
                if let Some(quote) = spec.chars().next().filter(|c| *c == '\'' || *c == '"') {
                    while spec[1..].find(quote).is_none() {
                        let Some(next) = lines.next() else {
                            return Err(self.error(
                                file,
                                include_line,
                                ErrorKind::UnterminatedInclude,
                            ));
                        };
                        line_no += 1;
                        offset += next.len();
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
            let content = if content.contains('\t') && !content.contains(',') {
                expand_tabs(content, &mut expanded);
                expanded.as_str()
            } else {
                content
            };
            self.add_line(content, file, line_no, start..offset, text)?;
        }
        self.finish_card(text)?;
        // A deck with executive and case control must close its bulk data; one that
        // does not was cut short.
        if top && self.model.begin_bulk && !ended {
            return Err(self.error(file, line_no, ErrorKind::NoEnddata));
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
        let data = std::fs::read(&target).map_err(|e| {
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
        let index = self.model.files.0.len() as u32;
        self.model.files.0.push(target);
        self.read_file(&data, index, false, depth + 1)
    }

    fn add_line(
        &mut self,
        line: &str,
        file: u32,
        line_no: u64,
        bytes: Range<usize>,
        source: &str,
    ) -> Result<(), NastranError> {
        let free = line.contains(',');
        let first: &str = if free {
            line.split(',').next().unwrap_or("")
        } else {
            line.get(..8).unwrap_or(line)
        };
        let first = first.trim();
        let continuation = first.is_empty() || first.starts_with('+') || first.starts_with('*');
        let large = if continuation {
            first.starts_with('*')
        } else {
            first.ends_with('*')
        };
        if continuation {
            if !self.card.active {
                return Err(self.error(file, line_no, ErrorKind::OrphanContinuation));
            }
            self.card.bytes.end = bytes.end;
            self.card.pending = None;
        } else {
            self.finish_card(source)?;
            let card = &mut self.card;
            card.active = true;
            card.name.clear();
            card.name
                .push_str(&first.trim_end_matches('*').to_ascii_uppercase());
            card.text.clear();
            card.fields.clear();
            card.first_line = line_no;
            card.file = file;
            card.bytes = bytes;
        }
        let per_line = if large { 4 } else { 8 };
        let card = &mut self.card;
        if free {
            let tokens: Vec<&str> = line.split(',').collect();
            let data = tokens.len() - 1;
            if data > per_line + 1 {
                return Err(self.error(file, line_no, ErrorKind::FreeFieldTooLong(tokens.len())));
            }
            if data == per_line + 1 {
                card.pending = continuation_marker(tokens[per_line + 1]).map(|m| (m, line_no));
            }
            for i in 0..per_line {
                push_field(card, tokens.get(i + 1).copied().unwrap_or(""), line_no);
            }
        } else {
            let width = if large { 16 } else { 8 };
            card.pending = line
                .get(72..)
                .and_then(continuation_marker)
                .map(|m| (m, line_no));
            let body = line.get(..72).unwrap_or(line);
            for i in 0..per_line {
                let start = 8 + i * width;
                let end = (start + width).min(body.len());
                let text = if start < body.len() {
                    body.get(start..end).unwrap_or("")
                } else {
                    ""
                };
                push_field(card, text, line_no);
            }
        }
        Ok(())
    }

    fn finish_card(&mut self, source: &str) -> Result<(), NastranError> {
        if !self.card.active {
            return Ok(());
        }
        self.card.active = false;
        if let Some((marker, line)) = self.card.pending.take() {
            let file = self.card.file;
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
        let name = std::mem::take(&mut self.card.name);
        let result = self.parse_card(&name, source);
        self.card.name = name;
        result
    }

    fn parse_card(&mut self, name: &str, source: &str) -> Result<(), NastranError> {
        let file = self.file_path(self.card.file);
        let card = Card {
            name,
            buf: &self.card,
            file: file.as_deref(),
        };
        let origin = Origin {
            file: self.card.file,
            line: self.card.first_line,
        };
        let m = &mut self.model;
        match name {
            "GRID" => {
                let grid = parse_grid(&card, origin)?;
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
            "CORD2R" | "CORD2C" | "CORD2S" => m.coords.push(parse_cord2(&card, origin)?),
            "CORD1R" | "CORD1C" | "CORD1S" => m.coords.extend(parse_cord1(&card, origin)?),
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
            "SPC1" => m.spc1s.push(parse_spc1(&card, origin)?),
            _ => match crate::model::ElementKind::from_name(name) {
                Some(kind) => {
                    let element = parse_element(&card, kind, origin)?;
                    if let Some(&first_line) = self.element_lines.get(&element.id) {
                        return Err(card.error(
                            None,
                            ErrorKind::DuplicateElement {
                                id: element.id,
                                first_line,
                            },
                        ));
                    }
                    self.element_lines.insert(element.id, origin.line);
                    m.elements.push(element);
                }
                None => {
                    let text = source
                        .get(self.card.bytes.clone())
                        .unwrap_or("")
                        .trim_end_matches(['\n', '\r'])
                        .to_string();
                    m.unsupported.push(RawCard {
                        name: name.to_string(),
                        text,
                        origin,
                    });
                }
            },
        }
        Ok(())
    }
}

/// A field 10 that announces a continuation: `+` or `*` then a name.
fn continuation_marker(field: &str) -> Option<String> {
    let f = field.trim();
    (f.starts_with('+') || f.starts_with('*')).then(|| f.to_string())
}

fn push_field(card: &mut CardBuf, text: &str, line: u64) {
    let text = text.trim();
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

fn has_begin_bulk(text: &str) -> bool {
    text.lines().any(|l| {
        let l = l.trim_start();
        starts_with_ignore_case(l, "BEGIN") && is_begin_bulk(l)
    })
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
    fn text(&self, i: usize) -> &str {
        match i.checked_sub(1).and_then(|k| self.buf.fields.get(k)) {
            Some((r, _)) => &self.buf.text[r.clone()],
            None => "",
        }
    }

    fn value(&self, i: usize) -> Value<'_> {
        parse_value(self.text(i))
    }

    fn len(&self) -> usize {
        self.buf.fields.len() + 1
    }

    fn label(&self) -> String {
        match self.value(1) {
            Value::Int(id) => format!("{} {id}", self.name),
            _ => self.name.to_string(),
        }
    }

    fn error(&self, field: Option<usize>, kind: ErrorKind) -> NastranError {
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

    fn opt_int(&self, i: usize) -> Result<Option<i64>, NastranError> {
        match self.value(i) {
            Value::Blank => Ok(None),
            Value::Int(v) => Ok(Some(v)),
            _ => Err(self.error(Some(i), ErrorKind::ExpectedInteger(self.text(i).into()))),
        }
    }

    fn int(&self, i: usize) -> Result<i64, NastranError> {
        self.opt_int(i)?
            .ok_or_else(|| self.error(Some(i), ErrorKind::Missing))
    }

    fn opt_id(&self, i: usize) -> Result<Option<u64>, NastranError> {
        match self.opt_int(i)? {
            None => Ok(None),
            Some(v) if v > 0 => Ok(Some(v as u64)),
            Some(_) => Err(self.error(Some(i), ErrorKind::ExpectedId(self.text(i).into()))),
        }
    }

    fn id(&self, i: usize) -> Result<u64, NastranError> {
        self.opt_id(i)?
            .ok_or_else(|| self.error(Some(i), ErrorKind::Missing))
    }

    /// A non-negative id where 0 or blank means "basic" / "none".
    fn id_or_zero(&self, i: usize) -> Result<u64, NastranError> {
        match self.opt_int(i)? {
            None => Ok(0),
            Some(v) if v >= 0 => Ok(v as u64),
            Some(_) => Err(self.error(Some(i), ErrorKind::ExpectedId(self.text(i).into()))),
        }
    }

    /// A real; integers are accepted where a real is expected (hand-written decks
    /// often write `0` for `0.`).
    fn opt_real(&self, i: usize) -> Result<Option<f64>, NastranError> {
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

    fn real_or(&self, i: usize, default: f64) -> Result<f64, NastranError> {
        Ok(self.opt_real(i)?.unwrap_or(default))
    }

    /// Fields from `i` on, as read (trailing blanks were dropped already).
    fn rest(&self, i: usize) -> Vec<OwnedValue> {
        (i..self.len())
            .map(|k| self.value(k).to_owned_value())
            .collect()
    }

    fn constraints(&self) -> Result<Vec<Constraint>, NastranError> {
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

fn parse_grid(card: &Card, origin: Origin) -> Result<Grid, NastranError> {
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

fn parse_cord2(card: &Card, origin: Origin) -> Result<Coord, NastranError> {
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

fn parse_cord1(card: &Card, origin: Origin) -> Result<Vec<Coord>, NastranError> {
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

fn parse_spc1(card: &Card, origin: Origin) -> Result<Spc1, NastranError> {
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
                if to < from || to - from > 100_000_000 {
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

fn parse_element(card: &Card, kind: ElementKind, origin: Origin) -> Result<Element, NastranError> {
    let id = card.id(1)?;
    let (pid, first_node) = if kind.has_pid() {
        // A blank PID defaults to the EID (MSC's rule for elements).
        (Some(card.opt_id(2)?.unwrap_or(id)), 3)
    } else {
        (None, 2)
    };
    let max = kind.max_nodes();
    let mut nodes = Vec::with_capacity(max);
    for i in first_node..first_node + max {
        nodes.push(card.id_or_zero(i)?);
    }
    let extra = card.rest(first_node + max);
    let element = Element {
        kind,
        id,
        pid,
        nodes,
        extra,
        origin,
    };
    // Corner nodes are required; Nastran lets any midside node be left out.
    let corners = kind.allowed_nodes()[0];
    if element.nodes[..corners].contains(&0) {
        return Err(card.error(
            None,
            ErrorKind::NodeCount {
                kind: kind.name(),
                given: element.nodes[..corners].iter().filter(|&&n| n != 0).count(),
                allowed: "all its corner nodes",
            },
        ));
    }
    Ok(element)
}
