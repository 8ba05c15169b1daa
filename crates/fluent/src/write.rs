//! Writing a [`Mesh`] as a Fluent mesh file, ASCII or binary.
//!
//! Faces are derived from the cells: each cell's faces are taken outward (VTK's
//! face lists), shared faces are merged, and each face is written with the
//! right-hand rule Fluent uses: the normal of its node order points into `c0`, and
//! a boundary face has `c1 = 0` (in 2D, `c0` lies left of `n0 -> n1`).
//!
//! Zones come from the mesh: the cell field `fluent:zone` when the mesh came from a
//! Fluent file, else `property_id` (Nastran) or `gmsh:physical` (Gmsh), else one
//! zone. A zone is named after the cell set holding exactly its cells, and typed by
//! `fluent:zone_type` (default fluid for cells, wall for boundary faces). Boundary
//! cells (lines in 2D; triangles, quads and polygons in 3D) put the boundary faces
//! they cover in their zone; boundary faces no cell covers go to a `wall` zone, and
//! every interior face to one `interior` zone.

use std::collections::HashMap;
use std::io::Write;

use rustc_hash::FxHashMap;

use meshmorph_core::faces::{face_key, face_table, FaceKey};
use meshmorph_core::text::round_trip_real as real;
use meshmorph_core::{CellType, FormatError, Mesh};

use crate::cells::{ZONE, ZONE_TYPE};
use crate::model::bc_type_name;

struct Zone {
    id: u32,
    name: String,
    code: u32,
    /// Global cell indices (volume cells) or boundary faces' keys, in order.
    cells: Vec<usize>,
}

struct Faces {
    offsets: Vec<usize>,
    nodes: Vec<u32>,
    cells: Vec<[u32; 2]>,
}

fn io(e: std::io::Error) -> FormatError {
    FormatError::Io {
        path: None,
        source: e,
    }
}

/// Write `mesh` as a Fluent mesh (`.msh` / `.cas` mesh sections).
pub fn write_fluent(mesh: &Mesh, out: &mut dyn Write, binary: bool) -> Result<(), FormatError> {
    let dim = mesh.dimension();
    if mesh.points().len() > u32::MAX as usize - 1 {
        return Err(FormatError::Unsupported(
            "Fluent indices are 32-bit: too many nodes".into(),
        ));
    }
    // Per cell: its block, index in block and zone key.
    let key_field = [ZONE, meshmorph_core::names::PROPERTY_ID, "gmsh:physical"]
        .into_iter()
        .find_map(|n| mesh.cell_field(n).map(|f| (n, f)));
    let type_field = mesh.cell_field(ZONE_TYPE);
    let mut cell_ref: Vec<(usize, usize)> = Vec::with_capacity(mesh.cell_count());
    for (b, block) in mesh.cells().iter().enumerate() {
        cell_ref.extend((0..block.len()).map(|i| (b, i)));
    }
    let key = |gi: usize| {
        key_field
            .map(|(_, f)| f.values.get_f64(gi) as i64)
            .unwrap_or(0)
    };

    let mut volume: Vec<Zone> = Vec::new();
    let mut boundary: Vec<Zone> = Vec::new();
    let mut volume_keys: Vec<i64> = Vec::new();
    let mut boundary_keys: Vec<i64> = Vec::new();
    for (gi, &(b, _)) in cell_ref.iter().enumerate() {
        let t = mesh.cells()[b].cell_type();
        let (zones, keys) = if t.dimension() == dim {
            check_type(t, dim)?;
            (&mut volume, &mut volume_keys)
        } else if t.dimension() + 1 == dim && t != CellType::Vertex {
            if !matches!(
                t,
                CellType::Line | CellType::Triangle | CellType::Quad | CellType::Polygon
            ) {
                continue;
            }
            (&mut boundary, &mut boundary_keys)
        } else {
            continue;
        };
        let k = key(gi);
        let z = match keys.iter().position(|&x| x == k) {
            Some(z) => z,
            None => {
                keys.push(k);
                zones.push(Zone {
                    id: 0,
                    name: String::new(),
                    code: type_field.map(|f| f.values.get_f64(gi) as u32).unwrap_or(0),
                    cells: Vec::new(),
                });
                zones.len() - 1
            }
        };
        zones[z].cells.push(gi);
    }
    if volume.is_empty() {
        return Err(FormatError::Unsupported(format!(
            "Fluent meshes need {dim}D cells; this mesh has none"
        )));
    }

    // Zone ids: Fluent's own when they came from a Fluent file, else 2, 3, ...
    let keep_ids = key_field.is_some_and(|(n, _)| n == ZONE) && {
        let mut all: Vec<i64> = volume_keys.iter().chain(&boundary_keys).copied().collect();
        let n = all.len();
        all.sort_unstable();
        all.dedup();
        all.len() == n && all.iter().all(|&k| k > 0 && k < u32::MAX as i64 / 2)
    };
    let mut next_id = 1u32;
    for (zones, keys) in [(&mut volume, &volume_keys), (&mut boundary, &boundary_keys)] {
        for (z, &k) in zones.iter_mut().zip(keys.iter()) {
            z.id = if keep_ids {
                k as u32
            } else {
                next_id += 1;
                next_id
            };
        }
    }
    let max_id = volume
        .iter()
        .chain(&boundary)
        .map(|z| z.id)
        .max()
        .unwrap_or(1);
    let (node_zone, interior_zone, wall_zone) = (max_id + 1, max_id + 2, max_id + 3);
    name_zones(mesh, &mut volume, "fluid", 1);
    name_zones(mesh, &mut boundary, "wall", 3);

    let ncells: u32 = volume.iter().map(|z| z.cells.len() as u32).sum();

    // Every face once, outward from its owner (the first cell, in zone order, to
    // list it). The owner's outward nodes point away from it: in 3D that is into
    // the neighbour, which is therefore c0; a boundary face is flipped so that its
    // normal points into its only cell. In 2D the owner's counter-clockwise edge
    // has it on the left: c0.
    let points = mesh.points();
    let order: Vec<(usize, usize)> = volume
        .iter()
        .flat_map(|z| z.cells.iter().map(|&gi| cell_ref[gi]))
        .collect();
    let table = face_table(mesh, &order, dim).map_err(|e| {
        FormatError::Unsupported(format!(
            "a face of cell {} is shared by {} cells; Fluent faces join two",
            e.cell + 1,
            e.count
        ))
    })?;
    let mut faces = Faces {
        offsets: Vec::with_capacity(table.len() + 1),
        nodes: Vec::with_capacity(table.len() * 4),
        cells: Vec::with_capacity(table.len()),
    };
    faces.offsets.push(0);
    for f in 0..table.len() {
        let nodes = table.face(f).iter().map(|&p| p + 1);
        let owner = table.owner[f] + 1;
        let other = table.is_internal(f).then(|| table.neighbour[f] + 1);
        match (dim, other) {
            (2, n) => {
                faces.nodes.extend(nodes);
                faces.cells.push([owner, n.unwrap_or(0)]);
            }
            (_, Some(n)) => {
                faces.nodes.extend(nodes);
                faces.cells.push([n, owner]);
            }
            (_, None) => {
                faces.nodes.extend(nodes.rev());
                faces.cells.push([owner, 0]);
            }
        }
        faces.offsets.push(faces.nodes.len());
    }
    drop(table);

    // Faces grouped by zone: interior, the mesh's boundary zones, the rest.
    let mut boundary_zone_of: FxHashMap<FaceKey, usize> = FxHashMap::default();
    for (z, zone) in boundary.iter().enumerate() {
        for &gi in &zone.cells {
            let (b, i) = cell_ref[gi];
            let nodes: Vec<u32> = mesh.cells()[b]
                .cell(i)
                .iter()
                .map(|&p| p as u32 + 1)
                .collect();
            boundary_zone_of.insert(face_key(&nodes), z);
        }
    }
    let mut interior = Vec::new();
    let mut by_zone: Vec<Vec<u32>> = vec![Vec::new(); boundary.len() + 1];
    for f in 0..faces.cells.len() {
        if faces.cells[f][1] != 0 {
            interior.push(f as u32);
        } else {
            let nodes = &faces.nodes[faces.offsets[f]..faces.offsets[f + 1]];
            let z = boundary_zone_of
                .get(&face_key(nodes))
                .copied()
                .unwrap_or(boundary.len());
            by_zone[z].push(f as u32);
        }
    }
    let mut face_zones: Vec<(u32, u32, String, Vec<u32>)> = Vec::new();
    if !interior.is_empty() {
        face_zones.push((interior_zone, 2, "interior".into(), interior));
    }
    for (z, list) in by_zone.into_iter().enumerate() {
        if list.is_empty() {
            continue;
        }
        match boundary.get(z) {
            Some(zone) => face_zones.push((zone.id, zone.code, zone.name.clone(), list)),
            None => face_zones.push((wall_zone, 3, "wall".into(), list)),
        }
    }
    let nfaces = faces.cells.len() as u32;

    // Output.
    let mut w = std::io::BufWriter::with_capacity(1 << 16, out);
    let npoints = points.len() as u32;
    writeln!(w, "(0 \"written by meshmorph\")").map_err(io)?;
    writeln!(w, "(0 \"Dimensions:\")\n(2 {dim})").map_err(io)?;
    writeln!(w, "(10 (0 1 {npoints:x} 0 {dim}))").map_err(io)?;
    writeln!(w, "(13 (0 1 {nfaces:x} 0))").map_err(io)?;
    writeln!(w, "(12 (0 1 {ncells:x} 0))").map_err(io)?;
    let d = dim as usize;
    if npoints > 0 {
        if binary {
            write!(w, "(3010 ({node_zone:x} 1 {npoints:x} 1 {dim})\n(").map_err(io)?;
            let mut chunk = Chunk::new();
            for p in points {
                for c in &p[..d] {
                    chunk.push(&mut w, &c.to_le_bytes())?;
                }
            }
            chunk.flush(&mut w)?;
            writeln!(w, ")\nEnd of Binary Section 3010)").map_err(io)?;
        } else {
            writeln!(w, "(10 ({node_zone:x} 1 {npoints:x} 1 {dim})\n(").map_err(io)?;
            for p in points {
                let line: Vec<String> = p[..d].iter().map(|&c| real(c)).collect();
                writeln!(w, "{}", line.join(" ")).map_err(io)?;
            }
            writeln!(w, "))").map_err(io)?;
        }
    }
    let mut first = 1u32;
    for z in &volume {
        let last = first + z.cells.len() as u32 - 1;
        let types: Vec<u32> = z
            .cells
            .iter()
            .map(|&gi| element_type(mesh.cells()[cell_ref[gi].0].cell_type()))
            .collect();
        let uniform = types.iter().all(|&t| t == types[0]);
        let etype = if uniform { types[0] } else { 0 };
        if uniform && binary {
            // As ANSYS Meshing writes it; VTK finds binary sections by their end marker.
            writeln!(
                w,
                "(2012 ({:x} {first:x} {last:x} 1 {etype:x})\nEnd of Binary Section 2012)",
                z.id
            )
            .map_err(io)?;
        } else if uniform {
            writeln!(w, "(12 ({:x} {first:x} {last:x} 1 {etype:x}))", z.id).map_err(io)?;
        } else if binary {
            write!(w, "(2012 ({:x} {first:x} {last:x} 1 0)\n(", z.id).map_err(io)?;
            let mut chunk = Chunk::new();
            for t in &types {
                chunk.push(&mut w, &t.to_le_bytes())?;
            }
            chunk.flush(&mut w)?;
            writeln!(w, ")\nEnd of Binary Section 2012)").map_err(io)?;
        } else {
            writeln!(w, "(12 ({:x} {first:x} {last:x} 1 0)\n(", z.id).map_err(io)?;
            for chunk in types.chunks(20) {
                let line: Vec<String> = chunk.iter().map(|t| format!("{t:x}")).collect();
                writeln!(w, "{}", line.join(" ")).map_err(io)?;
            }
            writeln!(w, "))").map_err(io)?;
        }
        first = last + 1;
    }
    let mut first = 1u32;
    for (id, code, _, list) in &face_zones {
        let last = first + list.len() as u32 - 1;
        let len = |f: u32| faces.offsets[f as usize + 1] - faces.offsets[f as usize];
        let n0 = len(list[0]);
        let uniform = n0 <= 4 && list.iter().all(|&f| len(f) == n0);
        let ftype = if uniform { n0 as u32 } else { 0 };
        if binary {
            write!(w, "(2013 ({id:x} {first:x} {last:x} {code:x} {ftype:x})\n(").map_err(io)?;
        } else {
            writeln!(w, "(13 ({id:x} {first:x} {last:x} {code:x} {ftype:x})\n(").map_err(io)?;
        }
        let mut line = String::new();
        let mut chunk = Chunk::new();
        for &f in list {
            let f = f as usize;
            let nodes = &faces.nodes[faces.offsets[f]..faces.offsets[f + 1]];
            let [c0, c1] = faces.cells[f];
            if binary {
                if !uniform {
                    chunk.push(&mut w, &(nodes.len() as u32).to_le_bytes())?;
                }
                for v in nodes.iter().chain([&c0, &c1]) {
                    chunk.push(&mut w, &v.to_le_bytes())?;
                }
            } else {
                use std::fmt::Write as _;
                line.clear();
                if !uniform {
                    let _ = write!(line, "{:x} ", nodes.len());
                }
                for v in nodes.iter().chain([&c0, &c1]) {
                    let _ = write!(line, "{v:x} ");
                }
                writeln!(w, "{}", line.trim_end()).map_err(io)?;
            }
        }
        chunk.flush(&mut w)?;
        if binary {
            writeln!(w, ")\nEnd of Binary Section 2013)").map_err(io)?;
        } else {
            writeln!(w, "))").map_err(io)?;
        }
        first = last + 1;
    }
    for z in &volume {
        let kind = bc_type_name(z.code).unwrap_or("fluid");
        writeln!(w, "(45 ({} {kind} {})())", z.id, zone_label(&z.name)).map_err(io)?;
    }
    for (id, code, name, _) in &face_zones {
        let kind = bc_type_name(*code).unwrap_or("wall");
        writeln!(w, "(45 ({id} {kind} {})())", zone_label(name)).map_err(io)?;
    }
    w.flush().map_err(io)
}

/// Binary values gathered into one buffer, written a megabyte at a time (a
/// `write_all` per 4-byte value costs more than the values).
struct Chunk(Vec<u8>);

impl Chunk {
    fn new() -> Chunk {
        Chunk(Vec::with_capacity(1 << 20))
    }

    fn push(&mut self, w: &mut impl Write, bytes: &[u8]) -> Result<(), FormatError> {
        self.0.extend_from_slice(bytes);
        if self.0.len() >= 1 << 20 {
            self.flush(w)?;
        }
        Ok(())
    }

    fn flush(&mut self, w: &mut impl Write) -> Result<(), FormatError> {
        w.write_all(&self.0).map_err(io)?;
        self.0.clear();
        Ok(())
    }
}

/// Zone names are bare words in Fluent files.
fn zone_label(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_whitespace() || c == '(' || c == ')' || c == '"' {
                '_'
            } else {
                c
            }
        })
        .collect();
    if s.is_empty() {
        "zone".into()
    } else {
        s
    }
}

fn name_zones(mesh: &Mesh, zones: &mut [Zone], fallback: &str, default_code: u32) {
    let mut zone_of: HashMap<usize, usize> = HashMap::new();
    for (z, zone) in zones.iter().enumerate() {
        for &gi in &zone.cells {
            zone_of.insert(gi, z);
        }
    }
    for (name, members) in mesh.cell_sets() {
        let Some(&z) = members.first().and_then(|m| zone_of.get(m)) else {
            continue;
        };
        if zones[z].name.is_empty()
            && members.len() == zones[z].cells.len()
            && members.iter().all(|m| zone_of.get(m) == Some(&z))
        {
            zones[z].name = name.clone();
        }
    }
    let mut used: Vec<String> = Vec::new();
    for z in zones.iter_mut() {
        if z.name.is_empty() || used.contains(&z.name) {
            z.name = format!("{fallback}-{}", z.id);
        }
        used.push(z.name.clone());
        if bc_type_name(z.code).is_none() {
            z.code = default_code;
        }
    }
}

fn check_type(t: CellType, dim: u8) -> Result<(), FormatError> {
    use CellType::*;
    let ok = match dim {
        2 => matches!(t, Triangle | Quad | Polygon),
        _ => matches!(t, Tetra | Pyramid | Wedge | Hexahedron | Polyhedron),
    };
    if ok {
        Ok(())
    } else {
        Err(FormatError::Unsupported(format!(
            "Fluent meshes hold linear cells; {t} cells cannot be written"
        )))
    }
}

fn element_type(t: CellType) -> u32 {
    use CellType::*;
    match t {
        Triangle => 1,
        Tetra => 2,
        Quad => 3,
        Hexahedron => 4,
        Pyramid => 5,
        Wedge => 6,
        Polyhedron => 7,
        // Polygons: Fluent has no 2D polygon cell type; 7 is the closest it reads.
        _ => 7,
    }
}

/// How a zone's ASCII coordinates are written: their most significant digits; C's
/// `%e` when every value has an exponent, else C's `%g`; and the exponent's form
/// (Windows' C library writes three digits).
#[derive(Debug, Clone, Copy, PartialEq)]
struct AsciiStyle {
    significant: usize,
    /// Every value has an exponent (`%e`).
    scientific: bool,
    exponent: Option<Exponent>,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Exponent {
    upper: bool,
    /// Whether positive exponents carry a `+`.
    plus: bool,
    digits: usize,
}

impl AsciiStyle {
    /// The style of the first values of a node zone's body (`None`: no value).
    fn of(body: &[u8]) -> Option<AsciiStyle> {
        let text = std::str::from_utf8(body.get(..body.len().min(8192))?).ok()?;
        let mut style: Option<AsciiStyle> = None;
        for token in text.split_ascii_whitespace().take(300) {
            let (mantissa, exponent) = match token.find(['e', 'E']) {
                Some(at) => {
                    let e = &token[at + 1..];
                    let digits = e.trim_start_matches(['+', '-']).len();
                    let exponent = Exponent {
                        upper: token.as_bytes()[at] == b'E',
                        // A signed exponent is C's `%e`, which signs positive ones too.
                        plus: e.starts_with(['+', '-']),
                        digits,
                    };
                    (&token[..at], Some(exponent))
                }
                None => (token, None),
            };
            if token.parse::<f64>().is_err() {
                continue;
            }
            let significant = mantissa
                .bytes()
                .filter(u8::is_ascii_digit)
                .skip_while(|&b| b == b'0')
                .count()
                .max(1);
            let s = style.get_or_insert(AsciiStyle {
                significant,
                scientific: true,
                exponent,
            });
            s.significant = s.significant.max(significant);
            s.scientific &= exponent.is_some();
            if s.exponent.is_none() {
                s.exponent = exponent;
            }
        }
        style
    }

    /// Where each of a line's `d` values ends, when the body's first lines all
    /// end their values in the same columns (right-aligned fields).
    fn columns(body: &[u8], d: usize) -> Option<Vec<usize>> {
        let mut found: Option<Vec<usize>> = None;
        let lines = body
            .split(|&b| b == b'\n')
            .map(|l| l.strip_suffix(b"\r").unwrap_or(l))
            .filter(|l| l.iter().any(|b| !b.is_ascii_whitespace()))
            .take(50);
        for line in lines {
            let mut ends = Vec::with_capacity(d);
            for (i, &b) in line.iter().enumerate() {
                let next_blank = line.get(i + 1).is_none_or(u8::is_ascii_whitespace);
                if !b.is_ascii_whitespace() && next_blank {
                    ends.push(i + 1);
                }
            }
            if ends.len() != d || found.as_ref().is_some_and(|f| *f != ends) {
                return None;
            }
            found = Some(ends);
        }
        found
    }

    /// The leading blanks of the body's first value line.
    fn indent(body: &[u8]) -> &[u8] {
        let line = body
            .split(|&b| b == b'\n')
            .map(|l| l.strip_suffix(b"\r").unwrap_or(l))
            .find(|l| l.iter().any(|b| !b.is_ascii_whitespace()))
            .unwrap_or(&[]);
        let n = line
            .iter()
            .take_while(|b| **b == b' ' || **b == b'\t')
            .count();
        &line[..n]
    }

    fn format(&self, v: f64) -> String {
        let p = self.significant.clamp(1, 17);
        // The value rounded to p significant digits, as mantissa and exponent.
        let sci = format!("{:.*e}", p - 1, v);
        let (mantissa, exp) = sci.split_once('e').unwrap_or((&sci, "0"));
        let exp: i32 = exp.parse().unwrap_or(0);
        // C's exponent unless the file showed another form.
        let form = self.exponent.unwrap_or(Exponent {
            upper: false,
            plus: true,
            digits: 2,
        });
        let with_exponent = |mantissa: &str| {
            let sign = if exp < 0 {
                "-"
            } else if form.plus {
                "+"
            } else {
                ""
            };
            let letter = if form.upper { 'E' } else { 'e' };
            format!(
                "{mantissa}{letter}{sign}{:0width$}",
                exp.unsigned_abs(),
                width = form.digits
            )
        };
        if self.scientific {
            with_exponent(mantissa)
        } else if v == 0.0 {
            "0".to_string()
        } else if exp < -4 || exp >= p as i32 {
            // %g's scientific form drops the mantissa's trailing zeros.
            with_exponent(trim_zeros(mantissa))
        } else {
            let decimals = (p as i32 - 1 - exp).max(0) as usize;
            trim_zeros(&format!("{v:.decimals$}")).to_string()
        }
    }
}

/// A decimal's trailing zeros (and a bare point) dropped, as `%g` drops them.
fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// The file `data` as it was, byte for byte, with only the coordinates of its node
/// zones replaced by `nodes` (Fluent's order: node i is `nodes[i - 1]`). This is how a
/// morphed mesh or case comes back with nothing else changed: its settings, zones,
/// faces and unknown sections stay as they were. Binary coordinates keep their width
/// (single precision stays single); ASCII ones keep the zone's style and digits
/// (`%.10g` stays ten significant digits, `%.16e` sixteen decimals with a two-digit
/// signed exponent), so an unmoved node is written as it was read.
pub fn rewrite_coordinates(data: &[u8], nodes: &[[f64; 3]]) -> Result<Vec<u8>, FormatError> {
    let mesh = crate::read_fluent(data)?;
    if nodes.len() != mesh.nodes.len() {
        return Err(FormatError::Unsupported(format!(
            "the file has {} nodes, the new coordinates {}",
            mesh.nodes.len(),
            nodes.len()
        )));
    }
    let mut zones: Vec<_> = mesh
        .node_zones
        .iter()
        .filter_map(|z| z.body.map(|b| (b, z)))
        .collect();
    zones.sort_by_key(|(b, _)| b.0);
    let mut out = Vec::with_capacity(data.len() + data.len() / 8);
    let mut at = 0;
    for ((start, end), z) in zones {
        out.extend_from_slice(&data[at..start]);
        let d = z.dimension as usize;
        let range = z.first as usize - 1..z.last as usize;
        match z.binary_width {
            8 => {
                for p in &nodes[range] {
                    for c in &p[..d] {
                        out.extend_from_slice(&c.to_le_bytes());
                    }
                }
            }
            4 => {
                for p in &nodes[range] {
                    for c in &p[..d] {
                        out.extend_from_slice(&(*c as f32).to_le_bytes());
                    }
                }
            }
            _ => {
                // Keep the file's line ends (ICEM writes CRLF).
                let eol: &[u8] = if memchr::memmem::find(&data[start..end], b"\r\n").is_some() {
                    b"\r\n"
                } else {
                    b"\n"
                };
                let body = &data[start..end];
                let style = AsciiStyle::of(body);
                let indent = AsciiStyle::indent(body);
                let columns = AsciiStyle::columns(body, d);
                let mut line = String::new();
                for p in &nodes[range] {
                    line.clear();
                    for (k, &c) in p[..d].iter().enumerate() {
                        let text = style.map_or_else(|| real(c), |s| s.format(c));
                        match &columns {
                            // Right-aligned to the file's columns (`% .16e`).
                            Some(ends) => {
                                let pad = ends[k].saturating_sub(line.len() + text.len());
                                let pad = if k > 0 { pad.max(1) } else { pad };
                                line.extend(std::iter::repeat_n(' ', pad));
                            }
                            None if k == 0 => {}
                            None => line.push(' '),
                        }
                        line.push_str(&text);
                    }
                    out.extend_from_slice(eol);
                    if columns.is_none() {
                        out.extend_from_slice(indent);
                    }
                    out.extend_from_slice(line.as_bytes());
                }
            }
        }
        at = end;
    }
    out.extend_from_slice(&data[at..]);
    Ok(out)
}

#[cfg(test)]
mod style_tests {
    use super::AsciiStyle;

    /// Issue 17: a coordinate is written with the digits and form its file used.
    #[test]
    fn ascii_coordinates_keep_their_style() {
        let g10 = AsciiStyle::of(b"\n47.10158094 22.88611594\n1.732050808 9\n").expect("style");
        assert_eq!(g10.significant, 10);
        assert!(!g10.scientific);
        // %g with Windows' three exponent digits where a value needs one.
        let g3 = AsciiStyle::of(b"-0.05744816675 1.2e-005 3").expect("style");
        assert_eq!(g3.format(-0.05744816675), "-0.05744816675");
        assert_eq!(g3.format(0.0000123), "1.23e-005");
        for (v, text) in [
            (47.10158094, "47.10158094"),
            (9.0, "9"),
            (47.101580941234, "47.10158094"),
            (0.000012345678912, "1.234567891e-05"),
            (-0.25, "-0.25"),
            (1.0e12, "1e+12"),
        ] {
            assert_eq!(g10.format(v), text, "{v}");
        }
        let e16 =
            AsciiStyle::of(b"\n 3.1749987349131651e-03 -5.4992591228342812e-03\n").expect("style");
        assert_eq!(e16.significant, 17);
        let read: f64 = "3.1749987349131651e-03".parse().expect("a number");
        assert_eq!(e16.format(read), "3.1749987349131651e-03");
        assert_eq!(e16.format(12.5), "1.2500000000000000e+01");
        assert_eq!(AsciiStyle::indent(b"\n 3.1e-03 1\n"), b" ");
        let aligned = b"\n 3.1749987349131651e-03 -5.4992591228342812e-03\n-3.1749987349121976e-03 -5.4992591228348381e-03\n";
        assert_eq!(AsciiStyle::columns(aligned, 2), Some(vec![23, 47]));
        assert_eq!(AsciiStyle::columns(b"\n-0.05 1.5\n0.25 1\n", 2), None);
        let upper = AsciiStyle::of(b"1.50E+000 2.25E+000").expect("style");
        assert_eq!(upper.format(-0.5), "-5.00E-001");
    }
}
