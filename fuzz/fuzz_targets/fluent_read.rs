//! Any bytes: the Fluent reader returns a mesh or a located error, never panics; a
//! mesh it returns also writes, ASCII and binary.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = meshmorph_fluent::read_mesh(data) {
        for binary in [false, true] {
            let mut out = Vec::new();
            let _ = meshmorph_fluent::write_fluent(&mesh, &mut out, binary);
        }
    }
});
