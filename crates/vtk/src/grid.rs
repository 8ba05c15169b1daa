//! The data both VTK flavours hold, and its conversion to and from `core::Mesh`.
//!
//! Node ids travel as the point array `node_id` and element ids as the cell array
//! `element_id`; reading a file restores them as the mesh's ids, so a Nastran deck
//! converted to VTU and back keeps every id. Cells keep file order: each run of
//! cells of one type becomes one block.

use meshmorph_core::{
    names, CellBlock, CellType, Field, FieldValues, Mesh, MeshParts, PolyhedronFaces,
};

/// VTK's linear pixel and voxel, which the model holds as quad and hexahedron.
const VTK_PIXEL: u8 = 8;
const VTK_VOXEL: u8 = 11;

/// Cells as VTK lays them out.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VtkCells {
    pub types: Vec<u8>,
    /// `cells + 1` entries starting at 0.
    pub offsets: Vec<usize>,
    pub connectivity: Vec<usize>,
    /// For each cell, its faces when it is a polyhedron.
    pub faces: Vec<Option<Vec<Vec<usize>>>>,
}

impl VtkCells {
    /// Check what the mesh model will rely on: known cell types with the right
    /// node counts and point indices in range. The message names the cell.
    pub fn check(&self, points: usize) -> Result<(), String> {
        let n = self.types.len();
        if self.offsets.len() != n + 1 {
            return Err(format!(
                "{n} cell types but {} cells",
                self.offsets.len().saturating_sub(1)
            ));
        }
        for i in 0..n {
            let nodes = self
                .connectivity
                .get(self.offsets[i]..self.offsets[i + 1])
                .ok_or_else(|| format!("cell {i}: offsets run past the connectivity"))?;
            let vtk = self.types[i];
            let expected = match vtk {
                VTK_PIXEL => Some(4),
                VTK_VOXEL => Some(8),
                _ => CellType::from_vtk_id(vtk)
                    .ok_or_else(|| format!("cell {i}: VTK cell type {vtk} is not supported"))?
                    .node_count(),
            };
            if let Some(k) = expected.filter(|&k| k != nodes.len()) {
                return Err(format!(
                    "cell {i}: VTK cell type {vtk} has {k} nodes, this one {}",
                    nodes.len()
                ));
            }
            if let Some(&p) = nodes.iter().find(|&&p| p >= points) {
                return Err(format!(
                    "cell {i} refers to point {p}, but there are {points} points"
                ));
            }
        }
        Ok(())
    }
}

/// Points, cells and arrays of one dataset.
#[derive(Debug, Clone, Default)]
pub struct VtkGrid {
    pub points: Vec<[f64; 3]>,
    pub cells: VtkCells,
    pub point_data: Vec<Field>,
    pub cell_data: Vec<Field>,
}

fn take_field(fields: &mut Vec<Field>, name: &str) -> Option<Field> {
    let i = fields
        .iter()
        .position(|f| f.name == name && f.components == 1)?;
    Some(fields.remove(i))
}

fn as_ids(f: &Field) -> Option<Vec<u64>> {
    match &f.values {
        FieldValues::I64(v) => v.iter().map(|&x| u64::try_from(x).ok()).collect(),
        FieldValues::F64(v) => v
            .iter()
            .map(|&x| (x >= 0.0 && x.fract() == 0.0).then_some(x as u64))
            .collect(),
    }
}

impl VtkGrid {
    /// Build the mesh; errors are plain messages for the reader to locate.
    pub fn into_mesh(mut self) -> Result<Mesh, String> {
        let point_ids = take_field(&mut self.point_data, names::NODE_ID)
            .as_ref()
            .and_then(as_ids);
        let element_ids = take_field(&mut self.cell_data, names::ELEMENT_ID)
            .as_ref()
            .and_then(as_ids);
        let c = &self.cells;
        let n = c.types.len();
        if c.offsets.len() != n + 1 {
            return Err(format!(
                "{} cell types but {} offsets",
                n,
                c.offsets.len().saturating_sub(1)
            ));
        }
        let mut blocks = Vec::new();
        let mut run_type: Option<CellType> = None;
        let mut conn: Vec<usize> = Vec::new();
        let mut offsets: Vec<usize> = vec![0];
        let mut faces = PolyhedronFaces::default();
        let mut run_start = 0usize;
        let flush = |t: CellType,
                     conn: &mut Vec<usize>,
                     offsets: &mut Vec<usize>,
                     faces: &mut PolyhedronFaces,
                     start: usize,
                     end: usize,
                     blocks: &mut Vec<CellBlock>|
         -> Result<(), String> {
            let block = match t {
                CellType::Polygon => {
                    CellBlock::polygons(std::mem::take(conn), std::mem::replace(offsets, vec![0]))
                }
                CellType::Polyhedron => {
                    conn.clear();
                    *offsets = vec![0];
                    CellBlock::polyhedra(std::mem::take(faces))
                }
                _ => CellBlock::new(t, std::mem::take(conn)),
            }
            .map_err(|e| e.to_string())?;
            let block = match &element_ids {
                Some(ids) => block
                    .with_ids(ids[start..end].to_vec())
                    .map_err(|e| e.to_string())?,
                None => block,
            };
            blocks.push(block);
            Ok(())
        };
        for i in 0..n {
            let (a, b) = (c.offsets[i], c.offsets[i + 1]);
            let nodes = c
                .connectivity
                .get(a..b)
                .ok_or("cell offsets run past the connectivity")?;
            let vtk = c.types[i];
            let t = match vtk {
                VTK_PIXEL => CellType::Quad,
                VTK_VOXEL => CellType::Hexahedron,
                _ => CellType::from_vtk_id(vtk)
                    .ok_or_else(|| format!("cell {i}: VTK cell type {vtk} is not supported"))?,
            };
            if let Some(k) = t.node_count() {
                if nodes.len() != k {
                    return Err(format!(
                        "cell {i}: a {t} has {k} nodes, this one {}",
                        nodes.len()
                    ));
                }
            }
            if run_type.is_some_and(|r| r != t) {
                if let Some(r) = run_type {
                    flush(
                        r,
                        &mut conn,
                        &mut offsets,
                        &mut faces,
                        run_start,
                        i,
                        &mut blocks,
                    )?;
                }
                run_start = i;
            }
            run_type = Some(t);
            match vtk {
                VTK_PIXEL => conn.extend([nodes[0], nodes[1], nodes[3], nodes[2]]),
                VTK_VOXEL => conn.extend([0, 1, 3, 2, 4, 5, 7, 6].map(|k| nodes[k])),
                _ => conn.extend_from_slice(nodes),
            }
            match t {
                CellType::Polygon => offsets.push(conn.len()),
                CellType::Polyhedron => {
                    let cell_faces = c
                        .faces
                        .get(i)
                        .and_then(|f| f.as_ref())
                        .ok_or_else(|| format!("cell {i}: a polyhedron without faces"))?;
                    if faces.face_offsets.is_empty() {
                        faces.face_offsets.push(0);
                        faces.cell_face_offsets.push(0);
                    }
                    for f in cell_faces {
                        faces.face_connectivity.extend_from_slice(f);
                        faces.face_offsets.push(faces.face_connectivity.len());
                    }
                    faces.cell_face_offsets.push(faces.face_offsets.len() - 1);
                }
                _ => {}
            }
        }
        if let Some(r) = run_type {
            flush(
                r,
                &mut conn,
                &mut offsets,
                &mut faces,
                run_start,
                n,
                &mut blocks,
            )?;
        }
        Mesh::try_new(MeshParts {
            points: self.points,
            point_ids,
            cells: blocks,
            point_data: self.point_data,
            cell_data: self.cell_data,
            ..MeshParts::default()
        })
        .map_err(|e| e.to_string())
    }

    /// The VTK layout of a mesh, with ids added as `node_id` / `element_id` arrays.
    pub fn from_mesh(mesh: &Mesh) -> VtkGrid {
        let mut cells = VtkCells {
            offsets: vec![0],
            ..VtkCells::default()
        };
        let any_poly = mesh
            .cells()
            .iter()
            .any(|b| b.cell_type() == CellType::Polyhedron);
        for b in mesh.cells() {
            let t = b.cell_type().vtk_id();
            for i in 0..b.len() {
                cells.types.push(t);
                cells.connectivity.extend_from_slice(b.cell(i));
                cells.offsets.push(cells.connectivity.len());
                if any_poly {
                    cells.faces.push(
                        b.faces()
                            .map(|f| f.cell_faces(i).map(<[usize]>::to_vec).collect()),
                    );
                }
            }
        }
        let mut point_data = Vec::new();
        if let Some(ids) = mesh.point_ids() {
            point_data.push(Field::i64(
                names::NODE_ID,
                1,
                ids.iter().map(|&i| i as i64).collect(),
            ));
        }
        point_data.extend(mesh.point_data().iter().cloned());
        let mut cell_data = Vec::new();
        if let Some(ids) = mesh.element_ids() {
            cell_data.push(Field::i64(
                names::ELEMENT_ID,
                1,
                ids.iter().map(|&i| i as i64).collect(),
            ));
        }
        cell_data.extend(mesh.cell_data().iter().cloned());
        VtkGrid {
            points: mesh.points().to_vec(),
            cells,
            point_data,
            cell_data,
        }
    }
}
