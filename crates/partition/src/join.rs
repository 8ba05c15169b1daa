//! Pieces joined into one mesh, each shared point once.
//!
//! How points are matched, by what every piece carries:
//! - [`names::GLOBAL_POINT_IDS`] (pieces that [`crate::split`] or VTK's
//!   `vtkGenerateGlobalIds` numbered): the joined mesh is ordered by them, and
//!   when they number the whole mesh without a gap they are its positions, so
//!   they are dropped, as are [`names::GLOBAL_CELL_IDS`], which then order the cells;
//! - node ids (`node_id`): shared points kept once, in the order first met;
//! - neither: the pieces appended as they are, as VTK's readers append them
//!   (points on a boundary between pieces then appear once per piece).
//!
//! Cells are gathered into a block per run of one type (as VTK files hold them).
//! Cells that VTK's ghost flags ([`names::VTK_GHOST_TYPE`], bit 0) mark as
//! another piece's are left out, and the flags with them. A point or cell array
//! missing from some piece is left out, and the notes say so.

use std::collections::BTreeMap;

use meshmorph_core::{names, Field, FieldValues, Mesh, MeshParts};
use rustc_hash::FxHashMap;

use crate::runs::Runs;
use crate::split::{block_starts, locate};
use crate::PartitionError;

/// A joined mesh and what the join did that a user should hear of.
#[derive(Debug)]
pub struct Joined {
    pub mesh: Mesh,
    pub notes: Vec<String>,
}

/// An `I64` field of one component whose values are all non-negative.
fn key_field<'a>(fields: &'a [Field], name: &str) -> Option<&'a [i64]> {
    fields
        .iter()
        .find(|f| f.name == name && f.components == 1)
        .and_then(|f| match &f.values {
            FieldValues::I64(v) if v.iter().all(|&x| x >= 0) => Some(v.as_slice()),
            _ => None,
        })
}

/// Each piece's position of each of its points in the joined mesh, and the joined
/// point count; whether the global ids were dense.
fn number_points(pieces: &[Mesh], notes: &mut Vec<String>) -> (Vec<Vec<usize>>, usize, bool) {
    let global: Option<Vec<&[i64]>> = pieces
        .iter()
        .map(|m| key_field(m.point_data(), names::GLOBAL_POINT_IDS))
        .collect();
    if let Some(keys) = global {
        let mut all: Vec<i64> = keys.iter().flat_map(|k| k.iter().copied()).collect();
        all.sort_unstable();
        all.dedup();
        let dense = all.last().is_none_or(|&m| m as usize + 1 == all.len());
        let maps = keys
            .iter()
            .map(|k| {
                k.iter()
                    .map(|&g| match dense {
                        true => g as usize,
                        false => all.binary_search(&g).unwrap_or(0),
                    })
                    .collect()
            })
            .collect();
        return (maps, all.len(), dense);
    }
    let node: Option<Vec<&[u64]>> = pieces.iter().map(|m| m.point_ids()).collect();
    if let Some(ids) = node {
        let mut at: FxHashMap<u64, usize> = FxHashMap::default();
        let maps = ids
            .iter()
            .map(|k| {
                k.iter()
                    .map(|&id| {
                        let n = at.len();
                        *at.entry(id).or_insert(n)
                    })
                    .collect()
            })
            .collect();
        return (maps, at.len(), false);
    }
    if pieces.len() > 1 {
        notes.push(format!(
            "the {} pieces carry neither {} nor node ids: their shared points are kept once per piece",
            pieces.len(),
            names::GLOBAL_POINT_IDS
        ));
    }
    let mut next = 0;
    let maps = pieces
        .iter()
        .map(|m| {
            let n = m.points().len();
            next += n;
            (next - n..next).collect()
        })
        .collect();
    (maps, next, false)
}

/// Whether each cell of `mesh` is another piece's (VTK's ghost flag, bit 0).
fn ghosts(mesh: &Mesh) -> Vec<bool> {
    let n = mesh.cell_count();
    match mesh
        .cell_data()
        .iter()
        .find(|f| f.name == names::VTK_GHOST_TYPE && f.components == 1)
    {
        Some(f) => (0..n)
            .map(|i| (f.values.get_f64(i) as i64) & 1 == 1)
            .collect(),
        None => vec![false; n],
    }
}

/// A field's name, components and kind: what must agree for pieces' fields to be
/// one field.
fn signature(f: &Field) -> (&str, usize, bool) {
    (
        f.name.as_str(),
        f.components,
        matches!(f.values, FieldValues::F64(_)),
    )
}

/// The fields every piece has, each as its piece-by-piece copies, and the names of
/// those some piece lacks.
fn common<'a>(lists: &[&'a [Field]], skip: &[&str]) -> (Vec<Vec<&'a Field>>, Vec<String>) {
    let mut all: Vec<(&str, usize, bool)> = Vec::new();
    for list in lists {
        for f in list.iter() {
            if !skip.contains(&f.name.as_str()) && !all.contains(&signature(f)) {
                all.push(signature(f));
            }
        }
    }
    let mut kept = Vec::new();
    let mut lost = Vec::new();
    for sig in all {
        let copies: Option<Vec<&Field>> = lists
            .iter()
            .map(|l| l.iter().find(|f| signature(f) == sig))
            .collect();
        match copies {
            Some(c) => kept.push(c),
            None => lost.push(sig.0.to_string()),
        }
    }
    (kept, lost)
}

/// A field of `len` entities filled from its pieces' copies `copies`, entity `j` of
/// piece `p` going to `maps[p][j]` (`None`: left out); the first piece to fill an
/// entity gives its values.
fn place(copies: &[&Field], maps: &[Vec<Option<usize>>], len: usize) -> Field {
    let first = copies[0];
    let c = first.components;
    let real = matches!(first.values, FieldValues::F64(_));
    let mut filled = vec![false; len];
    let mut f64s = if real { vec![0.0; len * c] } else { Vec::new() };
    let mut i64s = if real { Vec::new() } else { vec![0; len * c] };
    for (f, map) in copies.iter().zip(maps) {
        for (j, to) in map.iter().enumerate() {
            let Some(to) = *to else { continue };
            if std::mem::replace(&mut filled[to], true) {
                continue;
            }
            match &f.values {
                FieldValues::F64(v) => {
                    f64s[to * c..(to + 1) * c].copy_from_slice(&v[j * c..(j + 1) * c])
                }
                FieldValues::I64(v) => {
                    i64s[to * c..(to + 1) * c].copy_from_slice(&v[j * c..(j + 1) * c])
                }
            }
        }
    }
    Field {
        name: first.name.clone(),
        components: c,
        values: if real {
            FieldValues::F64(f64s)
        } else {
            FieldValues::I64(i64s)
        },
    }
}

/// Join `pieces` into one mesh (see the module doc).
pub fn join(pieces: Vec<Mesh>) -> Result<Joined, PartitionError> {
    join_with(pieces, false)
}

/// [`join`] of some of a mesh's pieces, keeping their global ids (which a join of
/// every piece drops when they number the whole mesh), so that the part knows
/// where its points and cells are in the whole.
pub fn join_part(pieces: Vec<Mesh>) -> Result<Joined, PartitionError> {
    join_with(pieces, true)
}

fn join_with(pieces: Vec<Mesh>, keep_global_ids: bool) -> Result<Joined, PartitionError> {
    let mut notes = Vec::new();
    if pieces.is_empty() {
        return Err(PartitionError::NoPieces);
    }
    let (point_maps, npoints, dense_points) = number_points(&pieces, &mut notes);
    // Cells: their order (by global id when every piece has them), ghosts left out.
    let ghost: Vec<Vec<bool>> = pieces.iter().map(ghosts).collect();
    let dropped: usize = ghost.iter().flatten().filter(|&&g| g).count();
    if dropped > 0 {
        notes.push(format!(
            "{dropped} ghost cells (another piece's, by {}) left out",
            names::VTK_GHOST_TYPE
        ));
    }
    let cell_keys: Option<Vec<&[i64]>> = pieces
        .iter()
        .map(|m| key_field(m.cell_data(), names::GLOBAL_CELL_IDS))
        .collect();
    let mut order: Vec<(i64, usize, usize)> = Vec::new();
    for (p, m) in pieces.iter().enumerate() {
        for c in 0..m.cell_count() {
            if !ghost[p][c] {
                let key = cell_keys.as_ref().map_or(0, |k| k[p][c]);
                order.push((key, p, c));
            }
        }
    }
    if cell_keys.is_some() {
        order.sort_by_key(|&(k, p, c)| (k, p, c));
        let before = order.len();
        order.dedup_by_key(|e| e.0);
        if order.len() < before {
            notes.push(format!(
                "{} cells held by two pieces kept once",
                before - order.len()
            ));
        }
    }
    let dense_cells = cell_keys.is_some()
        && order
            .iter()
            .enumerate()
            .all(|(i, &(k, _, _))| k as usize == i);
    // The joined cells, and each piece cell's joined position.
    let starts: Vec<Vec<usize>> = pieces.iter().map(block_starts).collect();
    let mut cell_maps: Vec<Vec<Option<usize>>> =
        pieces.iter().map(|m| vec![None; m.cell_count()]).collect();
    let mut runs = Runs::new();
    for (joined, &(_, p, c)) in order.iter().enumerate() {
        let (b, i) = locate(&starts[p], c);
        let map = &point_maps[p];
        runs.push(&pieces[p].cells()[b], i, |q| map[q])?;
        cell_maps[p][c] = Some(joined);
    }
    let ncells = runs.len();
    let cells = runs.into_blocks()?;
    let point_maps: Vec<Vec<Option<usize>>> = point_maps
        .into_iter()
        .map(|m| m.into_iter().map(Some).collect())
        .collect();
    let mut points = vec![[0.0; 3]; npoints];
    for (m, map) in pieces.iter().zip(&point_maps) {
        for (j, to) in map.iter().enumerate() {
            if let Some(to) = to {
                points[*to] = m.points()[j];
            }
        }
    }
    let point_ids = pieces.iter().all(|m| m.point_ids().is_some()).then(|| {
        let mut ids = vec![0u64; npoints];
        for (m, map) in pieces.iter().zip(&point_maps) {
            for (j, to) in map.iter().enumerate() {
                if let (Some(to), Some(src)) = (to, m.point_ids()) {
                    ids[*to] = src[j];
                }
            }
        }
        ids
    });
    let mut skip_points = vec![names::VTK_GHOST_TYPE];
    if dense_points && !keep_global_ids {
        skip_points.push(names::GLOBAL_POINT_IDS);
    }
    let mut skip_cells = vec![names::VTK_GHOST_TYPE];
    if dense_cells && !keep_global_ids {
        skip_cells.push(names::GLOBAL_CELL_IDS);
    }
    let lists: Vec<&[Field]> = pieces.iter().map(|m| m.point_data()).collect();
    let (kept, lost) = common(&lists, &skip_points);
    let point_data = kept
        .iter()
        .map(|copies| place(copies, &point_maps, npoints))
        .collect();
    for name in lost {
        notes.push(format!(
            "point array {name:?} is not in every piece: left out"
        ));
    }
    let lists: Vec<&[Field]> = pieces.iter().map(|m| m.cell_data()).collect();
    let (kept, lost) = common(&lists, &skip_cells);
    let cell_data = kept
        .iter()
        .map(|copies| place(copies, &cell_maps, ncells))
        .collect();
    for name in lost {
        notes.push(format!(
            "cell array {name:?} is not in every piece: left out"
        ));
    }
    let union = |sets_of: &dyn Fn(&Mesh) -> &BTreeMap<String, Vec<usize>>,
                 maps: &[Vec<Option<usize>>]| {
        let mut out: BTreeMap<String, Vec<usize>> = BTreeMap::new();
        for (m, map) in pieces.iter().zip(maps) {
            for (name, members) in sets_of(m) {
                out.entry(name.clone())
                    .or_default()
                    .extend(members.iter().filter_map(|&j| map[j]));
            }
        }
        for members in out.values_mut() {
            members.sort_unstable();
            members.dedup();
        }
        out
    };
    let point_sets = union(&|m: &Mesh| m.point_sets(), &point_maps);
    let cell_sets = union(&|m: &Mesh| m.cell_sets(), &cell_maps);
    let mesh = Mesh::try_new(MeshParts {
        points,
        point_ids,
        cells,
        point_data,
        cell_data,
        point_sets,
        cell_sets,
        structure: None,
    })?;
    Ok(Joined { mesh, notes })
}
