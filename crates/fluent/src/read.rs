//! Reading the mesh sections of a Fluent `.msh` / `.cas` file into [`FluentMesh`].
//!
//! A Fluent file is a sequence of parenthesised sections `(index header body)`.
//! Headers and ASCII bodies hold hexadecimal integers (decimal in sections 0-4, 39
//! and 45) and decimal reals; sections numbered 20xx and 30xx hold binary bodies
//! (32-bit little-endian integers; reals in single or double precision), closed by
//! `End of Binary Section NNNN)`. Sections this reader does not model are skipped by
//! balanced parentheses, ignoring quoted text; unknown binary sections are skipped to
//! their end marker, since their bytes may hold any parenthesis.

use std::collections::BTreeMap;

use meshmorph_core::FormatError;

use crate::model::{CellZone, FaceZone, FluentMesh, NodeZone, PeriodicShadows, ZoneName};

/// Read the mesh sections of a Fluent mesh or case file.
pub fn read_fluent(data: &[u8]) -> Result<FluentMesh, FormatError> {
    let mut r = Reader {
        s: Scanner {
            data,
            pos: 0,
            counted: (0, 1),
        },
        section_line: 1,
        mesh: FluentMesh::default(),
        declared: Declared::default(),
        skipped: BTreeMap::new(),
    };
    r.run()?;
    r.finish()
}

#[derive(Default)]
struct Declared {
    nodes: Option<u32>,
    node_dim: Option<u8>,
}

struct Reader<'a> {
    s: Scanner<'a>,
    mesh: FluentMesh,
    declared: Declared,
    section_line: u64,
    skipped: BTreeMap<u32, usize>,
}

struct Scanner<'a> {
    data: &'a [u8],
    pos: usize,
    /// A line count known at a position, so that section lines cost one pass.
    counted: (usize, u64),
}

fn section_name(index: u32) -> String {
    let what = match index % 1000 {
        0 => "comment",
        1 => "header",
        2 => "dimension",
        4 => "machine configuration",
        10 => "nodes",
        12 => "cells",
        13 => "faces",
        18 => "periodic shadow faces",
        39 | 45 => "zone",
        59 => "face tree",
        _ => "section",
    };
    format!("section {index} ({what})")
}

impl<'a> Scanner<'a> {
    fn line(&self, pos: usize) -> u64 {
        let end = pos.min(self.data.len());
        memchr::memchr_iter(b'\n', &self.data[..end]).count() as u64 + 1
    }

    /// The line at `pos`, counting on from the last position asked about.
    fn line_forward(&mut self, pos: usize) -> u64 {
        let (from, line) = self.counted;
        if pos < from {
            return self.line(pos);
        }
        let end = pos.min(self.data.len());
        let line = line + memchr::memchr_iter(b'\n', &self.data[from..end]).count() as u64;
        self.counted = (end, line);
        line
    }

    fn error(&self, section: Option<u32>, message: impl Into<String>) -> FormatError {
        FormatError::at_line(self.line(self.pos), section.map(section_name), message)
    }

    fn byte_error(&self, section: u32, pos: usize, message: impl Into<String>) -> FormatError {
        FormatError::at_byte(pos as u64, Some(section_name(section)), message)
    }

    fn skip_ws(&mut self) {
        while self.pos < self.data.len() && self.data[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
    }

    fn peek(&self) -> Option<u8> {
        self.data.get(self.pos).copied()
    }

    fn expect(&mut self, byte: u8, section: Option<u32>) -> Result<(), FormatError> {
        self.skip_ws();
        match self.peek() {
            Some(b) if b == byte => {
                self.pos += 1;
                Ok(())
            }
            Some(b) => Err(self.error(
                section,
                format!("expected '{}', found '{}'", byte as char, b.escape_ascii()),
            )),
            None => Err(self.error(
                section,
                format!("expected '{}', found the end of the file", byte as char),
            )),
        }
    }

    /// The next whitespace- or parenthesis-delimited token.
    fn token(&mut self) -> &'a [u8] {
        self.skip_ws();
        let start = self.pos;
        while let Some(b) = self.peek() {
            if b.is_ascii_whitespace() || b == b'(' || b == b')' {
                break;
            }
            self.pos += 1;
        }
        &self.data[start..self.pos]
    }

    fn hex(&mut self, section: u32, what: &str) -> Result<u32, FormatError> {
        let t = self.token();
        parse_int(t, 16).ok_or_else(|| {
            self.error(
                Some(section),
                format!(
                    "expected {what} (a hexadecimal integer), found {:?}",
                    lossy(t)
                ),
            )
        })
    }

    fn real(&mut self, section: u32) -> Result<f64, FormatError> {
        self.skip_ws();
        match lexical_core::parse_partial::<f64>(&self.data[self.pos..]) {
            Ok((v, n)) if n > 0 && v.is_finite() => {
                self.pos += n;
                Ok(v)
            }
            Ok((_, n)) if n > 0 => {
                let t = lossy(&self.data[self.pos..self.pos + n]);
                Err(self.error(
                    Some(section),
                    format!("a coordinate is {t}, not a finite number"),
                ))
            }
            _ => {
                let t = self.token();
                Err(self.error(
                    Some(section),
                    format!("expected a coordinate, found {:?}", lossy(t)),
                ))
            }
        }
    }

    /// The integers of a header list `(a b c ...)`, in `radix`.
    fn header(&mut self, section: u32, radix: u32) -> Result<Vec<u32>, FormatError> {
        self.expect(b'(', Some(section))?;
        let mut values = Vec::new();
        loop {
            self.skip_ws();
            match self.peek() {
                Some(b')') => {
                    self.pos += 1;
                    return Ok(values);
                }
                None => return Err(self.error(Some(section), "unterminated header")),
                _ => {
                    let t = self.token();
                    let v = parse_int(t, radix).ok_or_else(|| {
                        self.error(
                            Some(section),
                            if too_large(t, radix) {
                                format!(
                                    "count too large: {} is beyond 4294967295, the most a \
                                     Fluent index or count holds",
                                    lossy(t)
                                )
                            } else {
                                format!("expected an integer in the header, found {:?}", lossy(t))
                            },
                        )
                    })?;
                    values.push(v);
                }
            }
        }
    }

    /// Skip to just after the ')' closing the current depth, ignoring quoted text.
    fn skip_balanced(&mut self, section: u32) -> Result<(), FormatError> {
        let start = self.pos;
        let mut depth = 1usize;
        let mut quoted = false;
        while let Some(b) = self.peek() {
            self.pos += 1;
            if quoted {
                match b {
                    b'\\' => self.pos += 1,
                    b'"' => quoted = false,
                    _ => {}
                }
                continue;
            }
            match b {
                b'"' => quoted = true,
                b'(' => depth += 1,
                b')' => {
                    depth -= 1;
                    if depth == 0 {
                        return Ok(());
                    }
                }
                _ => {}
            }
        }
        self.pos = start;
        Err(self.error(
            Some(section),
            "unbalanced parentheses: the section never ends",
        ))
    }

    /// Skip a binary section's remains up to and past `End of Binary Section N)`.
    /// Fluent writes any run of blanks before the number (`End of Binary Section
    /// 3012)` and `End of Binary Section   3012)` are both real), so the marker is the
    /// phrase, blanks, then the section's own number.
    fn skip_binary(&mut self, section: u32) -> Result<(), FormatError> {
        const PHRASE: &[u8] = b"End of Binary Section";
        let wanted = section.to_string();
        let mut from = self.pos;
        while let Some(at) = memchr::memmem::find(&self.data[from..], PHRASE) {
            let mut p = from + at + PHRASE.len();
            while self.data.get(p).is_some_and(|b| *b == b' ' || *b == b'\t') {
                p += 1;
            }
            let digits = self.data[p..]
                .iter()
                .take_while(|b| b.is_ascii_digit())
                .count();
            if &self.data[p..p + digits] == wanted.as_bytes() {
                self.pos = p + digits;
                return self.expect(b')', Some(section));
            }
            from = p;
        }
        Err(self.error(
            Some(section),
            format!("binary section without its end marker \"End of Binary Section {section})\""),
        ))
    }

    fn binary_u32(&mut self, section: u32, count: usize) -> Result<&'a [u8], FormatError> {
        self.bytes(section, count.checked_mul(4), "integers")
    }

    fn bytes(
        &mut self,
        section: u32,
        len: Option<usize>,
        what: &str,
    ) -> Result<&'a [u8], FormatError> {
        let start = self.pos;
        let end = len
            .and_then(|n| start.checked_add(n))
            .filter(|&e| e <= self.data.len())
            .ok_or_else(|| {
                self.byte_error(
                    section,
                    start,
                    format!("binary {what} run past the end of the file"),
                )
            })?;
        self.pos = end;
        Ok(&self.data[start..end])
    }
}

fn lossy(t: &[u8]) -> String {
    String::from_utf8_lossy(&t[..t.len().min(40)]).into_owned()
}

/// Whether `t` is a well-formed integer that only its size keeps from a u32.
fn too_large(t: &[u8], radix: u32) -> bool {
    !t.is_empty()
        && t.iter().all(|b| (*b as char).is_digit(radix))
        && u128::from_str_radix(std::str::from_utf8(t).unwrap_or(""), radix)
            .map_or(true, |v| v > u32::MAX as u128)
}

fn parse_int(t: &[u8], radix: u32) -> Option<u32> {
    if t.is_empty() || t.len() > 10 {
        return None;
    }
    let s = std::str::from_utf8(t).ok()?;
    u32::from_str_radix(s, radix).ok()
}

fn le_u32(b: &[u8], i: usize) -> u32 {
    u32::from_le_bytes([b[4 * i], b[4 * i + 1], b[4 * i + 2], b[4 * i + 3]])
}

impl Reader<'_> {
    fn run(&mut self) -> Result<(), FormatError> {
        loop {
            self.s.skip_ws();
            if self.s.peek().is_none() {
                return Ok(());
            }
            self.section_line = self.s.line_forward(self.s.pos);
            self.s.expect(b'(', None)?;
            let t = self.s.token();
            let index = parse_int(t, 10).ok_or_else(|| {
                self.s.error(
                    None,
                    format!("expected a section index, found {:?}", lossy(t)),
                )
            })?;
            self.section(index)?;
        }
    }

    fn section(&mut self, index: u32) -> Result<(), FormatError> {
        let binary = index >= 2000;
        match index {
            2 => {
                let t = self.s.token();
                let d = parse_int(t, 10)
                    .filter(|d| *d == 2 || *d == 3)
                    .ok_or_else(|| {
                        self.s.error(
                            Some(index),
                            format!("dimension must be 2 or 3, found {:?}", lossy(t)),
                        )
                    })?;
                self.mesh.dimension = d as u8;
                self.s.skip_balanced(index)
            }
            10 | 2010 | 3010 => self.nodes(index),
            12 | 2012 | 3012 => self.cells(index),
            13 | 2013 | 3013 => self.faces(index),
            18 | 2018 | 3018 => self.shadows(index),
            59 | 2059 | 3059 => self.face_tree(index),
            61 | 2061 | 3061 => self.interface_parents(index),
            39 | 45 => self.zone(index),
            _ => {
                *self.skipped.entry(index).or_default() += 1;
                if binary {
                    self.s.skip_binary(index)
                } else {
                    self.s.skip_balanced(index)
                }
            }
        }
    }

    /// After a section's body: the rest up to its closing parenthesis.
    fn close(&mut self, index: u32) -> Result<(), FormatError> {
        if index >= 2000 {
            self.s.skip_ws();
            if self.s.peek() == Some(b')') {
                self.s.pos += 1;
                return Ok(());
            }
            self.s.skip_binary(index)
        } else {
            self.s.expect(b')', Some(index))
        }
    }

    /// Whether a body `(` follows the header; consumes it.
    fn open_body(&mut self) -> bool {
        self.s.skip_ws();
        if self.s.peek() == Some(b'(') {
            self.s.pos += 1;
            true
        } else {
            false
        }
    }

    fn range(&self, index: u32, first: u32, last: u32) -> Result<usize, FormatError> {
        if first == 0 || last < first {
            return Err(self
                .s
                .error(Some(index), format!("bad index range {first:x}..{last:x}")));
        }
        Ok((last - first) as usize + 1)
    }

    fn nodes(&mut self, index: u32) -> Result<(), FormatError> {
        let h = self.s.header(index, 16)?;
        if h.len() < 4 {
            return Err(self.s.error(
                Some(index),
                "a node header needs (zone first last type [dimension])",
            ));
        }
        let (zone, first, last, kind) = (h[0], h[1], h[2], h[3]);
        let nd = h.get(4).map(|&d| d as u8);
        if zone == 0 {
            self.declared.nodes = Some(last);
            self.declared.node_dim = nd;
            if self.open_body() {
                self.s.skip_balanced(index)?;
            }
            return self.close(index);
        }
        let count = self.range(index, first, last)?;
        let dim = match nd.or(self.declared.node_dim).or(match self.mesh.dimension {
            0 => None,
            d => Some(d),
        }) {
            Some(d @ (2 | 3)) => d as usize,
            Some(d) => {
                return Err(self.s.error(
                    Some(index),
                    format!("node dimension must be 2 or 3, not {d}"),
                ))
            }
            None => {
                return Err(self.s.error(
                    Some(index),
                    "nodes before the dimension is known (no section 2 and no ND field)",
                ))
            }
        };
        self.mesh.node_zones.push(NodeZone {
            id: zone,
            first,
            last,
            kind,
            dimension: dim as u8,
            binary_width: match index {
                3000.. => 8,
                2000.. => 4,
                _ => 0,
            },
            body: None,
        });
        if !self.open_body() {
            return self.close(index);
        }
        // Every coordinate takes at least two bytes in ASCII ("0 "), its width in
        // binary: a header cannot ask for more nodes than the file can hold.
        let least = if index >= 3000 {
            8
        } else if index >= 2000 {
            4
        } else {
            2
        };
        if count.saturating_mul(dim * least) > self.s.data.len() - self.s.pos {
            return Err(self.s.error(
                Some(index),
                format!("{count} nodes declared, more than the rest of the file can hold"),
            ));
        }
        let end = last as usize;
        if self.mesh.nodes.len() < end {
            self.mesh.nodes.resize(end, [f64::NAN; 3]);
        }
        let at = first as usize - 1;
        let body_start = self.s.pos;
        if index >= 2000 {
            let width = if index >= 3000 { 8 } else { 4 };
            let start = self.s.pos;
            let bytes = self
                .s
                .bytes(index, count.checked_mul(dim * width), "coordinates")?;
            for (i, p) in bytes.chunks_exact(dim * width).enumerate() {
                let mut xyz = [0.0; 3];
                for (k, c) in p.chunks_exact(width).enumerate() {
                    xyz[k] = if width == 8 {
                        f64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]])
                    } else {
                        f32::from_le_bytes([c[0], c[1], c[2], c[3]]) as f64
                    };
                }
                if !xyz.iter().all(|v| v.is_finite()) {
                    return Err(self.s.byte_error(
                        index,
                        start + i * dim * width,
                        format!("node {:x} has a non-finite coordinate", first as usize + i),
                    ));
                }
                self.mesh.nodes[at + i] = xyz;
            }
        } else {
            for i in 0..count {
                let mut xyz = [0.0; 3];
                for c in xyz.iter_mut().take(dim) {
                    *c = self.s.real(index)?;
                }
                self.mesh.nodes[at + i] = xyz;
            }
        }
        if let Some(z) = self.mesh.node_zones.last_mut() {
            z.body = Some((body_start, self.s.pos));
        }
        self.s.expect(b')', Some(index))?;
        self.close(index)
    }

    fn cells(&mut self, index: u32) -> Result<(), FormatError> {
        let h = self.s.header(index, 16)?;
        if h.len() < 4 {
            return Err(self.s.error(
                Some(index),
                "a cell header needs (zone first last type [element-type])",
            ));
        }
        let (zone, first, last, zone_type) = (h[0], h[1], h[2], h[3]);
        if zone == 0 {
            if self.open_body() {
                self.s.skip_balanced(index)?;
            }
            return self.close(index);
        }
        let count = self.range(index, first, last)?;
        let element_type = h.get(4).copied();
        if let Some(t) = element_type.filter(|&t| t > 7) {
            return Err(self
                .s
                .error(Some(index), format!("unknown element type {t:x}")));
        }
        let mut cell_types = Vec::new();
        if self.open_body() {
            if element_type == Some(0) {
                cell_types.reserve(count.min(self.s.data.len()));
                if index >= 2000 {
                    let start = self.s.pos;
                    let b = self.s.binary_u32(index, count)?;
                    for i in 0..count {
                        let t = le_u32(b, i);
                        if t > 7 {
                            return Err(self.s.byte_error(
                                index,
                                start + 4 * i,
                                format!("unknown element type {t}"),
                            ));
                        }
                        cell_types.push(t as u8);
                    }
                } else {
                    for _ in 0..count {
                        let t = self.s.hex(index, "an element type")?;
                        if t > 7 {
                            return Err(self
                                .s
                                .error(Some(index), format!("unknown element type {t:x}")));
                        }
                        cell_types.push(t as u8);
                    }
                }
                self.s.expect(b')', Some(index))?;
            } else if index >= 2000 {
                // A uniform zone has no body; be lenient if one is there.
                self.s.skip_binary(index)?;
                self.push_cell_zone(zone, first, last, zone_type, element_type, cell_types);
                return Ok(());
            } else {
                self.s.skip_balanced(index)?;
            }
        } else if element_type == Some(0) {
            return Err(self.s.error(
                Some(index),
                format!("mixed cell zone {zone:x} has no list of cell types"),
            ));
        }
        self.push_cell_zone(zone, first, last, zone_type, element_type, cell_types);
        self.close(index)
    }

    fn push_cell_zone(
        &mut self,
        id: u32,
        first: u32,
        last: u32,
        zone_type: u32,
        element_type: Option<u32>,
        cell_types: Vec<u8>,
    ) {
        self.mesh.cell_zones.push(CellZone {
            id,
            first,
            last,
            zone_type,
            element_type,
            cell_types,
            line: self.section_line,
        });
    }

    fn faces(&mut self, index: u32) -> Result<(), FormatError> {
        let h = self.s.header(index, 16)?;
        if h.len() < 4 {
            return Err(self.s.error(
                Some(index),
                "a face header needs (zone first last bc-type face-type)",
            ));
        }
        let (zone, first, last, bc_type) = (h[0], h[1], h[2], h[3]);
        let face_type = h.get(4).copied().unwrap_or(0);
        if zone == 0 {
            if self.open_body() {
                self.s.skip_balanced(index)?;
            }
            return self.close(index);
        }
        let count = self.range(index, first, last)?;
        if !matches!(face_type, 0 | 2 | 3 | 4 | 5) {
            return Err(self
                .s
                .error(Some(index), format!("unknown face type {face_type:x}")));
        }
        let start_face = self.mesh.faces.len();
        if !self.open_body() {
            return Err(self
                .s
                .error(Some(index), format!("face zone {zone:x} has no faces")));
        }
        let variable = face_type == 0 || face_type == 5;
        let mut nodes: Vec<u32> = Vec::with_capacity(8);
        if index >= 2000 {
            for _ in 0..count {
                let at = self.s.pos;
                let n = if variable {
                    le_u32(self.s.binary_u32(index, 1)?, 0) as usize
                } else {
                    face_type as usize
                };
                if !(2..=4096).contains(&n) {
                    return Err(self
                        .s
                        .byte_error(index, at, format!("a face with {n} nodes")));
                }
                let b = self.s.binary_u32(index, n + 2)?;
                nodes.clear();
                nodes.extend((0..n).map(|i| le_u32(b, i)));
                let (c0, c1) = (le_u32(b, n), le_u32(b, n + 1));
                let (c0, c1) = self.check_face(index, &mut nodes, c0, c1, Some(at))?;
                self.mesh.faces.push(&nodes, c0, c1);
            }
        } else {
            for _ in 0..count {
                let n = if variable {
                    self.s.hex(index, "a face's node count")? as usize
                } else {
                    face_type as usize
                };
                if !(2..=4096).contains(&n) {
                    return Err(self.s.error(Some(index), format!("a face with {n} nodes")));
                }
                nodes.clear();
                for _ in 0..n {
                    nodes.push(self.s.hex(index, "a node index")?);
                }
                let c0 = self.s.hex(index, "a cell index")?;
                let c1 = self.s.hex(index, "a cell index")?;
                let (c0, c1) = self.check_face(index, &mut nodes, c0, c1, None)?;
                self.mesh.faces.push(&nodes, c0, c1);
            }
        }
        self.s.expect(b')', Some(index))?;
        self.mesh.face_zones.push(FaceZone {
            id: zone,
            first,
            last,
            bc_type,
            face_type,
            table: start_face..self.mesh.faces.len(),
            line: self.section_line,
        });
        self.close(index)
    }

    /// Checks a face and returns its `(c0, c1)` in Fluent's usual orientation.
    /// GAMBIT writes boundary faces with `c0 = 0` and the cell as `c1`; such a face
    /// is turned around (nodes reversed, cells swapped), which keeps its normal
    /// pointing into `c0` by the right-hand rule, as vtkFLUENTReader reads it.
    fn check_face(
        &self,
        index: u32,
        nodes: &mut [u32],
        c0: u32,
        c1: u32,
        at: Option<usize>,
    ) -> Result<(u32, u32), FormatError> {
        let message = if nodes.contains(&0) {
            "a face refers to node 0 (indices start at 1)"
        } else if c0 == 0 && c1 == 0 {
            "a face with no cell on either side"
        } else if c0 == 0 {
            nodes.reverse();
            return Ok((c1, 0));
        } else {
            return Ok((c0, c1));
        };
        Err(match at {
            Some(p) => self.s.byte_error(index, p, message),
            None => self.s.error(Some(index), message),
        })
    }

    /// `(59 (first last parent-zone child-zone) (n kid ... per parent))`: the kids
    /// of adapted faces. They are dropped from the cells, which keep their parents'
    /// shape, as vtkFLUENTReader does.
    fn face_tree(&mut self, index: u32) -> Result<(), FormatError> {
        let h = self.s.header(index, 16)?;
        if h.len() < 2 {
            return Err(self
                .s
                .error(Some(index), "a face-tree header needs (first last ...)"));
        }
        let count = self.range(index, h[0], h[1])?;
        let before = self.mesh.dropped_faces.len();
        if self.open_body() {
            for _ in 0..count {
                if index >= 2000 {
                    let n = le_u32(self.s.binary_u32(index, 1)?, 0) as usize;
                    let kids = self.s.binary_u32(index, n)?;
                    self.mesh
                        .dropped_faces
                        .extend((0..n).map(|i| le_u32(kids, i)));
                } else {
                    let n = self.s.hex(index, "a child count")?;
                    for _ in 0..n {
                        let kid = self.s.hex(index, "a child face")?;
                        self.mesh.dropped_faces.push(kid);
                    }
                }
            }
            self.s.expect(b')', Some(index))?;
        }
        let dropped = self.mesh.dropped_faces.len() - before;
        self.mesh.notes.push(format!(
            "section {index}: dropped {dropped} child face(s) of {count} adapted parent face(s)"
        ));
        self.close(index)
    }

    /// `(61 (first last) (parent0 parent1 ... per face))`: faces first..last are
    /// interface children; they are dropped from the cells.
    fn interface_parents(&mut self, index: u32) -> Result<(), FormatError> {
        let h = self.s.header(index, 16)?;
        if h.len() < 2 {
            return Err(self
                .s
                .error(Some(index), "an interface header needs (first last)"));
        }
        let count = self.range(index, h[0], h[1])?;
        self.mesh.dropped_faces.extend(h[0]..=h[1]);
        if self.open_body() {
            if index >= 2000 {
                self.s.skip_binary(index)?;
                self.mesh.notes.push(format!(
                    "section {index}: dropped {count} interface face(s)"
                ));
                return Ok(());
            }
            self.s.skip_balanced(index)?;
        }
        self.mesh.notes.push(format!(
            "section {index}: dropped {count} interface face(s)"
        ));
        self.close(index)
    }

    fn shadows(&mut self, index: u32) -> Result<(), FormatError> {
        let h = self.s.header(index, 16)?;
        if h.len() < 4 {
            return Err(self.s.error(
                Some(index),
                "a periodic header needs (first last periodic-zone shadow-zone)",
            ));
        }
        let count = self.range(index, h[0], h[1])?;
        let mut pairs = Vec::with_capacity(count.min(self.s.data.len() / 4));
        if self.open_body() {
            if index >= 2000 {
                let b = self.s.binary_u32(index, 2 * count)?;
                pairs.extend((0..count).map(|i| [le_u32(b, 2 * i), le_u32(b, 2 * i + 1)]));
            } else {
                for _ in 0..count {
                    let a = self.s.hex(index, "a face index")?;
                    let b = self.s.hex(index, "a face index")?;
                    pairs.push([a, b]);
                }
            }
            self.s.expect(b')', Some(index))?;
        }
        self.mesh.periodic_shadows.push(PeriodicShadows {
            periodic_zone: h[2],
            shadow_zone: h[3],
            pairs,
        });
        self.close(index)
    }

    /// `(39 (id type name [domain]) (settings))` or `(45 ...)`; ids are decimal.
    fn zone(&mut self, index: u32) -> Result<(), FormatError> {
        self.s.expect(b'(', Some(index))?;
        let t = self.s.token();
        let id = parse_int(t, 10).ok_or_else(|| {
            self.s.error(
                Some(index),
                format!("expected a zone id, found {:?}", lossy(t)),
            )
        })?;
        let kind = String::from_utf8_lossy(self.s.token()).into_owned();
        let name = String::from_utf8_lossy(self.s.token())
            .trim_matches('"')
            .to_string();
        if kind.is_empty() || name.is_empty() {
            return Err(self
                .s
                .error(Some(index), "a zone section needs a type and a name"));
        }
        self.s.skip_balanced(index)?; // rest of the header (domain id)
        self.mesh.zone_names.insert(id, ZoneName { kind, name });
        self.s.skip_balanced(index) // the settings and the section's end
    }

    fn finish(mut self) -> Result<FluentMesh, FormatError> {
        if self.mesh.dimension == 0 {
            self.mesh.dimension = self.declared.node_dim.unwrap_or(3);
        }
        let hole = self.mesh.nodes.iter().position(|p| p[0].is_nan());
        let given = self.mesh.nodes.len();
        let missing = match (hole, self.declared.nodes) {
            (Some(i), _) => Some(i),
            (None, Some(n)) if n as usize > given => Some(given),
            (None, Some(n)) if (n as usize) < given => {
                return Err(self.s.error(
                    None,
                    format!("nodes up to {given:x} were given but {n:x} declared"),
                ));
            }
            _ => None,
        };
        if let Some(i) = missing {
            return Err(FormatError::at_line(
                self.s.line(self.s.data.len()),
                Some("nodes".into()),
                format!("node {:x} is declared but never given", i + 1),
            ));
        }
        let nnodes = self.mesh.nodes.len() as u32;
        for zone in &self.mesh.face_zones {
            let nodes = &self.mesh.faces.nodes[self.mesh.faces.offsets[zone.table.start]
                ..self.mesh.faces.offsets[zone.table.end]];
            if let Some(&n) = nodes.iter().find(|&&n| n > nnodes) {
                return Err(FormatError::at_line(
                    zone.line,
                    Some(format!("face zone {}", zone.id)),
                    format!("a face refers to node {n:x}, but there are {nnodes:x} nodes"),
                ));
            }
        }
        for (index, n) in &self.skipped {
            let what = match index % 1000 {
                62 => Some("non-conformal face pairs"),
                _ => None,
            };
            if let Some(w) = what {
                self.mesh
                    .notes
                    .push(format!("skipped {n} section(s) {index}: {w}"));
            }
        }
        Ok(self.mesh)
    }
}
