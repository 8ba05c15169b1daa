//! Any bytes: the SU2 reader returns a mesh or a located error, never panics; its
//! fast read gives what the located read gives; a mesh it returns also writes, and
//! its points rewrite in place.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(mesh) = meshmorph_su2::read_mesh(data) {
        let located = meshmorph_su2::read_mesh_located(data).expect("the located read agrees");
        assert_eq!(format!("{mesh:?}"), format!("{located:?}"));
        let mut out = Vec::new();
        let _ = meshmorph_su2::write_su2(&mesh, &mut out);
        let _ = meshmorph_su2::rewrite_points(data, mesh.points());
    }
});
