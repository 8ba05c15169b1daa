//! A mesh cut into pieces along the Hilbert curve through its cells' centroids.

use std::collections::BTreeMap;

use meshmorph_core::{names, Field, FieldValues, Mesh, MeshParts};

use crate::hilbert::Curve;
use crate::runs::Runs;
use crate::PartitionError;

/// Which cells and which points that no cell uses each piece holds, both as
/// ascending global indices.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Share {
    pub cells: Vec<usize>,
    pub loose_points: Vec<usize>,
}

/// What goes in each of `pieces` pieces: the cells (and the points no cell uses)
/// in Hilbert order of their centroids, cut where the points met so far reach
/// each piece's share, so that the pieces hold about equal numbers of points
/// (each also holds the points it shares with its neighbours) and no piece is
/// empty.
pub fn assign(mesh: &Mesh, pieces: usize) -> Result<Vec<Share>, PartitionError> {
    let npoints = mesh.points().len();
    let ncells = mesh.cell_count();
    let mut used = vec![false; npoints];
    for b in mesh.cells() {
        for &p in b.connectivity() {
            used[p] = true;
        }
    }
    let loose: Vec<usize> = (0..npoints).filter(|&p| !used[p]).collect();
    let items = ncells + loose.len();
    if pieces == 0 || pieces > items {
        return Err(PartitionError::Pieces { pieces, items });
    }
    let Some([low, high]) = mesh.bounds() else {
        return Err(PartitionError::Pieces { pieces, items: 0 });
    };
    let curve = Curve::over(low, high);
    // (key, item): cells first by global index, then the loose points.
    let mut order: Vec<(u64, usize)> = Vec::with_capacity(items);
    let points = mesh.points();
    for b in mesh.cells() {
        for cell in b.iter() {
            let mut c = [0.0; 3];
            for &p in cell {
                for k in 0..3 {
                    c[k] += points[p][k];
                }
            }
            let n = cell.len().max(1) as f64;
            order.push((curve.key(c.map(|x| x / n)), order.len()));
        }
    }
    for &p in &loose {
        order.push((curve.key(points[p]), order.len()));
    }
    order.sort_unstable();
    let total = npoints;
    let mut shares = vec![Share::default(); pieces];
    let mut seen = vec![false; npoints];
    let mut met = 0usize;
    let mut piece = 0usize;
    let starts = block_starts(mesh);
    for (rank, &(_, item)) in order.iter().enumerate() {
        if item < ncells {
            shares[piece].cells.push(item);
            let (b, i) = locate(&starts, item);
            for &p in mesh.cells()[b].cell(i) {
                if !seen[p] {
                    seen[p] = true;
                    met += 1;
                }
            }
        } else {
            let p = loose[item - ncells];
            shares[piece].loose_points.push(p);
            seen[p] = true;
            met += 1;
        }
        let left_items = items - rank - 1;
        let left_pieces = pieces - piece - 1;
        let reached = met * pieces >= (piece + 1) * total;
        if left_pieces > 0 && (reached || left_items == left_pieces) {
            piece += 1;
        }
    }
    for s in &mut shares {
        s.cells.sort_unstable();
        s.loose_points.sort_unstable();
    }
    Ok(shares)
}

/// The first global cell index of each block, and the cell count after the last.
pub fn block_starts(mesh: &Mesh) -> Vec<usize> {
    let mut starts = Vec::with_capacity(mesh.cells().len() + 1);
    let mut at = 0;
    for b in mesh.cells() {
        starts.push(at);
        at += b.len();
    }
    starts.push(at);
    starts
}

/// The block of global cell `cell` (among blocks starting at `starts`, from
/// [`block_starts`]), and its index in that block.
pub fn locate(starts: &[usize], cell: usize) -> (usize, usize) {
    let b = starts.partition_point(|&s| s <= cell) - 1;
    (b, cell - starts[b])
}

/// `mesh` in `pieces` pieces ([`assign`], then [`extract`] of each share).
pub fn split(mesh: &Mesh, pieces: usize) -> Result<Vec<Mesh>, PartitionError> {
    let shares = assign(mesh, pieces)?;
    let mut scratch = Scratch::new(mesh.points().len());
    shares
        .iter()
        .map(|s| extract_with(mesh, s, &mut scratch))
        .collect()
}

/// The piece of `mesh` that holds `share`: its cells (in global order) and the
/// points they use with the loose ones (in global order), every field, id and set
/// restricted to them, and each point's and cell's global position as
/// [`names::GLOBAL_POINT_IDS`] and [`names::GLOBAL_CELL_IDS`] (replacing any the
/// mesh had). A structured grid's piece is unstructured.
pub fn extract(mesh: &Mesh, share: &Share) -> Result<Mesh, PartitionError> {
    extract_with(mesh, share, &mut Scratch::new(mesh.points().len()))
}

/// A global-to-local point table, reset after each piece (only the entries a piece
/// touched), so that cutting a mesh into many pieces costs one table.
struct Scratch {
    local: Vec<u32>,
}

const UNUSED: u32 = u32::MAX;

impl Scratch {
    fn new(points: usize) -> Scratch {
        Scratch {
            local: vec![UNUSED; points],
        }
    }
}

fn extract_with(mesh: &Mesh, share: &Share, scratch: &mut Scratch) -> Result<Mesh, PartitionError> {
    let starts = block_starts(mesh);
    let mut globals: Vec<usize> = share.loose_points.clone();
    for &c in &share.cells {
        let (b, i) = locate(&starts, c);
        // A polyhedron's cell() is the points of its faces.
        for &p in mesh.cells()[b].cell(i) {
            if scratch.local[p] == UNUSED {
                scratch.local[p] = 0;
                globals.push(p);
            }
        }
    }
    globals.sort_unstable();
    globals.dedup();
    if globals.len() >= UNUSED as usize {
        return Err(PartitionError::TooLarge(globals.len()));
    }
    for (l, &g) in globals.iter().enumerate() {
        scratch.local[g] = l as u32;
    }
    let local = &scratch.local;
    let mut runs = Runs::new();
    let mut last_block = usize::MAX;
    for &c in &share.cells {
        let (b, i) = locate(&starts, c);
        if b != last_block {
            runs.cut()?;
            last_block = b;
        }
        runs.push(&mesh.cells()[b], i, |p| local[p] as usize)?;
    }
    let cells = runs.into_blocks()?;
    let mut point_data: Vec<Field> = mesh
        .point_data()
        .iter()
        .filter(|f| f.name != names::GLOBAL_POINT_IDS)
        .map(|f| gather(f, &globals))
        .collect();
    point_data.push(Field::i64(
        names::GLOBAL_POINT_IDS,
        1,
        globals.iter().map(|&g| g as i64).collect(),
    ));
    let mut cell_data: Vec<Field> = mesh
        .cell_data()
        .iter()
        .filter(|f| f.name != names::GLOBAL_CELL_IDS)
        .map(|f| gather(f, &share.cells))
        .collect();
    cell_data.push(Field::i64(
        names::GLOBAL_CELL_IDS,
        1,
        share.cells.iter().map(|&g| g as i64).collect(),
    ));
    let point_sets = restrict(mesh.point_sets(), |p| globals.binary_search(&p).ok());
    let cell_sets = restrict(mesh.cell_sets(), |c| share.cells.binary_search(&c).ok());
    let parts = MeshParts {
        points: globals.iter().map(|&g| mesh.points()[g]).collect(),
        point_ids: mesh
            .point_ids()
            .map(|ids| globals.iter().map(|&g| ids[g]).collect()),
        cells,
        point_data,
        cell_data,
        point_sets,
        cell_sets,
        structure: None,
    };
    for &g in &globals {
        scratch.local[g] = UNUSED;
    }
    Ok(Mesh::try_new(parts)?)
}

/// `field`'s values at the entities `at`, in that order.
pub(crate) fn gather(field: &Field, at: &[usize]) -> Field {
    let c = field.components;
    let values = match &field.values {
        FieldValues::F64(v) => FieldValues::F64(
            at.iter()
                .flat_map(|&i| v[i * c..(i + 1) * c].iter().copied())
                .collect(),
        ),
        FieldValues::I64(v) => FieldValues::I64(
            at.iter()
                .flat_map(|&i| v[i * c..(i + 1) * c].iter().copied())
                .collect(),
        ),
    };
    Field {
        name: field.name.clone(),
        components: c,
        values,
    }
}

/// Every set (empty ones too), its members renumbered by `local` (those it maps to
/// nothing left out), in ascending order.
pub(crate) fn restrict(
    sets: &BTreeMap<String, Vec<usize>>,
    local: impl Fn(usize) -> Option<usize>,
) -> BTreeMap<String, Vec<usize>> {
    sets.iter()
        .map(|(name, members)| {
            let mut m: Vec<usize> = members.iter().filter_map(|&g| local(g)).collect();
            m.sort_unstable();
            m.dedup();
            (name.clone(), m)
        })
        .collect()
}
