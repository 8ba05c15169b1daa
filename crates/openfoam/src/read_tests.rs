//! The block reads held to the whole-file read (tests of `read.rs`).

use super::*;

fn cavity() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/openfoam/cavity/constant/polyMesh")
}

/// The folder read whole, through the lexer alone.
fn whole(folder: &Path) -> PolyMesh {
    parse_polymesh(|name| match find(folder, name) {
        Some(p) => read_bytes(&p).map(|bytes| Some((p, bytes))),
        None => Ok(None),
    })
    .expect("reads whole")
}

fn streamed(folder: &Path, block: usize) -> PolyMesh {
    parse_files(&mut Folder { folder, block }).expect("reads in blocks")
}

/// A FoamFile's header and a binary list of `values` (each `width` bytes).
fn binary_file(class: &str, arch: &str, count: usize, values: &[u8]) -> Vec<u8> {
    let mut out = format!(
        "FoamFile\n{{\n    version 2.0;\n    format binary;\n    arch \"{arch}\";\n    \
         class {class};\n    object x;\n}}\n// comment\n\n{count}\n("
    )
    .into_bytes();
    out.extend_from_slice(values);
    out.extend_from_slice(b")\n\n// ****** //\n");
    out
}

/// The cavity's polyMesh in binary with 64-bit labels and 32-bit scalars.
fn wide_labels_single_scalars(poly: &PolyMesh, dir: &Path) {
    let arch = "LSB;label=64;scalar=32";
    let labels =
        |v: &mut dyn Iterator<Item = i64>| -> Vec<u8> { v.flat_map(i64::to_le_bytes).collect() };
    let points: Vec<u8> = poly
        .points
        .iter()
        .flatten()
        .flat_map(|&x| (x as f32).to_le_bytes())
        .collect();
    let mut faces = binary_file(
        "faceCompactList",
        arch,
        poly.face_offsets.len(),
        &labels(&mut poly.face_offsets.iter().map(|&o| o as i64)),
    );
    // The second list, after the first's `)`.
    let tail = faces.split_off(faces.len() - b"\n\n// ****** //\n".len());
    faces.extend_from_slice(format!("\n{}\n(", poly.face_nodes.len()).as_bytes());
    faces.extend(labels(&mut poly.face_nodes.iter().map(|&p| i64::from(p))));
    faces.extend_from_slice(b")");
    faces.extend(tail);
    let label_list = |list: &[u32]| {
        let bytes = labels(&mut list.iter().map(|&c| i64::from(c)));
        binary_file("labelList", arch, list.len(), &bytes)
    };
    let files = [
        (
            "points",
            binary_file("vectorField", arch, poly.points.len(), &points),
        ),
        ("faces", faces),
        ("owner", label_list(&poly.owner)),
        ("neighbour", label_list(&poly.neighbour)),
    ];
    for (name, bytes) in files {
        std::fs::write(dir.join(name), bytes).expect("write");
    }
    std::fs::copy(cavity().join("boundary"), dir.join("boundary")).expect("copy");
}

#[test]
fn lists_read_in_blocks_equal_the_whole_file_read_in_every_encoding() {
    let ascii = whole(&cavity());
    assert_eq!((ascii.points.len(), ascii.owner.len()), (882, 1640));
    for block in [1, 100, 4096, stream::BLOCK] {
        assert!(
            streamed(&cavity(), block) == ascii,
            "ASCII, blocks of {block}"
        );
    }
    let dir = tempfile::tempdir().expect("tmp");
    wide_labels_single_scalars(&ascii, dir.path());
    let wide = whole(dir.path());
    assert_eq!(wide.face_nodes, ascii.face_nodes);
    assert_eq!(wide.owner, ascii.owner);
    for block in [1, 100, stream::BLOCK] {
        let again = streamed(dir.path(), block);
        // Read through the stream, not the fallback: same as the whole read.
        assert!(stream::faces(&dir.path().join("faces"), 882, block).is_some());
        assert!(stream::points(&dir.path().join("points"), block).is_some());
        assert!(again == wide, "binary, 64-bit labels, blocks of {block}");
    }
}

#[test]
fn what_the_blocks_do_not_expect_falls_back_to_the_whole_file_read() {
    let dir = tempfile::tempdir().expect("tmp");
    for name in ["points", "faces", "owner", "neighbour", "boundary"] {
        std::fs::copy(cavity().join(name), dir.path().join(name)).expect("copy");
    }
    let owner = std::fs::read_to_string(cavity().join("owner")).expect("owner");
    // A comment inside the list, and a label out of range: the first reads the
    // same, the second is an error naming the owner file's line.
    let commented = owner.replacen("\n0\n0\n", "\n0 // the first cell\n0\n", 1);
    std::fs::write(dir.path().join("owner"), &commented).expect("write");
    assert!(stream::labels(&dir.path().join("owner"), 4096).is_none());
    let (ours, theirs) = (streamed(dir.path(), 4096), whole(&cavity()));
    assert!(
        (&ours.points, &ours.face_nodes, &ours.owner, &ours.neighbour)
            == (
                &theirs.points,
                &theirs.face_nodes,
                &theirs.owner,
                &theirs.neighbour
            ),
        "read past the comment"
    );
    let short = owner.replacen("1640\n(", "1639\n(", 1);
    std::fs::write(dir.path().join("owner"), short).expect("write");
    let e = parse_files(&mut Folder {
        folder: dir.path(),
        block: 4096,
    })
    .expect_err("a short owner list");
    let text = e.to_string();
    assert!(
        text.contains("owner:20:") && text.contains("1639 labels"),
        "{text}"
    );
}
