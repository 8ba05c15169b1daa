//! Small meshes whose pictures are known.

use meshmorph_core::{CellBlock, CellType, Mesh, MeshParts};

/// Two unit quads side by side in the xy plane: cell 0 on x in [0, 1], cell 1 on
/// [1, 2].
pub fn two_quads() -> Mesh {
    let points = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [2.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [2.0, 1.0, 0.0],
    ];
    let quads = CellBlock::new(CellType::Quad, vec![0, 1, 4, 3, 1, 2, 5, 4]).expect("quads");
    Mesh::try_new(MeshParts {
        points,
        cells: vec![quads],
        ..MeshParts::default()
    })
    .expect("mesh")
}

/// The unit cube as one hexahedron.
pub fn cube() -> Mesh {
    let mut points = Vec::new();
    for z in [0.0, 1.0] {
        for (x, y) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
            points.push([x, y, z]);
        }
    }
    let hex = CellBlock::new(CellType::Hexahedron, (0..8).collect()).expect("hex");
    Mesh::try_new(MeshParts {
        points,
        cells: vec![hex],
        ..MeshParts::default()
    })
    .expect("mesh")
}

/// The RGB of pixel (x, y).
pub fn pixel(rgba: &[u8], width: u32, x: u32, y: u32) -> [u8; 3] {
    let i = 4 * (y * width + x) as usize;
    [rgba[i], rgba[i + 1], rgba[i + 2]]
}
