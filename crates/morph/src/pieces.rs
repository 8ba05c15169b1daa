//! A morph over pieces of a mesh that no process holds whole: each process (an MPI
//! rank that read only its pieces of a `.pvtu`) holds its piece's points and cells,
//! and every point's position in the whole mesh (`GlobalPointIds`).
//!
//! What needs the whole mesh is made from what the pieces exchange:
//! - the boundary: a piece's boundary facets less those another piece has too (the
//!   faces of the cut between them), matched by their corners' global positions;
//! - the motion: each piece resolves the spec on its own points (every selector is
//!   a property of a point, given the boundary), then every process gets every
//!   source (its global position, where it is, how it moves, which groups selected
//!   it) and orders them by global position, as the whole mesh's resolution orders
//!   them; sources another piece holds are appended to this piece's points;
//! - the Delaunay graph's interior nodes and IDW's surface normals
//!   ([`crate::graph`], [`crate::morph_piece`]) from each piece's share.
//!
//! So every process fits the field a single process fits on the whole mesh, from the
//! same sources in the same order, and evaluates it at its own points, including
//! those it shares with a neighbour; nothing is exchanged after an increment. The
//! exchanges go through [`Collective::all_gather`], whose byte layout is this
//! module's (little-endian words).

use meshmorph_core::Mesh;
use rustc_hash::{FxHashMap, FxHashSet};

use crate::motion::{BoundaryMotion, GroupCount, Motion};
use crate::shared::Collective;
use crate::MorphError;

type V = [f64; 3];

/// This process's piece of a morph.
#[derive(Clone, Copy)]
pub struct Piece<'a> {
    /// Per point this process holds, its position in the whole mesh (the points of
    /// the piece, then the sources other pieces hold).
    pub global: &'a [u64],
    pub collective: &'a dyn Collective,
}

/// Little-endian words, written.
#[derive(Default)]
pub(crate) struct Words(Vec<u8>);

impl Words {
    pub(crate) fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub(crate) fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub(crate) fn bytes(&self) -> &[u8] {
        &self.0
    }
}

/// Little-endian words, read back. A short buffer reads as zeros: every buffer is
/// one this module wrote, in the same build, so that is never met.
pub(crate) struct Read<'a>(&'a [u8]);

impl<'a> Read<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> Read<'a> {
        Read(bytes)
    }
    fn word(&mut self) -> [u8; 8] {
        let mut w = [0u8; 8];
        let n = self.0.len().min(8);
        w[..n].copy_from_slice(&self.0[..n]);
        self.0 = &self.0[n..];
        w
    }
    pub(crate) fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.word())
    }
    pub(crate) fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.word())
    }
    pub(crate) fn done(&self) -> bool {
        self.0.is_empty()
    }
}

/// `values` summed over every process, in the processes' order, so that every
/// process gets the same bits (an MPI reduction need not add in one order).
pub fn sum(collective: &dyn Collective, values: &mut [f64]) {
    let mut w = Words::default();
    for &v in values.iter() {
        w.f64(v);
    }
    let all = collective.all_gather(w.bytes());
    values.iter_mut().for_each(|v| *v = 0.0);
    for part in &all {
        let mut r = Read::new(part);
        for v in values.iter_mut() {
            *v += r.f64();
        }
    }
}

/// Every process's `values` (each sends as many), in the processes' order.
pub fn every(collective: &dyn Collective, values: &[f64]) -> Vec<Vec<f64>> {
    let mut w = Words::default();
    for &v in values {
        w.f64(v);
    }
    collective
        .all_gather(w.bytes())
        .iter()
        .map(|part| {
            let mut r = Read::new(part);
            values.iter().map(|_| r.f64()).collect()
        })
        .collect()
}

/// The largest of `value` over every process.
pub fn max(collective: &dyn Collective, value: f64) -> f64 {
    let mut w = Words::default();
    w.f64(value);
    collective
        .all_gather(w.bytes())
        .iter()
        .map(|part| Read::new(part).f64())
        .fold(value, f64::max)
}

/// The bounds of every process's `points` together (`None` when no process has one).
pub fn bounds(collective: &dyn Collective, points: &[V]) -> Option<[V; 2]> {
    let mut w = Words::default();
    let (mut low, mut high) = crate::delaunay::bounds(points);
    for v in low.iter().chain(&high) {
        w.f64(*v);
    }
    for part in collective.all_gather(w.bytes()) {
        let mut r = Read::new(&part);
        for l in &mut low {
            *l = l.min(r.f64());
        }
        for h in &mut high {
            *h = h.max(r.f64());
        }
    }
    (low[0] <= high[0]).then_some([low, high])
}

/// The whole mesh's boundary facets that lie in this piece (oriented as
/// [`crate::boundary_facets`] gives them): the piece's own, less the faces (edges
/// in 2D) of its top-dimensional cells that another piece has too.
pub fn boundary_facets(mesh: &Mesh, piece: &Piece) -> Vec<Vec<usize>> {
    let volume =
        mesh.dimension() == 3 && mesh.cells().iter().any(|b| b.cell_type().dimension() == 3);
    // (facet, whether another piece may share it)
    let candidates: Vec<(Vec<usize>, bool)> = if volume {
        meshmorph_core::surface::boundary_faces_where(mesh, |_| true)
            .into_iter()
            .map(|f| (f.nodes, f.of_volume))
            .collect()
    } else {
        crate::boundary_facets(mesh)
            .into_iter()
            .map(|f| (f, true))
            .collect()
    };
    let key = |f: &[usize]| -> Vec<u64> {
        let mut k: Vec<u64> = f.iter().map(|&p| piece.global[p]).collect();
        k.sort_unstable();
        k
    };
    let mut w = Words::default();
    for (f, shareable) in &candidates {
        if *shareable {
            w.u64(f.len() as u64);
            for g in key(f) {
                w.u64(g);
            }
        }
    }
    // A facet of this piece is in its own list once; met again, it is another's.
    let mut seen: FxHashMap<Vec<u64>, u32> = FxHashMap::default();
    for part in piece.collective.all_gather(w.bytes()) {
        let mut r = Read::new(&part);
        while !r.done() {
            let n = r.u64() as usize;
            let k: Vec<u64> = (0..n.min(part.len() / 8)).map(|_| r.u64()).collect();
            *seen.entry(k).or_insert(0) += 1;
        }
    }
    candidates
        .into_iter()
        .filter(|(f, shareable)| !*shareable || seen.get(&key(f)).copied().unwrap_or(0) < 2)
        .map(|(f, _)| f)
        .collect()
}

/// Per point, whether it lies on one of `facets`.
pub(crate) fn on_facets(points: usize, facets: &[Vec<usize>]) -> Vec<bool> {
    let mut on = vec![false; points];
    for f in facets {
        for &n in f {
            on[n] = true;
        }
    }
    on
}

/// Which of this piece's points are on the whole mesh's boundary: on one of its
/// `facets` (the whole boundary's that lie in it), or on one another piece holds. A
/// piece can touch a boundary node only at a corner or an edge of its cells, every
/// boundary face at that node lying in other pieces; alone it would take the node
/// for an interior one, select it otherwise than they do (an `all_boundary` group,
/// `boundary_only`, an FFD box) and so give it another motion. Every piece sends
/// its flagged points' global ids (the boundary's size in all); each process must
/// call this at the same point.
pub(crate) fn boundary_flags(points: usize, facets: &[Vec<usize>], piece: &Piece) -> Vec<bool> {
    let mut on = on_facets(points, facets);
    let mut w = Words::default();
    for (n, _) in on.iter().enumerate().filter(|(_, &f)| f) {
        w.u64(piece.global[n]);
    }
    let mut anywhere: FxHashSet<u64> = FxHashSet::default();
    for part in piece.collective.all_gather(w.bytes()) {
        let mut r = Read::new(&part);
        while !r.done() {
            anywhere.insert(r.u64());
        }
    }
    for (n, f) in on.iter_mut().enumerate() {
        *f = *f || anywhere.contains(&piece.global[n]);
    }
    on
}

/// A source as the pieces exchange it.
#[derive(Debug, Clone)]
struct Source {
    global: u64,
    position: V,
    /// 0: a group prescribes it; 1: an FFD box does; 2: it slides.
    part: u8,
    motion: Motion,
    surface: usize,
    /// The group (0-based) whose motion it takes, `None` for a box's node.
    owner: Option<u32>,
    /// The groups, then the boxes (numbered after them), that selected it.
    selected_by: Vec<u32>,
}

impl Source {
    fn write(&self, w: &mut Words) {
        w.u64(self.global);
        for v in self.position {
            w.f64(v);
        }
        w.u64(self.part as u64);
        match &self.motion {
            Motion::Fixed => w.u64(0),
            Motion::Displacement(d) => {
                w.u64(1);
                d.iter().for_each(|v| w.f64(*v));
            }
            Motion::Rigid {
                axis,
                origin,
                degrees,
                translate,
            } => {
                w.u64(2);
                axis.iter()
                    .chain(origin)
                    .chain(std::iter::once(degrees))
                    .chain(translate)
                    .for_each(|v| w.f64(*v));
            }
        }
        w.u64(self.surface as u64);
        w.u64(self.owner.map_or(u64::MAX, u64::from));
        w.u64(self.selected_by.len() as u64);
        for &g in &self.selected_by {
            w.u64(g as u64);
        }
    }

    fn read(r: &mut Read) -> Source {
        let global = r.u64();
        let position = [r.f64(), r.f64(), r.f64()];
        let part = r.u64() as u8;
        let three = |r: &mut Read| [r.f64(), r.f64(), r.f64()];
        let motion = match r.u64() {
            1 => Motion::Displacement(three(r)),
            2 => {
                let axis = three(r);
                let origin = three(r);
                let degrees = r.f64();
                let translate = three(r);
                Motion::Rigid {
                    axis,
                    origin,
                    degrees,
                    translate,
                }
            }
            _ => Motion::Fixed,
        };
        let surface = r.u64() as usize;
        let owner = match r.u64() {
            u64::MAX => None,
            g => Some(g as u32),
        };
        let n = r.u64() as usize;
        let selected_by = (0..n.min(1 << 20)).map(|_| r.u64() as u32).collect();
        Source {
            global,
            position,
            part,
            motion,
            surface,
            owner,
            selected_by,
        }
    }
}

/// What a piece's own resolution of a motion spec found: the motion on its points,
/// the nodes each group (then each box) selected, and the group each node takes its
/// motion from after the boxes took theirs.
pub(crate) struct Resolved {
    pub motion: BoundaryMotion,
    pub selections: Vec<Vec<usize>>,
    pub owner: Vec<Option<usize>>,
}

/// The motion of the whole mesh as this piece holds it: its points with the sources
/// other pieces hold appended, their global positions, and the motion over them.
#[derive(Debug, Clone)]
pub struct PieceMotion {
    pub points: Vec<V>,
    pub global: Vec<u64>,
    pub motion: BoundaryMotion,
}

/// Every piece's sources to every piece (see the module doc). `groups` and `boxes`
/// count the spec's groups and FFD boxes; the counts come back whole-mesh, each
/// source counted once.
pub(crate) fn gather_sources(
    points: &[V],
    piece: &Piece,
    local: Resolved,
    groups: usize,
) -> PieceMotion {
    let Resolved {
        motion,
        selections,
        owner,
    } = local;
    let mut selected_by: FxHashMap<usize, Vec<u32>> = FxHashMap::default();
    for (g, nodes) in selections.iter().enumerate() {
        for &n in nodes {
            selected_by.entry(n).or_default().push(g as u32);
        }
    }
    let mut w = Words::default();
    let mut record = |n: usize, part: u8, motion: Motion, surface: usize| {
        Source {
            global: piece.global[n],
            position: points[n],
            part,
            motion,
            surface,
            owner: owner[n].map(|g| g as u32),
            selected_by: selected_by.get(&n).cloned().unwrap_or_default(),
        }
        .write(&mut w)
    };
    for (n, m) in &motion.prescribed {
        let part = if owner[*n].is_some() { 0 } else { 1 };
        record(*n, part, m.clone(), 0);
    }
    for &(n, s) in &motion.sliding {
        record(n, 2, Motion::Fixed, s);
    }
    // Every source once (a point two pieces share is in both), in the order the
    // whole mesh's resolution gives: groups' nodes, then boxes', each by position.
    let mut all: Vec<Source> = Vec::new();
    let mut met: FxHashSet<u64> = FxHashSet::default();
    for part in piece.collective.all_gather(w.bytes()) {
        let mut r = Read::new(&part);
        while !r.done() {
            let s = Source::read(&mut r);
            if met.insert(s.global) {
                all.push(s);
            }
        }
    }
    all.sort_by_key(|s| (s.part, s.global));
    let mut local_of: FxHashMap<u64, usize> = FxHashMap::default();
    let mut ext_points = points.to_vec();
    let mut ext_global = piece.global[..points.len()].to_vec();
    {
        let wanted: FxHashSet<u64> = all.iter().map(|s| s.global).collect();
        for (i, &g) in ext_global.iter().enumerate() {
            if wanted.contains(&g) {
                local_of.insert(g, i);
            }
        }
    }
    let mut at = |s: &Source| -> usize {
        *local_of.entry(s.global).or_insert_with(|| {
            ext_points.push(s.position);
            ext_global.push(s.global);
            ext_points.len() - 1
        })
    };
    let boxes = selections.len().saturating_sub(groups);
    let mut counts: Vec<GroupCount> = motion.groups.clone();
    for c in &mut counts {
        c.selected = 0;
        c.owned = 0;
    }
    let mut prescribed = Vec::new();
    let mut sliding = Vec::new();
    for s in &all {
        for &g in &s.selected_by {
            if let Some(c) = counts.get_mut(g as usize) {
                c.selected += 1;
                if g as usize >= groups {
                    c.owned += 1;
                }
            }
        }
        if let Some(c) = s.owner.and_then(|g| counts.get_mut(g as usize)) {
            c.owned += 1;
        }
        let n = at(s);
        match s.part {
            2 => sliding.push((n, s.surface)),
            _ => prescribed.push((n, s.motion.clone())),
        }
    }
    debug_assert!(counts.len() == groups + boxes);
    let mut node_groups = motion.node_groups;
    if !node_groups.is_empty() {
        node_groups.resize(ext_points.len(), 0);
    }
    PieceMotion {
        points: ext_points,
        global: ext_global,
        motion: BoundaryMotion {
            prescribed,
            sliding,
            groups: counts,
            node_groups,
            ..motion
        },
    }
}

/// An error on one process made every process's: `Ok` only when none failed (each
/// process must call this at the same point).
pub fn agree<T>(
    collective: &dyn Collective,
    result: Result<T, MorphError>,
) -> Result<T, MorphError> {
    let mut failed = [result.is_err()];
    collective.any(&mut failed);
    match result {
        Err(e) => Err(e),
        Ok(_) if failed[0] => Err(MorphError::input(
            "another process sharing the morph failed (its own message says why)".into(),
        )),
        Ok(v) => Ok(v),
    }
}

#[cfg(test)]
mod tests {
    use meshmorph_core::{names, CellBlock, CellType, FieldValues, MeshParts};

    use super::*;
    use crate::choose::{morph_mesh_among, Choice};
    use crate::shared::testutil::{options_of, Member, Threads, SHARED_METHODS};
    use crate::shared::Among;
    use crate::spec::{MotionSpec, Resources};

    /// The cube [-1, 1]^3 in 10^3 hexahedra less the 2^3 at its centre: a hole
    /// whose faces turn, the outer faces fixed but the bottom, which slides.
    fn holed_cube() -> Mesh {
        let n = 10;
        let m = n + 1;
        let at = |i: usize, j: usize, k: usize| i + m * (j + m * k);
        let mut points = Vec::new();
        for k in 0..m {
            for j in 0..m {
                for i in 0..m {
                    let f = |v: usize| -1.0 + 2.0 * v as f64 / n as f64;
                    let mut p = [f(i), f(j), f(k)];
                    // Interior nodes off the lattice: in general position, no point
                    // lies on a face of the Delaunay graph, where which of two
                    // elements holds it (and so the rounding) depends on the order
                    // points are located in.
                    let inside = [i, j, k].iter().all(|&v| v > 0 && v < n);
                    let on_hole = [i, j, k].iter().all(|&v| (4..=6).contains(&v));
                    if inside && !on_hole {
                        let h = (i * 73 + j * 151 + k * 283) % 97;
                        for (c, v) in p.iter_mut().enumerate() {
                            *v += 0.02 * (((h * (c + 3)) % 97) as f64 / 97.0 - 0.5);
                        }
                    }
                    points.push(p);
                }
            }
        }
        let mut conn = Vec::new();
        for k in 0..n {
            for j in 0..n {
                for i in 0..n {
                    if [i, j, k].iter().all(|&v| v == 4 || v == 5) {
                        continue;
                    }
                    conn.extend([
                        at(i, j, k),
                        at(i + 1, j, k),
                        at(i + 1, j + 1, k),
                        at(i, j + 1, k),
                        at(i, j, k + 1),
                        at(i + 1, j, k + 1),
                        at(i + 1, j + 1, k + 1),
                        at(i, j + 1, k + 1),
                    ]);
                }
            }
        }
        // The centre point no cell uses is left out.
        let centre = at(5, 5, 5);
        points.remove(centre);
        for c in &mut conn {
            if *c > centre {
                *c -= 1;
            }
        }
        Mesh::try_new(MeshParts {
            points,
            cells: vec![CellBlock::new(CellType::Hexahedron, conn).expect("hexes")],
            ..MeshParts::default()
        })
        .expect("mesh")
    }

    const SPEC: &str = r#"
steps = 2

[[group]]
select = { all_boundary = true }
motion = "fixed"

[[group]]
select = { plane = { point = [0, 0, -1], normal = [0, 0, 1] } }
slide = { plane = { point = [0, 0, -1], normal = [0, 0, 1] } }

[[group]]
select = { ids = [1, "2-3"] }
motion = "fixed"

[[group]]
select = { box = [-0.3, -0.3, -0.3, 0.3, 0.3, 0.3] }
boundary_only = true
motion = { rotate = { axis = [0, 0, 1], origin = [0, 0, 0], degrees = 25 }, translate = [0.05, 0.02, 0] }
"#;

    fn globals(piece: &Mesh) -> Vec<u64> {
        match &piece
            .point_field(names::GLOBAL_POINT_IDS)
            .expect("global ids")
            .values
        {
            FieldValues::I64(v) => v.iter().map(|&g| g as u64).collect(),
            _ => panic!("i64 global ids"),
        }
    }

    /// Each of k threads holding only its piece of the holed cube, resolving the spec
    /// and morphing there, moves every point of its piece where one process moving
    /// the whole mesh does (1e-12), and counts the groups as it does, for each
    /// meshless method.
    #[test]
    fn pieces_morph_as_the_whole_mesh_does() {
        let mesh = holed_cube();
        let spec = MotionSpec::from_toml(SPEC).expect("spec");
        let resources = Resources::default();
        let whole = spec.resolve(&mesh, &resources, None).expect("whole motion");
        assert_eq!(whole.groups[2].owned, 3, "the ids group takes three nodes");
        for k in [1, 2, 3] {
            let pieces = meshmorph_partition::split(&mesh, k).expect("split");
            let global: Vec<Vec<u64>> = pieces.iter().map(globals).collect();
            for (name, option) in SHARED_METHODS {
                let options = options_of(option);
                let choice = Choice::new(name, &options, 3).expect("method");
                let (serial, _, _) =
                    morph_mesh_among(&mesh, mesh.points(), &choice, &whole, None, &|_| {}, None)
                        .expect("serial");
                let threads = Threads::new(k, vec![Vec::new(); k]);
                let results: Vec<(Vec<V>, Vec<GroupCount>)> = std::thread::scope(|s| {
                    let handles: Vec<_> = (0..k)
                        .map(|rank| {
                            let (threads, pieces, global, spec, resources, choice) =
                                (&threads, &pieces, &global, &spec, &resources, &choice);
                            s.spawn(move || {
                                let member = Member { all: threads, rank };
                                let piece = Piece {
                                    global: &global[rank],
                                    collective: &member,
                                };
                                let held = spec
                                    .resolve_piece(&pieces[rank], resources, None, &piece)
                                    .expect("piece motion");
                                let share = Among::Piece(Piece {
                                    global: &held.global,
                                    collective: &member,
                                });
                                let (moved, _, _) = morph_mesh_among(
                                    &pieces[rank],
                                    &held.points,
                                    choice,
                                    &held.motion,
                                    None,
                                    &|_| {},
                                    Some(share),
                                )
                                .expect("piece morph");
                                (moved, held.motion.groups)
                            })
                        })
                        .collect();
                    handles
                        .into_iter()
                        .map(|h| h.join().expect("thread"))
                        .collect()
                });
                for (rank, (moved, groups)) in results.iter().enumerate() {
                    assert_eq!(groups, &whole.groups, "{name} k={k} rank {rank}: counts");
                    let own = pieces[rank].points().len();
                    let worst = (0..own)
                        .flat_map(|i| {
                            let s = serial[global[rank][i] as usize];
                            (0..3).map(move |c| (moved[i][c] - s[c]).abs())
                        })
                        .fold(0.0, f64::max);
                    assert!(
                        worst <= 1e-12,
                        "{name} {option:?} k={k}: rank {rank} differs by {worst:e}"
                    );
                }
                assert!(serial != mesh.points(), "{name}: it moved");
            }
        }
    }
}
