//! Legacy `.vtk`: versions 4.2 (`CELLS n size` with counts inline) and 5.1
//! (`OFFSETS` / `CONNECTIVITY`), ASCII and binary (big endian), datasets
//! UNSTRUCTURED_GRID and POLYDATA, and STRUCTURED_GRID for reading (its hexahedra,
//! quads or lines built from DIMENSIONS, the lattice kept as the mesh's structure). Arrays: SCALARS, VECTORS, NORMALS, TENSORS and
//! FIELD; LOOKUP_TABLE and METADATA blocks are skipped.

use std::io::Write;

use meshmorph_core::{CellType, Field, FieldValues, FormatError};

use crate::array::{decode_raw, Scalar, Values};
use crate::grid::{VtkCells, VtkGrid};
use crate::polydata::{PolySection, PolySections};

struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
    binary: bool,
    section: &'static str,
}

impl<'a> Cursor<'a> {
    fn line_at(&self, pos: usize) -> u64 {
        1 + self.data[..pos.min(self.data.len())]
            .iter()
            .filter(|&&b| b == b'\n')
            .count() as u64
    }

    fn err(&self, message: impl Into<String>) -> FormatError {
        let pos = self.pos.min(self.data.len());
        let mut e =
            FormatError::at_line(self.line_at(pos), Some(self.section.to_string()), message);
        if let FormatError::Parse { location, .. } = &mut e {
            location.byte_offset = Some(pos as u64);
        }
        e
    }

    /// The next non-blank line, trimmed; `None` at the end.
    fn line(&mut self) -> Option<&'a str> {
        while self.pos < self.data.len() {
            let start = self.pos;
            let end = self.data[start..]
                .iter()
                .position(|&b| b == b'\n')
                .map_or(self.data.len(), |i| start + i);
            self.pos = (end + 1).min(self.data.len()).max(end);
            if end == self.data.len() {
                self.pos = end;
            }
            let text = std::str::from_utf8(&self.data[start..end])
                .unwrap_or("")
                .trim();
            if !text.is_empty() {
                return Some(text);
            }
        }
        None
    }

    fn values(&mut self, scalar: Scalar, count: usize) -> Result<Values, FormatError> {
        if self.binary {
            let size = scalar.size();
            let n = count
                .checked_mul(size)
                .ok_or_else(|| self.err("array size overflows"))?;
            let bytes = self
                .data
                .get(self.pos..self.pos.saturating_add(n))
                .ok_or_else(|| {
                    self.err(format!(
                        "binary data ends early: {count} values of {size} bytes declared"
                    ))
                })?;
            let v = decode_raw(bytes, scalar, true, count)
                .ok_or_else(|| self.err("binary data ends early"))?;
            self.pos += n;
            // The binary block ends with a newline.
            if self.data.get(self.pos) == Some(&b'\n') {
                self.pos += 1;
            }
            Ok(v)
        } else {
            let mut ints = Vec::new();
            let mut floats = Vec::new();
            let float = scalar.is_float();
            for k in 0..count {
                while self.pos < self.data.len() && self.data[self.pos].is_ascii_whitespace() {
                    self.pos += 1;
                }
                let start = self.pos;
                while self.pos < self.data.len() && !self.data[self.pos].is_ascii_whitespace() {
                    self.pos += 1;
                }
                let t = &self.data[start..self.pos];
                if t.is_empty() {
                    return Err(self.err(format!("{count} values declared, {k} found")));
                }
                if float {
                    floats.push(crate::array::parse_f64(t).ok_or_else(|| {
                        self.err(format!("not a number: {:?}", String::from_utf8_lossy(t)))
                    })?);
                } else {
                    ints.push(lexical_core::parse::<i64>(t).map_err(|_| {
                        self.err(format!("not an integer: {:?}", String::from_utf8_lossy(t)))
                    })?);
                }
            }
            Ok(if float {
                Values::F64(floats)
            } else {
                Values::I64(ints)
            })
        }
    }

    /// `count` strings of a `string` array: a line each in ASCII (`%XX` escapes
    /// decoded), length-prefixed in binary (VTK's `vtkDataWriter` prefix: one
    /// byte `0xC0 | n` below 64, two bytes `0x8000 | n` below 2^14, four bytes
    /// `0x4000_0000 | n` below 2^30, else eight).
    fn strings(&mut self, count: usize) -> Result<Vec<String>, FormatError> {
        let mut out = Vec::with_capacity(count.min(self.data.len()));
        for _ in 0..count {
            if self.binary {
                let first = *self
                    .data
                    .get(self.pos)
                    .ok_or_else(|| self.err("a string array ends early"))?;
                let (width, mask) = match first >> 6 {
                    3 => (1, 0x3f_u64),
                    2 => (2, 0x3fff),
                    1 => (4, 0x3fff_ffff),
                    _ => (8, u64::MAX >> 2),
                };
                let head = self
                    .data
                    .get(self.pos..self.pos + width)
                    .ok_or_else(|| self.err("a string array ends early"))?;
                let n = head.iter().fold(0u64, |a, &b| (a << 8) | u64::from(b)) & mask;
                self.pos += width;
                let n = usize::try_from(n).unwrap_or(usize::MAX);
                let bytes = self
                    .data
                    .get(self.pos..self.pos.saturating_add(n))
                    .ok_or_else(|| self.err("a string array ends early"))?;
                out.push(String::from_utf8_lossy(bytes).into_owned());
                self.pos += n;
            } else {
                let line = self
                    .line()
                    .ok_or_else(|| self.err("a string array ends early"))?;
                out.push(decode_percent(line));
            }
        }
        if self.binary && self.data.get(self.pos) == Some(&b'\n') {
            self.pos += 1;
        }
        Ok(out)
    }

    fn indices(&mut self, scalar: Scalar, count: usize) -> Result<Vec<usize>, FormatError> {
        let v = self
            .values(scalar, count)?
            .into_i64()
            .ok_or_else(|| self.err("indices must be integers"))?;
        v.into_iter()
            .map(|x| usize::try_from(x).map_err(|_| self.err(format!("negative index {x}"))))
            .collect()
    }
}

fn number(cur: &Cursor, word: Option<&str>) -> Result<usize, FormatError> {
    word.and_then(|w| w.parse().ok())
        .ok_or_else(|| cur.err(format!("expected a count, found {:?}", word.unwrap_or(""))))
}

fn scalar(cur: &Cursor, word: Option<&str>) -> Result<Scalar, FormatError> {
    word.and_then(Scalar::parse)
        .ok_or_else(|| cur.err(format!("unknown data type {:?}", word.unwrap_or(""))))
}

/// Read a legacy file.
pub fn read_legacy(data: &[u8]) -> Result<VtkGrid, FormatError> {
    let mut cur = Cursor {
        data,
        pos: 0,
        binary: false,
        section: "header",
    };
    let magic = cur.line().ok_or_else(|| cur.err("empty file"))?;
    if !magic
        .to_ascii_lowercase()
        .starts_with("# vtk datafile version")
    {
        return Err(cur.err("not a legacy VTK file (no '# vtk DataFile Version' line)"));
    }
    // The title line may be blank, so take the raw next line.
    let title_end = data[cur.pos..]
        .iter()
        .position(|&b| b == b'\n')
        .map_or(data.len(), |i| cur.pos + i);
    cur.pos = (title_end + 1).min(data.len());
    let mode = cur
        .line()
        .ok_or_else(|| cur.err("missing ASCII/BINARY line"))?;
    cur.binary = match mode.to_ascii_uppercase().as_str() {
        "ASCII" => false,
        "BINARY" => true,
        other => return Err(cur.err(format!("expected ASCII or BINARY, found {other:?}"))),
    };
    let dataset = cur.line().ok_or_else(|| cur.err("missing DATASET line"))?;
    let kind = dataset
        .split_whitespace()
        .nth(1)
        .unwrap_or("")
        .to_ascii_uppercase();
    const KINDS: [&str; 5] = [
        "UNSTRUCTURED_GRID",
        "POLYDATA",
        "STRUCTURED_GRID",
        "RECTILINEAR_GRID",
        "STRUCTURED_POINTS",
    ];
    if !KINDS.contains(&kind.as_str()) {
        return Err(cur.err(format!(
            "DATASET {kind} is not supported ({} are)",
            KINDS.join(", ")
        )));
    }
    let lattice = matches!(
        kind.as_str(),
        "STRUCTURED_GRID" | "RECTILINEAR_GRID" | "STRUCTURED_POINTS"
    );
    let mut dimensions: Option<[usize; 3]> = None;
    // RECTILINEAR_GRID's coordinate lists; STRUCTURED_POINTS' origin and spacing.
    let mut axes: [Option<Vec<f64>>; 3] = [None, None, None];
    let mut origin = [0.0; 3];
    let mut spacing = [1.0; 3];
    let mut grid = VtkGrid::default();
    let mut cells: Option<(Vec<usize>, Vec<usize>)> = None;
    let mut types: Option<Vec<u8>> = None;
    let mut poly = PolySections::default();
    let mut attribute_target: Option<(bool, usize)> = None;
    let mut cells_at = 0usize;
    while let Some(line) = cur.line() {
        let mut words = line.split_whitespace();
        let key = words.next().unwrap_or("").to_ascii_uppercase();
        match key.as_str() {
            "X_COORDINATES" | "Y_COORDINATES" | "Z_COORDINATES" if kind == "RECTILINEAR_GRID" => {
                cur.section = match key.as_str() {
                    "X_COORDINATES" => "X_COORDINATES",
                    "Y_COORDINATES" => "Y_COORDINATES",
                    _ => "Z_COORDINATES",
                };
                let axis = (key.as_bytes()[0] - b'X') as usize;
                let n = number(&cur, words.next())?;
                let s = scalar(&cur, words.next())?;
                axes[axis] = Some(cur.values(s, n)?.into_f64());
            }
            "ORIGIN" | "SPACING" | "ASPECT_RATIO" if kind == "STRUCTURED_POINTS" => {
                cur.section = if key == "ORIGIN" { "ORIGIN" } else { "SPACING" };
                let mut v = [0.0; 3];
                for x in v.iter_mut() {
                    *x = words
                        .next()
                        .and_then(|w| w.parse::<f64>().ok())
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| cur.err("expected three finite numbers"))?;
                }
                if key == "ORIGIN" {
                    origin = v;
                } else {
                    spacing = v;
                }
            }
            "DIMENSIONS" if lattice => {
                cur.section = "DIMENSIONS";
                let mut d = [0; 3];
                for v in d.iter_mut() {
                    *v = number(&cur, words.next())?;
                }
                dimensions = Some(d);
            }
            "POINTS" => {
                cur.section = "POINTS";
                let n = number(&cur, words.next())?;
                let s = scalar(&cur, words.next())?;
                let v = cur
                    .values(
                        s,
                        n.checked_mul(3).ok_or_else(|| cur.err("too many points"))?,
                    )?
                    .into_f64();
                grid.points = v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
            }
            "CELLS" | "VERTICES" | "LINES" | "POLYGONS" | "TRIANGLE_STRIPS" => {
                cur.section = match key.as_str() {
                    "CELLS" => "CELLS",
                    "VERTICES" => "VERTICES",
                    "LINES" => "LINES",
                    "POLYGONS" => "POLYGONS",
                    _ => "TRIANGLE_STRIPS",
                };
                cells_at = cur.pos;
                let a = number(&cur, words.next())?;
                let b = number(&cur, words.next())?;
                let parsed = read_cell_array(&mut cur, a, b)?;
                match key.as_str() {
                    "CELLS" => cells = Some(parsed),
                    "VERTICES" => poly.verts = Some(PolySection::from_offsets(parsed.0, parsed.1)),
                    "LINES" => poly.lines = Some(PolySection::from_offsets(parsed.0, parsed.1)),
                    "POLYGONS" => poly.polys = Some(PolySection::from_offsets(parsed.0, parsed.1)),
                    _ => poly.strips = Some(PolySection::from_offsets(parsed.0, parsed.1)),
                }
            }
            "CELL_TYPES" => {
                cur.section = "CELL_TYPES";
                let n = number(&cur, words.next())?;
                let v = cur.indices(Scalar::I32, n)?;
                types = Some(
                    v.into_iter()
                        .map(|t| u8::try_from(t).map_err(|_| cur.err(format!("cell type {t}"))))
                        .collect::<Result<_, _>>()?,
                );
            }
            "POINT_DATA" | "CELL_DATA" => {
                cur.section = if key == "POINT_DATA" {
                    "POINT_DATA"
                } else {
                    "CELL_DATA"
                };
                attribute_target = Some((key == "POINT_DATA", number(&cur, words.next())?));
            }
            "SCALARS"
            | "VECTORS"
            | "NORMALS"
            | "TENSORS"
            | "TEXTURE_COORDINATES"
            | "COLOR_SCALARS" => {
                let (is_point, n) = attribute_target
                    .ok_or_else(|| cur.err(format!("{key} before POINT_DATA or CELL_DATA")))?;
                let name = words
                    .next()
                    .ok_or_else(|| cur.err("missing array name"))?
                    .to_string();
                let (s, comps) = match key.as_str() {
                    "SCALARS" => {
                        let s = scalar(&cur, words.next())?;
                        let c = words.next().map_or(Ok(1), |w| number(&cur, Some(w)))?;
                        // LOOKUP_TABLE line follows (optional in practice).
                        let save = cur.pos;
                        match cur.line() {
                            Some(l) if l.to_ascii_uppercase().starts_with("LOOKUP_TABLE") => {}
                            _ => cur.pos = save,
                        }
                        (s, c)
                    }
                    "TEXTURE_COORDINATES" => {
                        let c = number(&cur, words.next())?;
                        (scalar(&cur, words.next())?, c)
                    }
                    "COLOR_SCALARS" => {
                        let c = number(&cur, words.next())?;
                        (if cur.binary { Scalar::U8 } else { Scalar::F32 }, c)
                    }
                    "TENSORS" => (scalar(&cur, words.next())?, 9),
                    _ => (scalar(&cur, words.next())?, 3),
                };
                let v = cur.values(
                    s,
                    n.checked_mul(comps)
                        .ok_or_else(|| cur.err("array too large"))?,
                )?;
                push_field(&mut grid, is_point, &name, comps, v);
            }
            "FIELD" => {
                let k = number(&cur, words.nth(1))?;
                for _ in 0..k {
                    let header = cur.line().ok_or_else(|| cur.err("FIELD ends early"))?;
                    let mut w = header.split_whitespace();
                    let name = decode_percent(w.next().unwrap_or(""));
                    let comps = number(&cur, w.next())?;
                    let tuples = number(&cur, w.next())?;
                    let kind = w.next();
                    if kind.is_some_and(|t| t.eq_ignore_ascii_case("string")) {
                        let n = comps
                            .checked_mul(tuples)
                            .filter(|&n| n <= data.len())
                            .ok_or_else(|| cur.err("string array too large"))?;
                        let strings = cur.strings(n)?;
                        if attribute_target.is_none() {
                            grid.string_tables.push((name, strings));
                        }
                        skip_metadata(&mut cur);
                        continue;
                    }
                    let s = scalar(&cur, kind)?;
                    let v = cur.values(
                        s,
                        comps
                            .checked_mul(tuples)
                            .ok_or_else(|| cur.err("array too large"))?,
                    )?;
                    match attribute_target {
                        Some((is_point, n)) if tuples == n => {
                            push_field(&mut grid, is_point, &name, comps, v);
                        }
                        // A dataset's byte table: strings, a 0 after each.
                        None if name.ends_with("_names") || s == Scalar::U8 || s == Scalar::I8 => {
                            let bytes: Vec<u8> = match v {
                                Values::I64(b) => b.into_iter().map(|x| x as u8).collect(),
                                Values::F64(b) => b.into_iter().map(|x| x as u8).collect(),
                            };
                            grid.string_tables
                                .push((name, crate::sets::table_strings(&bytes)));
                        }
                        _ => {}
                    }
                    skip_metadata(&mut cur);
                }
            }
            "LOOKUP_TABLE" => {
                let _name = words.next();
                let n = number(&cur, words.next())?;
                let s = if cur.binary { Scalar::U8 } else { Scalar::F32 };
                cur.values(
                    s,
                    n.checked_mul(4).ok_or_else(|| cur.err("table too large"))?,
                )?;
            }
            "METADATA" => skip_metadata_block(&mut cur),
            other => return Err(cur.err(format!("unknown section {other:?}"))),
        }
    }
    if lattice {
        cur.section = "DIMENSIONS";
        let dims = dimensions.ok_or_else(|| cur.err(format!("{kind} without DIMENSIONS")))?;
        match kind.as_str() {
            "RECTILINEAR_GRID" => {
                let [x, y, z] = axes;
                let (Some(x), Some(y), Some(z)) = (x, y, z) else {
                    return Err(cur.err("RECTILINEAR_GRID needs X_, Y_ and Z_COORDINATES"));
                };
                if [x.len(), y.len(), z.len()] != dims {
                    return Err(cur.err(format!(
                        "DIMENSIONS {} {} {} do not match coordinate lists of {}, {} and {}",
                        dims[0],
                        dims[1],
                        dims[2],
                        x.len(),
                        y.len(),
                        z.len()
                    )));
                }
                crate::grid::lattice_size(dims, crate::grid::lattice_limit(data.len()))
                    .map_err(|m| cur.err(m))?;
                grid.points = crate::grid::rectilinear_points(&x, &y, &z);
            }
            "STRUCTURED_POINTS" => {
                crate::grid::lattice_size(dims, crate::grid::lattice_limit(data.len()))
                    .map_err(|m| cur.err(m))?;
                grid.points =
                    crate::grid::image_points(dims, [0; 3], origin, spacing, crate::grid::IDENTITY);
            }
            _ => {}
        }
        if dims.iter().try_fold(1usize, |p, &d| p.checked_mul(d)) != Some(grid.points.len()) {
            return Err(cur.err(format!(
                "DIMENSIONS {} {} {} do not match the {} points",
                dims[0],
                dims[1],
                dims[2],
                grid.points.len()
            )));
        }
        grid.cells = crate::grid::structured_cells(dims);
        grid.structure = Some(dims);
        grid.checked = true;
        return Ok(grid);
    }
    if kind == "POLYDATA" {
        let (cells, source, note) = poly.into_cells_with_source().map_err(|m| cur.err(m))?;
        grid.cells = cells;
        grid.notes.extend(note);
        // A split poly-line or strip repeats its cell data for every piece.
        grid.cell_data = grid
            .cell_data
            .iter()
            .map(|f| crate::xml::expand(f, &source))
            .collect::<Result<_, _>>()
            .map_err(|m| cur.err(m))?;
    } else {
        let (offsets, connectivity) = cells.unwrap_or((vec![0], Vec::new()));
        let types = types.unwrap_or_default();
        if types.len() + 1 != offsets.len() {
            return Err(cur.err(format!(
                "CELLS has {} cells, CELL_TYPES {}",
                offsets.len() - 1,
                types.len()
            )));
        }
        grid.cells = legacy_polyhedra(types, offsets, connectivity).map_err(|m| cur.err(m))?;
        if let Some((source, note)) = grid.cells.split_composite() {
            grid.cell_data = grid
                .cell_data
                .iter()
                .map(|f| crate::xml::expand(f, &source))
                .collect::<Result<_, _>>()
                .map_err(|m| cur.err(m))?;
            grid.notes.push(note);
        }
    }
    cur.pos = cells_at;
    cur.section = "CELLS";
    grid.cells
        .check(grid.points.len())
        .map_err(|m| cur.err(m))?;
    grid.checked = true;
    Ok(grid)
}

/// A legacy ASCII string with VTK's `%XX` escapes decoded.
fn decode_percent(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = b
            .get(i + 1..i + 3)
            .and_then(|h| std::str::from_utf8(h).ok())
            .and_then(|h| u8::from_str_radix(h, 16).ok());
        match (b[i], hex) {
            (b'%', Some(v)) => {
                out.push(v);
                i += 3;
            }
            (c, _) => {
                out.push(c);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// A string as VTK's legacy ASCII writes it: blanks, `%` and unprintable bytes as
/// `%XX`.
fn encode_percent(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for b in text.bytes() {
        if b.is_ascii_graphic() && b != b'%' {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

/// Legacy 4.2 polyhedra carry their faces inline: `[nfaces, n0, ids.., n1, ..]`.
fn legacy_polyhedra(
    types: Vec<u8>,
    offsets: Vec<usize>,
    connectivity: Vec<usize>,
) -> Result<VtkCells, String> {
    let poly = CellType::Polyhedron.vtk_id();
    if !types.contains(&poly) {
        return Ok(VtkCells {
            types,
            offsets,
            connectivity,
            faces: Vec::new(),
        });
    }
    let mut out = VtkCells {
        offsets: vec![0],
        ..VtkCells::default()
    };
    for (i, &t) in types.iter().enumerate() {
        let cell = &connectivity[offsets[i]..offsets[i + 1]];
        if t == poly {
            let mut faces = Vec::new();
            let nfaces = *cell.first().ok_or("empty polyhedron")?;
            let mut at = 1;
            for _ in 0..nfaces {
                let n = *cell.get(at).ok_or("polyhedron face list ends early")?;
                let f = cell
                    .get(at + 1..at + 1 + n)
                    .ok_or("polyhedron face list ends early")?;
                faces.push(f.to_vec());
                at += 1 + n;
            }
            let pts = meshmorph_core::unique_in_order(faces.iter().flatten().copied());
            out.connectivity.extend_from_slice(&pts);
            out.faces.push(Some(faces));
        } else {
            out.connectivity.extend_from_slice(cell);
            out.faces.push(None);
        }
        out.types.push(t);
        out.offsets.push(out.connectivity.len());
    }
    Ok(out)
}

fn skip_metadata(cur: &mut Cursor) {
    let save = cur.pos;
    match cur.line() {
        Some(l) if l.eq_ignore_ascii_case("METADATA") => skip_metadata_block(cur),
        _ => cur.pos = save,
    }
}

/// METADATA blocks end at the first blank line.
fn skip_metadata_block(cur: &mut Cursor) {
    while cur.pos < cur.data.len() {
        let start = cur.pos;
        let end = cur.data[start..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(cur.data.len(), |i| start + i);
        cur.pos = (end + 1).min(cur.data.len());
        if cur.data[start..end].iter().all(|b| b.is_ascii_whitespace()) {
            break;
        }
    }
}

fn push_field(grid: &mut VtkGrid, is_point: bool, name: &str, comps: usize, v: Values) {
    let values = match v {
        Values::F64(x) => FieldValues::F64(x),
        Values::I64(x) => FieldValues::I64(x),
    };
    let f = Field {
        name: name.to_string(),
        components: comps,
        values,
    };
    if is_point {
        grid.point_data.push(f);
    } else {
        grid.cell_data.push(f);
    }
}

/// A cell array in either layout; returns (`cells + 1` offsets, connectivity).
fn read_cell_array(
    cur: &mut Cursor,
    a: usize,
    b: usize,
) -> Result<(Vec<usize>, Vec<usize>), FormatError> {
    let save = cur.pos;
    if let Some(line) = cur.line() {
        if line.to_ascii_uppercase().starts_with("OFFSETS") {
            let s = scalar(cur, line.split_whitespace().nth(1))?;
            let offsets = cur.indices(s, a)?;
            let line = cur.line().ok_or_else(|| cur.err("missing CONNECTIVITY"))?;
            if !line.to_ascii_uppercase().starts_with("CONNECTIVITY") {
                return Err(cur.err(format!("expected CONNECTIVITY, found {line:?}")));
            }
            let s = scalar(cur, line.split_whitespace().nth(1))?;
            let connectivity = cur.indices(s, b)?;
            if offsets.first().copied().unwrap_or(0) != 0
                || offsets.last().copied().unwrap_or(0) != connectivity.len()
                || offsets.windows(2).any(|w| w[0] > w[1])
            {
                return Err(cur.err("OFFSETS do not match CONNECTIVITY"));
            }
            return Ok((
                if offsets.is_empty() { vec![0] } else { offsets },
                connectivity,
            ));
        }
    }
    cur.pos = save;
    let flat = cur.indices(Scalar::I32, b)?;
    // `a` and `b` are the file's claims: reserve only what `flat` can back.
    let mut offsets = Vec::with_capacity(a.min(flat.len()) + 1);
    offsets.push(0);
    let mut connectivity = Vec::with_capacity(b.saturating_sub(a).min(flat.len()));
    let mut at = 0;
    for _ in 0..a {
        let n = *flat
            .get(at)
            .ok_or_else(|| cur.err("cell list ends early"))?;
        let ids = flat
            .get(at + 1..at + 1 + n)
            .ok_or_else(|| cur.err("cell list ends early"))?;
        connectivity.extend_from_slice(ids);
        offsets.push(connectivity.len());
        at += 1 + n;
    }
    Ok((offsets, connectivity))
}

/// Write a legacy UNSTRUCTURED_GRID file.
pub fn write_legacy(
    grid: &VtkGrid,
    out: &mut dyn Write,
    binary: bool,
    version51: bool,
) -> Result<(), FormatError> {
    let has_poly = grid.cells.faces.iter().any(Option::is_some);
    let mut w = LegacyWriter { out, binary };
    writeln!(
        w.out,
        "# vtk DataFile Version {}",
        if version51 { "5.1" } else { "4.2" }
    )?;
    writeln!(w.out, "written by meshmorph")?;
    writeln!(w.out, "{}", if binary { "BINARY" } else { "ASCII" })?;
    writeln!(w.out, "DATASET UNSTRUCTURED_GRID")?;
    // String tables as bytes, a 0 after each string (see `xml::write_string_tables`
    // for why not VTK's `string` arrays).
    if !grid.string_tables.is_empty() {
        writeln!(w.out, "FIELD FieldData {}", grid.string_tables.len())?;
        for (name, strings) in &grid.string_tables {
            let bytes = crate::sets::table_bytes(strings);
            // As `double`: the one type word that VTK's and meshio's 4.2 and 5.1
            // readers all read alike in a FIELD (meshio's 5.1 reader knows no byte
            // type, VTK's no `vtktypeuint8` there, and meshio takes `int` as 64-bit).
            writeln!(w.out, "{} 1 {} double", encode_percent(name), bytes.len())?;
            if binary {
                for &b in &bytes {
                    w.out.write_all(&f64::from(b).to_be_bytes())?;
                }
                writeln!(w.out)?;
            } else {
                let text: Vec<String> = bytes.iter().map(u8::to_string).collect();
                writeln!(w.out, "{}", text.join(" "))?;
            }
        }
    }
    writeln!(w.out, "POINTS {} double", grid.points.len())?;
    let flat: Vec<f64> = grid.points.iter().flatten().copied().collect();
    w.floats(&flat, 3)?;
    let ncells = grid.cells.types.len();
    // Polyhedra go inline with their faces, which only the 4.2 layout can hold.
    let conn: Vec<i64>;
    let offsets: Vec<i64>;
    if has_poly {
        let mut c = Vec::new();
        let mut o = vec![0i64];
        for i in 0..ncells {
            match &grid.cells.faces[i] {
                Some(faces) => {
                    c.push(faces.len() as i64);
                    for f in faces {
                        c.push(f.len() as i64);
                        c.extend(f.iter().map(|&p| p as i64));
                    }
                }
                None => c.extend(
                    grid.cells.connectivity[grid.cells.offsets[i]..grid.cells.offsets[i + 1]]
                        .iter()
                        .map(|&p| p as i64),
                ),
            }
            o.push(c.len() as i64);
        }
        conn = c;
        offsets = o;
    } else {
        conn = grid.cells.connectivity.iter().map(|&p| p as i64).collect();
        offsets = grid.cells.offsets.iter().map(|&p| p as i64).collect();
    }
    if version51 && !has_poly {
        writeln!(w.out, "CELLS {} {}", ncells + 1, conn.len())?;
        writeln!(w.out, "OFFSETS vtktypeint64")?;
        w.int64(&offsets, 9)?;
        writeln!(w.out, "CONNECTIVITY vtktypeint64")?;
        w.int64(&conn, 9)?;
    } else {
        if version51 {
            return Err(FormatError::Unsupported(
                "legacy VTK 5.1 polyhedra are not written; use version=4.2 or .vtu".into(),
            ));
        }
        writeln!(w.out, "CELLS {} {}", ncells, ncells + conn.len())?;
        let mut flat = Vec::with_capacity(ncells + conn.len());
        for i in 0..ncells {
            let (a, b) = (offsets[i] as usize, offsets[i + 1] as usize);
            flat.push((b - a) as i64);
            flat.extend_from_slice(&conn[a..b]);
        }
        w.int32(&flat, 9)?;
    }
    writeln!(w.out, "CELL_TYPES {ncells}")?;
    let types: Vec<i64> = grid.cells.types.iter().map(|&t| t as i64).collect();
    w.int32(&types, 9)?;
    for (is_point, fields, n) in [
        (true, &grid.point_data, grid.points.len()),
        (false, &grid.cell_data, ncells),
    ] {
        if fields.is_empty() {
            continue;
        }
        writeln!(
            w.out,
            "{} {n}",
            if is_point { "POINT_DATA" } else { "CELL_DATA" }
        )?;
        writeln!(w.out, "FIELD FieldData {}", fields.len())?;
        for f in fields {
            let name: String = f
                .name
                .chars()
                .map(|c| if c.is_whitespace() { '_' } else { c })
                .collect();
            match &f.values {
                FieldValues::F64(v) => {
                    writeln!(w.out, "{name} {} {n} double", f.components)?;
                    w.floats(v, f.components.max(1))?;
                }
                // 4.2 readers (meshio's among them) know `int` but not
                // `vtktypeint64`; `int` is 32 bits on every platform, unlike `long`.
                FieldValues::I64(v)
                    if !version51 && v.iter().all(|&x| i32::try_from(x).is_ok()) =>
                {
                    writeln!(w.out, "{name} {} {n} int", f.components)?;
                    w.int32(v, f.components.max(1))?;
                }
                FieldValues::I64(v) => {
                    writeln!(w.out, "{name} {} {n} vtktypeint64", f.components)?;
                    w.int64(v, f.components.max(1))?;
                }
            }
        }
    }
    Ok(())
}

struct LegacyWriter<'a> {
    out: &'a mut dyn Write,
    binary: bool,
}

impl LegacyWriter<'_> {
    fn floats(&mut self, v: &[f64], per_line: usize) -> std::io::Result<()> {
        if self.binary {
            let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_be_bytes()).collect();
            self.out.write_all(&bytes)?;
            return writeln!(self.out);
        }
        let mut s = String::with_capacity(v.len() * 20);
        for (i, x) in v.iter().enumerate() {
            s.push_str(&format!("{x:?}"));
            s.push(if (i + 1) % per_line == 0 { '\n' } else { ' ' });
        }
        if !s.ends_with('\n') {
            s.push('\n');
        }
        self.out.write_all(s.as_bytes())
    }

    fn int64(&mut self, v: &[i64], per_line: usize) -> std::io::Result<()> {
        if self.binary {
            let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_be_bytes()).collect();
            self.out.write_all(&bytes)?;
            return writeln!(self.out);
        }
        self.ints_ascii(v, per_line)
    }

    fn int32(&mut self, v: &[i64], per_line: usize) -> std::io::Result<()> {
        if self.binary {
            let bytes: Vec<u8> = v.iter().flat_map(|&x| (x as i32).to_be_bytes()).collect();
            self.out.write_all(&bytes)?;
            return writeln!(self.out);
        }
        self.ints_ascii(v, per_line)
    }

    fn ints_ascii(&mut self, v: &[i64], per_line: usize) -> std::io::Result<()> {
        let mut s = String::with_capacity(v.len() * 8);
        for (i, x) in v.iter().enumerate() {
            s.push_str(&x.to_string());
            s.push(if (i + 1) % per_line == 0 { '\n' } else { ' ' });
        }
        if !s.ends_with('\n') {
            s.push('\n');
        }
        self.out.write_all(s.as_bytes())
    }
}

#[cfg(test)]
mod tests {
    /// Found by cargo fuzz: a poly-line, a strip and a poly-vertex (each split into
    /// pieces that repeat its cell data) with CELL_DATA for one cell only indexed
    /// past the field. The field is now named in an error.
    #[test]
    fn regression_fuzz_cell_data_shorter_than_split_cells_is_an_error() {
        let text = b"# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 12 double\n0 0 0 1 0 0 2 0 0 3 0 0\n0 1 0 1 1 0 2 1 0 3 1 0\n0 0 1 1 0 1 2 0 1 3 0 1\nCELLS 3 16\n3 0 1 2 3\n6 4 5 6 7 3 2\n3 8 9 10\nCELL_TYPES 3\n4\n6\n2\nCELL_DATA 1\nSCALARS id int 1\nLOOKUP_TABLE default\n9\n";
        let message = super::read_legacy(text)
            .expect_err("a short field")
            .to_string();
        assert!(message.contains("\"id\""), "{message}");
        let seed = include_bytes!(
            "../../../fuzz/seeds/vtk_legacy_read/regression-cell-data-shorter-than-split-cells"
        );
        assert!(super::read_legacy(seed).is_err());
    }

    /// Found by cargo fuzz: `CELLS 6000000008 ...` reserved memory for six billion
    /// cells before reading any (48 GB). Reservations are now capped by the data.
    #[test]
    fn regression_fuzz_huge_declared_count_is_an_error_not_an_allocation() {
        let text = b"# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 1 double\n0 0 0\nCELLS 6000000008 0 1 2 3\n";
        assert!(super::read_legacy(text).is_err());
        let text = b"# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\nPOINTS 900000000000 double\n0 0 0\n";
        assert!(super::read_legacy(text).is_err());
    }

    /// Found by cargo fuzz: a structured grid of DIMENSIONS 0 3 400000000000 and no
    /// points passed the point count and built 10^12 quads (the fuzzer's file is a
    /// seed).
    #[test]
    fn regression_fuzz_zero_dimension_has_no_cells() {
        let text = b"# vtk DataFile Version 4.2\nt\nASCII\nDATASET STRUCTURED_GRID\nDIMENSIONS 0 3 400000000000\nPOINTS 0 double\n";
        let grid = super::read_legacy(text).expect("an empty lattice");
        assert!(grid.cells.types.is_empty());
    }

    /// An image's points are computed, not read: a few bytes may not ask for 10^15
    /// of them, and a zero dimension is an empty image, not a loop over the others.
    #[test]
    fn a_huge_image_is_refused_and_an_empty_one_is_empty() {
        let text = b"# vtk DataFile Version 4.2\nt\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 100000 100000 100000\nORIGIN 0 0 0\nSPACING 1 1 1\n";
        let e = super::read_legacy(text).expect_err("too large");
        assert!(
            e.to_string().contains("more than this file can describe"),
            "{e}"
        );
        let text = b"# vtk DataFile Version 4.2\nt\nASCII\nDATASET STRUCTURED_POINTS\nDIMENSIONS 0 3 400000000000\nORIGIN 0 0 0\nSPACING 1 1 1\n";
        let grid = super::read_legacy(text).expect("an empty image");
        assert!(grid.points.is_empty() && grid.cells.types.is_empty());
        let text = b"# vtk DataFile Version 4.2\nt\nASCII\nDATASET RECTILINEAR_GRID\nDIMENSIONS 2 1 1\nX_COORDINATES 2 float\n0 1\nY_COORDINATES 1 float\n0\nZ_COORDINATES 2 float\n0 1\n";
        let e = super::read_legacy(text).expect_err("mismatch");
        assert!(e.to_string().contains("do not match"), "{e}");
    }
}
