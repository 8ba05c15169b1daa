//! Between the card model and `core::Mesh`.
//!
//! Nastran's node order equals VTK's for every element here except the quadratic
//! solids, whose midside nodes come in a different order: CHEXA20 lists the four
//! vertical edges (G13-G16) before the top ones (G17-G20), VTK the top ones first;
//! CPENTA15 likewise. Both permutations are their own inverse.

use std::collections::{BTreeMap, HashMap};

use meshmorph_core::{names, CellBlock, CellType, Field, Mesh, MeshParts};

use crate::coord::{resolve_frames, Frame, ResolveError};
use crate::error::{ErrorKind, NastranError};
use crate::model::*;
pub use crate::properties::DeckOptions;
use crate::value::OwnedValue;

const HEX20_ORDER: [usize; 20] = [
    0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 16, 17, 18, 19, 12, 13, 14, 15,
];
const WEDGE15_ORDER: [usize; 15] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 13, 14, 9, 10, 11];

/// The VTK cell type an element becomes, given how many nodes it has.
pub fn cell_type_of(kind: ElementKind, nodes: usize) -> CellType {
    use ElementKind::*;
    let quadratic = nodes > kind.allowed_nodes()[0];
    match kind {
        Ctria3 | Ctriar => CellType::Triangle,
        Ctria6 if quadratic => CellType::Triangle6,
        Ctria6 => CellType::Triangle,
        Cquad4 | Cquadr | Cshear => CellType::Quad,
        Cquad8 if quadratic => CellType::Quad8,
        Cquad8 => CellType::Quad,
        Ctetra if quadratic => CellType::Tetra10,
        Ctetra => CellType::Tetra,
        Cpyram if quadratic => CellType::Pyramid13,
        Cpyram => CellType::Pyramid,
        Cpenta if quadratic => CellType::Wedge15,
        Cpenta => CellType::Wedge,
        Chexa if quadratic => CellType::Hexahedron20,
        Chexa => CellType::Hexahedron,
        Cbar | Cbeam | Crod | Ctube | Cvisc | Conrod => CellType::Line,
        Conm2 => CellType::Vertex,
    }
}

pub(crate) fn vtk_order(cell_type: CellType) -> Option<&'static [usize]> {
    match cell_type {
        CellType::Hexahedron20 => Some(&HEX20_ORDER),
        CellType::Wedge15 => Some(&WEDGE15_ORDER),
        _ => None,
    }
}

/// Node id to point index, as a table when ids are dense enough, else a hash map.
pub(crate) enum IdIndex {
    Dense(Vec<u32>),
    Sparse(HashMap<u64, usize>),
}

impl IdIndex {
    pub(crate) fn new(ids: impl ExactSizeIterator<Item = u64> + Clone) -> IdIndex {
        let n = ids.len();
        let max = ids.clone().max().unwrap_or(0);
        if (max as usize) < 4 * n + 1024 && n < u32::MAX as usize {
            let mut table = vec![u32::MAX; max as usize + 1];
            for (i, id) in ids.enumerate() {
                table[id as usize] = i as u32;
            }
            IdIndex::Dense(table)
        } else {
            IdIndex::Sparse(ids.enumerate().map(|(i, id)| (id, i)).collect())
        }
    }

    pub(crate) fn get(&self, id: u64) -> Option<usize> {
        match self {
            IdIndex::Dense(t) => t
                .get(id as usize)
                .copied()
                .filter(|&i| i != u32::MAX)
                .map(|i| i as usize),
            IdIndex::Sparse(m) => m.get(&id).copied(),
        }
    }
}

fn file_of(model: &BulkData, origin: Origin) -> Option<std::path::PathBuf> {
    model
        .files
        .0
        .get(origin.file as usize)
        .filter(|p| !p.as_os_str().is_empty())
        .cloned()
}

fn located(model: &BulkData, origin: Origin, card: String, kind: ErrorKind) -> NastranError {
    NastranError {
        file: file_of(model, origin),
        line: origin.line,
        card: Some(card),
        field: None,
        kind,
    }
}

/// Resolve every coordinate system of the deck to a frame in basic.
pub fn coordinate_frames(model: &BulkData) -> Result<HashMap<u64, Frame>, NastranError> {
    let grid_index = IdIndex::new(model.grids.iter().map(|g| g.id));
    let coords: Vec<_> = model
        .coords
        .iter()
        .map(|c| (c.id, c.kind, &c.definition))
        .collect();
    resolve_frames(&coords, |id| {
        grid_index
            .get(id)
            .map(|i| (model.grids[i].position, model.grids[i].cp))
    })
    .map_err(|e| {
        let (i, kind) = match e {
            ResolveError::MissingCoord { coord, missing } => {
                (coord, ErrorKind::MissingCoord(missing))
            }
            ResolveError::MissingGrid { coord, missing } => {
                (coord, ErrorKind::MissingGrid(missing))
            }
            ResolveError::Degenerate { coord } => (coord, ErrorKind::DegenerateCoord),
            ResolveError::Cycle { coords } => {
                let ids: Vec<String> = coords
                    .iter()
                    .map(|&i| model.coords[i].id.to_string())
                    .collect();
                (coords[0], ErrorKind::CoordCycle(ids.join(", ")))
            }
        };
        let c = &model.coords[i];
        located(
            model,
            c.origin,
            format!("CORD{} {}", c.kind.letter(), c.id),
            kind,
        )
    })
}

/// Move GRIDs to new positions given in the basic system, by GRID id, writing each
/// back in its own CP system (resolved from the deck as read, so that a system
/// defined through GRIDs keeps its frame). Every other card stays as it is: this is
/// how a morphed deck comes back with only its coordinates changed. Returns how many
/// GRIDs were moved.
pub fn set_basic_positions(
    model: &mut BulkData,
    position_of: impl Fn(u64) -> Option<[f64; 3]>,
) -> Result<usize, NastranError> {
    let frames = coordinate_frames(model)?;
    if let Some(g) = model.grids.iter().find(|g| !frames.contains_key(&g.cp)) {
        return Err(located(
            model,
            g.origin,
            format!("GRID {}", g.id),
            ErrorKind::MissingCoord(g.cp),
        ));
    }
    let mut moved = 0;
    for g in &mut model.grids {
        if let (Some(p), Some(frame)) = (position_of(g.id), frames.get(&g.cp)) {
            g.position = frame.from_basic(p);
            moved += 1;
        }
    }
    Ok(moved)
}

/// Grid positions in the basic system, in GRID order.
pub fn basic_positions(model: &BulkData) -> Result<Vec<[f64; 3]>, NastranError> {
    let frames = coordinate_frames(model)?;
    model
        .grids
        .iter()
        .map(|g| match frames.get(&g.cp) {
            Some(_) if g.cp == 0 => Ok(g.position),
            Some(f) => Ok(f.to_basic(g.position)),
            None => Err(located(
                model,
                g.origin,
                format!("GRID {}", g.id),
                ErrorKind::MissingCoord(g.cp),
            )),
        })
        .collect()
}

/// Build the mesh: points in GRID order and in basic, element blocks in card order
/// (one block per run of elements of one type), ids kept, PIDs as the
/// `property_id` cell field, SPC/SPC1 sets as point sets `spc_<sid>`, and elements
/// by property as cell sets `pid_<pid>`.
pub fn bulk_data_to_mesh(model: &BulkData) -> Result<Mesh, NastranError> {
    let points = basic_positions(model)?;
    let index = IdIndex::new(model.grids.iter().map(|g| g.id));
    let mut blocks: Vec<CellBlock> = Vec::new();
    let mut run: Option<(CellType, Vec<usize>, Vec<u64>)> = None;
    let mut pids: Vec<i64> = Vec::with_capacity(model.elements.len());
    let mut by_pid: BTreeMap<u64, Vec<usize>> = BTreeMap::new();
    let mut scratch = Vec::with_capacity(20);
    let mut arrays = crate::cards::CardArrays::default();
    let flush = |run: &mut Option<(CellType, Vec<usize>, Vec<u64>)>,
                 blocks: &mut Vec<CellBlock>|
     -> Result<(), meshmorph_core::MeshError> {
        if let Some((t, conn, ids)) = run.take() {
            blocks.push(CellBlock::new(t, conn)?.with_ids(ids)?);
        }
        Ok(())
    };
    for (cell, e) in model.elements.iter().enumerate() {
        let nodes = e.mesh_nodes();
        let cell_type = cell_type_of(e.kind, nodes.len());
        scratch.clear();
        for &n in nodes {
            match index.get(n) {
                Some(i) => scratch.push(i),
                None => {
                    return Err(located(
                        model,
                        e.origin,
                        format!("{} {}", e.kind.name(), e.id),
                        ErrorKind::MissingGrid(n),
                    ))
                }
            }
        }
        if run.as_ref().is_some_and(|r| r.0 != cell_type) {
            flush(&mut run, &mut blocks).map_err(|err| mesh_error(model, err))?;
        }
        let r = run.get_or_insert_with(|| (cell_type, Vec::new(), Vec::new()));
        match vtk_order(cell_type) {
            Some(order) => r.1.extend(order.iter().map(|&k| scratch[k])),
            None => r.1.extend_from_slice(&scratch),
        }
        r.2.push(e.id);
        arrays.push(cell, e.kind, cell_type, |k| {
            crate::cards::extra_value(&e.extra, k)
        });
        pids.push(e.pid.map_or(0, |p| p as i64));
        if let Some(p) = e.pid {
            by_pid.entry(p).or_default().push(cell);
        }
    }
    flush(&mut run, &mut blocks).map_err(|err| mesh_error(model, err))?;

    let mut point_sets: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    let mut add = |sid: u64, components: i64, grid: u64, origin: Origin, card: &str| {
        let i = index.get(grid).ok_or_else(|| {
            located(
                model,
                origin,
                format!("{card} {sid}"),
                ErrorKind::MissingGrid(grid),
            )
        })?;
        for name in spc_set_names(sid, components) {
            point_sets.entry(name).or_default().push(i);
        }
        Ok::<(), NastranError>(())
    };
    for s in &model.spcs {
        for c in &s.constraints {
            add(s.sid, c.components, c.grid, s.origin, "SPC")?;
        }
    }
    for s in &model.spc1s {
        for &g in &s.grids {
            add(s.sid, s.components, g, s.origin, "SPC1")?;
        }
    }
    for members in point_sets.values_mut() {
        members.sort_unstable();
        members.dedup();
    }
    let cell_sets = by_pid
        .into_iter()
        .map(|(p, cells)| (format!("pid_{p}"), cells))
        .collect();
    let mut cell_data = if model.elements.is_empty() {
        Vec::new()
    } else {
        vec![Field::i64(names::PROPERTY_ID, 1, pids)]
    };
    cell_data.extend(
        arrays.into_fields(
            blocks
                .iter()
                .flat_map(|b| std::iter::repeat_n(b.cell_type(), b.len())),
        ),
    );
    Mesh::try_new(MeshParts {
        points,
        point_ids: Some(model.grids.iter().map(|g| g.id).collect()),
        cells: blocks,
        point_data: Vec::new(),
        cell_data,
        point_sets,
        cell_sets,
        structure: None,
    })
    .map_err(|err| mesh_error(model, err))
}

fn mesh_error(model: &BulkData, err: meshmorph_core::MeshError) -> NastranError {
    NastranError {
        file: file_of(model, Origin::default()),
        line: 0,
        card: None,
        field: None,
        kind: ErrorKind::InvalidMesh(err.to_string()),
    }
}

/// Why a mesh cannot become bulk data.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ToBulkError {
    #[error("Nastran bulk data has no card for {0} cells")]
    NoCard(CellType),
    #[error("{what} id {id} is used twice")]
    DuplicateId { what: &'static str, id: u64 },
    #[error("{what} id 0 is not allowed in Nastran")]
    ZeroId { what: &'static str },
    #[error("{what} {index}'s {array} is {value}, which is no Nastran id (a whole number from 1 to 99999999)")]
    NotAnId {
        what: &'static str,
        index: usize,
        array: &'static str,
        value: f64,
    },
}

/// The ids in an id array that the reader could not take as ids (negative or
/// fractional), named by its first bad value.
fn check_id_array(
    field: Option<&meshmorph_core::Field>,
    what: &'static str,
    array: &'static str,
) -> Result<(), ToBulkError> {
    let Some(f) = field.filter(|f| f.components == 1) else {
        return Ok(());
    };
    for index in 0..f.values.len() {
        let value = f.values.get_f64(index);
        if !(value >= 1.0 && value.fract() == 0.0) {
            return Err(ToBulkError::NotAnId {
                what,
                index,
                array,
                value,
            });
        }
    }
    Ok(())
}

/// The point sets a constrained grid of an SPC set is in: `spc_<sid>`, and, when
/// its components are not all six, `spc_<sid>_c<components>` too (`spc_1_c123`), so
/// that a deck written from the mesh constrains what the deck did.
pub(crate) fn spc_set_names(sid: u64, components: i64) -> impl Iterator<Item = String> {
    let partial = (components != 123456).then(|| format!("spc_{sid}_c{components}"));
    std::iter::once(format!("spc_{sid}")).chain(partial)
}

/// The SPC set and components of a point set named by [`spc_set_names`]:
/// `spc_7` is (7, 123456), `spc_7_c123` (7, 123).
fn spc_of_set(name: &str) -> Option<(u64, i64)> {
    let rest = name.strip_prefix("spc_")?;
    match rest.split_once("_c") {
        Some((sid, c)) => Some((sid.parse().ok()?, c.parse().ok()?)),
        None => Some((rest.parse().ok()?, 123456)),
    }
}

/// The card a cell type is written as when nothing says otherwise.
pub(crate) fn element_kind_for(cell_type: CellType) -> Option<ElementKind> {
    use CellType::*;
    Some(match cell_type {
        Line => ElementKind::Crod,
        Triangle => ElementKind::Ctria3,
        Triangle6 => ElementKind::Ctria6,
        Quad => ElementKind::Cquad4,
        Quad8 => ElementKind::Cquad8,
        Tetra | Tetra10 => ElementKind::Ctetra,
        Pyramid | Pyramid13 => ElementKind::Cpyram,
        Wedge | Wedge15 => ElementKind::Cpenta,
        Hexahedron | Hexahedron20 => ElementKind::Chexa,
        Vertex => ElementKind::Conm2,
        _ => return None,
    })
}

/// Bulk data for a mesh: a GRID per point (ids from the mesh, else 1..n), an
/// element card per cell (ids from the mesh, else 1..n; PID from `property_id`,
/// else 1). Lines become CROD. Points are written in basic (CP 0). The result has
/// no executive or case control: it is bulk data to INCLUDE from a deck.
pub fn mesh_to_bulk_data(mesh: &Mesh) -> Result<BulkData, ToBulkError> {
    mesh_to_deck(mesh, &DeckOptions::default()).map(|(model, _)| model)
}

/// [`mesh_to_bulk_data`] with `options`: PIDs by the rule of [`crate::properties`],
/// with a property card and a MAT1 per PID when `options.properties`, vertex and
/// line cells kept or left out. Returns the deck and what a user should hear of it
/// (placeholder values, cells left out, where the PIDs came from).
pub fn mesh_to_deck(
    mesh: &Mesh,
    options: &DeckOptions,
) -> Result<(BulkData, Vec<String>), ToBulkError> {
    let mut notes = Vec::new();
    let point_ids: Vec<u64> = match mesh.point_ids() {
        Some(ids) => ids.to_vec(),
        None => {
            check_id_array(mesh.point_field(names::NODE_ID), "point", names::NODE_ID)?;
            (1..=mesh.points().len() as u64).collect()
        }
    };
    check_unique("GRID", &point_ids)?;
    let element_ids: Vec<u64> = match mesh.element_ids() {
        Some(ids) => ids,
        None => {
            check_id_array(
                mesh.cell_field(names::ELEMENT_ID),
                "cell",
                names::ELEMENT_ID,
            )?;
            (1..=mesh.cell_count() as u64).collect()
        }
    };
    // Vertex cells become CONM2s, whose ids are apart from the elements'.
    let mut mass_ids = Vec::new();
    let mut other_ids = Vec::with_capacity(element_ids.len());
    let mut cell = 0;
    for block in mesh.cells() {
        let ids = &element_ids[cell..cell + block.len()];
        if block.cell_type() == CellType::Vertex {
            mass_ids.extend_from_slice(ids);
        } else {
            other_ids.extend_from_slice(ids);
        }
        cell += block.len();
    }
    check_unique("element", &other_ids)?;
    check_unique("CONM2", &mass_ids)?;
    drop((mass_ids, other_ids));
    let (mut pids, pid_source) = crate::properties::cell_pids(mesh);
    if options.properties {
        let dims: Vec<u8> = mesh
            .cells()
            .iter()
            .flat_map(|b| std::iter::repeat_n(b.cell_type().dimension(), b.len()))
            .collect();
        notes.extend(crate::properties::split_by_dimension(&mut pids, &dims));
        if mesh.cell_field(names::PROPERTY_ID).is_none() {
            notes.push(format!("PIDs from {pid_source}"));
        }
    }
    let mut pid_kinds: BTreeMap<u64, std::collections::BTreeSet<ElementKind>> = BTreeMap::new();
    let (mut vertices_left, mut lines_left) = (0usize, 0usize);
    let card_field = mesh.cell_field(crate::cards::CARD);
    let orientation = mesh.cell_field(crate::cards::ORIENTATION);
    let g0 = mesh.cell_field(crate::cards::G0);
    let offsets = mesh.cell_field(crate::cards::OFFSETS);
    // Pure bulk data (no BEGIN BULK): a file to INCLUDE from a deck's case control.
    let grids = mesh
        .points()
        .iter()
        .zip(&point_ids)
        .map(|(p, &id)| Grid {
            id,
            cp: 0,
            position: *p,
            cd: 0,
            ps: None,
            seid: None,
            origin: Origin::default(),
        })
        .collect();
    let mut model = BulkData {
        grids,
        ..BulkData::default()
    };
    let mut cell = 0usize;
    for block in mesh.cells() {
        let t = block.cell_type();
        let left_out = match t.dimension() {
            0 if !options.vertices => Some(&mut vertices_left),
            1 if !options.lines => Some(&mut lines_left),
            _ => None,
        };
        if let Some(count) = left_out {
            *count += block.len();
            cell += block.len();
            continue;
        }
        let default = element_kind_for(t).ok_or(ToBulkError::NoCard(t))?;
        for nodes in block.iter() {
            // The card the cell was read from, when it is one for this cell.
            let kind = card_field
                .and_then(|f| crate::cards::kind_of_code(f.values.get_f64(cell) as i64))
                .filter(|&k| {
                    k.allowed_nodes().contains(&nodes.len()) && cell_type_of(k, nodes.len()) == t
                })
                .unwrap_or(default);
            let mut ids: Vec<u64> = match vtk_order(t) {
                Some(order) => order.iter().map(|&k| point_ids[nodes[k]]).collect(),
                None => nodes.iter().map(|&n| point_ids[n]).collect(),
            };
            ids.resize(kind.max_nodes(), 0);
            let pid = pids[cell];
            if kind.has_pid() || kind == ElementKind::Conrod {
                pid_kinds.entry(pid).or_default().insert(kind);
            }
            let extra = match kind {
                ElementKind::Cbar | ElementKind::Cbeam => {
                    crate::cards::bar_fields(orientation, g0, offsets, cell)
                }
                // A CONROD holds its own material and area: the PID's MAT1 and the
                // PROD's area a deck written from a mesh gives the others.
                ElementKind::Conrod if options.properties => vec![
                    OwnedValue::Int(pid as i64),
                    OwnedValue::Real(options.area.unwrap_or(1.0)),
                ],
                _ => Vec::new(),
            };
            model.elements.push(Element {
                kind,
                id: element_ids[cell],
                pid: kind.has_pid().then_some(pid),
                nodes: ids,
                extra,
                origin: Origin::default(),
            });
            cell += 1;
        }
    }
    if options.properties {
        crate::properties::add_properties(&mut model, &pid_kinds, options, &mut notes);
        // SPC sets read from a deck (point sets `spc_<sid>` and `spc_<sid>_c<c>`)
        // as SPC1 cards: each grid with the components of its partial set, else all
        // six.
        let mut partial: BTreeMap<u64, std::collections::BTreeSet<usize>> = BTreeMap::new();
        let mut sets: Vec<(u64, i64, &Vec<usize>)> = Vec::new();
        for (name, members) in mesh.point_sets() {
            if let Some((sid, c)) = spc_of_set(name).filter(|&(sid, _)| sid > 0) {
                if c != 123456 {
                    partial.entry(sid).or_default().extend(members);
                }
                sets.push((sid, c, members));
            }
        }
        for (sid, components, members) in sets {
            let all_six = components == 123456;
            let grids: Vec<u64> = members
                .iter()
                .filter(|p| !all_six || !partial.get(&sid).is_some_and(|s| s.contains(p)))
                .map(|&p| point_ids[p])
                .collect();
            if !grids.is_empty() {
                model.spc1s.push(Spc1 {
                    sid,
                    components,
                    grids,
                    origin: Origin::default(),
                });
            }
        }
    }
    let vertex_cells = model
        .elements
        .iter()
        .filter(|e| e.kind == ElementKind::Conm2)
        .count();
    if vertex_cells > 0 && options.properties {
        notes.push(format!(
            "{vertex_cells} vertex cells are CONM2 without mass (the write option \
             vertices=skip leaves them out)"
        ));
    }
    for (n, what) in [(vertices_left, "vertex"), (lines_left, "line")] {
        if n > 0 {
            notes.push(format!("{n} {what} cells left out"));
        }
    }
    Ok((model, notes))
}

fn check_unique(what: &'static str, ids: &[u64]) -> Result<(), ToBulkError> {
    if ids.contains(&0) {
        return Err(ToBulkError::ZeroId { what });
    }
    let mut sorted = ids.to_vec();
    sorted.sort_unstable();
    if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
        return Err(ToBulkError::DuplicateId { what, id: w[0] });
    }
    Ok(())
}
