//! A deck straight to a `core::Mesh`, without the card model in between.
//!
//! The mesh is what most reads want (convert, quality, morph), and a million-element
//! deck's card model is several times the size of its mesh. This sink keeps only
//! the mesh's own arrays while the lexer streams the file: points and node ids,
//! connectivity as node ids in VTK order (turned into point indices in place at the
//! end, so that elements may come before their GRIDs), element ids, PIDs and SPC
//! sets; unmodelled cards are only counted.
//!
//! It gives the same mesh as `bulk_data_to_mesh(read_bulk_data(..))` (a test checks
//! this on every corpus deck). Errors are not located here: on any error the deck is
//! read again through the card model, whose errors name the line, card and field.
//! Bad input is rare, so the fast path stores no line numbers.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use meshmorph_core::{names, CellBlock, CellType, Field, Mesh, MeshParts};

use crate::convert::{cell_type_of, spc_set_names, vtk_order};
use crate::coord::resolve_frames;
use crate::error::{ErrorKind, NastranError};
use crate::model::{Coord, CoordDefinition, ElementKind};
use std::io::BufReader;

use crate::reader::{
    element_starts, find_begin_bulk, parse_cord1, parse_cord2, parse_element_nodes, parse_grid,
    parse_spc1, read_deck_bytes, read_deck_file, read_deck_range, read_line, Card, CardSink,
    READ_BUFFER,
};

/// A mesh and the counts of the cards it did not use.
#[derive(Debug, Clone)]
pub struct MeshRead {
    pub mesh: Mesh,
    /// Cards kept by the card model but not part of a mesh, by name.
    pub unsupported: BTreeMap<String, usize>,
    /// Cards the card model holds as types but a mesh does not (PSHELL, PSOLID,
    /// MAT1, SPCD), by name.
    pub modelled_apart: BTreeMap<String, usize>,
    /// Every file read: the deck first, then its INCLUDEs (empty for a deck read
    /// from memory without a path).
    pub files: Vec<std::path::PathBuf>,
    /// What the reader let pass but a user should hear of (no ENDDATA).
    pub warnings: Vec<String>,
}

impl MeshRead {
    /// The mesh of a card model, with the model's counts and notes.
    fn of_model(model: crate::BulkData) -> Result<MeshRead, NastranError> {
        let mut read = Self::of_model_ref(&model)?;
        read.files = model.files.0;
        read.warnings = model.warnings.0;
        Ok(read)
    }

    /// [`MeshRead::of_model`], the model kept (its file list and warnings copied).
    pub(crate) fn of_model_ref(model: &crate::BulkData) -> Result<MeshRead, NastranError> {
        let mesh = crate::bulk_data_to_mesh(model)?;
        let modelled_apart = [
            ("MAT1", model.mat1s.len()),
            ("PSHELL", model.pshells.len()),
            ("PSOLID", model.psolids.len()),
            ("SPCD", model.spcds.len()),
        ]
        .into_iter()
        .filter(|&(_, n)| n > 0)
        .map(|(k, n)| (k.to_string(), n))
        .collect();
        Ok(MeshRead {
            mesh,
            unsupported: model.unsupported_counts(),
            modelled_apart,
            files: model.files.0.clone(),
            warnings: model.warnings.0.clone(),
        })
    }

    /// What the deck holds that the mesh does not, as `NAME count`, by name.
    pub fn left_out(&self) -> Vec<String> {
        let mut all = self.unsupported.clone();
        all.extend(self.modelled_apart.iter().map(|(k, &n)| (k.clone(), n)));
        all.iter().map(|(k, n)| format!("{k} {n}")).collect()
    }
}

/// Read a deck file as a mesh. Large files are read in parallel: the bulk data is
/// cut into byte ranges that each begin at a card, each range is lexed on its own
/// thread, and the pieces are joined in file order.
pub fn read_mesh_file(path: &Path) -> Result<MeshRead, NastranError> {
    read_mesh_file_fast(path).or_else(|_| MeshRead::of_model(crate::read_bulk_data_file(path)?))
}

/// One range of a deck read: its sink and whether it met ENDDATA.
type PieceResult = Result<(MeshSink, bool, Vec<std::path::PathBuf>), NastranError>;

/// Files smaller than this are read on one thread.
const PARALLEL_MIN_BYTES: u64 = 8 << 20;

fn read_mesh_file_fast(path: &Path) -> Result<MeshRead, NastranError> {
    let io = |e: std::io::Error| {
        unlocated(ErrorKind::Include {
            path: path.display().to_string(),
            message: e.to_string(),
        })
    };
    let size = std::fs::metadata(path).map_err(io)?.len();
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .min(8) as u64;
    if size < PARALLEL_MIN_BYTES || threads < 2 {
        let mut sink = MeshSink::default();
        let info = read_deck_file(path, &mut sink)?;
        let mut read = sink.finish()?;
        read.files = info.files;
        read.warnings = info.warnings;
        return Ok(read);
    }
    let open = || meshmorph_core::files::open_input(path).map_err(io);
    let bulk_start =
        find_begin_bulk(BufReader::new(open()?)).map_err(|(line, e)| NastranError {
            file: Some(path.to_path_buf()),
            line,
            ..io(e)
        })?;
    let has_header = bulk_start.is_some();
    let bulk_start = bulk_start.unwrap_or(0);
    // Four ranges a thread, taken in turn: GRID and element lines cost differently
    // per byte, so equal halves would leave one thread idle.
    let pieces_wanted = threads * 4;
    let mut starts = vec![0u64];
    for k in 1..pieces_wanted {
        let nominal = bulk_start + (size - bulk_start) * k / pieces_wanted;
        if let Some(at) = card_start_after(open()?, nominal).map_err(io)? {
            if at > *starts.last().unwrap_or(&0) {
                starts.push(at);
            }
        }
    }
    starts.push(size);
    let ranges: Vec<(u64, u64)> = starts.windows(2).map(|w| (w[0], w[1])).collect();
    let pieces: Vec<PieceResult> = in_parallel(ranges, threads as usize, |k, (start, end)| {
        let mut sink = MeshSink::default();
        read_deck_range(path, &mut sink, start, end - start, k == 0 && has_header)
            .map(|info| (sink, info.ended, info.files))
    })?;
    let mut whole = MeshSink::default();
    let mut ended = false;
    let mut files = vec![path.to_path_buf()];
    for piece in pieces {
        let (sink, piece_ended, piece_files) = piece?;
        whole.append(sink);
        files.extend(piece_files.into_iter().skip(1));
        // Everything after ENDDATA is ignored, as the serial reader does.
        if piece_ended {
            ended = true;
            break;
        }
    }
    let mut warnings = Vec::new();
    if has_header && !ended {
        if !ends_with_newline(path).map_err(io)? {
            return Err(unlocated(ErrorKind::NoEnddata));
        }
        warnings.push(crate::reader::NO_ENDDATA.to_string());
    }
    let mut read = whole.finish()?;
    read.files = files;
    read.warnings = warnings;
    Ok(read)
}

/// Whether the file's last byte is a newline.
fn ends_with_newline(path: &Path) -> std::io::Result<bool> {
    use std::io::{Read, Seek, SeekFrom};
    let mut file = meshmorph_core::files::open_input(path)?;
    if file.seek(SeekFrom::End(0))? == 0 {
        return Ok(true);
    }
    file.seek(SeekFrom::End(-1))?;
    let mut last = [0u8];
    file.read_exact(&mut last)?;
    Ok(last[0] == b'\n')
}

/// The offset of the first line after `pos` that starts a card (its first byte is a
/// letter: continuations start with `+`, `*`, a blank, a tab or a comma, comments
/// with `$`), or `None` when no card starts after `pos`.
fn card_start_after(mut file: std::fs::File, pos: u64) -> std::io::Result<Option<u64>> {
    use std::io::{Seek, SeekFrom};
    file.seek(SeekFrom::Start(pos))?;
    let mut r = BufReader::with_capacity(READ_BUFFER, file);
    let mut line = Vec::with_capacity(256);
    let mut at = pos;
    // The line `pos` falls in belongs to the piece before.
    at += read_line(&mut r, &mut line)? as u64;
    loop {
        line.clear();
        let n = read_line(&mut r, &mut line)?;
        if n == 0 {
            return Ok(None);
        }
        if line[0].is_ascii_alphabetic() {
            return Ok(Some(at));
        }
        at += n as u64;
    }
}

/// Read a deck held in memory as a mesh (`path` for errors and INCLUDEs).
pub fn read_mesh(data: &[u8], path: Option<&Path>) -> Result<MeshRead, NastranError> {
    let mut sink = MeshSink::default();
    let fast = read_deck_bytes(data, path, &mut sink).and_then(|info| {
        let mut read = sink.finish()?;
        read.files = info.files;
        read.warnings = info.warnings;
        Ok(read)
    });
    fast.or_else(|_| MeshRead::of_model(crate::read_bulk_data(data, path)?))
}

/// Ids to indices: a table while ids are dense, a hash map once they are not.
enum IdMap {
    Dense(Vec<u32>),
    Sparse(HashMap<u64, u32>),
}

impl Default for IdMap {
    fn default() -> Self {
        IdMap::Dense(Vec::new())
    }
}

impl IdMap {
    fn get(&self, id: u64) -> Option<usize> {
        match self {
            IdMap::Dense(t) => t
                .get(id as usize)
                .filter(|&&i| i != u32::MAX)
                .map(|&i| i as usize),
            IdMap::Sparse(m) => m.get(&id).map(|&i| i as usize),
        }
    }

    /// Insert; `false` if the id was there already.
    fn insert(&mut self, id: u64, index: usize, count: usize) -> bool {
        if let IdMap::Dense(t) = self {
            if id as usize >= t.len() {
                // Grow while the table stays within a few times the entries.
                if (id as usize) < 4 * count + (1 << 20) {
                    let new_len = (id as usize + 1).max(t.len() * 3 / 2);
                    t.resize(new_len, u32::MAX);
                } else {
                    let map = t
                        .iter()
                        .enumerate()
                        .filter(|(_, &i)| i != u32::MAX)
                        .map(|(k, &i)| (k as u64, i))
                        .collect();
                    *self = IdMap::Sparse(map);
                }
            }
        }
        match self {
            IdMap::Dense(t) => {
                let slot = &mut t[id as usize];
                let fresh = *slot == u32::MAX;
                *slot = index as u32;
                fresh
            }
            IdMap::Sparse(m) => m.insert(id, index as u32).is_none(),
        }
    }
}

struct Block {
    cell_type: CellType,
    /// Node ids until `finish`, then point indices.
    connectivity: Vec<usize>,
    ids: Vec<u64>,
}

#[derive(Default)]
struct MeshSink {
    points: Vec<[f64; 3]>,
    point_ids: Vec<u64>,
    /// Grids whose position is in a coordinate system other than basic.
    local: Vec<(usize, u64)>,
    coords: Vec<Coord>,
    blocks: Vec<Block>,
    element_count: usize,
    pids: Vec<i64>,
    by_pid: BTreeMap<u64, Vec<usize>>,
    /// SPC sets' grids, by point set name (`crate::convert::spc_set_names`).
    spc: BTreeMap<String, Vec<u64>>,
    unsupported: BTreeMap<String, usize>,
    modelled_apart: BTreeMap<String, usize>,
    cards: crate::cards::CardArrays,
}

/// Append `more` to `to`, growing `to` by exactly what is needed (a large buffer
/// grows in place, by remapping, without a second copy in memory).
fn join<T: Copy>(to: &mut Vec<T>, more: Vec<T>) {
    to.reserve_exact(more.len());
    to.extend_from_slice(&more);
}

/// `work` on every item, on up to `threads` threads that take the items in turn;
/// the results in item order. A worker that panics makes the whole an error.
fn in_parallel<T: Send, R: Send>(
    items: Vec<T>,
    threads: usize,
    work: impl Fn(usize, T) -> R + Sync,
) -> Result<Vec<R>, NastranError> {
    let count = items.len();
    let queue = std::sync::Mutex::new(items.into_iter().enumerate());
    let mut done: Vec<(usize, R)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads.clamp(1, count.max(1)))
            .map(|_| {
                scope.spawn(|| {
                    let mut out = Vec::new();
                    loop {
                        let next = queue.lock().unwrap_or_else(|e| e.into_inner()).next();
                        let Some((i, item)) = next else { break };
                        out.push((i, work(i, item)));
                    }
                    out
                })
            })
            .collect();
        handles
            .into_iter()
            .filter_map(|h| h.join().ok())
            .flatten()
            .collect()
    });
    if done.len() != count {
        return Err(unlocated(ErrorKind::InvalidMesh(
            "a reader thread panicked".into(),
        )));
    }
    done.sort_by_key(|(i, _)| *i);
    Ok(done.into_iter().map(|(_, r)| r).collect())
}

/// An unlocated error: the caller re-reads through the card model to locate it.
fn unlocated(kind: ErrorKind) -> NastranError {
    NastranError {
        file: None,
        line: 0,
        card: None,
        field: None,
        kind,
    }
}

impl CardSink for MeshSink {
    fn card(&mut self, card: &Card<'_>) -> Result<(), NastranError> {
        let origin = card.origin();
        match card.name {
            "GRID" => {
                let g = parse_grid(card, origin)?;
                let index = self.points.len();
                if g.cp != 0 {
                    self.local.push((index, g.cp));
                }
                self.points.push(g.position);
                self.point_ids.push(g.id);
            }
            "CORD2R" | "CORD2C" | "CORD2S" => self.coords.push(parse_cord2(card, origin)?),
            "CORD1R" | "CORD1C" | "CORD1S" => self.coords.extend(parse_cord1(card, origin)?),
            "SPC" => {
                let sid = card.id(1)?;
                for c in card.constraints()? {
                    for name in spc_set_names(sid, c.components) {
                        self.spc.entry(name).or_default().push(c.grid);
                    }
                }
            }
            "SPC1" => {
                let s = parse_spc1(card, origin)?;
                for name in spc_set_names(s.sid, s.components) {
                    self.spc.entry(name).or_default().extend(&s.grids);
                }
            }
            name => match ElementKind::from_name(name) {
                Some(kind) => {
                    for &shift in element_starts(card, kind)? {
                        self.element(card, kind, shift)?;
                    }
                }
                None => {
                    // PSHELL, PSOLID, MAT1 and SPCD are modelled but not part of a mesh.
                    let counts = if matches!(name, "PSHELL" | "PSOLID" | "MAT1" | "SPCD") {
                        &mut self.modelled_apart
                    } else {
                        &mut self.unsupported
                    };
                    *counts.entry(name.to_string()).or_default() += 1;
                }
            },
        }
        Ok(())
    }
}

impl MeshSink {
    fn element(
        &mut self,
        card: &Card<'_>,
        kind: ElementKind,
        shift: usize,
    ) -> Result<(), NastranError> {
        let (id, pid, nodes) = parse_element_nodes(card, kind, shift)?;
        let cell = self.element_count;
        self.element_count += 1;
        let all = &nodes[..kind.max_nodes()];
        let used = if all.iter().all(|&n| n != 0) {
            all
        } else {
            &all[..kind.allowed_nodes()[0]]
        };
        let cell_type = cell_type_of(kind, used.len());
        if self.blocks.last().is_none_or(|b| b.cell_type != cell_type) {
            self.blocks.push(Block {
                cell_type,
                connectivity: Vec::new(),
                ids: Vec::new(),
            });
        }
        let block = self
            .blocks
            .last_mut()
            .ok_or_else(|| unlocated(ErrorKind::InvalidMesh("no block".into())))?;
        match vtk_order(cell_type) {
            Some(order) => block
                .connectivity
                .extend(order.iter().map(|&k| used[k] as usize)),
            None => block.connectivity.extend(used.iter().map(|&n| n as usize)),
        }
        block.ids.push(id);
        let after = if kind.has_pid() { 3 } else { 2 } + shift + kind.max_nodes();
        self.cards
            .push(cell, kind, cell_type, |k| card.value(after + k));
        self.pids.push(pid.map_or(0, |p| p as i64));
        if let Some(p) = pid {
            self.by_pid.entry(p).or_default().push(cell);
        }
        Ok(())
    }

    /// Join the next piece of the same deck. Its cell blocks are kept as they are
    /// (a run of one type may then be two blocks): copying connectivity would hold
    /// it twice at the peak. The other arrays are joined one at a time, each source
    /// freed as soon as it is copied.
    fn append(&mut self, other: MeshSink) {
        let MeshSink {
            points,
            point_ids,
            local,
            coords,
            blocks,
            element_count,
            pids,
            by_pid,
            spc,
            unsupported,
            modelled_apart,
            cards,
        } = other;
        let point_shift = self.points.len();
        let cell_shift = self.element_count;
        join(&mut self.points, points);
        join(&mut self.point_ids, point_ids);
        self.local
            .extend(local.into_iter().map(|(i, cp)| (i + point_shift, cp)));
        self.coords.extend(coords);
        self.blocks.extend(blocks);
        self.element_count += element_count;
        join(&mut self.pids, pids);
        for (p, cells) in by_pid {
            let set = self.by_pid.entry(p).or_default();
            set.reserve_exact(cells.len());
            set.extend(cells.into_iter().map(|c| c + cell_shift));
        }
        for (name, grids) in spc {
            self.spc.entry(name).or_default().extend(grids);
        }
        for (name, n) in unsupported {
            *self.unsupported.entry(name).or_default() += n;
        }
        for (name, n) in modelled_apart {
            *self.modelled_apart.entry(name).or_default() += n;
        }
        self.cards.append(cards, cell_shift);
    }

    fn finish(&mut self) -> Result<MeshRead, NastranError> {
        let sink = std::mem::take(self);
        let MeshSink {
            mut points,
            point_ids,
            local,
            coords,
            blocks,
            pids,
            by_pid,
            spc,
            unsupported,
            modelled_apart,
            cards,
            ..
        } = sink;
        let mut index = IdMap::default();
        for (i, &id) in point_ids.iter().enumerate() {
            if !index.insert(id, i, i + 1) {
                return Err(unlocated(ErrorKind::DuplicateGrid { id, first_line: 0 }));
            }
        }
        // Vertex cells are CONM2s, whose ids are apart from the elements'.
        let (mut elements, mut masses) = (IdMap::default(), IdMap::default());
        let mut count = 0;
        for b in &blocks {
            let ids = if b.cell_type == CellType::Vertex {
                &mut masses
            } else {
                &mut elements
            };
            for &id in &b.ids {
                if !ids.insert(id, count, count + 1) {
                    return Err(unlocated(ErrorKind::DuplicateElement { id, first_line: 0 }));
                }
                count += 1;
            }
        }
        drop((elements, masses));
        if !coords.is_empty() || !local.is_empty() {
            let defs: Vec<(u64, crate::model::CoordKind, &CoordDefinition)> = coords
                .iter()
                .map(|c| (c.id, c.kind, &c.definition))
                .collect();
            let cps: HashMap<usize, u64> = local.iter().copied().collect();
            let frames = resolve_frames(&defs, |id| {
                index
                    .get(id)
                    .map(|i| (points[i], cps.get(&i).copied().unwrap_or(0)))
            })
            .map_err(|_| unlocated(ErrorKind::DegenerateCoord))?;
            for &(i, cp) in &local {
                let frame = frames
                    .get(&cp)
                    .ok_or_else(|| unlocated(ErrorKind::MissingCoord(cp)))?;
                points[i] = frame.to_basic(points[i]);
            }
        }
        // Node ids to point indices, block by block on every core (a deck read in
        // parallel has a block per piece at least).
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
        let resolved = in_parallel(blocks, threads, |_, mut b: Block| {
            for n in b.connectivity.iter_mut() {
                *n = index
                    .get(*n as u64)
                    .ok_or_else(|| unlocated(ErrorKind::MissingGrid(*n as u64)))?;
            }
            CellBlock::new(b.cell_type, b.connectivity)
                .and_then(|block| block.with_ids(b.ids))
                .map_err(|e| unlocated(ErrorKind::InvalidMesh(e.to_string())))
        })?;
        let cells = resolved.into_iter().collect::<Result<Vec<_>, _>>()?;
        let mut point_sets = BTreeMap::new();
        for (name, grids) in spc {
            let mut members = grids
                .into_iter()
                .map(|g| {
                    index
                        .get(g)
                        .ok_or_else(|| unlocated(ErrorKind::MissingGrid(g)))
                })
                .collect::<Result<Vec<usize>, _>>()?;
            members.sort_unstable();
            members.dedup();
            point_sets.insert(name, members);
        }
        let cell_sets = by_pid
            .into_iter()
            .map(|(p, c)| (format!("pid_{p}"), c))
            .collect();
        let mut cell_data = if pids.is_empty() {
            Vec::new()
        } else {
            vec![Field::i64(names::PROPERTY_ID, 1, pids)]
        };
        cell_data.extend(
            cards.into_fields(
                cells
                    .iter()
                    .flat_map(|b| std::iter::repeat_n(b.cell_type(), b.len())),
            ),
        );
        drop(index);
        let mesh = Mesh::try_new(MeshParts {
            points,
            point_ids: Some(point_ids),
            cells,
            point_data: Vec::new(),
            cell_data,
            point_sets,
            cell_sets,
            structure: None,
        })
        .map_err(|e| unlocated(ErrorKind::InvalidMesh(e.to_string())))?;
        Ok(MeshRead {
            mesh,
            unsupported,
            modelled_apart,
            files: Vec::new(),
            warnings: Vec::new(),
        })
    }
}
