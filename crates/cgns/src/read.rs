//! Reading a CGNS/HDF5 file (see the crate doc).

use std::collections::BTreeMap;
use std::path::Path;

use meshmorph_core::faces::{cell_from_shell, CellGroups, ShellCell};
use meshmorph_core::{CellType, FormatError, Mesh, MeshParts};

use crate::elements::{cell_type, to_vtk, MIXED, NFACE, NGON};
use crate::tree::{h5, Node};

/// One zone's elements before they become blocks: by element number (1-based
/// within the zone), the cell, or for an NGON face its nodes (faces are no cells
/// unless a boundary condition names them).
#[derive(Default)]
struct ZoneElements {
    /// element number -> cell
    cells: BTreeMap<i64, ShellCell>,
    faces: BTreeMap<i64, Vec<usize>>,
    /// The numbers of the elements of the zone's own dimension (the volume).
    volume: Vec<i64>,
}

fn bad(node: &Node, message: impl Into<String>) -> FormatError {
    FormatError::Unsupported(format!(
        "{} ({}): {}",
        node.name,
        node.label,
        message.into()
    ))
}

fn index(node: &Node, v: i64, count: usize, what: &str) -> Result<usize, FormatError> {
    if v < 1 || v as usize > count {
        return Err(bad(node, format!("{what} {v} is outside 1..={count}")));
    }
    Ok(v as usize - 1)
}

/// Element `e`'s range in a polygonal section's connectivity: from its
/// `ElementStartOffset` entries, or (without them, the CGNS 3 layout) from the
/// count before its nodes at `at`, which moves past it.
fn element_span(
    section: &Node,
    conn_node: &Node,
    conn: &[i64],
    offsets: &Option<Vec<i64>>,
    e: usize,
    at: &mut usize,
) -> Result<(usize, usize), FormatError> {
    let (start, end) = match offsets {
        Some(o) => match (o.get(e), o.get(e + 1)) {
            (Some(&a), Some(&b)) if a >= 0 && b >= 0 => (a as usize, b as usize),
            _ => return Err(bad(section, "ElementStartOffset too short or negative")),
        },
        None => {
            let n = *conn.get(*at).ok_or_else(|| bad(conn_node, "ends early"))?;
            let n = usize::try_from(n).map_err(|_| bad(conn_node, format!("a count of {n}")))?;
            *at += 1;
            (*at, at.saturating_add(n))
        }
    };
    if end > conn.len() || start > end {
        return Err(bad(conn_node, "ends early"));
    }
    *at = end;
    Ok((start, end))
}

/// A zone whose sections are each of one fixed type, numbered without overlap
/// (as most writers write them): its blocks, each section's connectivity turned
/// into point indices in place rather than a cell at a time. `None` for any other
/// zone, and for a section with anything wrong, which [`sections`] then reads
/// (and names).
fn simple_sections(
    zone: &Node,
    base: usize,
    npoints: usize,
) -> Result<Option<Vec<meshmorph_core::CellBlock>>, FormatError> {
    let mut found = Vec::new();
    for section in zone.by_label("Elements_t")? {
        let Some(&etype) = section.ints()?.first() else {
            return Ok(None);
        };
        let Some(t) = cell_type(etype).filter(|_| ![MIXED, NGON, NFACE].contains(&etype)) else {
            return Ok(None);
        };
        let Some(range) = section.child("ElementRange")? else {
            return Ok(None);
        };
        match range.ints()?.as_slice() {
            [a, b, ..] if a <= b && *a >= 1 => found.push((*a, *b, t, section)),
            _ => return Ok(None),
        }
    }
    found.sort_by_key(|s| s.0);
    if found.windows(2).any(|w| w[0].1 >= w[1].0) {
        return Ok(None);
    }
    // Blocks by type, in the order first met by number.
    let mut by_type: Vec<(CellType, Vec<usize>, Vec<u64>)> = Vec::new();
    for (first, last, t, section) in found {
        let Some(conn_node) = section.child("ElementConnectivity")? else {
            return Ok(None);
        };
        let per = t.node_count().unwrap_or(0);
        let count = (last - first + 1) as u64;
        let conn = conn_node.ints()?;
        if per == 0 || conn.len() as u64 != count.saturating_mul(per as u64) {
            return Ok(None);
        }
        if conn.iter().any(|&v| v < 1 || v as u64 > npoints as u64) {
            return Ok(None);
        }
        // i64 to usize of the same size: the allocation is reused.
        let mut nodes: Vec<usize> = conn.into_iter().map(|v| v as usize - 1 + base).collect();
        for cell in nodes.chunks_exact_mut(per) {
            to_vtk(t, cell);
        }
        let ids = (first as u64..=last as u64).collect::<Vec<_>>();
        match by_type.iter_mut().find(|(x, ..)| *x == t) {
            Some((_, c, i)) => {
                c.append(&mut nodes);
                i.extend(ids);
            }
            None => by_type.push((t, nodes, ids)),
        }
    }
    let mut blocks = Vec::new();
    for (t, conn, ids) in by_type {
        blocks.push(meshmorph_core::CellBlock::new(t, conn)?.with_ids(ids)?);
    }
    Ok(Some(blocks))
}

/// An unstructured zone's element sections.
fn sections(
    zone: &Node,
    base: usize,
    npoints: usize,
    cell_dim: i64,
) -> Result<ZoneElements, FormatError> {
    let mut out = ZoneElements::default();
    let mut nface_sections = Vec::new();
    for section in zone.by_label("Elements_t")? {
        let head = section.ints()?;
        let etype = *head
            .first()
            .ok_or_else(|| bad(&section, "no element type"))?;
        let range = section
            .child("ElementRange")?
            .ok_or_else(|| bad(&section, "no ElementRange"))?
            .ints()?;
        let (first, last) = match range.as_slice() {
            [a, b, ..] if a <= b && *a >= 1 => (*a, *b),
            _ => return Err(bad(&section, format!("ElementRange {range:?}"))),
        };
        let count = (last - first + 1) as usize;
        let conn_node = section
            .child("ElementConnectivity")?
            .ok_or_else(|| bad(&section, "no ElementConnectivity"))?;
        let conn = conn_node.ints()?;
        let offsets = match section.child("ElementStartOffset")? {
            Some(o) => Some(o.ints()?),
            None => None,
        };
        let point = |v: i64| index(&conn_node, v, npoints, "node").map(|p| p + base);
        match etype {
            NFACE => nface_sections.push((first, count, conn, offsets, conn_node, section)),
            NGON => {
                let mut at = 0usize;
                for e in 0..count {
                    let (start, end) =
                        element_span(&section, &conn_node, &conn, &offsets, e, &mut at)?;
                    let face: Vec<usize> = conn[start..end]
                        .iter()
                        .map(|&v| point(v))
                        .collect::<Result<_, _>>()?;
                    out.faces.insert(first + e as i64, face);
                }
            }
            _ => {
                let mut at = 0usize;
                for e in 0..count {
                    let (t, start) = if etype == MIXED {
                        let s = match &offsets {
                            Some(o) => *o
                                .get(e)
                                .ok_or_else(|| bad(&section, "ElementStartOffset too short"))?
                                as usize,
                            None => at,
                        };
                        let code = *conn.get(s).ok_or_else(|| bad(&conn_node, "ends early"))?;
                        let t = cell_type(code).ok_or_else(|| {
                            bad(
                                &section,
                                format!("element type {code} in MIXED is not read"),
                            )
                        })?;
                        (t, s + 1)
                    } else {
                        let t = cell_type(etype).ok_or_else(|| {
                            bad(&section, format!("element type {etype} is not read"))
                        })?;
                        (t, at)
                    };
                    let n = t.node_count().unwrap_or(0);
                    if start.checked_add(n).is_none_or(|end| end > conn.len()) {
                        return Err(bad(&conn_node, "ends early"));
                    }
                    let mut nodes: Vec<usize> = conn[start..start + n]
                        .iter()
                        .map(|&v| point(v))
                        .collect::<Result<_, _>>()?;
                    at = start + n;
                    to_vtk(t, &mut nodes);
                    let number = first + e as i64;
                    if t.dimension() as i64 == cell_dim {
                        out.volume.push(number);
                    }
                    out.cells.insert(number, ShellCell::Fixed(t, nodes));
                }
            }
        }
    }
    // NFACE_n: cells of NGON faces, a negative number a face turned inward.
    for (first, count, conn, offsets, conn_node, section) in nface_sections {
        let mut at = 0usize;
        for e in 0..count {
            let (start, end) = element_span(&section, &conn_node, &conn, &offsets, e, &mut at)?;
            let mut shell = Vec::with_capacity(end - start);
            for &f in &conn[start..end] {
                let face = out
                    .faces
                    .get(&f.abs())
                    .ok_or_else(|| bad(&conn_node, format!("face {f} is no NGON element")))?;
                shell.push(match f > 0 {
                    true => face.clone(),
                    false => face.iter().rev().copied().collect(),
                });
            }
            let cell = cell_from_shell(&shell, 3).ok_or_else(|| {
                bad(
                    &conn_node,
                    format!("cell {} does not close", first + e as i64),
                )
            })?;
            out.volume.push(first + e as i64);
            out.cells.insert(first + e as i64, cell);
        }
    }
    Ok(out)
}

/// Read a CGNS/HDF5 file: every base's every zone, points after the last zone's.
pub fn read_cgns(path: &Path) -> Result<(Mesh, Vec<String>), FormatError> {
    let file = hdf5::File::open(path).map_err(h5)?;
    let root = Node::open(file.group("/").map_err(h5)?)?;
    let mut notes = Vec::new();
    let mut points: Vec<[f64; 3]> = Vec::new();
    let mut blocks = Vec::new();
    let mut cell_sets: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    let mut point_sets: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    let mut total = 0usize;
    let mut structure = None;
    let mut zones_seen = 0usize;
    let bases = root.by_label("CGNSBase_t")?;
    if bases.is_empty() {
        return Err(FormatError::Unsupported(
            "no CGNSBase_t node: not a CGNS file".into(),
        ));
    }
    let zone_count: usize = bases
        .iter()
        .map(|b| b.by_label("Zone_t").map_or(0, |z| z.len()))
        .sum();
    for b in &bases {
        let dims = b.ints()?;
        let cell_dim = *dims.first().unwrap_or(&3);
        for zone in b.by_label("Zone_t")? {
            zones_seen += 1;
            let kind = match zone.child("ZoneType")? {
                Some(t) => t.string()?,
                None => "Unstructured".to_string(),
            };
            let size = zone.ints()?;
            let coords = zone
                .by_label("GridCoordinates_t")?
                .into_iter()
                .find(|g| g.name == "GridCoordinates")
                .ok_or_else(|| bad(&zone, "no GridCoordinates"))?;
            let mut xyz: [Vec<f64>; 3] = [Vec::new(), Vec::new(), Vec::new()];
            for (k, name) in ["CoordinateX", "CoordinateY", "CoordinateZ"]
                .iter()
                .enumerate()
            {
                if let Some(c) = coords.child(name)? {
                    xyz[k] = c.reals()?;
                }
            }
            let n = xyz[0].len();
            if xyz[1].len() != n || (!xyz[2].is_empty() && xyz[2].len() != n) {
                return Err(bad(&coords, "coordinate arrays of different lengths"));
            }
            let base = points.len();
            for i in 0..n {
                points.push([xyz[0][i], xyz[1][i], xyz[2].get(i).copied().unwrap_or(0.0)]);
            }
            let start = total;
            if kind == "Structured" {
                let d = (size.len() / 3).clamp(1, 3);
                let lattice: Vec<usize> = size
                    .iter()
                    .take(d)
                    .map(|&v| usize::try_from(v.max(1)).unwrap_or(usize::MAX))
                    .collect();
                let [ni, nj, nk] = [0, 1, 2].map(|k| *lattice.get(k).unwrap_or(&1));
                let points_claimed = ni.checked_mul(nj).and_then(|p| p.checked_mul(nk));
                if points_claimed != Some(n) {
                    return Err(bad(
                        &zone,
                        format!("a {ni} x {nj} x {nk} lattice of {n} points"),
                    ));
                }
                let block = lattice_block(base, [ni, nj, nk])?;
                total += block.len();
                blocks.push(block);
                if zone_count == 1 {
                    structure = Some([ni, nj, nk]);
                }
            } else {
                let zone_first = blocks.len();
                let elements = match simple_sections(&zone, base, n)? {
                    Some(zone_blocks) => {
                        blocks.extend(zone_blocks);
                        ZoneElements::default()
                    }
                    None => {
                        let elements = sections(&zone, base, n, cell_dim)?;
                        let mut groups = CellGroups::new();
                        for (number, cell) in elements.cells.iter() {
                            groups.push(cell.clone(), *number as u64);
                        }
                        blocks.extend(groups.into_blocks()?);
                        elements
                    }
                };
                let zone_cells: usize = blocks[zone_first..].iter().map(|b| b.len()).sum();
                // Where each element number went, for boundary conditions.
                let zbcs = zone.by_label("ZoneBC_t")?;
                let mut position: BTreeMap<i64, usize> = BTreeMap::new();
                if !zbcs.is_empty() {
                    let mut k = total;
                    for block in &blocks[zone_first..] {
                        for &id in block.ids().unwrap_or(&[]) {
                            position.insert(id as i64, k);
                            k += 1;
                        }
                    }
                }
                total += zone_cells;
                // Boundary conditions: vertices as point sets, faces (elements, or
                // NGON faces as new surface cells) as cell sets.
                let mut face_cells = CellGroups::new();
                let mut face_sets: Vec<(String, i64)> = Vec::new();
                for zbc in zbcs {
                    for bc in zbc.by_label("BC_t")? {
                        let location = match bc.child("GridLocation")? {
                            Some(l) => l.string()?,
                            None => "Vertex".to_string(),
                        };
                        let members: Vec<i64> = if let Some(r) = bc.child("PointRange")? {
                            // A range is two numbers in the file: no longer than
                            // the zone's points or elements, so that it is not an
                            // allocation of any size.
                            let most = n.max(zone_cells + elements.faces.len()) as i64;
                            match r.ints()?.as_slice() {
                                [a, b] if a <= b && b - a < most => (*a..=*b).collect(),
                                other => return Err(bad(&r, format!("PointRange {other:?}"))),
                            }
                        } else if let Some(l) = bc.child("PointList")? {
                            l.ints()?
                        } else {
                            continue;
                        };
                        let family = match bc.child("FamilyName")? {
                            Some(f) => Some(f.string()?),
                            None => None,
                        };
                        let names: Vec<String> =
                            std::iter::once(bc.name.clone()).chain(family).collect();
                        if location == "Vertex" {
                            let list: Vec<usize> = members
                                .iter()
                                .map(|&v| index(&bc, v, n, "vertex").map(|p| p + base))
                                .collect::<Result<_, _>>()?;
                            for name in &names {
                                point_sets.entry(name.clone()).or_default().extend(&list);
                            }
                            continue;
                        }
                        for &m in &members {
                            if let Some(&c) = position.get(&m) {
                                for name in &names {
                                    cell_sets.entry(name.clone()).or_default().push(c);
                                }
                            } else if let Some(face) = elements.faces.get(&m) {
                                face_cells.push(ShellCell::surface(face.clone()), m as u64);
                                for name in &names {
                                    face_sets.push((name.clone(), m));
                                }
                            } else {
                                return Err(bad(&bc, format!("element {m} is in no section")));
                            }
                        }
                    }
                }
                let mut face_position: BTreeMap<i64, usize> = BTreeMap::new();
                for block in face_cells.into_blocks()? {
                    for (k, &id) in block.ids().unwrap_or(&[]).iter().enumerate() {
                        face_position.entry(id as i64).or_insert(total + k);
                    }
                    total += block.len();
                    blocks.push(block);
                }
                for (name, m) in face_sets {
                    if let Some(&c) = face_position.get(&m) {
                        cell_sets.entry(name).or_default().push(c);
                    }
                }
            }
            if zone_count > 1 {
                cell_sets
                    .entry(zone.name.clone())
                    .or_default()
                    .extend(start..total);
            }
        }
    }
    if zones_seen > 1 && structure.is_none() && bases.iter().any(|_| false) {
        notes.push("several zones: read as one unstructured mesh".into());
    }
    for set in cell_sets.values_mut().chain(point_sets.values_mut()) {
        set.sort_unstable();
        set.dedup();
    }
    let mesh = Mesh::try_new(MeshParts {
        points,
        cells: blocks,
        cell_sets,
        point_sets,
        structure,
        ..MeshParts::default()
    })?;
    Ok((mesh, notes))
}

/// The cells of a lattice of points (i fastest): hexahedra, or quads for a flat
/// one, or lines.
fn lattice_block(
    base: usize,
    [ni, nj, nk]: [usize; 3],
) -> Result<meshmorph_core::CellBlock, FormatError> {
    let id = |i: usize, j: usize, k: usize| base + i + ni * (j + nj * k);
    let mut conn = Vec::new();
    let t = if nk > 1 {
        for k in 0..nk - 1 {
            for j in 0..nj - 1 {
                for i in 0..ni - 1 {
                    conn.extend([
                        id(i, j, k),
                        id(i + 1, j, k),
                        id(i + 1, j + 1, k),
                        id(i, j + 1, k),
                        id(i, j, k + 1),
                        id(i + 1, j, k + 1),
                        id(i + 1, j + 1, k + 1),
                        id(i, j + 1, k + 1),
                    ]);
                }
            }
        }
        CellType::Hexahedron
    } else if nj > 1 {
        for j in 0..nj - 1 {
            for i in 0..ni - 1 {
                conn.extend([
                    id(i, j, 0),
                    id(i + 1, j, 0),
                    id(i + 1, j + 1, 0),
                    id(i, j + 1, 0),
                ]);
            }
        }
        CellType::Quad
    } else {
        for i in 0..ni.saturating_sub(1) {
            conn.extend([id(i, 0, 0), id(i + 1, 0, 0)]);
        }
        CellType::Line
    };
    Ok(meshmorph_core::CellBlock::new(t, conn)?)
}
