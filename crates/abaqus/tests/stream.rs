//! The streamed read (no text or line kept) gives what the whole read (every line
//! kept, for a rewrite in place) gives: the same mesh and notes for every fixture,
//! every cut of a deck, and a deck longer than the stream's buffer; the located
//! error for every bad deck.

use std::path::{Path, PathBuf};

use meshmorph_abaqus::{read_deck, read_mesh, read_mesh_file};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name)
}

/// The streamed read of the deck at `path` and the whole read of it, as text.
fn both(path: &Path) -> (String, String) {
    let streamed = match read_mesh_file(path) {
        Ok((mesh, notes)) => format!("{mesh:?}\n{notes:?}"),
        Err(e) => format!("error: {e}"),
    };
    let bytes = std::fs::read(path).expect("read");
    let whole = match read_deck(Some(path), bytes) {
        Ok((_, _, mesh, _, notes)) => format!("{mesh:?}\n{notes:?}"),
        Err(e) => format!("error: {e}"),
    };
    (streamed, whole)
}

#[test]
fn every_fixture_reads_as_the_whole_read_reads_it() {
    for name in ["abaqus/assembly.inp", "abaqus/with_include.inp"] {
        let (streamed, whole) = both(&fixture(name));
        assert!(!streamed.starts_with("error"), "{name}: {streamed}");
        assert_eq!(streamed, whole, "{name}");
    }
}

#[test]
fn bad_decks_give_the_located_error() {
    for name in [
        "bad_number.inp",
        "missing_node.inp",
        "short_element.inp",
        "unknown_part.inp",
        "../abaqus/include_nodes.inp",
    ] {
        let path = fixture(&format!("bad/{name}"));
        let (streamed, whole) = both(&path);
        assert!(streamed.starts_with("error"), "{name}: {streamed}");
        // Located: the file and its line.
        let file = path
            .file_name()
            .expect("a file name")
            .to_string_lossy()
            .into_owned();
        assert!(streamed.contains(&format!("{file}:")), "{name}: {streamed}");
        assert_eq!(streamed, whole, "{name}");
    }
}

#[test]
fn every_cut_of_a_deck_reads_as_the_whole_read_reads_it() {
    let text = std::fs::read(fixture("abaqus/assembly.inp")).expect("fixture");
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("cut.inp");
    let mut errors = 0;
    for end in 0..=text.len() {
        std::fs::write(&path, &text[..end]).expect("write");
        let (streamed, whole) = both(&path);
        assert_eq!(streamed, whole, "cut at byte {end}");
        errors += usize::from(streamed.starts_with("error"));
        // From memory (no path) as well.
        let memory = read_mesh(&text[..end]).map(|m| format!("{m:?}"));
        let whole_memory = read_deck(None, text[..end].to_vec()).map(|r| format!("{:?}", r.2));
        assert_eq!(
            memory.map_err(|e| e.to_string()),
            whole_memory.map_err(|e| e.to_string()),
            "cut at byte {end}, from memory"
        );
    }
    assert!(
        errors > 0 && errors < text.len(),
        "{errors} cuts are errors"
    );
}

#[test]
fn a_deck_past_the_stream_buffer_reads_whole() {
    // 36 x 36 x 36 hexahedra in a part placed once, elements over two lines, sets
    // by GENERATE and by list: about 6 MB, longer than the 4 MiB buffer.
    let n = 36usize;
    let m = n + 1;
    let mut text = String::from("*Heading\n*Part, name=P\n*Node\n");
    for p in 0..m * m * m {
        text += &format!(
            "{}, {}, {}, {}\n",
            p + 1,
            (p % m) as f64 * 0.1,
            ((p / m) % m) as f64 * 0.137,
            (p / (m * m)) as f64 * 0.3e-3
        );
    }
    text += "*Element, type=C3D8R, elset=All\n";
    let mut e = 1;
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let b = (k * m + j) * m + i + 1;
                text += &format!(
                    "{e}, {}, {}, {}, {},\n {}, {}, {}, {}\n",
                    b,
                    b + 1,
                    b + 1 + m,
                    b + m,
                    b + m * m,
                    b + m * m + 1,
                    b + m * m + 1 + m,
                    b + m * m + m
                );
                e += 1;
            }
        }
    }
    text += &format!("*Nset, nset=Low, generate\n 1, {}, 1\n", m * m);
    text += "*Elset, elset=Two\n 1, 2\n*End Part\n*Assembly, name=A\n*Instance, name=I, part=P\n 1., 2., 3.\n*End Instance\n*End Assembly\n";
    assert!(text.len() > meshmorph_core::files::LINE_BLOCK);
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("big.inp");
    std::fs::write(&path, &text).expect("write");
    let (streamed, whole) = both(&path);
    assert!(!streamed.starts_with("error"), "{}", &streamed[..200]);
    assert_eq!(streamed, whole);
    let (mesh, _) = read_mesh_file(&path).expect("mesh");
    assert_eq!(mesh.points().len(), m * m * m);
    assert_eq!(mesh.cells()[0].len(), n * n * n);
    // The last node, translated by the instance; sets named after it.
    let last = mesh.points()[m * m * m - 1];
    let want = [3.6 + 1.0, 36.0 * 0.137 + 2.0, 36.0 * 0.3e-3 + 3.0];
    for c in 0..3 {
        assert!((last[c] - want[c]).abs() < 1e-12, "{last:?}");
    }
    assert_eq!(mesh.point_sets()["I.Low"].len(), m * m);
    assert_eq!(mesh.cell_sets()["I.Two"], vec![0, 1]);
}
