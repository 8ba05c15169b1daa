//! The mesh: points, cell blocks, fields and named sets, validated on construction.

use std::collections::BTreeMap;

use crate::{CellBlock, CellType, Field, MeshError};

/// Everything needed to build a [`Mesh`]; [`Mesh::try_new`] checks it.
#[derive(Debug, Clone, Default)]
pub struct MeshParts {
    pub points: Vec<[f64; 3]>,
    pub point_ids: Option<Vec<u64>>,
    pub cells: Vec<CellBlock>,
    pub point_data: Vec<Field>,
    /// Over all cells, in block order.
    pub cell_data: Vec<Field>,
    /// Named point sets, as point indices.
    pub point_sets: BTreeMap<String, Vec<usize>>,
    /// Named cell sets, as global cell indices (block order).
    pub cell_sets: BTreeMap<String, Vec<usize>>,
    /// The point lattice of a structured grid, `[ni, nj, nk]`: points ordered with i
    /// fastest, then j, then k (VTK's order), `ni * nj * nk` of them.
    pub structure: Option<[usize; 3]>,
}

/// An unstructured mesh. Fields are private so that every `Mesh` satisfies the
/// invariants checked by [`Mesh::try_new`]: cells refer to existing points, ids and
/// fields have one entry per entity, sets index existing entities, and coordinates
/// are finite.
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    points: Vec<[f64; 3]>,
    point_ids: Option<Vec<u64>>,
    cells: Vec<CellBlock>,
    point_data: Vec<Field>,
    cell_data: Vec<Field>,
    point_sets: BTreeMap<String, Vec<usize>>,
    cell_sets: BTreeMap<String, Vec<usize>>,
    structure: Option<[usize; 3]>,
}

impl Mesh {
    /// Check `parts` and build the mesh.
    pub fn try_new(parts: MeshParts) -> Result<Mesh, MeshError> {
        let MeshParts {
            points,
            point_ids,
            cells,
            point_data,
            cell_data,
            point_sets,
            cell_sets,
            structure,
        } = parts;
        let npoints = points.len();
        if let Some(dims) = structure {
            if dims.iter().try_fold(1usize, |p, &d| p.checked_mul(d)) != Some(npoints) {
                return Err(MeshError::StructureSize {
                    dims,
                    points: npoints,
                });
            }
        }
        if let Some(index) = points.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(MeshError::NonFiniteCoordinate { index });
        }
        if let Some(ids) = &point_ids {
            if ids.len() != npoints {
                return Err(MeshError::IdsLength {
                    what: "point",
                    len: ids.len(),
                    expected: npoints,
                });
            }
        }
        for (block, b) in cells.iter().enumerate() {
            if let Some(index) = b.max_index().filter(|&m| m >= npoints) {
                return Err(MeshError::PointOutOfRange {
                    block,
                    cell_type: b.cell_type(),
                    index,
                    points: npoints,
                });
            }
        }
        let ncells: usize = cells.iter().map(CellBlock::len).sum();
        for (fields, entities) in [(&point_data, npoints), (&cell_data, ncells)] {
            for f in fields {
                if f.components == 0 || f.values.len() != f.components * entities {
                    return Err(MeshError::FieldLength {
                        name: f.name.clone(),
                        len: f.values.len(),
                        components: f.components,
                        entities,
                    });
                }
            }
        }
        for (what, sets, count) in [
            ("point", &point_sets, npoints),
            ("cell", &cell_sets, ncells),
        ] {
            for (name, members) in sets {
                if let Some(&index) = members.iter().find(|&&i| i >= count) {
                    return Err(MeshError::SetOutOfRange {
                        what,
                        name: name.clone(),
                        index,
                        count,
                    });
                }
            }
        }
        Ok(Mesh {
            points,
            point_ids,
            cells,
            point_data,
            cell_data,
            point_sets,
            cell_sets,
            structure,
        })
    }

    /// Take the mesh apart (to change it and build a new one).
    pub fn into_parts(self) -> MeshParts {
        MeshParts {
            points: self.points,
            point_ids: self.point_ids,
            cells: self.cells,
            point_data: self.point_data,
            cell_data: self.cell_data,
            point_sets: self.point_sets,
            cell_sets: self.cell_sets,
            structure: self.structure,
        }
    }

    /// The point lattice when the mesh is a structured grid (see [`MeshParts`]).
    pub fn structure(&self) -> Option<[usize; 3]> {
        self.structure
    }

    pub fn points(&self) -> &[[f64; 3]] {
        &self.points
    }

    /// Replace the coordinates, keeping everything else (the morph's output).
    pub fn set_points(&mut self, points: Vec<[f64; 3]>) -> Result<(), MeshError> {
        if points.len() != self.points.len() {
            return Err(MeshError::IdsLength {
                what: "point coordinate",
                len: points.len(),
                expected: self.points.len(),
            });
        }
        if let Some(index) = points.iter().position(|p| !p.iter().all(|c| c.is_finite())) {
            return Err(MeshError::NonFiniteCoordinate { index });
        }
        self.points = points;
        Ok(())
    }

    /// Add a point field, or replace the one of its name (a morph's `displacement`).
    pub fn set_point_field(&mut self, field: Field) -> Result<(), MeshError> {
        if field.entities() != self.points.len() || field.components == 0 {
            return Err(MeshError::IdsLength {
                what: "point field value",
                len: field.entities(),
                expected: self.points.len(),
            });
        }
        match self.point_data.iter_mut().find(|f| f.name == field.name) {
            Some(f) => *f = field,
            None => self.point_data.push(field),
        }
        Ok(())
    }

    pub fn point_ids(&self) -> Option<&[u64]> {
        self.point_ids.as_deref()
    }

    pub fn cells(&self) -> &[CellBlock] {
        &self.cells
    }

    pub fn point_data(&self) -> &[Field] {
        &self.point_data
    }

    pub fn cell_data(&self) -> &[Field] {
        &self.cell_data
    }

    pub fn point_field(&self, name: &str) -> Option<&Field> {
        self.point_data.iter().find(|f| f.name == name)
    }

    pub fn cell_field(&self, name: &str) -> Option<&Field> {
        self.cell_data.iter().find(|f| f.name == name)
    }

    pub fn point_sets(&self) -> &BTreeMap<String, Vec<usize>> {
        &self.point_sets
    }

    pub fn cell_sets(&self) -> &BTreeMap<String, Vec<usize>> {
        &self.cell_sets
    }

    /// Total number of cells over all blocks.
    pub fn cell_count(&self) -> usize {
        self.cells.iter().map(CellBlock::len).sum()
    }

    /// Cell counts by type, summed over blocks of the same type.
    pub fn cell_counts(&self) -> BTreeMap<CellType, usize> {
        let mut counts = BTreeMap::new();
        for b in &self.cells {
            *counts.entry(b.cell_type()).or_insert(0) += b.len();
        }
        counts
    }

    /// 2 when every z is 0 and no cell is 3D, else 3.
    pub fn dimension(&self) -> u8 {
        let flat = self.points.iter().all(|p| p[2] == 0.0);
        let solid = self.cells.iter().any(|b| b.cell_type().dimension() == 3);
        if flat && !solid {
            2
        } else {
            3
        }
    }

    /// Axis-aligned bounds `[min, max]`, or `None` for a mesh without points.
    pub fn bounds(&self) -> Option<[[f64; 3]; 2]> {
        let first = *self.points.first()?;
        let mut b = [first, first];
        for p in &self.points {
            for k in 0..3 {
                b[0][k] = b[0][k].min(p[k]);
                b[1][k] = b[1][k].max(p[k]);
            }
        }
        Some(b)
    }

    /// Element ids over all cells in block order, where every block has them.
    pub fn element_ids(&self) -> Option<Vec<u64>> {
        let mut ids = Vec::with_capacity(self.cell_count());
        for b in &self.cells {
            ids.extend_from_slice(b.ids()?);
        }
        Some(ids)
    }
}
