//! A polyMesh's volume cells from its faces: in parallel, and letting the faces go
//! as the cells that need them are built.
//!
//! Each cell's type follows from its faces' sizes before any cell is built
//! ([`shell_type`]: 4 triangles a tetrahedron, 6 quads a hexahedron, ...), so the
//! blocks are laid out first and every chunk of cells has a known range in each
//! block, which its thread fills. A cell whose faces do not fit the shape their sizes
//! suggest comes back from [`cell_from_shell`] as a polyhedron: its place in the
//! fixed block stays a hole (id 0), closed up at the end.
//!
//! Cells are built in batches from the highest label down. OpenFOAM orders the
//! internal faces by owner (upper-triangular order), so once the cells from `lo` up
//! are built, the internal faces whose owner and neighbour are both `lo` or more are
//! done, and they are the face list's tail, which is cut off; so is the tail of the
//! cells' face lists. The boundary faces (the list's end, owned anywhere) are set
//! aside first, for the patches. The faces and the cells built from them so hold
//! the memory in turn rather than together: on a million hexahedra, 110 MB of
//! faces, owners, neighbours and cell face lists against 72 MB of cells. A file in
//! another order reads the same, its faces held until its cells are built.

use std::ops::Range;
use std::path::PathBuf;

use meshmorph_core::faces::{cell_from_shell, shell_type, ShellCell};
use meshmorph_core::{CellBlock, CellBlockBuilder, CellType, FormatError, MeshError};
use rayon::prelude::*;

/// The fixed types, in the order of a cell's kind; kind [`POLYHEDRON`] is the rest.
const FIXED: [CellType; 4] = [
    CellType::Tetra,
    CellType::Pyramid,
    CellType::Wedge,
    CellType::Hexahedron,
];
const POLYHEDRON: u8 = FIXED.len() as u8;

/// A neighbour's face in a cell's face list: reversed in the cell's shell.
const REVERSED: u32 = 1 << 31;

/// The polyMesh's connectivity, handed over to be consumed.
pub(crate) struct Topology {
    pub face_offsets: Vec<usize>,
    pub face_nodes: Vec<u32>,
    pub owner: Vec<u32>,
    pub neighbour: Vec<u32>,
}

/// How the cells are cut into work: cells per chunk (a thread's unit), chunks per
/// batch (the faces are cut back between batches).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Layout {
    pub cells_per_chunk: usize,
    pub chunks_per_batch: usize,
}

impl Default for Layout {
    fn default() -> Layout {
        Layout {
            cells_per_chunk: 4096,
            chunks_per_batch: 16,
        }
    }
}

/// Faces `first..` of the polyMesh: what the patches (or the faceZones) need once
/// the cells are built.
pub(crate) struct KeptFaces {
    first: usize,
    offsets: Vec<usize>,
    nodes: Vec<u32>,
}

impl KeptFaces {
    /// Faces `first..` of `faces`, copied.
    fn tail(face_offsets: &[usize], face_nodes: &[u32], first: usize) -> KeptFaces {
        let base = face_offsets[first];
        KeptFaces {
            first,
            offsets: face_offsets[first..].iter().map(|&o| o - base).collect(),
            nodes: face_nodes[base..].to_vec(),
        }
    }

    /// Face `f`'s point labels (`f` from `first` on).
    pub fn face(&self, f: usize) -> &[u32] {
        let f = f - self.first;
        &self.nodes[self.offsets[f]..self.offsets[f + 1]]
    }
}

/// The internal faces still held: `0..offsets.len() - 1`.
struct HeldFaces {
    offsets: Vec<usize>,
    nodes: Vec<u32>,
}

impl HeldFaces {
    fn face(&self, f: usize) -> &[u32] {
        &self.nodes[self.offsets[f]..self.offsets[f + 1]]
    }

    fn truncate(&mut self, faces: usize) {
        self.nodes.truncate(self.offsets[faces]);
        self.offsets.truncate(faces + 1);
        self.nodes.shrink_to_fit();
        self.offsets.shrink_to_fit();
    }
}

/// Where a cell that closes no shape is reported: the owner file, at its list.
pub(crate) struct OwnerAt<'a>(pub &'a (PathBuf, u64));

impl OwnerAt<'_> {
    fn error(&self, cell: usize, message: String) -> FormatError {
        let (file, line) = self.0;
        FormatError::at_line(*line, Some(format!("cell {cell}")), message).in_file(file)
    }
}

fn invalid(e: MeshError) -> FormatError {
    FormatError::InvalidMesh {
        file: None,
        source: e,
    }
}

/// The volume cells, one block per type in the order of their lowest label, each
/// cell's id its label plus one; and the faces kept for what follows (every face
/// when `keep_all`, else the boundary's). `ncells` bounds every owner and neighbour
/// label, and the faces number less than 2^31 (both checked by the caller).
pub(crate) fn volume_cells(
    topology: Topology,
    ncells: usize,
    keep_all: bool,
    layout: Layout,
    owner_at: OwnerAt<'_>,
) -> Result<(Vec<CellBlock>, KeptFaces), FormatError> {
    let Topology {
        face_offsets,
        face_nodes,
        mut owner,
        mut neighbour,
    } = topology;
    let ninternal = neighbour.len();
    let (mut starts, mut cell_faces) = cell_face_lists(&owner, &neighbour, ncells);
    let per_chunk = layout.cells_per_chunk.max(1);
    let nchunks = ncells.div_ceil(per_chunk);
    let size = |f: u32| {
        let f = (f & !REVERSED) as usize;
        face_offsets[f + 1] - face_offsets[f]
    };
    let kind_of = |c: usize| {
        let faces = &cell_faces[starts[c] as usize..starts[c + 1] as usize];
        shell_type(faces.iter().map(|&f| size(f)))
            .and_then(|t| FIXED.iter().position(|&x| x == t))
            .map_or(POLYHEDRON, |k| k as u8)
    };
    let kinds: Vec<u8> = (0..ncells).into_par_iter().map(kind_of).collect();
    // Where each chunk's cells of each fixed kind start in their block.
    let mut ranks = vec![[0usize; 4]; nchunks + 1];
    for (ch, cells) in kinds.chunks(per_chunk).enumerate() {
        let mut next = ranks[ch];
        for &k in cells {
            if k != POLYHEDRON {
                next[k as usize] += 1;
            }
        }
        ranks[ch + 1] = next;
    }
    let totals = ranks[nchunks];
    let mut conn: [Vec<usize>; 4] =
        std::array::from_fn(|k| vec![0; totals[k] * FIXED[k].node_count().unwrap_or(0)]);
    let mut ids: [Vec<u64>; 4] = std::array::from_fn(|k| vec![0; totals[k]]);

    let (kept, mut held) = if keep_all {
        let kept = KeptFaces {
            first: 0,
            offsets: face_offsets,
            nodes: face_nodes,
        };
        let held = HeldFaces {
            offsets: vec![0],
            nodes: Vec::new(),
        };
        (kept, held)
    } else {
        let kept = KeptFaces::tail(&face_offsets, &face_nodes, ninternal);
        let mut held = HeldFaces {
            offsets: face_offsets,
            nodes: face_nodes,
        };
        held.truncate(ninternal);
        owner.truncate(ninternal);
        owner.shrink_to_fit();
        (kept, held)
    };
    // Internal faces `0..held_to` are held.
    let mut held_to = if keep_all { 0 } else { ninternal };

    let mut polyhedra: Vec<(usize, CellBlockBuilder)> = Vec::new();
    let mut holes = false;
    let per_batch = layout.chunks_per_batch.max(1);
    for batch in (0..nchunks.div_ceil(per_batch)).rev() {
        let chunks = batch * per_batch..((batch + 1) * per_batch).min(nchunks);
        let jobs = carve(
            &mut conn,
            &mut ids,
            &ranks,
            chunks.clone(),
            per_chunk,
            ncells,
        );
        let shared = Shared {
            starts: &starts,
            cell_faces: &cell_faces,
            kinds: &kinds,
            held: &held,
            kept: &kept,
            owner_at: &owner_at,
        };
        let done: Vec<Result<Built, FormatError>> =
            jobs.into_par_iter().map(|job| shared.build(job)).collect();
        for built in done {
            let built = built?;
            holes |= built.holes;
            if let Some(p) = built.polyhedra {
                polyhedra.push((built.chunk, p));
            }
        }
        if keep_all {
            continue;
        }
        // Every cell from `lo` up is built: let go of what only they needed.
        let lo = chunks.start * per_chunk;
        cell_faces.truncate(starts[lo] as usize);
        cell_faces.shrink_to_fit();
        starts.truncate(lo + 1);
        starts.shrink_to_fit();
        while held_to > 0 && owner[held_to - 1].min(neighbour[held_to - 1]) as usize >= lo {
            held_to -= 1;
        }
        if held_to < owner.len() {
            held.truncate(held_to);
            owner.truncate(held_to);
            neighbour.truncate(held_to);
            owner.shrink_to_fit();
            neighbour.shrink_to_fit();
        }
    }

    let mut blocks = Vec::new();
    for (k, (mut conn, mut ids)) in conn.into_iter().zip(ids).enumerate() {
        if holes {
            close_holes(&mut conn, &mut ids, FIXED[k].node_count().unwrap_or(1));
        }
        if !ids.is_empty() {
            blocks.push(
                CellBlock::new(FIXED[k], conn)
                    .and_then(|b| b.with_ids(ids))
                    .map_err(invalid)?,
            );
        }
    }
    if let Some(block) = join_polyhedra(polyhedra)? {
        blocks.push(block);
    }
    blocks.sort_by_key(|b| b.ids().and_then(|ids| ids.first().copied()));
    Ok((blocks, kept))
}

/// Each cell's faces (`cell_faces[starts[c]..starts[c + 1]]`), by counting sort: its
/// owned faces, then its neighbour's faces (tagged [`REVERSED`]), each in face order.
fn cell_face_lists(owner: &[u32], neighbour: &[u32], ncells: usize) -> (Vec<u32>, Vec<u32>) {
    let mut starts = vec![0u32; ncells + 1];
    for &c in owner.iter().chain(neighbour) {
        starts[c as usize] += 1;
    }
    let mut run = 0;
    for s in &mut starts[..ncells] {
        run += *s;
        *s = run;
    }
    starts[ncells] = run;
    // Each cell's end, counted back to its start as its faces are placed, last first.
    let mut cell_faces = vec![0u32; run as usize];
    let mut place = |c: u32, tagged: u32| {
        let s = &mut starts[c as usize];
        *s -= 1;
        cell_faces[*s as usize] = tagged;
    };
    for (f, &c) in neighbour.iter().enumerate().rev() {
        place(c, f as u32 | REVERSED);
    }
    for (f, &c) in owner.iter().enumerate().rev() {
        place(c, f as u32);
    }
    (starts, cell_faces)
}

/// One chunk's work: its cells and its places in the fixed blocks.
struct Job<'a> {
    chunk: usize,
    cells: Range<usize>,
    conn: [&'a mut [usize]; 4],
    ids: [&'a mut [u64]; 4],
}

/// The places of `chunks`' cells in the blocks, cut into one job per chunk.
fn carve<'a>(
    conn: &'a mut [Vec<usize>; 4],
    ids: &'a mut [Vec<u64>; 4],
    ranks: &[[usize; 4]],
    chunks: Range<usize>,
    per_chunk: usize,
    ncells: usize,
) -> Vec<Job<'a>> {
    let width = |k: usize| FIXED[k].node_count().unwrap_or(0);
    let (lo, hi) = (ranks[chunks.start], ranks[chunks.end]);
    let mut conn_left: [&mut [usize]; 4] = {
        let mut i = 0;
        conn.each_mut().map(|v| {
            let k = i;
            i += 1;
            &mut v[lo[k] * width(k)..hi[k] * width(k)]
        })
    };
    let mut ids_left: [&mut [u64]; 4] = {
        let mut i = 0;
        ids.each_mut().map(|v| {
            let k = i;
            i += 1;
            &mut v[lo[k]..hi[k]]
        })
    };
    let mut jobs = Vec::with_capacity(chunks.len());
    for ch in chunks {
        let count = |k: usize| ranks[ch + 1][k] - ranks[ch][k];
        let conn = std::array::from_fn(|k| {
            let (mine, rest) = std::mem::take(&mut conn_left[k]).split_at_mut(count(k) * width(k));
            conn_left[k] = rest;
            mine
        });
        let ids = std::array::from_fn(|k| {
            let (mine, rest) = std::mem::take(&mut ids_left[k]).split_at_mut(count(k));
            ids_left[k] = rest;
            mine
        });
        jobs.push(Job {
            chunk: ch,
            cells: ch * per_chunk..((ch + 1) * per_chunk).min(ncells),
            conn,
            ids,
        });
    }
    jobs
}

/// What every job reads.
struct Shared<'a> {
    starts: &'a [u32],
    cell_faces: &'a [u32],
    kinds: &'a [u8],
    held: &'a HeldFaces,
    kept: &'a KeptFaces,
    owner_at: &'a OwnerAt<'a>,
}

/// A chunk's polyhedra (with their ids), and whether it left holes.
struct Built {
    chunk: usize,
    polyhedra: Option<CellBlockBuilder>,
    holes: bool,
}

impl Shared<'_> {
    fn face(&self, f: usize) -> &[u32] {
        if f >= self.kept.first {
            self.kept.face(f)
        } else {
            self.held.face(f)
        }
    }

    fn build(&self, job: Job<'_>) -> Result<Built, FormatError> {
        // One shell buffer for the chunk: its faces keep their capacity.
        let mut shell: Vec<Vec<usize>> = Vec::new();
        let mut at = [0usize; 4];
        let mut built = Built {
            chunk: job.chunk,
            polyhedra: None,
            holes: false,
        };
        for c in job.cells.clone() {
            let faces = &self.cell_faces[self.starts[c] as usize..self.starts[c + 1] as usize];
            shell.resize_with(faces.len(), Vec::new);
            for (slot, &tagged) in shell.iter_mut().zip(faces) {
                let face = self
                    .face((tagged & !REVERSED) as usize)
                    .iter()
                    .map(|&p| p as usize);
                slot.clear();
                match tagged & REVERSED {
                    0 => slot.extend(face),
                    _ => slot.extend(face.rev()),
                }
            }
            let count = shell.len();
            let cell = cell_from_shell(&shell, 3).ok_or_else(|| {
                self.owner_at
                    .error(c, format!("its {count} face(s) do not close a cell"))
            })?;
            let kind = self.kinds[c] as usize;
            let id = c as u64 + 1;
            match cell {
                ShellCell::Fixed(t, nodes) if kind < FIXED.len() && FIXED[kind] == t => {
                    let n = nodes.len();
                    let r = at[kind];
                    job.conn[kind][r * n..(r + 1) * n].copy_from_slice(&nodes);
                    job.ids[kind][r] = id;
                    at[kind] += 1;
                }
                ShellCell::Polyhedron(faces) => {
                    if kind < FIXED.len() {
                        // Its place in the fixed block stays a hole (id 0).
                        at[kind] += 1;
                        built.holes = true;
                    }
                    let p = built
                        .polyhedra
                        .get_or_insert_with(|| CellBlockBuilder::new(CellType::Polyhedron));
                    p.push_faces(faces);
                    p.push_id(id);
                }
                other => {
                    return Err(self.owner_at.error(
                        c,
                        format!(
                            "its faces made a {} where their sizes said {}",
                            other.cell_type().name(),
                            FIXED.get(kind).map_or("polyhedron", |t| t.name())
                        ),
                    ))
                }
            }
        }
        debug_assert!((0..4).all(|k| at[k] == job.ids[k].len()));
        Ok(built)
    }
}

/// The fixed block without its holes (the cells with id 0, built as polyhedra).
fn close_holes(conn: &mut Vec<usize>, ids: &mut Vec<u64>, width: usize) {
    let mut kept = 0;
    for r in 0..ids.len() {
        if ids[r] != 0 {
            ids[kept] = ids[r];
            conn.copy_within(r * width..(r + 1) * width, kept * width);
            kept += 1;
        }
    }
    ids.truncate(kept);
    conn.truncate(kept * width);
}

/// The chunks' polyhedra as one block, in label order.
fn join_polyhedra(
    mut parts: Vec<(usize, CellBlockBuilder)>,
) -> Result<Option<CellBlock>, FormatError> {
    parts.sort_by_key(|(chunk, _)| *chunk);
    let mut parts = parts.into_iter().map(|(_, b)| b);
    let Some(first) = parts.next() else {
        return Ok(None);
    };
    let mut all = first;
    for part in parts {
        let block = part.into_block(true).map_err(invalid)?;
        for (i, &id) in block.ids().unwrap_or(&[]).iter().enumerate() {
            all.push_cell_of(&block, i, |p| p);
            all.push_id(id);
        }
    }
    all.into_block(true).map(Some).map_err(invalid)
}

#[cfg(test)]
#[path = "volume_tests.rs"]
mod tests;
