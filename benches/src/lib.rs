//! Shared inputs for the benchmarks: a structured block of hexahedra of any size.

use meshmorph_core::{CellBlock, CellType, Field, Mesh, MeshParts};

/// `n`^3 hexahedra on an irregularly spaced grid (reals that need several digits),
/// with node ids, element ids and a property id per cell.
pub fn hex_block(n: usize) -> Mesh {
    let m = n + 1;
    let mut points = Vec::with_capacity(m * m * m);
    for k in 0..m {
        for j in 0..m {
            for i in 0..m {
                points.push([
                    i as f64 * 0.01 + 0.003 * (j as f64 * 0.7).sin(),
                    j as f64 * 0.01 + 0.002 * (k as f64 * 0.3).cos(),
                    k as f64 * 0.01 + 0.001 * (i as f64 * 1.1).sin(),
                ]);
            }
        }
    }
    let mut conn = Vec::with_capacity(n * n * n * 8);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let b = k * m * m + j * m + i;
                conn.extend([
                    b,
                    b + 1,
                    b + 1 + m,
                    b + m,
                    b + m * m,
                    b + m * m + 1,
                    b + m * m + 1 + m,
                    b + m * m + m,
                ]);
            }
        }
    }
    let cells = n * n * n;
    Mesh::try_new(MeshParts {
        point_ids: Some((1..=points.len() as u64).collect()),
        points,
        cells: vec![CellBlock::new(CellType::Hexahedron, conn)
            .and_then(|b| b.with_ids((1..=cells as u64).collect()))
            .expect("hexes")],
        cell_data: vec![Field::i64("property_id", 1, vec![1; cells])],
        ..MeshParts::default()
    })
    .expect("mesh")
}
