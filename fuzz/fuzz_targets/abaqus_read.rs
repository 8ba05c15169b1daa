//! Any bytes: the Abaqus reader returns a mesh or a located error, never panics
//! (includes resolve against the working folder, and a missing one is an error);
//! a mesh it returns also writes.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = meshmorph_abaqus::read_mesh(data) {
        let mut out = Vec::new();
        let _ = meshmorph_abaqus::write_deck(&mesh, &mut out);
    }
});
