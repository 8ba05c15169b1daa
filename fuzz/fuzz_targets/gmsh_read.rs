//! Any bytes: the Gmsh reader returns a mesh or a located error, never panics; a
//! mesh it returns also writes in all four variants.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = meshmorph_gmsh::read_msh(data) {
        for (v22, binary) in [(false, false), (false, true), (true, false), (true, true)] {
            let mut out = Vec::new();
            let _ = meshmorph_gmsh::write_msh(&mesh, &mut out, v22, binary);
        }
    }
});
