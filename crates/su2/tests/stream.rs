//! The streamed read gives what the located read gives: the same mesh for every
//! fixture and for every way a fixture is cut or dressed (comments, CRLF, tabs, no
//! index column, blocks across the stream's buffer), and the located error for every
//! bad file.

use std::path::{Path, PathBuf};

use meshmorph_su2::{read_mesh, read_mesh_file, read_mesh_located};

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name)
}

/// The streamed read of `text` from a file, and the located read, as text.
fn both(text: &[u8]) -> (String, String) {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("m.su2");
    std::fs::write(&path, text).expect("write");
    let show = |r: Result<meshmorph_core::Mesh, meshmorph_core::FormatError>| match r {
        Ok(m) => format!("{m:?}"),
        Err(e) => format!("error: {e}"),
    };
    let streamed = show(read_mesh_file(&path));
    // The same bytes from memory take the fast path too.
    assert_eq!(
        show(read_mesh(text)),
        show(read_mesh_located(text)),
        "from memory"
    );
    let located = show(read_mesh_located(text).map_err(|e| e.in_file(&path)));
    (streamed, located)
}

#[test]
fn every_fixture_reads_as_the_located_reader_reads_it() {
    for name in ["box_tet.su2", "two_zones.su2"] {
        let text = std::fs::read(fixture(name)).expect("fixture");
        let (streamed, located) = both(&text);
        assert!(!streamed.starts_with("error"), "{name}: {streamed}");
        assert_eq!(streamed, located, "{name}");
    }
}

#[test]
fn bad_files_give_the_located_error() {
    for name in [
        "bad_element_type.su2",
        "point_out_of_range.su2",
        "truncated.su2",
    ] {
        let text = std::fs::read(fixture(&format!("bad/{name}"))).expect("fixture");
        let (streamed, located) = both(&text);
        assert!(streamed.starts_with("error"), "{name}: {streamed}");
        // Located: the file and the line.
        assert!(streamed.contains("m.su2:"), "{name}: {streamed}");
        assert_eq!(streamed, located, "{name}");
    }
}

#[test]
fn every_cut_of_a_file_reads_as_the_located_reader_reads_it() {
    let text = std::fs::read(fixture("two_zones.su2")).expect("fixture");
    let mut cuts = 0;
    for end in 0..text.len() {
        let (streamed, located) = both(&text[..end]);
        assert_eq!(streamed, located, "cut at byte {end}");
        cuts += usize::from(streamed.starts_with("error"));
    }
    assert!(cuts > text.len() / 2, "most cuts are errors: {cuts}");
}

#[test]
fn dressed_files_read_as_the_located_reader_reads_them() {
    let text =
        String::from_utf8(std::fs::read(fixture("box_tet.su2")).expect("fixture")).expect("utf-8");
    let commented: String = text
        .lines()
        .enumerate()
        .map(|(i, l)| match i % 7 {
            0 => format!("% a comment\n{l}\n"),
            3 => format!("{l}   % trailing\n\n"),
            _ => format!("{l}\n"),
        })
        .collect();
    let crlf = text.replace('\n', "\r\n");
    let tabs = text.replace(' ', "\t");
    // Without the index column, and a keyword the reader skips with its data lines.
    // (Markers have no index column.)
    let mut in_markers = false;
    let bare: String = text
        .lines()
        .map(|l| {
            in_markers |= l.starts_with("NMARK");
            let t: Vec<&str> = l.split_whitespace().collect();
            if l.contains('=') || in_markers {
                format!("{l}\n")
            } else {
                format!("{}\n", t[..t.len() - 1].join(" "))
            }
        })
        .collect::<String>()
        + "FFD_NBOX= 1\n1 2 3\n";
    for (what, t) in [
        ("commented", commented),
        ("crlf", crlf),
        ("tabs", tabs),
        ("bare", bare),
    ] {
        let (streamed, located) = both(t.as_bytes());
        assert!(!streamed.starts_with("error"), "{what}: {streamed}");
        assert_eq!(streamed, located, "{what}");
    }
}

#[test]
fn blocks_across_the_stream_buffer_read_whole() {
    // A block of 40 x 40 x 40 hexahedra, 5 MB: longer than the stream's 4 MiB buffer.
    let n = 40usize;
    let m = n + 1;
    let mut text = format!("NDIME= 3\nNELEM= {}\n", n * n * n);
    let mut e = 0;
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let b = (k * m + j) * m + i;
                text += &format!(
                    "12 {} {} {} {} {} {} {} {} {e}\n",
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
    text += &format!("NPOIN= {}\n", m * m * m);
    for p in 0..m * m * m {
        text += &format!(
            "{} {} {} {p}\n",
            (p % m) as f64 * 0.1,
            ((p / m) % m) as f64 * 0.137,
            (p / (m * m)) as f64 * 0.3e-3
        );
    }
    text += "NMARK= 1\nMARKER_TAG= bottom\nMARKER_ELEMS= 1\n9 0 1 42 41\n";
    assert!(text.len() > meshmorph_core::files::LINE_BLOCK);
    let (streamed, located) = both(text.as_bytes());
    assert!(!streamed.starts_with("error"), "{}", &streamed[..200]);
    assert_eq!(streamed, located);
    let mesh = read_mesh(text.as_bytes()).expect("mesh");
    assert_eq!(mesh.points().len(), m * m * m);
    assert_eq!(mesh.cells()[0].len(), n * n * n);
    assert_eq!(
        mesh.points()[m * m * m - 1],
        [4.0, 40.0 * 0.137, 40.0 * 0.3e-3]
    );
}
