//! SU2 on the command line: a morph in place changes only the coordinates of the
//! NPOIN block's lines (each point's index kept), to the positions the same morph
//! writes to a VTU; meshio reads the result with the input's cells and markers.

use std::process::Command;

use meshmorph_io::Registry;

#[allow(dead_code)]
mod common;
use common::{meshmorph, python, root, s};

#[test]
fn an_in_place_morph_changes_only_the_point_coordinates() {
    let dir = tempfile::tempdir().expect("tmp");
    let input = dir.path().join("box.su2");
    std::fs::copy(root().join("fixtures/box_tet.su2"), &input).expect("copy");
    let spec = dir.path().join("motion.toml");
    std::fs::write(
        &spec,
        "[[group]]\nselect = { set = \"ends\" }\nmotion = { translate = [0.02, 0, 0.01] }\n",
    )
    .expect("spec");
    let vtu = dir.path().join("morphed.vtu");
    let o = meshmorph(&["morph", s(&input), "--motion", s(&spec), "-o", s(&vtu)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = meshmorph(&["morph", s(&input), "--motion", s(&spec), "--in-place"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let output = dir.path().join("box.morphed.su2");

    let before = std::fs::read_to_string(&input).expect("input");
    let after = std::fs::read_to_string(&output).expect("output");
    let (b, a): (Vec<&str>, Vec<&str>) = (before.lines().collect(), after.lines().collect());
    assert_eq!(b.len(), a.len(), "line count");
    let npoin = b
        .iter()
        .position(|l| l.starts_with("NPOIN="))
        .expect("NPOIN");
    let count: usize = b[npoin]["NPOIN=".len()..].trim().parse().expect("count");
    let mut changed = 0;
    for (i, (x, y)) in b.iter().zip(&a).enumerate() {
        if i > npoin && i <= npoin + count {
            // The index, the last token, is kept.
            assert_eq!(
                x.split_whitespace().last(),
                y.split_whitespace().last(),
                "line {}",
                i + 1
            );
            changed += usize::from(x != y);
        } else {
            assert_eq!(x, y, "line {} is outside the points", i + 1);
        }
    }
    assert!(changed > 100, "{changed} point lines changed");

    let registry = Registry::default();
    let morphed = registry.read(&output, None).expect("read the output");
    let expected = registry.read(&vtu, None).expect("read the VTU");
    assert_eq!(
        morphed.points(),
        expected.points(),
        "positions (shortest round-trip text)"
    );
    assert_eq!(
        morphed.cells(),
        registry.read(&input, None).expect("input").cells()
    );

    if let Some(py) = python() {
        let check = Command::new(py)
            .arg("-c")
            .arg(
                "import sys, meshio, numpy as np\n\
                 a, b = meshio.read(sys.argv[1]), meshio.read(sys.argv[2])\n\
                 assert [(c.type, len(c.data)) for c in a.cells] == [(c.type, len(c.data)) for c in b.cells]\n\
                 assert all((x.data == y.data).all() for x, y in zip(a.cells, b.cells))\n\
                 print(np.abs(a.points - b.points).max())",
            )
            .arg(&input)
            .arg(&output)
            .output()
            .expect("meshio");
        assert!(
            check.status.success(),
            "{}",
            String::from_utf8_lossy(&check.stderr)
        );
        let moved: f64 = String::from_utf8_lossy(&check.stdout)
            .trim()
            .parse()
            .expect("a number");
        assert!(
            (moved - 0.02).abs() < 1e-9,
            "the largest move meshio sees: {moved}"
        );
    }
}
