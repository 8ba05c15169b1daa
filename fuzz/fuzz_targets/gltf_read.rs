//! Any bytes: the glTF reader returns a mesh or an error, never panics.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = meshmorph_gltf::read_gltf(data, None, false);
});
