//! Any bytes as a motion spec: parsing gives a spec or an error naming the line,
//! and a spec that parses resolves on a small mesh (a unit square of two
//! triangles) to a motion or an error, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;
use meshmorph_core::{CellBlock, CellType, Mesh, MeshParts};
use meshmorph_morph::spec::{MotionSpec, Resources};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(spec) = MotionSpec::from_toml(text) else {
        return;
    };
    let Ok(block) = CellBlock::new(CellType::Triangle, vec![0, 1, 2, 0, 2, 3]) else {
        return;
    };
    let Ok(mesh) = Mesh::try_new(MeshParts {
        points: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]],
        cells: vec![block],
        ..MeshParts::default()
    }) else {
        return;
    };
    let _ = spec.resolve(&mesh, &Resources::default(), None);
});
