//! Faces to a cell (see the [module doc](super)).
//!
//! Given a cell's faces each turned outward, the VTK node order follows from the
//! faces alone:
//!
//! - triangle, quad, polygon: chain the outward edges (counter-clockwise);
//! - tetrahedron: an outward face reversed, then the apex;
//! - pyramid: the quad reversed (so its normal points at the apex), then the apex;
//! - wedge, hexahedron: one triangle / quad reversed as the bottom, and each bottom
//!   node's partner along the edge that leaves the bottom face;
//! - anything else, or a cell whose faces do not fit its shape: a polyhedron with
//!   its outward faces.
//!
//! The shape comes from the faces themselves (4 triangles, 6 quads, 2 triangles and
//! 3 quads, 1 quad and 4 triangles), so files that omit the cell type still read.

use crate::{CellBlock, CellBlockBuilder, CellType, MeshError};

/// A cell recognised from its faces: its type and VTK-ordered nodes, or a polygon's
/// loop, or a polyhedron's outward faces.
#[derive(Debug, Clone, PartialEq)]
pub enum ShellCell {
    Fixed(CellType, Vec<usize>),
    Polygon(Vec<usize>),
    Polyhedron(Vec<Vec<usize>>),
}

impl ShellCell {
    pub fn cell_type(&self) -> CellType {
        match self {
            ShellCell::Fixed(t, _) => *t,
            ShellCell::Polygon(_) => CellType::Polygon,
            ShellCell::Polyhedron(_) => CellType::Polyhedron,
        }
    }

    /// A face (or a 2D cell's edge) as a cell of its own: a line, triangle, quad or
    /// polygon (a boundary patch's faces as surface cells).
    pub fn surface(nodes: Vec<usize>) -> ShellCell {
        match nodes.len() {
            2 => ShellCell::Fixed(CellType::Line, nodes),
            3 => ShellCell::Fixed(CellType::Triangle, nodes),
            4 => ShellCell::Fixed(CellType::Quad, nodes),
            _ => ShellCell::Polygon(nodes),
        }
    }
}

/// The cell whose outward faces are `shell` (point indices; in 2D, `dimension` 2,
/// its outward edges), or `None` when they close no cell (fewer than four faces in
/// 3D, edges that do not chain into one loop in 2D). The shell is borrowed, so a
/// reader can reuse one buffer for every cell; only a polyhedron copies it.
pub fn cell_from_shell(shell: &[Vec<usize>], dimension: u8) -> Option<ShellCell> {
    if dimension == 2 {
        return chain(shell).map(|loop_| match loop_.len() {
            3 => ShellCell::Fixed(CellType::Triangle, loop_),
            4 => ShellCell::Fixed(CellType::Quad, loop_),
            _ => ShellCell::Polygon(loop_),
        });
    }
    let first = |k: usize| shell.iter().find(|f| f.len() == k);
    let fixed = match shell_type(shell.iter().map(Vec::len)) {
        Some(CellType::Tetra) => first(3).and_then(|b| {
            apex(shell, b).map(|a| ShellCell::Fixed(CellType::Tetra, vec![b[0], b[2], b[1], a]))
        }),
        Some(CellType::Pyramid) => first(4).and_then(|b| {
            apex(shell, b)
                .map(|a| ShellCell::Fixed(CellType::Pyramid, vec![b[0], b[3], b[2], b[1], a]))
        }),
        Some(CellType::Wedge) => first(3).and_then(|b| {
            prism(shell, &[b[0], b[2], b[1]]).map(|n| ShellCell::Fixed(CellType::Wedge, n))
        }),
        Some(CellType::Hexahedron) => first(4).and_then(|b| {
            prism(shell, &[b[0], b[3], b[2], b[1]])
                .map(|n| ShellCell::Fixed(CellType::Hexahedron, n))
        }),
        _ => None,
    };
    match fixed {
        Some(c) => Some(c),
        None if shell.len() >= 4 && closed(shell) => Some(ShellCell::Polyhedron(shell.to_vec())),
        None => None,
    }
}

/// The fixed type a 3D cell of faces with these corner counts is tried as (4
/// triangles, 1 quad and 4 triangles, 2 triangles and 3 quads, 6 quads), or `None`
/// for a polyhedron. [`cell_from_shell`] gives that type or, when the faces do not
/// fit its shape, a polyhedron (or `None`), never another fixed type: a reader can
/// lay out its blocks from the faces' sizes before it builds any cell.
pub fn shell_type(face_sizes: impl IntoIterator<Item = usize>) -> Option<CellType> {
    let (mut faces, mut tris, mut quads) = (0, 0, 0);
    for k in face_sizes {
        faces += 1;
        tris += usize::from(k == 3);
        quads += usize::from(k == 4);
    }
    match (faces, tris, quads) {
        (4, 4, 0) => Some(CellType::Tetra),
        (5, 4, 1) => Some(CellType::Pyramid),
        (5, 2, 3) => Some(CellType::Wedge),
        (6, 0, 6) => Some(CellType::Hexahedron),
        _ => None,
    }
}

/// Whether outward faces close a volume: every edge one face walks from `a` to
/// `b`, another walks back from `b` to `a`.
fn closed(shell: &[Vec<usize>]) -> bool {
    let mut edges: Vec<(usize, usize)> = Vec::new();
    for face in shell {
        for i in 0..face.len() {
            edges.push((face[i], face[(i + 1) % face.len()]));
        }
    }
    let mut reversed: Vec<(usize, usize)> = edges.iter().map(|&(a, b)| (b, a)).collect();
    edges.sort_unstable();
    reversed.sort_unstable();
    edges == reversed
}

/// The edges of a 2D cell chained into a loop.
fn chain(edges: &[Vec<usize>]) -> Option<Vec<usize>> {
    if edges.len() < 3 || edges.iter().any(|e| e.len() != 2) {
        return None;
    }
    let mut nodes = vec![edges[0][0], edges[0][1]];
    let mut used = vec![false; edges.len()];
    used[0] = true;
    while nodes.len() < edges.len() {
        let last = *nodes.last()?;
        let next = (0..edges.len()).find(|&e| !used[e] && edges[e][0] == last)?;
        used[next] = true;
        nodes.push(edges[next][1]);
    }
    // The loop must close, through the one edge left.
    let left = (0..edges.len()).find(|&e| !used[e])?;
    (edges[left] == [*nodes.last()?, nodes[0]]).then_some(nodes)
}

/// The one node of the shell not on `base`.
fn apex(shell: &[Vec<usize>], base: &[usize]) -> Option<usize> {
    let mut apex = None;
    for &n in shell.iter().flatten() {
        if !base.contains(&n) {
            match apex {
                None => apex = Some(n),
                Some(a) if a == n => {}
                Some(_) => return None,
            }
        }
    }
    apex
}

/// Bottom nodes then, for each, its partner along the edge leaving the bottom: one
/// pass over the shell's edges, no allocation but the result's.
fn prism(shell: &[Vec<usize>], bottom: &[usize]) -> Option<Vec<usize>> {
    let n = bottom.len();
    let mut partner = [usize::MAX; 4];
    let slot = |p: usize| bottom.iter().position(|&b| b == p);
    for face in shell {
        let k = face.len();
        for i in 0..k {
            let (p, q) = (face[i], face[(i + 1) % k]);
            let (b, other) = match (slot(p), slot(q)) {
                (Some(b), None) => (b, q),
                (None, Some(b)) => (b, p),
                _ => continue,
            };
            match partner[b] {
                usize::MAX => partner[b] = other,
                x if x == other => {}
                _ => return None,
            }
        }
    }
    let partners = &partner[..n];
    if partners.contains(&usize::MAX) {
        return None;
    }
    // Each bottom node its own partner, none on the bottom (checked above).
    for i in 0..n {
        if partners[i + 1..].contains(&partners[i]) {
            return None;
        }
    }
    let mut out = Vec::with_capacity(2 * n);
    out.extend_from_slice(bottom);
    out.extend_from_slice(partners);
    Some(out)
}

/// Cells gathered into one block per type, the types in the order first met (the
/// cells of one zone or patch, say).
#[derive(Debug, Default)]
pub struct CellGroups {
    groups: Vec<Group>,
}

impl CellGroups {
    pub fn new() -> CellGroups {
        CellGroups::default()
    }

    /// Add a cell with its id.
    pub fn push(&mut self, cell: ShellCell, id: u64) {
        let kind = cell.cell_type();
        let g = match self.groups.iter().position(|g| g.0.cell_type() == kind) {
            Some(g) => g,
            None => {
                self.groups.push(Group::new(kind));
                self.groups.len() - 1
            }
        };
        self.groups[g].push(cell, id);
    }

    /// The blocks, one per type, each with its cells' ids.
    pub fn into_blocks(self) -> Result<Vec<CellBlock>, MeshError> {
        self.groups.into_iter().map(Group::into_block).collect()
    }
}

/// Cells of one type gathered for a block.
#[derive(Debug)]
struct Group(CellBlockBuilder);

impl Group {
    fn new(cell_type: CellType) -> Group {
        Group(CellBlockBuilder::new(cell_type))
    }

    fn push(&mut self, cell: ShellCell, id: u64) {
        match cell {
            ShellCell::Fixed(_, nodes) | ShellCell::Polygon(nodes) => self.0.push_nodes(nodes),
            ShellCell::Polyhedron(faces) => self.0.push_faces(faces),
        }
        self.0.push_id(id);
    }

    fn into_block(self) -> Result<CellBlock, MeshError> {
        self.0.into_block(true)
    }
}
