//! Any bytes: the OBJ reader returns a mesh or a located error, never panics.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = meshmorph_obj::read_obj(data);
});
