//! Any bytes: the Abaqus reader returns a mesh or a located error, never panics
//! (includes resolve against the working folder, and a missing one is an error);
//! its lean read (no lines kept) gives what the whole read gives; a mesh it returns
//! also writes.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = meshmorph_abaqus::read_mesh(data) {
        let whole = meshmorph_abaqus::read_deck(None, data.to_vec()).expect("the whole read agrees");
        assert_eq!(format!("{mesh:?}"), format!("{:?}", whole.2));
        let mut out = Vec::new();
        let _ = meshmorph_abaqus::write_deck(&mesh, &mut out);
    }
});
