//! Any bytes: the legacy VTK reader returns a mesh or a located error, never panics.
#![no_main]
use libfuzzer_sys::fuzz_target;
use meshmorph_core::{Input, MeshFormat};

fuzz_target!(|data: &[u8]| {
    let _ = meshmorph_vtk::LegacyVtkFormat.read(Input { path: None, data });
});
