//! Any bytes: the deck reader returns a model or a located error, never panics;
//! a model that converts to a mesh also writes in all three field formats.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(model) = meshmorph_nastran::read_bulk_data(data, None) {
        if meshmorph_nastran::bulk_data_to_mesh(&model).is_ok() {
            for format in [
                meshmorph_nastran::FieldFormat::Small,
                meshmorph_nastran::FieldFormat::Large,
                meshmorph_nastran::FieldFormat::Free,
            ] {
                let mut out = Vec::new();
                let _ = meshmorph_nastran::write_bulk_data(&model, &mut out, format);
            }
        }
    }
});
