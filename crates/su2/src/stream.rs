//! The fast read: the file streamed in blocks of lines straight into the mesh's
//! arrays, without the file whole in memory or [`Su2Mesh`](crate::Su2Mesh) in
//! between.
//!
//! A million-element file held whole beside its element model and then the mesh is
//! three copies of the mesh; this reader holds a block of the file and the mesh's
//! own arrays (points, each type's connectivity and ids), so its peak is about the
//! mesh. It keeps no line numbers: on anything it does not expect (a bad count, a
//! node out of range, a token it cannot read) it gives up, and the caller reads the
//! file again with [`read_su2`](crate::read_su2), whose errors name the line and
//! block. Real files are rarely bad, so the located read costs only when it is
//! needed. It gives the same mesh as `read_su2(..)?.to_mesh()` (a test checks this
//! on every fixture, and the `su2_read` fuzz target on any bytes).

use std::collections::BTreeMap;
use std::io::Read;

use meshmorph_core::{CellBlock, CellType, Mesh, MeshParts};

use crate::cell_type_of;

/// The mesh of a file streamed from `reader` (`size` bytes long, for the counts'
/// plausibility check); `Ok(None)` when the file needs the located read.
pub(crate) fn read_stream(reader: impl Read, size: u64) -> std::io::Result<Option<Mesh>> {
    /// Why the stream stopped early.
    enum Stop {
        Io(std::io::Error),
        Doubt,
    }
    let mut state = State::new(size);
    let read = meshmorph_core::files::read_line_blocks(reader, Stop::Io, |text, _| {
        match state.lines(text) {
            true => Ok(()),
            false => Err(Stop::Doubt),
        }
    });
    match read {
        Ok(()) => Ok(state.finish()),
        Err(Stop::Doubt) => Ok(None),
        Err(Stop::Io(e)) => Err(e),
    }
}

/// [`read_stream`] over bytes in memory.
pub(crate) fn read_bytes(data: &[u8]) -> Option<Mesh> {
    let mut state = State::new(data.len() as u64);
    if !state.lines(data) {
        return None;
    }
    state.finish()
}

/// One type's cells of a part: connectivity (offset by the zone's first point) and
/// each cell's ordinal in its part.
struct Group {
    cell_type: CellType,
    connectivity: Vec<usize>,
    ordinals: Vec<u64>,
}

/// A zone's elements or one of its markers, its types in the order first met.
#[derive(Default)]
struct Part {
    tag: Option<String>,
    groups: Vec<Group>,
    count: u64,
    /// The largest node number (within the zone), checked against the zone's points
    /// at the end.
    max_node: Option<usize>,
}

impl Part {
    fn tagged(tag: Option<String>) -> Part {
        Part {
            tag,
            ..Part::default()
        }
    }
}

#[derive(Default)]
struct Zone {
    dimension: u8,
    /// The points of the zones before this one.
    base: usize,
    points: Vec<[f64; 3]>,
    elements: Part,
    markers: Vec<Part>,
}

/// What the next data line is.
enum Block {
    /// Keyword lines only.
    None,
    /// Data lines of a keyword meshmorph does not read, up to the next keyword.
    Skipped,
    /// Element lines left, into the zone's elements (`None`) or its last marker.
    Elements {
        left: usize,
        marker: bool,
    },
    Points {
        left: usize,
    },
    /// Markers left (each a MARKER_TAG= and a MARKER_ELEMS= line).
    MarkerTag {
        left: usize,
    },
    MarkerElems {
        left: usize,
    },
}

struct State {
    size: u64,
    zones: Vec<Zone>,
    zone: Option<Zone>,
    zones_declared: Option<usize>,
    block: Block,
    /// Markers left after the current marker's elements.
    markers_left: usize,
}

/// Whitespace as the located reader splits tokens.
fn is_space(b: u8) -> bool {
    b.is_ascii_whitespace()
}

/// A cursor over one line's tokens.
struct Tokens<'a> {
    line: &'a [u8],
    at: usize,
}

impl<'a> Tokens<'a> {
    /// Past whitespace; `false` at the line's end or a comment.
    fn more(&mut self) -> bool {
        while self.at < self.line.len() && is_space(self.line[self.at]) {
            self.at += 1;
        }
        self.at < self.line.len() && self.line[self.at] != b'%'
    }

    /// The token ends here: at the line's end or before whitespace.
    fn ends_token(&self) -> bool {
        self.at == self.line.len() || is_space(self.line[self.at])
    }

    /// A token of decimal digits.
    fn uint(&mut self) -> Option<u64> {
        if !self.more() {
            return None;
        }
        let start = self.at;
        let mut v: u64 = 0;
        while let Some(&b) = self.line.get(self.at) {
            if !b.is_ascii_digit() {
                break;
            }
            v = v.checked_mul(10)?.checked_add(u64::from(b - b'0'))?;
            self.at += 1;
        }
        (self.at > start && self.ends_token()).then_some(v)
    }

    fn real(&mut self) -> Option<f64> {
        if !self.more() {
            return None;
        }
        let (v, used) = lexical_core::parse_partial::<f64>(&self.line[self.at..]).ok()?;
        self.at += used;
        (used > 0 && self.ends_token() && v.is_finite()).then_some(v)
    }
}

/// `KEY= value` (comment removed, trimmed), as the located reader takes it.
fn keyword(line: &[u8]) -> Option<(&[u8], &[u8])> {
    let line = match memchr::memchr(b'%', line) {
        Some(p) => &line[..p],
        None => line,
    };
    let eq = memchr::memchr(b'=', line)?;
    Some((line[..eq].trim_ascii(), line[eq + 1..].trim_ascii()))
}

/// The first token of a keyword's value as a count the file can hold (two bytes a
/// line at least).
fn count(value: &[u8], size: u64) -> Option<usize> {
    let first = value.split(|&b| is_space(b)).next()?;
    let n = lexical_core::parse::<u64>(first).ok()?;
    (n.saturating_mul(2) <= size)
        .then_some(n)
        .and_then(|n| usize::try_from(n).ok())
}

impl State {
    fn new(size: u64) -> State {
        State {
            size,
            zones: Vec::new(),
            zone: None,
            zones_declared: None,
            block: Block::None,
            markers_left: 0,
        }
    }

    /// Every line of `text` (which ends at a line's end, or the file's); `false` to
    /// give up.
    fn lines(&mut self, text: &[u8]) -> bool {
        let mut start = 0;
        for end in memchr::memchr_iter(b'\n', text) {
            if !self.line(&text[start..end]) {
                return false;
            }
            start = end + 1;
        }
        start == text.len() || self.line(&text[start..])
    }

    fn line(&mut self, line: &[u8]) -> bool {
        let mut t = Tokens { line, at: 0 };
        if !t.more() {
            // Blank or a comment.
            return true;
        }
        match self.block {
            Block::Elements { left, marker } => {
                let Some(zone) = self.zone.as_mut() else {
                    return false;
                };
                let dimension = if marker {
                    zone.dimension - 1
                } else {
                    zone.dimension
                };
                let base = zone.base;
                let size = self.size;
                let part = if marker {
                    match zone.markers.last_mut() {
                        Some(p) => p,
                        None => return false,
                    }
                } else {
                    &mut zone.elements
                };
                if !element(&mut t, part, dimension, base, left, size) {
                    return false;
                }
                self.block = if left > 1 {
                    Block::Elements {
                        left: left - 1,
                        marker,
                    }
                } else {
                    self.after_elements(marker)
                };
                true
            }
            Block::Points { left } => {
                let Some(zone) = self.zone.as_mut() else {
                    return false;
                };
                let mut p = [0.0; 3];
                for c in p.iter_mut().take(zone.dimension as usize) {
                    match t.real() {
                        Some(v) => *c = v,
                        None => return false,
                    }
                }
                zone.points.push(p);
                self.block = if left > 1 {
                    Block::Points { left: left - 1 }
                } else {
                    Block::None
                };
                true
            }
            Block::MarkerTag { left } => {
                let (Some((b"MARKER_TAG", tag)), Some(zone)) = (keyword(line), self.zone.as_mut())
                else {
                    return false;
                };
                let tag = String::from_utf8_lossy(tag).into_owned();
                zone.markers.push(Part::tagged(Some(tag)));
                self.block = Block::MarkerElems { left };
                true
            }
            Block::MarkerElems { left } => {
                let Some((b"MARKER_ELEMS", value)) = keyword(line) else {
                    return false;
                };
                let Some(k) = count(value, self.size) else {
                    return false;
                };
                self.markers_left = left - 1;
                self.block = if k > 0 {
                    Block::Elements {
                        left: k,
                        marker: true,
                    }
                } else {
                    self.after_elements(true)
                };
                true
            }
            Block::None | Block::Skipped => self.keyword_line(line),
        }
    }

    /// The block after an element block's last line.
    fn after_elements(&self, marker: bool) -> Block {
        if marker && self.markers_left > 0 {
            Block::MarkerTag {
                left: self.markers_left,
            }
        } else {
            Block::None
        }
    }

    fn keyword_line(&mut self, line: &[u8]) -> bool {
        let Some((key, value)) = keyword(line) else {
            // A data line of a skipped block, else one out of place.
            return matches!(self.block, Block::Skipped);
        };
        self.block = Block::None;
        match key {
            b"NZONE" => match count(value, self.size) {
                Some(n) => self.zones_declared = Some(n),
                None => return false,
            },
            b"IZONE" => {
                if let Some(z) = self.zone.take() {
                    self.zones.push(z);
                }
            }
            b"NDIME" => {
                let d = match count(value, self.size) {
                    Some(d @ (2 | 3)) => d as u8,
                    _ => return false,
                };
                if self.zone.as_ref().is_some_and(|z| z.dimension != 0) {
                    let z = self.zone.take().unwrap_or_default();
                    self.zones.push(z);
                }
                let base = self.zones.iter().map(|z| z.points.len()).sum();
                let zone = self.zone.get_or_insert_with(|| Zone {
                    base,
                    ..Zone::default()
                });
                zone.dimension = d;
            }
            b"NELEM" => {
                let (Some(zone), Some(n)) =
                    (with_dimension(&mut self.zone), count(value, self.size))
                else {
                    return false;
                };
                zone.elements = Part::tagged(None);
                if n > 0 {
                    self.block = Block::Elements {
                        left: n,
                        marker: false,
                    };
                }
            }
            b"NPOIN" => {
                let (Some(zone), Some(n)) =
                    (with_dimension(&mut self.zone), count(value, self.size))
                else {
                    return false;
                };
                // A point's line holds `dimension` tokens of two bytes at least.
                let fits = (self.size / (2 * u64::from(zone.dimension))) as usize;
                zone.points = Vec::new();
                if zone.points.try_reserve(n.min(fits)).is_err() {
                    return false;
                }
                if n > 0 {
                    self.block = Block::Points { left: n };
                }
            }
            b"NMARK" => {
                let (Some(_), Some(n)) = (with_dimension(&mut self.zone), count(value, self.size))
                else {
                    return false;
                };
                if n > 0 {
                    self.block = Block::MarkerTag { left: n };
                }
            }
            _ => self.block = Block::Skipped,
        }
        true
    }

    /// The mesh, as `Su2Mesh::to_mesh` makes it; `None` when a block is unfinished
    /// or a node is out of range.
    fn finish(mut self) -> Option<Mesh> {
        if matches!(
            self.block,
            Block::Elements { .. }
                | Block::Points { .. }
                | Block::MarkerTag { .. }
                | Block::MarkerElems { .. }
        ) {
            return None;
        }
        if let Some(z) = self.zone.take() {
            self.zones.push(z);
        }
        if self.zones_declared.is_some_and(|n| n != self.zones.len()) {
            return None;
        }
        let several = self.zones.len() > 1;
        let mut points = Vec::new();
        let mut blocks = Vec::new();
        let mut sets: BTreeMap<String, Vec<usize>> = BTreeMap::new();
        let mut total = 0usize;
        let mut next_id = 1u64;
        for (k, mut z) in self.zones.into_iter().enumerate() {
            let n = z.points.len();
            // One zone's points are the mesh's as they are.
            if several {
                points.extend_from_slice(&z.points);
            } else {
                points = std::mem::take(&mut z.points);
            }
            let parts = std::iter::once(z.elements).chain(z.markers);
            for part in parts {
                if part.max_node.is_some_and(|m| m >= n) {
                    return None;
                }
                for mut g in part.groups {
                    for id in &mut g.ordinals {
                        *id += next_id;
                    }
                    g.connectivity.shrink_to_fit();
                    let block = CellBlock::new(g.cell_type, g.connectivity)
                        .and_then(|b| b.with_ids(g.ordinals))
                        .ok()?;
                    let range = total..total + block.len();
                    total += block.len();
                    match &part.tag {
                        Some(t) => sets.entry(t.clone()).or_default().extend(range),
                        None if several => sets
                            .entry(format!("zone_{}", k + 1))
                            .or_default()
                            .extend(range),
                        None => {}
                    }
                    blocks.push(block);
                }
                next_id += part.count;
            }
        }
        Mesh::try_new(MeshParts {
            points,
            cells: blocks,
            cell_sets: sets,
            ..MeshParts::default()
        })
        .ok()
    }
}

/// One element line into `part`: its type code (of `dimension`), its nodes.
fn element(
    t: &mut Tokens<'_>,
    part: &mut Part,
    dimension: u8,
    base: usize,
    left: usize,
    size: u64,
) -> bool {
    let Some(cell_type) = t.uint().and_then(cell_type_of) else {
        return false;
    };
    if cell_type.dimension() != dimension {
        return false;
    }
    let k = cell_type.node_count().unwrap_or(0);
    let g = match part.groups.iter().position(|g| g.cell_type == cell_type) {
        Some(g) => g,
        None => {
            // The rest of the block is most often of this type, and each of its
            // lines holds k + 1 tokens of two bytes at least.
            let cells = left.min((size / (2 * (k as u64 + 1))) as usize);
            let mut group = Group {
                cell_type,
                connectivity: Vec::new(),
                ordinals: Vec::new(),
            };
            if group.connectivity.try_reserve(cells * k).is_err()
                || group.ordinals.try_reserve(cells).is_err()
            {
                return false;
            }
            part.groups.push(group);
            part.groups.len() - 1
        }
    };
    let group = &mut part.groups[g];
    let mut max = part.max_node.unwrap_or(0);
    for _ in 0..k {
        let Some(node) = t.uint().and_then(|n| usize::try_from(n).ok()) else {
            return false;
        };
        max = max.max(node);
        let Some(at) = node.checked_add(base) else {
            return false;
        };
        group.connectivity.push(at);
    }
    part.max_node = Some(max);
    group.ordinals.push(part.count);
    part.count += 1;
    true
}

/// The current zone once its NDIME= is read.
fn with_dimension(zone: &mut Option<Zone>) -> Option<&mut Zone> {
    zone.as_mut().filter(|z| z.dimension != 0)
}
