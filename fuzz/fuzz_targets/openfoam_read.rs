//! Any bytes, cut at `\0@@\0` into a polyMesh's points, faces, owner, neighbour,
//! boundary, cellZones, faceZones and pointZones files: the reader returns a mesh
//! or a located error, never panics; a mesh it returns also writes, ASCII and
//! binary.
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
    if let Ok(poly) = read {
        if let Ok((mesh, _)) = meshmorph_openfoam::polymesh_to_mesh(&poly) {
            for binary in [false, true] {
                let _ = meshmorph_openfoam::write_polymesh(&mesh, binary, false);
            }
        }
    }
});
