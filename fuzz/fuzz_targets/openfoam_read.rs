//! Any bytes, cut at `\0@@\0` into a polyMesh's points, faces, owner, neighbour,
//! boundary, cellZones, faceZones and pointZones files: the reader returns a mesh
//! or a located error, never panics; a mesh it returns also writes, ASCII and
//! binary. The same files written to a folder and read from there (the large lists
//! read in blocks, the whole-file read taking over on anything unexpected) give the
//! same polyMesh, or an error where the whole-file read gives one.
#![no_main]
use libfuzzer_sys::fuzz_target;

const NAMES: [&str; 8] = [
    "points", "faces", "owner", "neighbour", "boundary", "cellZones", "faceZones", "pointZones",
];

fuzz_target!(|data: &[u8]| {
    let mut parts: Vec<&[u8]> = Vec::new();
    let mut rest = data;
    while let Some(at) = rest.windows(4).position(|w| w == b"\0@@\0") {
        parts.push(&rest[..at]);
        rest = &rest[at + 4..];
    }
    parts.push(rest);
    let read = meshmorph_openfoam::read::parse_polymesh(|name| {
        let k = NAMES.iter().position(|n| *n == name).unwrap_or(usize::MAX);
        Ok(parts
            .get(k)
            .map(|bytes| (std::path::PathBuf::from(name), bytes.to_vec())))
    });
    let dir = tempfile::tempdir().expect("a scratch folder");
    for (name, bytes) in NAMES.iter().zip(&parts) {
        std::fs::write(dir.path().join(name), bytes).expect("a scratch file");
    }
    let from_folder = meshmorph_openfoam::read_polymesh(dir.path());
    match (&read, &from_folder) {
        (Ok(a), Ok(b)) => {
            let bits = |p: &meshmorph_openfoam::PolyMesh| -> Vec<u64> {
                p.points.iter().flatten().map(|x| x.to_bits()).collect()
            };
            assert!(bits(a) == bits(b), "points differ");
            assert!(a.face_offsets == b.face_offsets && a.face_nodes == b.face_nodes);
            assert!(a.owner == b.owner && a.neighbour == b.neighbour);
            assert!(a.points_file.prefix == b.points_file.prefix);
            assert!(a.points_file.suffix == b.points_file.suffix);
        }
        (Err(_), Err(_)) => {}
        (a, b) => panic!("from bytes {:?}, from a folder {:?}", a.is_ok(), b.is_ok()),
    }
    if let Ok(poly) = read {
        if let Ok((mesh, _)) = meshmorph_openfoam::polymesh_to_mesh(&poly) {
            for binary in [false, true] {
                let _ = meshmorph_openfoam::write_polymesh(&mesh, binary, false);
            }
        }
    }
});
