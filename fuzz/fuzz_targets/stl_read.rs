//! Any bytes: the STL reader (exact and with a tolerance) returns a mesh or a
//! located error, never panics.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = meshmorph_stl::read_stl(data, 0.0);
    let _ = meshmorph_stl::read_stl(data, 1e-3);
});
