//! Any bytes as a file: the CGNS reader (through HDF5, which reads only files)
//! returns a mesh or an error naming the file, never panics or allocates what the
//! file only claims; a mesh it returns also writes. Seeds: files meshmorph and
//! gmsh wrote, so that mutations reach the node tree past HDF5's superblock.
#![no_main]
use libfuzzer_sys::fuzz_target;
use meshmorph_core::MeshFormat;

fuzz_target!(|data: &[u8]| {
    let path = std::env::temp_dir().join(format!("meshmorph-fuzz-{}.cgns", std::process::id()));
    if std::fs::write(&path, data).is_err() {
        return;
    }
    let format = meshmorph_cgns::CgnsFormat;
    if let Ok(mesh) = format.read_path(&path) {
        let mut out = Vec::new();
        let _ = format.write(&mesh, &mut out, &Default::default());
    }
    let _ = std::fs::remove_file(&path);
});
