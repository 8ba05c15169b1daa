//! One cell of a parametric study: a mesh morphed by one method at a fraction
//! (`extent`) of a motion, checked as every morph is, and its quality measured
//! into a [`StudyRow`] (the table, JSON and page of `meshmorph study`).

use std::time::Instant;

use meshmorph_core::Mesh;
use meshmorph_morph::{BoundaryMotion, Choice};
use meshmorph_quality::study::StudyRow;

use crate::ApiError;

/// The mean scaled Jacobian over the cells of the mesh's own dimension (finite
/// values only); `None` when no cell has one.
pub fn mean_scaled_jacobian(mesh: &Mesh) -> Option<f64> {
    let dim = mesh.dimension();
    let values = meshmorph_quality::cell_values(mesh, "scaled_jacobian").ok()?;
    let mut cells = mesh
        .cells()
        .iter()
        .flat_map(|b| std::iter::repeat_n(b.cell_type().dimension() == dim, b.len()));
    let own: Vec<f64> = values
        .into_iter()
        .filter(|v| cells.next().unwrap_or(false) && v.is_finite())
        .collect();
    (!own.is_empty()).then(|| own.iter().sum::<f64>() / own.len() as f64)
}

/// A study's morph: the row, and the moved mesh or why there is none.
#[derive(Debug)]
pub struct StudyMorph {
    pub row: StudyRow,
    pub outcome: Result<Mesh, ApiError>,
}

/// Morph `mesh` by `choice` (named `method` in the row) under `motion` scaled by
/// `extent` (its angles too), checked as [`crate::morph`] checks; a failure is a
/// row with its error, not an error of the study.
pub fn morph_at_extent(
    mesh: &Mesh,
    method: &str,
    choice: &Choice,
    motion: &BoundaryMotion,
    extent: f64,
) -> StudyMorph {
    let mut scaled = motion.clone();
    for (_, m) in scaled.prescribed.iter_mut() {
        *m = m.scaled(extent);
    }
    for b in scaled.ffd.iter_mut() {
        *b = b.scaled(extent);
    }
    let started = Instant::now();
    let outcome = crate::morph(mesh, choice, &scaled, None, &|_| {});
    let seconds = started.elapsed().as_secs_f64();
    let mut row = StudyRow {
        method: method.to_string(),
        extent,
        min_scaled_jacobian: None,
        mean_scaled_jacobian: None,
        inverted: 0,
        cells: 0,
        seconds,
        error: None,
    };
    let outcome = outcome.map(|morphed| {
        let q = meshmorph_quality::summary(&morphed.mesh);
        row.min_scaled_jacobian = q.min_scaled_jacobian;
        row.mean_scaled_jacobian = mean_scaled_jacobian(&morphed.mesh);
        row.inverted = q.inverted;
        row.cells = q.cells;
        morphed.mesh
    });
    if let Err(e) = &outcome {
        row.error = Some(e.to_string());
    }
    StudyMorph { row, outcome }
}
