//! Cells rebuilt from faces, and the [`FluentMesh`] -> [`Mesh`] conversion.
//!
//! Fluent stores no cell connectivity: each face names the cells on either side,
//! and its right-hand normal points into `c0` (in 2D, `c0` lies left of the edge
//! `n0 -> n1`; both checked on every file of the corpus). Turning each cell's faces
//! outward therefore gives an oriented shell, from which the VTK node order
//! follows without looking at coordinates:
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
//! 3 quads, 1 quad and 4 triangles), which also covers zones that omit the element
//! type (TGrid 2D files do).

use std::collections::BTreeMap;

use meshmorph_core::{CellBlock, CellType, Field, FormatError, Mesh, MeshParts, PolyhedronFaces};

use crate::model::{bc_type_code, FluentMesh};

/// Cell field holding each cell's (or boundary face's) Fluent zone id.
pub const ZONE: &str = meshmorph_core::names::FLUENT_ZONE;
/// Cell field holding the zone's type code (1 fluid, 17 solid, 3 wall, ...).
pub const ZONE_TYPE: &str = "fluent:zone_type";

/// A rebuilt cell: its type and VTK-ordered nodes (0-based), or polyhedron faces.
pub(crate) enum Rebuilt {
    Fixed(CellType, Vec<usize>),
    Polygon(Vec<usize>),
    Polyhedron(Vec<Vec<usize>>),
}

/// For every cell (1-based), the faces touching it.
struct CellFaces {
    offsets: Vec<usize>,
    faces: Vec<u32>,
}

fn cell_faces(mesh: &FluentMesh, ncells: usize) -> Result<CellFaces, FormatError> {
    // Each cell needs three faces at least, each face serves two cells at most.
    if ncells > 2 * mesh.faces.len() / 3 + 1 {
        let zone = mesh.cell_zones.iter().max_by_key(|z| z.last);
        return Err(FormatError::at_line(
            zone.map_or(1, |z| z.line),
            Some(format!("cell zone {}", zone.map_or(0, |z| z.id))),
            format!(
                "cells up to {ncells:x}, more than {} faces can bound",
                mesh.faces.len()
            ),
        ));
    }
    let dropped = dropped_mask(mesh);
    let mut count = vec![0usize; ncells + 2];
    for (f, c) in mesh.faces.cells.iter().enumerate() {
        if dropped[f] {
            continue;
        }
        for (side, &cell) in c.iter().enumerate() {
            if cell as usize > ncells {
                let zone = mesh.face_zones.iter().find(|z| z.table.contains(&f));
                return Err(FormatError::at_line(
                    zone.map_or(1, |z| z.line),
                    Some(format!("face {:x}", face_index(mesh, f))),
                    format!("refers to cell {cell:x}, but the cell zones end at {ncells:x}"),
                ));
            }
            if cell > 0 && !(side == 1 && c[0] == c[1]) {
                count[cell as usize + 1] += 1;
            }
        }
    }
    for i in 1..count.len() {
        count[i] += count[i - 1];
    }
    let mut next = count.clone();
    let mut faces = vec![0u32; count[ncells + 1]];
    for (f, c) in mesh.faces.cells.iter().enumerate() {
        if dropped[f] {
            continue;
        }
        for (side, &cell) in c.iter().enumerate() {
            if cell > 0 && !(side == 1 && c[0] == c[1]) {
                let slot = &mut next[cell as usize];
                faces[*slot] = f as u32;
                *slot += 1;
            }
        }
    }
    Ok(CellFaces {
        offsets: count,
        faces,
    })
}

/// Per face of the table: whether the file says it is not part of the cells
/// (face-tree kids, interface children).
fn dropped_mask(mesh: &FluentMesh) -> Vec<bool> {
    let mut dropped = vec![false; mesh.faces.len()];
    if !mesh.dropped_faces.is_empty() {
        let set: std::collections::HashSet<u32> = mesh.dropped_faces.iter().copied().collect();
        for z in &mesh.face_zones {
            for (k, f) in z.table.clone().enumerate() {
                dropped[f] = set.contains(&(z.first + k as u32));
            }
        }
    }
    dropped
}

/// The Fluent index of the face at `table` position `f`.
fn face_index(mesh: &FluentMesh, f: usize) -> u64 {
    mesh.face_zones
        .iter()
        .find(|z| z.table.contains(&f))
        .map(|z| z.first as u64 + (f - z.table.start) as u64)
        .unwrap_or(f as u64 + 1)
}

/// The outward face `f` of `cell`, as 0-based nodes.
fn outward(mesh: &FluentMesh, f: u32, cell: u32, out: &mut Vec<usize>) {
    let f = f as usize;
    let nodes = mesh.faces.face(f);
    let as_given = (mesh.faces.cells[f][0] == cell) == (mesh.dimension == 2);
    out.clear();
    if as_given {
        out.extend(nodes.iter().map(|&n| n as usize - 1));
    } else {
        out.extend(nodes.iter().rev().map(|&n| n as usize - 1));
    }
}

pub(crate) fn rebuild(mesh: &FluentMesh, cell: u32, faces: &[u32]) -> Option<Rebuilt> {
    let mut shell: Vec<Vec<usize>> = Vec::with_capacity(faces.len());
    let mut buf = Vec::new();
    for &f in faces {
        outward(mesh, f, cell, &mut buf);
        shell.push(buf.clone());
    }
    if mesh.dimension == 2 {
        return chain(&shell).map(|loop_| match loop_.len() {
            3 => Rebuilt::Fixed(CellType::Triangle, loop_),
            4 => Rebuilt::Fixed(CellType::Quad, loop_),
            _ => Rebuilt::Polygon(loop_),
        });
    }
    let tris: Vec<&Vec<usize>> = shell.iter().filter(|f| f.len() == 3).collect();
    let quads: Vec<&Vec<usize>> = shell.iter().filter(|f| f.len() == 4).collect();
    let fixed = match (shell.len(), tris.len(), quads.len()) {
        (4, 4, 0) => {
            let b = tris[0];
            apex(&shell, b).map(|a| Rebuilt::Fixed(CellType::Tetra, vec![b[0], b[2], b[1], a]))
        }
        (5, 4, 1) => {
            let b = quads[0];
            apex(&shell, b)
                .map(|a| Rebuilt::Fixed(CellType::Pyramid, vec![b[0], b[3], b[2], b[1], a]))
        }
        (5, 2, 3) => {
            let b = tris[0];
            prism(&shell, &[b[0], b[2], b[1]]).map(|n| Rebuilt::Fixed(CellType::Wedge, n))
        }
        (6, 0, 6) => {
            let b = quads[0];
            prism(&shell, &[b[0], b[3], b[2], b[1]])
                .map(|n| Rebuilt::Fixed(CellType::Hexahedron, n))
        }
        _ => None,
    };
    match fixed {
        Some(c) => Some(c),
        None if shell.len() >= 4 => Some(Rebuilt::Polyhedron(shell)),
        None => None,
    }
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

/// Bottom nodes then, for each, its partner along the edge leaving the bottom.
fn prism(shell: &[Vec<usize>], bottom: &[usize]) -> Option<Vec<usize>> {
    let mut out = bottom.to_vec();
    for &b in bottom {
        let mut partner = None;
        for face in shell {
            let n = face.len();
            for i in 0..n {
                let (p, q) = (face[i], face[(i + 1) % n]);
                let other = if p == b {
                    q
                } else if q == b {
                    p
                } else {
                    continue;
                };
                if bottom.contains(&other) {
                    continue;
                }
                match partner {
                    None => partner = Some(other),
                    Some(x) if x == other => {}
                    Some(_) => return None,
                }
            }
        }
        out.push(partner?);
    }
    let mut sorted = out.clone();
    sorted.sort_unstable();
    sorted.dedup();
    (sorted.len() == out.len()).then_some(out)
}

/// Convert to a [`Mesh`]: cells rebuilt from faces, grouped by zone and then by
/// type (ids are Fluent's cell indices); boundary face zones as surface cells
/// (ids continue after the last cell); zone names as cell sets.
pub fn fluent_to_mesh(fluent: &FluentMesh) -> Result<Mesh, FormatError> {
    let invalid = |e| FormatError::InvalidMesh {
        file: None,
        source: e,
    };
    let ncells = fluent
        .cell_zones
        .iter()
        .map(|z| z.last as usize)
        .max()
        .unwrap_or(0);
    let cf = cell_faces(fluent, ncells)?;
    let mut blocks: Vec<CellBlock> = Vec::new();
    let mut zone_field: Vec<i64> = Vec::new();
    let mut type_field: Vec<i64> = Vec::new();
    let mut sets: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    let mut total = 0usize;
    let zone_type = |id: u32, fallback: u32| {
        fluent
            .zone_names
            .get(&id)
            .and_then(|z| bc_type_code(&z.kind))
            .unwrap_or(fallback)
    };

    let mut zones: Vec<&crate::model::CellZone> = fluent.cell_zones.iter().collect();
    zones.sort_by_key(|z| z.first);
    for zone in zones {
        let mut groups: Vec<Group> = Vec::new();
        for cell in zone.first..=zone.last {
            let c = cell as usize;
            let faces = &cf.faces[cf.offsets[c]..cf.offsets[c + 1]];
            let rebuilt = rebuild(fluent, cell, faces).ok_or_else(|| {
                FormatError::at_line(
                    zone.line,
                    Some(format!("cell {cell:x} of zone {}", zone.id)),
                    format!("its {} face(s) do not close a cell", faces.len()),
                )
            })?;
            let kind = match &rebuilt {
                Rebuilt::Fixed(t, _) => *t,
                Rebuilt::Polygon(_) => CellType::Polygon,
                Rebuilt::Polyhedron(_) => CellType::Polyhedron,
            };
            let g = match groups.iter().position(|g| g.cell_type == kind) {
                Some(g) => g,
                None => {
                    groups.push(Group::new(kind));
                    groups.len() - 1
                }
            };
            groups[g].push(rebuilt, cell as u64);
        }
        let name = zone_name(fluent, zone.id, "fluid");
        let code = zone_type(zone.id, 1);
        let set = sets.entry(name).or_default();
        for g in groups {
            let n = g.ids.len();
            set.extend(total..total + n);
            total += n;
            zone_field.extend(std::iter::repeat_n(zone.id as i64, n));
            type_field.extend(std::iter::repeat_n(code as i64, n));
            blocks.push(g.into_block().map_err(invalid)?);
        }
    }

    // Boundary face zones, as cells of one dimension less (dropped faces left out).
    let dropped = dropped_mask(fluent);
    for zone in &fluent.face_zones {
        if zone.bc_type == 2 || zone.table.is_empty() {
            continue;
        }
        let mut groups: Vec<Group> = Vec::new();
        for f in zone.table.clone().filter(|&f| !dropped[f]) {
            let nodes: Vec<usize> = fluent
                .faces
                .face(f)
                .iter()
                .map(|&n| n as usize - 1)
                .collect();
            // Outward from the domain: reversed from c0's side in 3D.
            let (kind, nodes) = match (fluent.dimension, nodes.len()) {
                (2, 2) => (CellType::Line, nodes),
                (3, 3) => (CellType::Triangle, nodes.into_iter().rev().collect()),
                (3, 4) => (CellType::Quad, nodes.into_iter().rev().collect()),
                (3, _) => (CellType::Polygon, nodes.into_iter().rev().collect()),
                _ => continue,
            };
            let id = (ncells + 1 + (f - zone.table.start) + zone.first as usize - 1) as u64;
            let g = match groups.iter().position(|g| g.cell_type == kind) {
                Some(g) => g,
                None => {
                    groups.push(Group::new(kind));
                    groups.len() - 1
                }
            };
            let rebuilt = if kind == CellType::Polygon {
                Rebuilt::Polygon(nodes)
            } else {
                Rebuilt::Fixed(kind, nodes)
            };
            groups[g].push(rebuilt, id);
        }
        let name = zone_name(fluent, zone.id, "boundary");
        let code = zone_type(zone.id, zone.bc_type);
        let set = sets.entry(name).or_default();
        for g in groups {
            let n = g.ids.len();
            set.extend(total..total + n);
            total += n;
            zone_field.extend(std::iter::repeat_n(zone.id as i64, n));
            type_field.extend(std::iter::repeat_n(code as i64, n));
            blocks.push(g.into_block().map_err(invalid)?);
        }
    }

    Mesh::try_new(MeshParts {
        points: fluent.nodes.clone(),
        cells: blocks,
        cell_data: vec![
            Field::i64(ZONE, 1, zone_field),
            Field::i64(ZONE_TYPE, 1, type_field),
        ],
        cell_sets: sets,
        ..MeshParts::default()
    })
    .map_err(invalid)
}

fn zone_name(fluent: &FluentMesh, id: u32, fallback: &str) -> String {
    fluent
        .zone_names
        .get(&id)
        .map(|z| z.name.clone())
        .unwrap_or_else(|| format!("{fallback}-{id}"))
}

/// Cells of one type gathered for a block.
struct Group {
    cell_type: CellType,
    connectivity: Vec<usize>,
    offsets: Vec<usize>,
    faces: PolyhedronFaces,
    ids: Vec<u64>,
}

impl Group {
    fn new(cell_type: CellType) -> Group {
        Group {
            cell_type,
            connectivity: Vec::new(),
            offsets: vec![0],
            faces: PolyhedronFaces {
                face_connectivity: Vec::new(),
                face_offsets: vec![0],
                cell_face_offsets: vec![0],
            },
            ids: Vec::new(),
        }
    }

    fn push(&mut self, cell: Rebuilt, id: u64) {
        match cell {
            Rebuilt::Fixed(_, nodes) => self.connectivity.extend(nodes),
            Rebuilt::Polygon(nodes) => {
                self.connectivity.extend(nodes);
                self.offsets.push(self.connectivity.len());
            }
            Rebuilt::Polyhedron(faces) => {
                for f in faces {
                    self.faces.face_connectivity.extend(f);
                    self.faces
                        .face_offsets
                        .push(self.faces.face_connectivity.len());
                }
                self.faces
                    .cell_face_offsets
                    .push(self.faces.face_offsets.len() - 1);
            }
        }
        self.ids.push(id);
    }

    fn into_block(self) -> Result<CellBlock, meshmorph_core::MeshError> {
        let block = match self.cell_type {
            CellType::Polygon => CellBlock::polygons(self.connectivity, self.offsets)?,
            CellType::Polyhedron => CellBlock::polyhedra(self.faces)?,
            t => CellBlock::new(t, self.connectivity)?,
        };
        block.with_ids(self.ids)
    }
}
