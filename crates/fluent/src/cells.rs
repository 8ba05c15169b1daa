//! Cells rebuilt from faces, and the [`FluentMesh`] -> [`Mesh`] conversion.
//!
//! Fluent stores no cell connectivity: each face names the cells on either side,
//! and its right-hand normal points into `c0` (in 2D, `c0` lies left of the edge
//! `n0 -> n1`; both checked on every file of the corpus). Turning each cell's faces
//! outward therefore gives an oriented shell, which
//! [`meshmorph_core::faces::shell`] turns into a VTK cell without looking at
//! coordinates.

use std::collections::BTreeMap;

use meshmorph_core::faces::{cell_from_shell, CellGroups, ShellCell};
use meshmorph_core::{CellBlock, Field, FormatError, Mesh, MeshParts};

use crate::model::{bc_type_code, FluentMesh};

/// Cell field holding each cell's (or boundary face's) Fluent zone id.
pub const ZONE: &str = meshmorph_core::names::FLUENT_ZONE;
/// Cell field holding the zone's type code (1 fluid, 17 solid, 3 wall, ...).
pub const ZONE_TYPE: &str = "fluent:zone_type";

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

pub(crate) fn rebuild(mesh: &FluentMesh, cell: u32, faces: &[u32]) -> Option<ShellCell> {
    let mut shell: Vec<Vec<usize>> = Vec::with_capacity(faces.len());
    let mut buf = Vec::new();
    for &f in faces {
        outward(mesh, f, cell, &mut buf);
        shell.push(buf.clone());
    }
    cell_from_shell(&shell, mesh.dimension)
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
        let mut groups = CellGroups::new();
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
            groups.push(rebuilt, cell as u64);
        }
        let name = zone_name(fluent, zone.id, "fluid");
        let code = zone_type(zone.id, 1);
        let set = sets.entry(name).or_default();
        for block in groups.into_blocks().map_err(invalid)? {
            let n = block.len();
            set.extend(total..total + n);
            total += n;
            zone_field.extend(std::iter::repeat_n(zone.id as i64, n));
            type_field.extend(std::iter::repeat_n(code as i64, n));
            blocks.push(block);
        }
    }

    // Boundary face zones, as cells of one dimension less (dropped faces left out).
    let dropped = dropped_mask(fluent);
    for zone in &fluent.face_zones {
        if zone.bc_type == 2 || zone.table.is_empty() {
            continue;
        }
        let mut groups = CellGroups::new();
        for f in zone.table.clone().filter(|&f| !dropped[f]) {
            let nodes = fluent.faces.face(f).iter().map(|&n| n as usize - 1);
            // Outward from the domain: reversed from c0's side in 3D.
            let nodes: Vec<usize> = match fluent.dimension {
                2 => nodes.collect(),
                _ => nodes.rev().collect(),
            };
            if (fluent.dimension == 2) != (nodes.len() == 2) {
                continue;
            }
            let id = (ncells + 1 + (f - zone.table.start) + zone.first as usize - 1) as u64;
            groups.push(ShellCell::surface(nodes), id);
        }
        let name = zone_name(fluent, zone.id, "boundary");
        let code = zone_type(zone.id, zone.bc_type);
        let set = sets.entry(name).or_default();
        for block in groups.into_blocks().map_err(invalid)? {
            let n = block.len();
            set.extend(total..total + n);
            total += n;
            zone_field.extend(std::iter::repeat_n(zone.id as i64, n));
            type_field.extend(std::iter::repeat_n(code as i64, n));
            blocks.push(block);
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
