//! Partitioned files end to end: `convert --pieces` to a `.pvtu` and back, the
//! pieces as inputs no run may replace, and a broken index or piece named in the
//! error.

#[allow(dead_code)]
mod common;

use std::path::Path;

use common::{meshmorph, root, s};

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// gmsh's block in four pieces, in `dir`.
fn four_pieces(dir: &Path) -> std::path::PathBuf {
    let index = dir.join("block.pvtu");
    let gmsh = root().join("examples/hole3d/block_with_cavity.msh");
    let o = meshmorph(&["--quiet", "convert", s(&gmsh), s(&index), "--pieces", "4"]);
    assert!(o.status.success(), "{}", stderr(&o));
    index
}

#[test]
fn pieces_and_back_give_the_file_one_conversion_gives() {
    let dir = tempfile::tempdir().expect("tempdir");
    let index = four_pieces(dir.path());
    let pieces: Vec<String> = std::fs::read_dir(dir.path().join("block"))
        .expect("the pieces' folder")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(pieces.len(), 4, "{pieces:?}");
    let back = dir.path().join("back.vtu");
    let o = meshmorph(&["--quiet", "convert", s(&index), s(&back)]);
    assert!(o.status.success(), "{}", stderr(&o));
    let direct = dir.path().join("direct.vtu");
    let gmsh = root().join("examples/hole3d/block_with_cavity.msh");
    let o = meshmorph(&["--quiet", "convert", s(&gmsh), s(&direct)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        std::fs::read(&back).expect("back") == std::fs::read(&direct).expect("direct"),
        "four pieces joined are the one-file conversion, byte for byte"
    );
    let o = meshmorph(&["info", s(&index), "--json"]);
    let info: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(info["points"], 909);
}

#[test]
fn a_piece_is_an_input_no_output_may_replace() {
    let dir = tempfile::tempdir().expect("tempdir");
    let index = four_pieces(dir.path());
    let piece = dir.path().join("block/block_1.vtu");
    let before = std::fs::read(&piece).expect("piece");
    let o = meshmorph(&["convert", s(&index), s(&piece)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("block_1.vtu"), "{}", stderr(&o));
    assert_eq!(std::fs::read(&piece).expect("piece"), before);
    // Writing the index over itself (its pieces too) is refused the same way.
    let o = meshmorph(&["convert", s(&index), s(&index), "--pieces", "2"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert_eq!(std::fs::read(&piece).expect("piece"), before);
}

#[test]
fn a_missing_or_broken_piece_is_named() {
    let dir = tempfile::tempdir().expect("tempdir");
    let index = four_pieces(dir.path());
    let piece = dir.path().join("block/block_2.vtu");
    std::fs::remove_file(&piece).expect("remove");
    let o = meshmorph(&["info", s(&index)]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    // The index, the line of its Piece element, and the piece.
    assert!(e.contains("block.pvtu:20") && e.contains("Piece"), "{e}");
    assert!(e.contains("block/block_2.vtu"), "{e}");
    std::fs::write(&piece, b"<VTKFile type=\"UnstructuredGrid\">").expect("write");
    let o = meshmorph(&["info", s(&index)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("block_2.vtu"), "{}", stderr(&o));
}

#[test]
fn pieces_only_where_a_format_has_them() {
    let dir = tempfile::tempdir().expect("tempdir");
    let gmsh = root().join("examples/hole3d/block_with_cavity.msh");
    let out = dir.path().join("one.vtu");
    let o = meshmorph(&["convert", s(&gmsh), s(&out), "--pieces", "3"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("pieces"), "{}", stderr(&o));
    assert!(!out.exists());
    let o = meshmorph(&[
        "convert",
        s(&gmsh),
        s(&dir.path().join("p.pvtu")),
        "--pieces",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(2));
    // More pieces than cells.
    let o = meshmorph(&[
        "convert",
        s(&gmsh),
        s(&dir.path().join("many.pvtu")),
        "--pieces",
        "4000",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("from 3441"), "{}", stderr(&o));
    assert!(!dir.path().join("many.pvtu").exists() && !dir.path().join("many").exists());
}

#[test]
fn fewer_pieces_over_more_name_the_old_pieces_left() {
    let dir = tempfile::tempdir().expect("tempdir");
    let index = four_pieces(dir.path());
    let gmsh = root().join("examples/hole3d/block_with_cavity.msh");
    let o = meshmorph(&["convert", s(&gmsh), s(&index), "--pieces", "2"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(
        e.contains("block_2.vtu, block_3.vtu (of an earlier write) left as they are")
            && e.contains("pieces 0 to 1 only"),
        "{e}"
    );
    // The new index reads as the whole mesh, the old pieces unread.
    let o = meshmorph(&["info", s(&index), "--json"]);
    let info: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert_eq!(info["points"], 909);
    assert_eq!(info["cells"], meshmorph_cells(&gmsh));
}

/// The cell count meshmorph reads from `path`.
fn meshmorph_cells(path: &Path) -> serde_json::Value {
    let o = meshmorph(&["info", s(path), "--json"]);
    let info: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    info["cells"].clone()
}
