//! Writing a [`Mesh`] as CGNS/HDF5: one base, one unstructured zone, a section
//! per cell block, and a boundary condition (of its own family) per cell set of
//! boundary cells.

use std::path::Path;

use meshmorph_core::{FormatError, Mesh};

use crate::elements::{code, to_cgns};
use crate::tree::{create, h5, Data};

/// Write `mesh` to `path`, a scratch file in a private temporary folder: HDF5
/// writes only to a file it can seek in, so [`crate::CgnsFormat`] writes here and
/// then copies the bytes into the run's output (the one write path). What the
/// writer left out is returned, for the caller to say.
pub(crate) fn write_scratch(mesh: &Mesh, path: &Path) -> Result<Vec<String>, FormatError> {
    let mut notes = Vec::new();
    let dim = mesh.dimension().max(1) as i32;
    let npoints = mesh.points().len();
    if npoints >= i32::MAX as usize || mesh.cell_count() >= i32::MAX as usize {
        return Err(FormatError::Unsupported(
            "more than 2^31 points or cells: not written as 32-bit CGNS".into(),
        ));
    }
    let file = hdf5::File::create(path).map_err(h5)?;
    let root = file.group("/").map_err(h5)?;
    // The root's own attributes and the two datasets the CGNS library looks for.
    for (attr, value) in [
        ("name", "HDF5 MotherNode"),
        ("label", "Root Node of HDF5 File"),
    ] {
        let v = hdf5::types::FixedAscii::<33>::from_ascii(value.as_bytes())
            .map_err(|e| FormatError::Unsupported(e.to_string()))?;
        root.new_attr::<hdf5::types::FixedAscii<33>>()
            .create(attr)
            .map_err(h5)?
            .write_scalar(&v)
            .map_err(h5)?;
    }
    let mt = hdf5::types::FixedAscii::<3>::from_ascii(b"MT")
        .map_err(|e| FormatError::Unsupported(e.to_string()))?;
    root.new_attr::<hdf5::types::FixedAscii<3>>()
        .create("type")
        .map_err(h5)?
        .write_scalar(&mt)
        .map_err(h5)?;
    let (major, minor, release) = hdf5::library_version();
    for (name, text) in [
        (" format", "IEEE_LITTLE_64".to_string()),
        (
            " hdf5version",
            format!("HDF5 Version {major}.{minor}.{release}"),
        ),
    ] {
        let mut bytes: Vec<i8> = text.bytes().map(|b| b as i8).collect();
        bytes.resize(33.max(bytes.len() + 1), 0);
        root.new_dataset::<i8>()
            .shape([bytes.len()])
            .create(name)
            .map_err(h5)?
            .write_raw(&bytes)
            .map_err(h5)?;
    }
    create(
        &root,
        "CGNSLibraryVersion",
        "CGNSLibraryVersion_t",
        Data::R4(&[3.4], &[1]),
    )?;
    let base = create(&root, "Base", "CGNSBase_t", Data::I4(&[dim, 3], &[2]))?;
    // Cells written: the blocks CGNS has a type for.
    let mut written: Vec<(usize, i64)> = Vec::new();
    let mut volume = 0i32;
    for (b, block) in mesh.cells().iter().enumerate() {
        match code(block.cell_type()) {
            Some(c) => {
                written.push((b, c));
                if block.cell_type().dimension() as i32 == dim {
                    volume += block.len() as i32;
                }
            }
            None => notes.push(format!(
                "{} {} cells not written (no CGNS section type for them)",
                block.len(),
                block.cell_type()
            )),
        }
    }
    let zone = create(
        &base,
        "Zone",
        "Zone_t",
        Data::I4(&[npoints as i32, volume, 0], &[3, 1]),
    )?;
    create(&zone, "ZoneType", "ZoneType_t", Data::C1("Unstructured"))?;
    let coords = create(&zone, "GridCoordinates", "GridCoordinates_t", Data::None)?;
    for (k, name) in ["CoordinateX", "CoordinateY", "CoordinateZ"]
        .iter()
        .enumerate()
    {
        let v: Vec<f64> = mesh.points().iter().map(|p| p[k]).collect();
        create(&coords, name, "DataArray_t", Data::R8(&v, &[v.len()]))?;
    }
    // Element numbers: 1, 2, ... through the written blocks in order.
    let mut number = vec![0i32; mesh.cell_count()];
    let mut first_of_block = vec![0usize; mesh.cells().len()];
    let mut g = 0usize;
    for (b, block) in mesh.cells().iter().enumerate() {
        first_of_block[b] = g;
        g += block.len();
    }
    let mut next = 1i32;
    for (k, &(b, c)) in written.iter().enumerate() {
        let block = &mesh.cells()[b];
        let mut conn: Vec<i32> = Vec::with_capacity(block.connectivity().len());
        for (i, cell) in block.iter().enumerate() {
            let mut nodes = cell.to_vec();
            to_cgns(block.cell_type(), &mut nodes);
            conn.extend(nodes.iter().map(|&p| p as i32 + 1));
            number[first_of_block[b] + i] = next + i as i32;
        }
        let name = format!("{}_{}", block.cell_type().name(), k + 1);
        let section = create(&zone, &name, "Elements_t", Data::I4(&[c as i32, 0], &[2]))?;
        let last = next + block.len() as i32 - 1;
        create(
            &section,
            "ElementRange",
            "IndexRange_t",
            Data::I4(&[next, last], &[2]),
        )?;
        create(
            &section,
            "ElementConnectivity",
            "DataArray_t",
            Data::I4(&conn, &[conn.len()]),
        )?;
        next = last + 1;
    }
    // Boundary conditions: cell sets of boundary cells, each its own family.
    let boundary: Vec<(&String, Vec<i32>)> = mesh
        .cell_sets()
        .iter()
        .filter_map(|(name, cells)| {
            let list: Vec<i32> = cells.iter().map(|&c| number[c]).collect();
            let is_boundary = cells.iter().all(|&c| {
                let b = mesh
                    .cells()
                    .iter()
                    .enumerate()
                    .rposition(|(k, _)| first_of_block[k] <= c)
                    .unwrap_or(0);
                mesh.cells()[b].cell_type().dimension() as i32 == dim - 1
            });
            (is_boundary && !list.is_empty() && list.iter().all(|&n| n > 0)).then_some((name, list))
        })
        .collect();
    if !boundary.is_empty() {
        let zbc = create(&zone, "ZoneBC", "ZoneBC_t", Data::None)?;
        let location = if dim == 3 { "FaceCenter" } else { "EdgeCenter" };
        for (name, list) in &boundary {
            let name: String = name.chars().take(32).collect();
            let bc = create(&zbc, &name, "BC_t", Data::C1("FamilySpecified"))?;
            create(
                &bc,
                "PointList",
                "IndexArray_t",
                Data::I4(list, &[list.len(), 1]),
            )?;
            create(&bc, "GridLocation", "GridLocation_t", Data::C1(location))?;
            create(&bc, "FamilyName", "FamilyName_t", Data::C1(&name))?;
            create(&base, &name, "Family_t", Data::None)
                .or_else(|_| base.group(&name).map_err(h5))?;
        }
    }
    if !mesh.point_sets().is_empty() {
        notes.push(format!(
            "{} point sets not written (CGNS boundary conditions are written from cell sets)",
            mesh.point_sets().len()
        ));
    }
    file.flush().map_err(h5)?;
    Ok(notes)
}
