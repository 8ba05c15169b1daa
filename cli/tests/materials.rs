//! Elasticity on a Nastran deck takes each element's material from the deck: E and
//! NU of the MAT1 its PSHELL names, and the PSHELL's thickness (plane stress, so the
//! stiffness scales with E t). Checked against scikit-fem with the same
//! per-element E t and nu on the same plate.

use std::process::Command;

use meshmorph_io::Registry;

#[allow(dead_code)]
mod common;
use common::{python, root};

/// A 2 x 1 plate of 8 x 4 CQUAD4s: PID 1 (E 1, NU 0.3, T 1) left of x = 1, PID 2
/// (E 3, G 1.2 so NU 0.25, T 2) right of it.
fn deck() -> String {
    let (nx, ny) = (8, 4);
    let mut text = String::from("BEGIN BULK\n");
    for j in 0..=ny {
        for i in 0..=nx {
            let id = j * (nx + 1) + i + 1;
            text += &format!("GRID,{id},,{},{},0.0\n", i as f64 * 0.25, j as f64 * 0.25);
        }
    }
    for j in 0..ny {
        for i in 0..nx {
            let g = |i: usize, j: usize| j * (nx + 1) + i + 1;
            let pid = if i < nx / 2 { 1 } else { 2 };
            text += &format!(
                "CQUAD4,{},{pid},{},{},{},{}\n",
                j * nx + i + 1,
                g(i, j),
                g(i + 1, j),
                g(i + 1, j + 1),
                g(i, j + 1)
            );
        }
    }
    text += "PSHELL,1,10,1.0\nPSHELL,2,20,2.0\nMAT1,10,1.0,,0.3\nMAT1,20,3.0,1.2\nENDDATA\n";
    text
}

#[test]
fn elasticity_takes_the_decks_materials() {
    let Some(python) = python() else {
        eprintln!("skipped: no oracle python");
        return;
    };
    let dir = tempfile::tempdir().expect("tmp");
    let input = dir.path().join("plate.bdf");
    std::fs::write(&input, deck()).expect("deck");
    let spec = dir.path().join("motion.toml");
    std::fs::write(
        &spec,
        "[[group]]\nselect = { plane = { point = [0, 0, 0], normal = [1, 0, 0], tolerance = 1e-9 } }\n\
         motion = \"fixed\"\n[[group]]\nselect = { plane = { point = [2, 0, 0], normal = [1, 0, 0], \
         tolerance = 1e-9 } }\nmotion = { translate = [0.1, 0.05, 0] }\n",
    )
    .expect("spec");
    let out = dir.path().join("out.vtu");
    let run = Command::new(env!("CARGO_BIN_EXE_meshmorph"))
        .args(["morph"])
        .arg(&input)
        .arg("-o")
        .arg(&out)
        .args(["--method", "elastic", "--motion"])
        .arg(&spec)
        .output()
        .expect("run");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let registry = Registry::default();
    let before = registry.read(&input, None).expect("deck");
    let after = registry.read(&out, None).expect("out");
    let ours: Vec<[f64; 3]> = before
        .points()
        .iter()
        .zip(after.points())
        .map(|(p, q)| [q[0] - p[0], q[1] - p[1], 0.0])
        .collect();
    // scikit-fem with E t and nu per element, the same prescribed nodes.
    let cells: Vec<Vec<usize>> = before.cells()[0].iter().map(|c| c.to_vec()).collect();
    let left = |c: &Vec<usize>| before.points()[c[0]][0] < 1.0 - 1e-9;
    let e_cells: Vec<f64> = cells
        .iter()
        .map(|c| if left(c) { 1.0 } else { 6.0 })
        .collect();
    let nu_cells: Vec<f64> = cells
        .iter()
        .map(|c| if left(c) { 0.3 } else { 0.25 })
        .collect();
    let (mut nodes, mut values) = (Vec::new(), Vec::new());
    for (n, p) in before.points().iter().enumerate() {
        if p[0] < 1e-9 {
            nodes.push(n);
            values.push([0.0, 0.0, 0.0]);
        } else if p[0] > 2.0 - 1e-9 {
            nodes.push(n);
            values.push([0.1, 0.05, 0.0]);
        }
    }
    let case = serde_json::json!({
        "points": before.points(), "dim": 2, "cells": cells, "kind": "quad",
        "method": "elastic", "E": 1.0, "nu": 0.3, "E_cells": e_cells, "nu_cells": nu_cells,
        "nodes": nodes, "values": values,
    });
    let path = dir.path().join("case.json");
    std::fs::write(&path, case.to_string()).expect("case");
    let oracle = Command::new(&python)
        .arg(root().join("scripts/oracle.py"))
        .arg("fem")
        .arg(&path)
        .output()
        .expect("oracle");
    assert!(
        oracle.status.success(),
        "{}",
        String::from_utf8_lossy(&oracle.stderr)
    );
    let theirs: serde_json::Value = serde_json::from_slice(&oracle.stdout).expect("json");
    let theirs = theirs["displacements"].as_array().expect("displacements");
    let mut differs_from_uniform = 0;
    for (n, (a, b)) in ours.iter().zip(theirs).enumerate() {
        for k in 0..2 {
            let b = b[k].as_f64().expect("number");
            assert!(
                (a[k] - b).abs() < 1e-9,
                "node {n} component {k}: {} vs {b}",
                a[k]
            );
        }
        // Uniform material would put the plate's middle column halfway across.
        let p = before.points()[n];
        if (p[0] - 1.0).abs() < 1e-9 && (a[0] - 0.05).abs() > 1e-3 {
            differs_from_uniform += 1;
        }
    }
    assert_eq!(differs_from_uniform, 5, "the stiffer right half moves less");
}
