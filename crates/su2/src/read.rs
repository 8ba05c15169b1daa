//! Reading an SU2 file into its zones (see the crate doc).

use std::collections::BTreeMap;

use meshmorph_core::faces::{CellGroups, ShellCell};
use meshmorph_core::{CellType, FormatError, Mesh, MeshParts};

use crate::cell_type_of;

/// Elements of one kind of block (a zone's volume, or a marker).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Elements {
    pub types: Vec<CellType>,
    /// Element `e`'s nodes are `nodes[offsets[e]..offsets[e + 1]]` (0-based, within
    /// its zone).
    pub offsets: Vec<usize>,
    pub nodes: Vec<usize>,
    /// The line of each element, for errors found after its zone's points.
    pub lines: Vec<u64>,
}

impl Elements {
    fn new() -> Elements {
        Elements {
            offsets: vec![0],
            ..Elements::default()
        }
    }

    pub fn len(&self) -> usize {
        self.types.len()
    }

    pub fn is_empty(&self) -> bool {
        self.types.is_empty()
    }

    pub fn element(&self, e: usize) -> &[usize] {
        &self.nodes[self.offsets[e]..self.offsets[e + 1]]
    }
}

/// One zone of an SU2 file.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Zone {
    pub dimension: u8,
    pub elements: Elements,
    pub points: Vec<[f64; 3]>,
    /// Markers by tag, in file order.
    pub markers: Vec<(String, Elements)>,
}

/// An SU2 file: its zones, and the keywords it holds that meshmorph does not read
/// (FFD boxes, say), by name and count.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Su2Mesh {
    pub zones: Vec<Zone>,
    pub skipped: BTreeMap<String, usize>,
}

/// The lines of a file, numbered, comments and blank lines left out.
struct Lines<'a> {
    rest: &'a [u8],
    number: u64,
}

impl<'a> Lines<'a> {
    fn new(data: &'a [u8]) -> Lines<'a> {
        Lines {
            rest: data,
            number: 0,
        }
    }

    /// The next line with content, and its 1-based number.
    fn next_line(&mut self) -> Option<(u64, &'a [u8])> {
        while !self.rest.is_empty() {
            let end = self.rest.iter().position(|&b| b == b'\n');
            let line = &self.rest[..end.unwrap_or(self.rest.len())];
            self.rest = &self.rest[end.map_or(self.rest.len(), |e| e + 1)..];
            self.number += 1;
            let content = match line.iter().position(|&b| b == b'%') {
                Some(p) => &line[..p],
                None => line,
            }
            .trim_ascii();
            if !content.is_empty() {
                return Some((self.number, content));
            }
        }
        None
    }
}

/// `KEY= value`: the key and the value, trimmed.
fn keyword(line: &[u8]) -> Option<(&[u8], &[u8])> {
    let eq = line.iter().position(|&b| b == b'=')?;
    Some((line[..eq].trim_ascii(), line[eq + 1..].trim_ascii()))
}

fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(|b| b.is_ascii_whitespace())
        .filter(|t| !t.is_empty())
}

fn err(line: u64, context: &str, message: impl Into<String>) -> FormatError {
    FormatError::at_line(line, Some(context.to_string()), message)
}

fn count(line: u64, key: &str, value: &[u8], left: usize) -> Result<usize, FormatError> {
    let first = tokens(value).next().unwrap_or(b"");
    let n = lexical_core::parse::<u64>(first)
        .ok()
        .and_then(|n| usize::try_from(n).ok())
        .ok_or_else(|| {
            err(
                line,
                key,
                format!(
                    "expected a count, found {:?}",
                    String::from_utf8_lossy(value)
                ),
            )
        })?;
    // Every entry takes a line of two bytes at least.
    if n.saturating_mul(2) > left {
        return Err(err(
            line,
            key,
            format!("{n} entries, more than the file can hold"),
        ));
    }
    Ok(n)
}

/// `n` element lines (type code, nodes, optional index) into `out`.
fn elements(
    lines: &mut Lines<'_>,
    (at, n): (u64, usize),
    context: &str,
    out: &mut Elements,
    dimension: Option<u8>,
) -> Result<(), FormatError> {
    for _ in 0..n {
        let (line, text) = lines.next_line().ok_or_else(|| {
            err(
                at,
                context,
                format!("the file ends before its {n} elements"),
            )
        })?;
        let mut t = tokens(text);
        let code = t
            .next()
            .and_then(|c| lexical_core::parse::<u64>(c).ok())
            .ok_or_else(|| err(line, context, "expected an element's type code"))?;
        let cell_type = cell_type_of(code).ok_or_else(|| {
            err(
                line,
                context,
                format!("element type {code} is not one SU2 has"),
            )
        })?;
        if let Some(d) = dimension {
            if cell_type.dimension() != d {
                return Err(err(
                    line,
                    context,
                    format!("a {cell_type} element in a {d}D zone's elements"),
                ));
            }
        }
        let k = cell_type.node_count().unwrap_or(0);
        for _ in 0..k {
            let node = t
                .next()
                .and_then(|c| lexical_core::parse::<u64>(c).ok())
                .and_then(|c| usize::try_from(c).ok())
                .ok_or_else(|| {
                    err(
                        line,
                        context,
                        format!("a {cell_type} needs {k} node numbers"),
                    )
                })?;
            out.nodes.push(node);
        }
        out.types.push(cell_type);
        out.offsets.push(out.nodes.len());
        out.lines.push(line);
    }
    Ok(())
}

/// Read an SU2 file.
pub fn read_su2(data: &[u8]) -> Result<Su2Mesh, FormatError> {
    let mut lines = Lines::new(data);
    let mut mesh = Su2Mesh::default();
    let mut zone: Option<Zone> = None;
    let mut zones_declared: Option<usize> = None;
    let mut last_unknown: Option<String> = None;
    while let Some((line, text)) = lines.next_line() {
        let Some((key, value)) = keyword(text) else {
            // The data lines of a block meshmorph does not read.
            if last_unknown.is_some() {
                continue;
            }
            return Err(err(
                line,
                "SU2",
                format!(
                    "expected a KEYWORD= line, found {:?}",
                    String::from_utf8_lossy(text)
                ),
            ));
        };
        let key = String::from_utf8_lossy(key).into_owned();
        let left = data.len();
        last_unknown = None;
        match key.as_str() {
            "NZONE" => zones_declared = Some(count(line, "NZONE", value, left)?),
            "IZONE" => {
                if let Some(z) = zone.take() {
                    mesh.zones.push(z);
                }
            }
            "NDIME" => {
                let d = count(line, "NDIME", value, left)?;
                if d != 2 && d != 3 {
                    return Err(err(line, "NDIME", format!("{d}: SU2 meshes are 2D or 3D")));
                }
                if let Some(z) = &zone {
                    if z.dimension != 0 {
                        let z = zone.take().unwrap_or_default();
                        mesh.zones.push(z);
                    }
                }
                zone.get_or_insert_with(Zone::default).dimension = d as u8;
            }
            "NELEM" => {
                let z = zone
                    .as_mut()
                    .filter(|z| z.dimension != 0)
                    .ok_or_else(|| err(line, "NELEM", "elements before NDIME="))?;
                let n = count(line, "NELEM", value, left)?;
                let mut e = Elements::new();
                elements(&mut lines, (line, n), "NELEM", &mut e, Some(z.dimension))?;
                z.elements = e;
            }
            "NPOIN" => {
                let z = zone
                    .as_mut()
                    .filter(|z| z.dimension != 0)
                    .ok_or_else(|| err(line, "NPOIN", "points before NDIME="))?;
                let n = count(line, "NPOIN", value, left)?;
                let d = z.dimension as usize;
                let mut points = Vec::with_capacity(n);
                for _ in 0..n {
                    let (pl, text) = lines.next_line().ok_or_else(|| {
                        err(
                            line,
                            "NPOIN",
                            format!("the file ends before its {n} points"),
                        )
                    })?;
                    let mut p = [0.0; 3];
                    let mut t = tokens(text);
                    for c in p.iter_mut().take(d) {
                        *c = t
                            .next()
                            .and_then(|v| lexical_core::parse::<f64>(v).ok())
                            .filter(|v| v.is_finite())
                            .ok_or_else(|| {
                                err(pl, "NPOIN", format!("a point needs {d} finite coordinates"))
                            })?;
                    }
                    points.push(p);
                }
                z.points = points;
            }
            "NMARK" => {
                let z = zone
                    .as_mut()
                    .filter(|z| z.dimension != 0)
                    .ok_or_else(|| err(line, "NMARK", "markers before NDIME="))?;
                let n = count(line, "NMARK", value, left)?;
                for _ in 0..n {
                    let (tl, text) = lines
                        .next_line()
                        .ok_or_else(|| err(line, "NMARK", "the file ends before its markers"))?;
                    let tag = match keyword(text) {
                        Some((b"MARKER_TAG", tag)) => String::from_utf8_lossy(tag).into_owned(),
                        _ => return Err(err(tl, "NMARK", "expected MARKER_TAG=")),
                    };
                    let (el, text) = lines
                        .next_line()
                        .ok_or_else(|| err(tl, "MARKER_TAG", "expected MARKER_ELEMS="))?;
                    let k = match keyword(text) {
                        Some((b"MARKER_ELEMS", v)) => count(el, "MARKER_ELEMS", v, left)?,
                        _ => return Err(err(el, "MARKER_TAG", "expected MARKER_ELEMS=")),
                    };
                    let mut e = Elements::new();
                    let context = format!("marker {tag}");
                    elements(&mut lines, (el, k), &context, &mut e, Some(z.dimension - 1))?;
                    z.markers.push((tag, e));
                }
            }
            _ => {
                *mesh.skipped.entry(key.clone()).or_default() += 1;
                last_unknown = Some(key);
            }
        }
    }
    if let Some(z) = zone {
        mesh.zones.push(z);
    }
    if let Some(n) = zones_declared {
        if n != mesh.zones.len() {
            return Err(err(
                1,
                "NZONE",
                format!("{n} zones declared, {} found", mesh.zones.len()),
            ));
        }
    }
    // Every node number within its zone's points.
    for z in &mesh.zones {
        let n = z.points.len();
        let blocks = std::iter::once(("NELEM".to_string(), &z.elements))
            .chain(z.markers.iter().map(|(t, e)| (format!("marker {t}"), e)));
        for (context, e) in blocks {
            for k in 0..e.len() {
                if let Some(&p) = e.element(k).iter().find(|&&p| p >= n) {
                    return Err(err(
                        e.lines[k],
                        &context,
                        format!("an element refers to point {p}, but the zone has {n} points"),
                    ));
                }
            }
        }
    }
    Ok(mesh)
}

impl Su2Mesh {
    /// The mesh: each zone's points after the previous zones', its elements (ids:
    /// SU2's 0-based index plus one, counted over the file) grouped by type, its
    /// markers as surface cells in cell sets named by their tags; with several
    /// zones, a cell set `zone_N` (1-based) per zone.
    pub fn to_mesh(&self) -> Result<Mesh, FormatError> {
        let mut points = Vec::new();
        let mut blocks = Vec::new();
        let mut sets: BTreeMap<String, Vec<usize>> = BTreeMap::new();
        let mut total = 0usize;
        let mut next_id = 1u64;
        for (k, z) in self.zones.iter().enumerate() {
            let base = points.len();
            points.extend_from_slice(&z.points);
            let parts = std::iter::once((None, &z.elements))
                .chain(z.markers.iter().map(|(t, e)| (Some(t), e)));
            for (tag, e) in parts {
                let mut groups = CellGroups::new();
                for i in 0..e.len() {
                    let nodes = e.element(i).iter().map(|&p| p + base).collect();
                    groups.push(ShellCell::Fixed(e.types[i], nodes), next_id);
                    next_id += 1;
                }
                for block in groups.into_blocks()? {
                    let range = total..total + block.len();
                    total += block.len();
                    match tag {
                        Some(t) => sets.entry(t.clone()).or_default().extend(range),
                        None if self.zones.len() > 1 => sets
                            .entry(format!("zone_{}", k + 1))
                            .or_default()
                            .extend(range),
                        None => {}
                    }
                    blocks.push(block);
                }
            }
        }
        Ok(Mesh::try_new(MeshParts {
            points,
            cells: blocks,
            cell_sets: sets,
            ..MeshParts::default()
        })?)
    }
}
