//! The data both VTK flavours hold, and its conversion to and from `core::Mesh`.
//!
//! Node ids travel as the point array `node_id` and element ids as the cell array
//! `element_id`; reading a file restores them as the mesh's ids, so a Nastran deck
//! converted to VTU and back keeps every id. Cells keep file order: each run of
//! cells of one type becomes one block.

use meshmorph_core::{
    names, CellBlock, CellType, Field, FieldValues, Mesh, MeshParts, PolyhedronFaces,
};
use rayon::prelude::*;

use crate::sets;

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

/// VTK's composite and prism cells, which the model holds split or as polyhedra.
const VTK_POLY_VERTEX: u8 = 2;
const VTK_POLY_LINE: u8 = 4;
const VTK_TRIANGLE_STRIP: u8 = 6;
const VTK_PENTAGONAL_PRISM: u8 = 15;
const VTK_HEXAGONAL_PRISM: u8 = 16;

/// How the reader turned a VTK cell the model has no type for into the model's
/// cells, as a note for the user (`None`: no such cell).
pub fn composite_note(split: &[(&str, usize, &str, usize)]) -> Option<String> {
    let parts: Vec<String> = split
        .iter()
        .filter(|(_, cells, _, _)| *cells > 0)
        .map(|(what, cells, into, pieces)| {
            let s = if *cells == 1 { "" } else { "s" };
            format!("{cells} {what} cell{s} as {pieces} {into}")
        })
        .collect();
    (!parts.is_empty()).then(|| format!("split {}", parts.join(", ")))
}

/// Nodes per cell by VTK type id: `Some(n)` fixed, `Some(0)` variable (polygon,
/// polyhedron), `None` for types the model does not hold.
fn node_counts() -> [Option<usize>; 256] {
    let mut table = [None; 256];
    for t in CellType::ALL {
        table[t.vtk_id() as usize] = Some(t.node_count().unwrap_or(0));
    }
    table[VTK_PIXEL as usize] = Some(4);
    table[VTK_VOXEL as usize] = Some(8);
    table
}

impl VtkCells {
    /// Split poly-vertices, poly-lines and triangle strips into vertices, segments
    /// and triangles, and turn pentagonal and hexagonal prisms into polyhedra (two
    /// caps and a quad per side, outward as VTK lists them), since the model has
    /// no such cells. Returns, when anything changed, the cell each new cell came
    /// from (to repeat cell data) and a note saying what was done.
    pub fn split_composite(&mut self) -> Option<(Vec<usize>, String)> {
        let composite = |t: u8| {
            matches!(
                t,
                VTK_POLY_VERTEX
                    | VTK_POLY_LINE
                    | VTK_TRIANGLE_STRIP
                    | VTK_PENTAGONAL_PRISM
                    | VTK_HEXAGONAL_PRISM
            )
        };
        if !self.types.iter().any(|&t| composite(t)) || self.offsets.len() != self.types.len() + 1 {
            return None;
        }
        let mut out = VtkCells {
            offsets: vec![0],
            ..VtkCells::default()
        };
        let mut source = Vec::with_capacity(self.types.len());
        fn push(out: &mut VtkCells, t: u8, nodes: &[usize], faces: Option<Vec<Vec<usize>>>) {
            out.types.push(t);
            out.connectivity.extend_from_slice(nodes);
            out.offsets.push(out.connectivity.len());
            out.faces.push(faces);
        }
        // (cells, pieces) per kind: poly-vertex, poly-line, strip, prism.
        let mut counts = [(0usize, 0usize); 4];
        for (i, &t) in self.types.iter().enumerate() {
            let cell = self
                .connectivity
                .get(self.offsets[i]..self.offsets[i + 1])?;
            let before = out.types.len();
            let kind = match t {
                VTK_POLY_VERTEX => {
                    for &p in cell {
                        push(&mut out, CellType::Vertex.vtk_id(), &[p], None);
                    }
                    Some(0)
                }
                VTK_POLY_LINE => {
                    for w in cell.windows(2) {
                        push(&mut out, CellType::Line.vtk_id(), w, None);
                    }
                    Some(1)
                }
                VTK_TRIANGLE_STRIP => {
                    for k in 0..cell.len().saturating_sub(2) {
                        let tri = if k % 2 == 0 {
                            [cell[k], cell[k + 1], cell[k + 2]]
                        } else {
                            [cell[k + 1], cell[k], cell[k + 2]]
                        };
                        push(&mut out, CellType::Triangle.vtk_id(), &tri, None);
                    }
                    Some(2)
                }
                VTK_PENTAGONAL_PRISM | VTK_HEXAGONAL_PRISM
                    if cell.len() == 2 * (t as usize - 10) =>
                {
                    let n = t as usize - 10;
                    let mut faces = vec![
                        (0..n).rev().map(|k| cell[k]).collect::<Vec<_>>(),
                        cell[n..].to_vec(),
                    ];
                    for k in 0..n {
                        let j = (k + 1) % n;
                        faces.push(vec![cell[k], cell[j], cell[n + j], cell[n + k]]);
                    }
                    push(&mut out, CellType::Polyhedron.vtk_id(), cell, Some(faces));
                    Some(3)
                }
                // Anything else (a prism of the wrong size included, for the check
                // to name) is kept as it is.
                _ => {
                    let faces = self.faces.get(i).cloned().flatten();
                    push(&mut out, t, cell, faces);
                    None
                }
            };
            source.extend(std::iter::repeat_n(i, out.types.len() - before));
            if let Some(k) = kind {
                counts[k].0 += 1;
                counts[k].1 += out.types.len() - before;
            }
        }
        *self = out;
        let note = composite_note(&[
            ("poly-vertex", counts[0].0, "vertex cells", counts[0].1),
            ("poly-line", counts[1].0, "lines", counts[1].1),
            ("triangle strip", counts[2].0, "triangles", counts[2].1),
            (
                "pentagonal or hexagonal prism",
                counts[3].0,
                "polyhedra",
                counts[3].1,
            ),
        ])
        .unwrap_or_default();
        Some((source, note))
    }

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
        // Parallel passes (a million-cell file's checks are a tenth of its read
        // otherwise); the culprit is looked for only when there is one.
        if self.offsets.last().copied() != Some(self.connectivity.len())
            || self.offsets.par_windows(2).any(|w| w[0] > w[1])
        {
            return Err("cell offsets do not match the connectivity".into());
        }
        let table = node_counts();
        let wrong = |(&vtk, w): (&u8, &[usize])| match table[vtk as usize] {
            None => true,
            Some(k) => k != 0 && k != w[1] - w[0],
        };
        if self
            .types
            .par_iter()
            .zip(self.offsets.par_windows(2))
            .any(wrong)
        {
            for (i, (&vtk, w)) in self.types.iter().zip(self.offsets.windows(2)).enumerate() {
                let count = w[1] - w[0];
                match table[vtk as usize] {
                    None => return Err(format!("cell {i}: VTK cell type {vtk} is not supported")),
                    Some(k) if k != 0 && k != count => {
                        return Err(format!(
                            "cell {i}: VTK cell type {vtk} has {k} nodes, this one {count}"
                        ));
                    }
                    _ => {}
                }
            }
        }
        if self
            .connectivity
            .par_iter()
            .copied()
            .max()
            .is_some_and(|m| m >= points)
        {
            let at = self
                .connectivity
                .iter()
                .position(|&p| p >= points)
                .unwrap_or(0);
            let cell = self.offsets.partition_point(|&o| o <= at).saturating_sub(1);
            let p = self.connectivity[at];
            return Err(format!(
                "cell {cell} refers to point {p}, but there are {points} points"
            ));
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
    /// The cells passed [`VtkCells::check`] for these points (the readers check
    /// where they can locate an error; `into_mesh` checks what was not).
    pub checked: bool,
    /// A structured grid's point lattice `[ni, nj, nk]` (its cells are then
    /// [`structured_cells`]).
    pub structure: Option<[usize; 3]>,
    /// What the reader did that a user should hear of (cells split).
    pub notes: Vec<String>,
    /// The dataset's FieldData string arrays (set names, see [`crate::sets`]).
    pub string_tables: Vec<(String, Vec<String>)>,
}

/// The most lattice points a file of `file_len` bytes may describe without
/// holding them (an image's points are computed from its origin and spacing): a
/// file asking for more is refused rather than filling memory.
pub fn lattice_limit(file_len: usize) -> usize {
    file_len.saturating_mul(8).max(1 << 24)
}

/// How many points a lattice of `dims` has, refused past `limit`.
pub fn lattice_size(dims: [usize; 3], limit: usize) -> Result<usize, String> {
    dims.iter()
        .try_fold(1usize, |p, &d| p.checked_mul(d))
        .filter(|&n| n <= limit)
        .ok_or_else(|| {
            format!(
                "a lattice of {} x {} x {} points is more than this file can describe ({limit} at most)",
                dims[0], dims[1], dims[2]
            )
        })
}

/// The points of a rectilinear grid (i fastest): every combination of the
/// three coordinate lists.
pub fn rectilinear_points(x: &[f64], y: &[f64], z: &[f64]) -> Vec<[f64; 3]> {
    let mut points = Vec::with_capacity(x.len() * y.len() * z.len());
    for &c in z {
        for &b in y {
            for &a in x {
                points.push([a, b, c]);
            }
        }
    }
    points
}

/// The points of an image (VTK's `vtkImageData`, i fastest): `origin +
/// direction * (index * spacing)`, with `index` counted from the extent's `start`
/// and `direction` row-major.
pub fn image_points(
    dims: [usize; 3],
    start: [i64; 3],
    origin: [f64; 3],
    spacing: [f64; 3],
    direction: [f64; 9],
) -> Vec<[f64; 3]> {
    if dims.contains(&0) {
        // No point; and no loop over the other axes, which may be huge.
        return Vec::new();
    }
    let mut points = Vec::with_capacity(dims[0] * dims[1] * dims[2]);
    for k in 0..dims[2] {
        for j in 0..dims[1] {
            for i in 0..dims[0] {
                let ijk = [
                    i as i64 + start[0],
                    j as i64 + start[1],
                    k as i64 + start[2],
                ];
                let v: [f64; 3] = std::array::from_fn(|a| ijk[a] as f64 * spacing[a]);
                points.push(std::array::from_fn(|r| {
                    origin[r] + (0..3).map(|c| direction[3 * r + c] * v[c]).sum::<f64>()
                }));
            }
        }
    }
    points
}

/// The identity, VTK's default image direction.
pub const IDENTITY: [f64; 9] = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0];

/// The cells of a structured grid of `dims` points (i fastest): hexahedra when all
/// three directions have more than one point, quads over the two that do, lines
/// along the one that does.
pub fn structured_cells(dims: [usize; 3]) -> VtkCells {
    let at = |i: usize, j: usize, k: usize| i + dims[0] * (j + dims[1] * k);
    let axes: Vec<usize> = (0..3).filter(|&a| dims[a] > 1).collect();
    let mut cells = VtkCells {
        offsets: vec![0],
        ..VtkCells::default()
    };
    // A direction of no points is a lattice of no points, and so of no cells
    // (found by cargo fuzz: DIMENSIONS 0 3 400000000000 with no points passed the
    // point count and built 10^12 quads).
    if dims.contains(&0) {
        return cells;
    }
    let mut push = |t: u8, nodes: &[usize]| {
        cells.types.push(t);
        cells.connectivity.extend_from_slice(nodes);
        cells.offsets.push(cells.connectivity.len());
    };
    let step = |a: usize| -> [usize; 3] {
        let mut s = [0; 3];
        s[a] = 1;
        s
    };
    let cell_count = |d: usize| dims[d].saturating_sub(1);
    match axes.len() {
        3 => {
            for k in 0..cell_count(2) {
                for j in 0..cell_count(1) {
                    for i in 0..cell_count(0) {
                        push(
                            CellType::Hexahedron.vtk_id(),
                            &[
                                at(i, j, k),
                                at(i + 1, j, k),
                                at(i + 1, j + 1, k),
                                at(i, j + 1, k),
                                at(i, j, k + 1),
                                at(i + 1, j, k + 1),
                                at(i + 1, j + 1, k + 1),
                                at(i, j + 1, k + 1),
                            ],
                        );
                    }
                }
            }
        }
        2 => {
            let (a, b) = (axes[0], axes[1]);
            let (sa, sb) = (step(a), step(b));
            for v in 0..cell_count(b) {
                for u in 0..cell_count(a) {
                    let mut base = [0; 3];
                    base[a] = u;
                    base[b] = v;
                    let node = |da: usize, db: usize| {
                        at(
                            base[0] + da * sa[0] + db * sb[0],
                            base[1] + da * sa[1] + db * sb[1],
                            base[2] + da * sa[2] + db * sb[2],
                        )
                    };
                    push(
                        CellType::Quad.vtk_id(),
                        &[node(0, 0), node(1, 0), node(1, 1), node(0, 1)],
                    );
                }
            }
        }
        1 => {
            let a = axes[0];
            let sa = step(a);
            for u in 0..cell_count(a) {
                let mut p = [0; 3];
                p[a] = u;
                push(
                    CellType::Line.vtk_id(),
                    &[
                        at(p[0], p[1], p[2]),
                        at(p[0] + sa[0], p[1] + sa[1], p[2] + sa[2]),
                    ],
                );
            }
        }
        _ => {}
    }
    cells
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
    /// Build the mesh; errors are plain messages for the reader to locate. Runs of
    /// one fixed-size type become blocks by moving (one run: the whole array) or
    /// slicing the connectivity, not cell by cell.
    pub fn into_mesh(mut self) -> Result<Mesh, String> {
        // Ids that are no ids (negative, fractional) stay an ordinary array, so that
        // a writer that needs ids (Nastran) can say which value it cannot use
        // instead of numbering the points anew.
        let ids_of = |fields: &mut Vec<Field>, name: &str| match take_field(fields, name) {
            Some(f) => match as_ids(&f) {
                Some(ids) => Some(ids),
                None => {
                    fields.push(f);
                    None
                }
            },
            None => None,
        };
        let point_ids = ids_of(&mut self.point_data, names::NODE_ID);
        let element_ids = ids_of(&mut self.cell_data, names::ELEMENT_ID);
        if !self.checked {
            self.cells.check(self.points.len())?;
        }
        let n = self.cells.types.len();
        let mut runs: Vec<(usize, usize)> = Vec::new();
        let mut start = 0;
        for i in 1..=n {
            if i == n || self.cells.types[i] != self.cells.types[start] {
                runs.push((start, i));
                start = i;
            }
        }
        let single = runs.len() == 1;
        let mut blocks = Vec::with_capacity(runs.len());
        for (s, e) in runs {
            let vtk = self.cells.types[s];
            let c = &self.cells;
            let block = match vtk {
                VTK_PIXEL | VTK_VOXEL => {
                    let (t, order): (CellType, &[usize]) = if vtk == VTK_PIXEL {
                        (CellType::Quad, &[0, 1, 3, 2])
                    } else {
                        (CellType::Hexahedron, &[0, 1, 3, 2, 4, 5, 7, 6])
                    };
                    let mut conn = Vec::with_capacity((e - s) * order.len());
                    for i in s..e {
                        let nodes = &c.connectivity[c.offsets[i]..c.offsets[i + 1]];
                        conn.extend(order.iter().map(|&k| nodes[k]));
                    }
                    CellBlock::new(t, conn)
                }
                _ => {
                    let t = CellType::from_vtk_id(vtk)
                        .ok_or_else(|| format!("VTK cell type {vtk} is not supported"))?;
                    let slice = c.offsets[s]..c.offsets[e];
                    match t {
                        CellType::Polygon => CellBlock::polygons(
                            c.connectivity[slice.clone()].to_vec(),
                            c.offsets[s..=e].iter().map(|&o| o - c.offsets[s]).collect(),
                        ),
                        CellType::Polyhedron => {
                            let mut faces = PolyhedronFaces {
                                face_offsets: vec![0],
                                cell_face_offsets: vec![0],
                                ..PolyhedronFaces::default()
                            };
                            for i in s..e {
                                let cell_faces =
                                    c.faces.get(i).and_then(|f| f.as_ref()).ok_or_else(|| {
                                        format!("cell {i}: a polyhedron without faces")
                                    })?;
                                for f in cell_faces {
                                    faces.face_connectivity.extend_from_slice(f);
                                    faces.face_offsets.push(faces.face_connectivity.len());
                                }
                                faces.cell_face_offsets.push(faces.face_offsets.len() - 1);
                            }
                            CellBlock::polyhedra(faces)
                        }
                        _ if single => {
                            CellBlock::new(t, std::mem::take(&mut self.cells.connectivity))
                        }
                        _ => CellBlock::new(t, c.connectivity[slice].to_vec()),
                    }
                }
            }
            .map_err(|e| e.to_string())?;
            let block = match &element_ids {
                Some(ids) => block
                    .with_ids(ids[s..e].to_vec())
                    .map_err(|e| e.to_string())?,
                None => block,
            };
            blocks.push(block);
        }
        let point_sets = sets::decode(&mut self.point_data, &self.string_tables, sets::POINT_SET);
        let cell_sets = sets::decode(&mut self.cell_data, &self.string_tables, sets::CELL_SET);
        Mesh::try_new(MeshParts {
            points: self.points,
            point_ids,
            cells: blocks,
            point_data: self.point_data,
            cell_data: self.cell_data,
            point_sets,
            cell_sets,
            structure: self.structure,
        })
        .map_err(|e| e.to_string())
    }

    /// The VTK layout of a mesh, with ids added as `node_id` / `element_id` arrays.
    pub fn from_mesh(mesh: &Mesh) -> VtkGrid {
        VtkGrid::from_mesh_with(mesh, sets::mesh_layers(mesh))
    }

    /// [`VtkGrid::from_mesh`] with the sets laid out in `layers` (the mesh's own
    /// sets are not used; see [`crate::vtu_writer::write_vtu_with`]).
    pub fn from_mesh_with(mesh: &Mesh, layers: sets::Layers) -> VtkGrid {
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
        let mut string_tables = Vec::new();
        for (layers, data) in [
            (layers.points, &mut point_data),
            (layers.cells, &mut cell_data),
        ] {
            for layer in layers {
                data.push(layer.array);
                string_tables.push(layer.table);
            }
        }
        VtkGrid {
            string_tables,
            points: mesh.points().to_vec(),
            cells,
            point_data,
            cell_data,
            checked: true,
            structure: mesh.structure(),
            notes: Vec::new(),
        }
    }
}
