//! [`PolyMesh`] -> [`Mesh`]: cells rebuilt from their faces, patches as boundary
//! surface cells, zones as sets.
//!
//! A face's right-hand normal points out of its owner (into its neighbour, or out
//! of the domain for a boundary face), so a cell's outward shell is its owned faces
//! as given and its neighbouring faces reversed; [`meshmorph_core::faces::shell`]
//! turns the shell into a VTK cell with positive volume.

use std::collections::BTreeMap;

mod volume;

use meshmorph_core::faces::{CellGroups, ShellCell};
use meshmorph_core::{Field, FormatError, Mesh, MeshParts};

use crate::model::{patch_type_code, PolyMesh};
use crate::PATCH_TYPE;
pub(crate) use volume::Layout;
use volume::{volume_cells, OwnerAt, Topology};

/// Convert to a [`Mesh`]: cells grouped by type (ids are OpenFOAM's cell labels
/// plus one), then each patch's faces as surface cells (ids continuing after the
/// cells), in a cell set named after the patch, the cell field
/// [`PATCH_TYPE`] holding the patch's type code (`-1` for volume cells); cellZones
/// as cell sets, pointZones as point sets, faceZones as the point sets of their
/// faces' nodes (their faces and flip maps are not kept: said in the notes).
pub fn polymesh_to_mesh(poly: &PolyMesh) -> Result<(Mesh, Vec<String>), FormatError> {
    polymesh_into_mesh(&mut poly.clone(), Layout::default())
}

/// [`polymesh_to_mesh`], consuming the polyMesh's points and connectivity (a read
/// that needs them nowhere else): they are let go as the cells are built (see
/// [`volume`]).
pub(crate) fn polymesh_into_mesh(
    poly: &mut PolyMesh,
    layout: Layout,
) -> Result<(Mesh, Vec<String>), FormatError> {
    let invalid = |e| FormatError::InvalidMesh {
        file: None,
        source: e,
    };
    let ncells = poly.cell_count();
    let nfaces = poly.face_count();
    // A cell has four faces at least and a face two cells at most: a larger label
    // is an error, not an allocation.
    if ncells > nfaces / 2 + 1 {
        let (file, line) = &poly.owner_at;
        return Err(FormatError::at_line(
            *line,
            Some("owner".into()),
            format!(
                "cells up to {}, more than {nfaces} faces can bound",
                ncells - 1
            ),
        )
        .in_file(file));
    }
    if nfaces >= 1 << 31 {
        return Err(FormatError::Unsupported(format!(
            "{nfaces} faces: more than meshmorph reads from one polyMesh (2^31)"
        )));
    }
    let ninternal = poly.neighbour.len();
    let points = std::mem::take(&mut poly.points);
    let topology = Topology {
        face_offsets: std::mem::take(&mut poly.face_offsets),
        face_nodes: std::mem::take(&mut poly.face_nodes),
        owner: std::mem::take(&mut poly.owner),
        neighbour: std::mem::take(&mut poly.neighbour),
    };
    let keep_all = !poly.face_zones.is_empty();
    let (mut blocks, faces_kept) =
        volume_cells(topology, ncells, keep_all, layout, OwnerAt(&poly.owner_at))?;
    // Where each cell label went once grouped by type (for the cellZones).
    let mut position = vec![
        0usize;
        if poly.cell_zones.is_empty() {
            0
        } else {
            ncells
        }
    ];
    if !position.is_empty() {
        let ids = blocks.iter().flat_map(|b| b.ids().unwrap_or(&[]));
        for (k, &id) in ids.enumerate() {
            position[id as usize - 1] = k;
        }
    }
    let mut patch_type = vec![-1i64; ncells];
    let mut sets: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    let mut notes = Vec::new();
    let mut total = ncells;
    for patch in &poly.patches {
        let code = patch_type_code(&patch.kind).unwrap_or_else(|| {
            notes.push(format!(
                "patch {:?} has type {:?}, which meshmorph keeps as \"patch\"",
                patch.name, patch.kind
            ));
            0
        });
        let mut faces = CellGroups::new();
        for f in patch.start..patch.start + patch.count {
            let nodes = faces_kept.face(f).iter().map(|&p| p as usize).collect();
            faces.push(
                ShellCell::surface(nodes),
                (ncells + 1 + f - ninternal) as u64,
            );
        }
        let set = sets.entry(patch.name.clone()).or_default();
        for block in faces.into_blocks().map_err(invalid)? {
            set.extend(total..total + block.len());
            total += block.len();
            patch_type.extend(std::iter::repeat_n(code, block.len()));
            blocks.push(block);
        }
    }
    for zone in &poly.cell_zones {
        let set = sets.entry(zone.name.clone()).or_default();
        for &c in &zone.labels {
            let p = position.get(c as usize).ok_or_else(|| {
                FormatError::at_line(
                    zone.line,
                    Some(format!("cellZone {}", zone.name)),
                    format!("holds cell {c}, but there are {ncells} cells"),
                )
                .in_file(&zone.file)
            })?;
            set.push(*p);
        }
    }
    let mut point_sets: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    let npoints = points.len();
    for zone in &poly.point_zones {
        if let Some(p) = zone.labels.iter().find(|&&p| p as usize >= npoints) {
            return Err(FormatError::at_line(
                zone.line,
                Some(format!("pointZone {}", zone.name)),
                format!("holds point {p}, but there are {npoints} points"),
            )
            .in_file(&zone.file));
        }
        point_sets
            .entry(zone.name.clone())
            .or_default()
            .extend(zone.labels.iter().map(|&p| p as usize));
    }
    for zone in &poly.face_zones {
        let mut nodes: Vec<usize> = Vec::new();
        for &f in &zone.labels {
            if f as usize >= nfaces {
                return Err(FormatError::at_line(
                    zone.line,
                    Some(format!("faceZone {}", zone.name)),
                    format!("holds face {f}, but there are {nfaces} faces"),
                )
                .in_file(&zone.file));
            }
            nodes.extend(faces_kept.face(f as usize).iter().map(|&p| p as usize));
        }
        nodes.sort_unstable();
        nodes.dedup();
        point_sets
            .entry(zone.name.clone())
            .or_default()
            .extend(nodes);
        notes.push(format!(
            "faceZone {:?} ({} faces) read as the point set of its faces' nodes",
            zone.name,
            zone.labels.len()
        ));
    }
    for set in point_sets.values_mut() {
        set.sort_unstable();
        set.dedup();
    }
    let mesh = Mesh::try_new(MeshParts {
        points,
        cells: blocks,
        cell_data: vec![Field::i64(PATCH_TYPE, 1, patch_type)],
        cell_sets: sets,
        point_sets,
        ..MeshParts::default()
    })
    .map_err(invalid)?;
    Ok((mesh, notes))
}
