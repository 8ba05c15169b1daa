//! Morph in place: every corpus deck, morphed by a small translation of one group
//! of nodes with another group fixed, comes back with only GRID coordinate fields
//! changed (line by line, in each card's own field format; included files with
//! moved GRIDs copied beside the output), pyNastran reads the result, and its
//! positions are the morph's (as the same morph writes them to a VTU) to the
//! precision of the fields. `--in-place` names the output NAME.morphed.EXT and
//! refuses to write over the input.

use std::path::{Path, PathBuf};
use std::process::Command;

use meshmorph_io::Registry;

#[allow(dead_code)]
mod common;
use common::{python, root};

fn corpus_decks() -> Vec<PathBuf> {
    let dir = root().join("../shared/corpus/nastran");
    if !dir.exists() {
        eprintln!("skipped: no ../shared/corpus");
        return Vec::new();
    }
    let mut out = Vec::new();
    let mut stack = vec![dir];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("corpus").flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if matches!(p.extension().and_then(|e| e.to_str()), Some("bdf" | "blk")) {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

fn expand_tabs(line: &str) -> String {
    let cut = line.find('$').unwrap_or(line.len());
    if !line[..cut].contains('\t') || line[..cut].contains(',') {
        return line.to_string();
    }
    let mut out = String::new();
    for c in line[..cut].chars() {
        if c == '\t' {
            out.push(' ');
            while out.len() % 8 != 0 {
                out.push(' ');
            }
        } else {
            out.push(c);
        }
    }
    out + &line[cut..]
}

/// The line with the given columns blanked out (padded so both compare alike).
fn outside(line: &str, cols: std::ops::Range<usize>) -> String {
    let mut b: Vec<u8> = expand_tabs(line).into_bytes();
    if b.len() < 80 {
        b.resize(80, b' ');
    }
    for x in &mut b[cols] {
        *x = b' ';
    }
    String::from_utf8_lossy(&b).trim_end().to_string()
}

/// The comma fields with the given ones blanked.
fn outside_tokens(line: &str, skip: &[usize]) -> Vec<String> {
    let cut = line.find('$').unwrap_or(line.len());
    let mut t: Vec<String> = line[..cut]
        .split(',')
        .map(|s| s.trim().to_string())
        .collect();
    t.resize(10, String::new());
    for k in skip {
        t[*k].clear();
    }
    t.push(line[cut..].to_string());
    t
}

fn first_field(line: &str) -> String {
    let cut = line.find('$').unwrap_or(line.len());
    let c = &line[..cut];
    let f = if c.contains(',') {
        c.split(',').next().unwrap_or("")
    } else {
        let e = expand_tabs(c);
        return e[..e.len().min(8)].trim().to_uppercase();
    };
    f.trim().to_uppercase()
}

/// What a changed line may differ in: `None` when it may not change at all.
fn check_line(old: &str, new: &str, head: &str, continuation: bool) -> Result<(), String> {
    let free = old[..old.find('$').unwrap_or(old.len())].contains(',');
    let same = match (head, continuation, free) {
        ("GRID", false, false) => outside(old, 24..48) == outside(new, 24..48),
        ("GRID", false, true) => outside_tokens(old, &[3, 4, 5]) == outside_tokens(new, &[3, 4, 5]),
        ("GRID*", false, false) => outside(old, 40..72) == outside(new, 40..72),
        ("GRID*", false, true) => outside_tokens(old, &[3, 4]) == outside_tokens(new, &[3, 4]),
        ("GRID*", true, false) => outside(old, 8..24) == outside(new, 8..24),
        ("GRID*", true, true) => outside_tokens(old, &[1]) == outside_tokens(new, &[1]),
        _ => {
            let include = |l: &str| l.trim_start().to_uppercase().starts_with("INCLUDE");
            include(old) && include(new)
        }
    };
    if same {
        Ok(())
    } else {
        Err(format!("{old:?} became {new:?}"))
    }
}

/// Every changed line of `new` against `old` is a GRID's coordinate fields (or an
/// INCLUDE naming a copy). Returns how many lines changed.
fn assert_only_coordinates(old_path: &Path, new_path: &Path) -> usize {
    let old = String::from_utf8_lossy(&std::fs::read(old_path).expect("old")).into_owned();
    let new = String::from_utf8_lossy(&std::fs::read(new_path).expect("new")).into_owned();
    let (a, b): (Vec<&str>, Vec<&str>) = (old.split('\n').collect(), new.split('\n').collect());
    assert_eq!(
        a.len(),
        b.len(),
        "{}: line count (a widened GRID?)",
        new_path.display()
    );
    let mut head = String::new();
    let mut changed = 0;
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        let f = first_field(x);
        let blank = x[..x.find('$').unwrap_or(x.len())].trim().is_empty();
        let continuation = !blank && (f.is_empty() || f.starts_with('+') || f.starts_with('*'));
        if !blank && !continuation {
            head = f.clone();
        }
        if x != y {
            changed += 1;
            let h = if continuation || head.starts_with("GRID") {
                head.as_str()
            } else {
                ""
            };
            if let Err(e) = check_line(x, y, h, continuation) {
                panic!("{}:{}: {e}", new_path.display(), i + 1);
            }
        }
    }
    changed
}

fn oracle_nodes(python: &Path, deck: &Path) -> serde_json::Value {
    let out = Command::new(python)
        .arg(root().join("scripts/oracle.py"))
        .arg("nastran")
        .arg(deck)
        .output()
        .expect("oracle");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    let key = deck.display().to_string();
    let entry = v[&key].clone();
    assert!(
        entry.get("error").is_none(),
        "pyNastran on {key}: {}",
        entry["error"]
    );
    entry
}

#[test]
fn corpus_decks_morph_with_only_coordinates_changed() {
    let decks = corpus_decks();
    if decks.is_empty() {
        return;
    }
    let python = python();
    if python.is_none() {
        eprintln!("skipped the pyNastran check: no oracle Python");
    }
    let registry = Registry::default();
    let dir = tempfile::tempdir().expect("tmp");
    let mut checked = 0;
    for (n, deck) in decks.iter().enumerate() {
        let Ok(mesh) = registry.read(deck, None) else {
            continue;
        };
        let Some(b) = mesh.bounds() else { continue };
        let size = (0..3).map(|k| b[1][k] - b[0][k]).fold(0.0, f64::max);
        if mesh.points().len() < 4 || size <= 0.0 {
            continue;
        }
        let axis = (0..3)
            .max_by(|&i, &j| (b[1][i] - b[0][i]).total_cmp(&(b[1][j] - b[0][j])))
            .unwrap_or(0);
        // Forty distinct nodes at each end of the longest axis: the low ones fixed,
        // the high ones translated (few sources, so that big decks stay quick).
        let ids = mesh.point_ids().expect("GRID ids");
        let mut order: Vec<usize> = (0..mesh.points().len()).collect();
        order.sort_by(|&i, &j| mesh.points()[i][axis].total_cmp(&mesh.points()[j][axis]));
        let pick = |it: &mut dyn Iterator<Item = &usize>| {
            let mut seen: Vec<[f64; 3]> = Vec::new();
            let mut out = Vec::new();
            for &i in it {
                let p = mesh.points()[i];
                if !seen.contains(&p) {
                    seen.push(p);
                    out.push(ids[i]);
                }
                if out.len() == 40 {
                    break;
                }
            }
            out
        };
        let low = pick(&mut order.iter());
        let high = pick(&mut order.iter().rev());
        let d = 0.01 * size;
        let spec = dir.path().join(format!("m{n}.toml"));
        std::fs::write(
            &spec,
            format!(
                "[[group]]\nselect = {{ ids = {low:?} }}\nmotion = \"fixed\"\n[[group]]\nselect = {{ ids = {high:?} }}\nmotion = {{ translate = [{d}, {}, 0.0] }}\n",
                d / 2.0
            ),
        )
        .expect("spec");
        let out_dir = dir.path().join(format!("d{n}"));
        std::fs::create_dir(&out_dir).expect("dir");
        let name = deck.file_name().expect("name");
        let out = out_dir.join(name);
        let vtu = out_dir.join("morphed.vtu");
        for target in [&out, &vtu] {
            let r = Command::new(env!("CARGO_BIN_EXE_meshmorph"))
                .arg("morph")
                .arg(deck)
                .arg("-o")
                .arg(target)
                .arg("--motion")
                .arg(&spec)
                .arg("--allow-inverted")
                .output()
                .expect("run");
            assert!(
                r.status.success(),
                "{}: {}",
                deck.display(),
                String::from_utf8_lossy(&r.stderr)
            );
            if target == &out {
                let stderr = String::from_utf8_lossy(&r.stderr);
                assert!(!stderr.contains("widened"), "{}: {stderr}", deck.display());
                let mut changed = assert_only_coordinates(deck, &out);
                // Included files with moved GRIDs: their copies beside the output.
                for line in stderr.lines().filter(|l| l.contains("(an included file")) {
                    let (src, rest) = line.split_once(" -> ").expect("copy line");
                    let copy = rest.split(" (").next().expect("copy");
                    changed += assert_only_coordinates(Path::new(src), Path::new(copy));
                }
                assert!(changed > 0, "{}: nothing moved", deck.display());
            }
        }
        if let Some(py) = &python {
            let theirs = oracle_nodes(py, &out);
            let morphed = registry.read(&vtu, None).expect("vtu");
            let ids = morphed.point_ids().expect("ids");
            let nodes = theirs["nodes"].as_object().expect("nodes");
            assert_eq!(nodes.len(), ids.len(), "{}", deck.display());
            for (id, p) in ids.iter().zip(morphed.points()) {
                let q = nodes[&id.to_string()].as_array().expect("node");
                for k in 0..3 {
                    let qk = q[k].as_f64().expect("coordinate");
                    assert!(
                        (qk - p[k]).abs() <= 1e-5 * size,
                        "{}: GRID {id}: pyNastran {qk}, morph {}",
                        deck.display(),
                        p[k]
                    );
                }
            }
        }
        checked += 1;
    }
    assert!(checked >= 5, "{checked} decks checked");
}

#[test]
fn in_place_names_the_output_and_keeps_the_input() {
    let dir = tempfile::tempdir().expect("tmp");
    let deck = dir.path().join("plate.bdf");
    std::fs::copy(root().join("fixtures/plate_spcd.bdf"), &deck).expect("copy");
    let before = std::fs::read(&deck).expect("read");
    let run = |extra: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_meshmorph"))
            .arg("morph")
            .arg(&deck)
            .args(extra)
            .output()
            .expect("run")
    };
    let r = run(&["--in-place"]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let morphed = dir.path().join("plate.morphed.bdf");
    assert!(morphed.exists());
    assert_eq!(
        std::fs::read(&deck).expect("read"),
        before,
        "the input is untouched"
    );
    assert!(assert_only_coordinates(&deck, &morphed) > 0);
    // Over the input: refused, unless --overwrite.
    let r = run(&["--in-place", "-o", deck.to_str().expect("path")]);
    assert_eq!(r.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&r.stderr).contains("refusing"));
    assert_eq!(std::fs::read(&deck).expect("read"), before);
    let r = run(&[
        "--in-place",
        "-o",
        deck.to_str().expect("path"),
        "--overwrite",
    ]);
    assert!(r.status.success());
    assert_eq!(
        std::fs::read(&deck).expect("read"),
        std::fs::read(&morphed).expect("read")
    );
    // Neither -o nor --in-place is a usage error.
    assert_eq!(run(&[]).status.code(), Some(2));
}

/// Every corpus Fluent file, morphed by a small translation of one group of nodes
/// with another fixed: outside its node sections' bodies the output is the input
/// byte for byte (zones, faces, cells, settings, binary sections), vtkFLUENTReader
/// reads it (where it reads the input; it fails on elbow.msh), and its points are
/// the morph's as the same morph writes them to a VTU.
#[test]
fn corpus_fluent_files_morph_with_only_their_nodes_changed() {
    let dir = root().join("../shared/corpus/fluent");
    if !dir.exists() {
        eprintln!("skipped: no ../shared/corpus");
        return;
    }
    let registry = Registry::default();
    let tmp = tempfile::tempdir().expect("tmp");
    let mut checked = 0;
    for name in [
        "rotateSphere.msh",
        "mesh.msh",
        "elbow.msh",
        "wedge_cylinder.cas",
    ] {
        let input = dir.join(name);
        let mesh = registry.read(&input, None).expect(name);
        let b = mesh.bounds().expect("bounds");
        let size = (0..3).map(|k| b[1][k] - b[0][k]).fold(0.0, f64::max);
        let axis = (0..3)
            .max_by(|&i, &j| (b[1][i] - b[0][i]).total_cmp(&(b[1][j] - b[0][j])))
            .unwrap_or(0);
        let mut order: Vec<usize> = (0..mesh.points().len()).collect();
        order.sort_by(|&i, &j| mesh.points()[i][axis].total_cmp(&mesh.points()[j][axis]));
        // Node ids are 1-based indices here.
        let low: Vec<usize> = order.iter().take(30).map(|i| i + 1).collect();
        let high: Vec<usize> = order.iter().rev().take(30).map(|i| i + 1).collect();
        let spec = tmp.path().join(format!("{name}.toml"));
        std::fs::write(
            &spec,
            format!(
                "[[group]]\nselect = {{ ids = {low:?} }}\nmotion = \"fixed\"\n[[group]]\nselect = {{ ids = {high:?} }}\nmotion = {{ translate = [{}, {}, 0.0] }}\n",
                0.01 * size,
                0.005 * size
            ),
        )
        .expect("spec");
        let out = tmp.path().join(format!("morphed_{name}"));
        let vtu = tmp.path().join(format!("{name}.vtu"));
        for target in [&out, &vtu] {
            let mut cmd = Command::new(env!("CARGO_BIN_EXE_meshmorph"));
            cmd.arg("morph").arg(&input).arg("-o").arg(target);
            if target == &out {
                cmd.args(["--to", "fluent"]);
            }
            let r = cmd
                .arg("--motion")
                .arg(&spec)
                .arg("--allow-inverted")
                .output()
                .expect("run");
            assert!(
                r.status.success(),
                "{name}: {}",
                String::from_utf8_lossy(&r.stderr)
            );
        }
        let before = std::fs::read(&input).expect("input");
        let after = std::fs::read(&out).expect("output");
        let a = meshmorph_fluent::read_fluent(&before).expect("before");
        let z = meshmorph_fluent::read_fluent(&after).expect("after");
        let strip = |d: &[u8], m: &meshmorph_fluent::FluentMesh| -> Vec<u8> {
            let mut bodies: Vec<(usize, usize)> =
                m.node_zones.iter().filter_map(|z| z.body).collect();
            bodies.sort();
            let mut v = Vec::new();
            let mut at = 0;
            for (s, e) in bodies {
                v.extend_from_slice(&d[at..s]);
                at = e;
            }
            v.extend_from_slice(&d[at..]);
            v
        };
        assert_eq!(
            strip(&before, &a),
            strip(&after, &z),
            "{name}: outside the node bodies"
        );
        // ASCII coordinates keep the file's digits (issue 17): no value written has
        // more significant digits than the input's longest, and an unmoved node's
        // line is the one read.
        let digits = |d: &[u8], m: &meshmorph_fluent::FluentMesh| -> (usize, Vec<String>) {
            let mut most = 0;
            let mut lines = Vec::new();
            for z in m.node_zones.iter().filter(|z| z.binary_width == 0) {
                let Some((s, e)) = z.body else { continue };
                let text = String::from_utf8_lossy(&d[s..e]).to_string();
                for t in text.split_ascii_whitespace() {
                    let mantissa = t.split(['e', 'E']).next().unwrap_or("");
                    let n = mantissa
                        .bytes()
                        .filter(u8::is_ascii_digit)
                        .skip_while(|&b| b == b'0')
                        .count();
                    most = most.max(n);
                }
                lines.extend(text.lines().map(str::to_string));
            }
            (most, lines)
        };
        let (most_before, lines_before) = digits(&before, &a);
        let (most_after, lines_after) = digits(&after, &z);
        assert!(
            most_after <= most_before,
            "{name}: {most_after} significant digits written, {most_before} read"
        );
        if !lines_before.is_empty() {
            let same = lines_before
                .iter()
                .zip(&lines_after)
                .filter(|(x, y)| x == y)
                .count();
            let unmoved = a.nodes.iter().zip(&z.nodes).filter(|(p, q)| p == q).count();
            assert!(
                same >= unmoved,
                "{name}: {same} lines kept, {unmoved} nodes unmoved"
            );
        }
        let morphed = registry.read(&vtu, None).expect("vtu");
        let moved = a.nodes.iter().zip(&z.nodes).filter(|(p, q)| p != q).count();
        assert!(moved > 30, "{name}: {moved} nodes moved");
        // The written coordinates are the morph's, to the file's precision.
        for (p, q) in z.nodes.iter().zip(morphed.points()) {
            for k in 0..3 {
                assert!((p[k] - q[k]).abs() <= 1e-6 * size, "{name}: {p:?} vs {q:?}");
            }
        }
        if let (Some(py), true) = (python(), name != "elbow.msh") {
            let v = Command::new(py)
                .arg(root().join("scripts/oracle.py"))
                .arg("fluent")
                .arg(&out)
                .output()
                .expect("oracle");
            assert!(v.status.success(), "{}", String::from_utf8_lossy(&v.stderr));
            let v: serde_json::Value = serde_json::from_slice(&v.stdout).expect("json");
            let e = &v[&out.display().to_string()];
            let pts: Vec<f64> = e["points"]
                .as_array()
                .unwrap_or_else(|| panic!("{name}: VTK read nothing: {e}"))
                .iter()
                .filter_map(serde_json::Value::as_f64)
                .collect();
            assert_eq!(
                pts.len(),
                3 * morphed.points().len(),
                "{name}: VTK's points"
            );
            for (i, q) in morphed.points().iter().enumerate() {
                for k in 0..3 {
                    assert!(
                        (pts[3 * i + k] - q[k]).abs() <= 1e-6 * size,
                        "{name}: VTK point {i}"
                    );
                }
            }
        }
        checked += 1;
    }
    assert_eq!(checked, 4);
}
