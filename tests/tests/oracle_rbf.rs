//! scipy as the oracle for the RBF family: for every kernel scipy's
//! `RBFInterpolator` has, with its epsilon and a linear polynomial (degree 1), our
//! field equals scipy's at every target to 1e-8 of the largest displacement, in 3D
//! and in 2D; for positive definite kernels also without a polynomial and with a
//! constant. Wendland kernels (compact support, sparse solver) against a dense numpy
//! solve of the same saddle system. Greedy selection with a zero tolerance must end
//! with every source used and the same field.

use std::path::PathBuf;

use meshmorph_morph::greedy::GreedySettings;
use meshmorph_morph::{rbf, Kernel, Polynomial, RbfSettings};
use meshmorph_tests::*;
use serde_json::{json, Value};

struct Case {
    kernel: &'static str,
    shape: f64,
    radius: Option<f64>,
    degree: i64,
    dim: usize,
    sources: Vec<[f64; 3]>,
    displacements: Vec<[f64; 3]>,
    targets: Vec<[f64; 3]>,
}

fn case(
    kernel: &'static str,
    shape: f64,
    radius: Option<f64>,
    degree: i64,
    dim: usize,
    seed: u64,
) -> Case {
    let mut g = Lcg(seed);
    let sources: Vec<[f64; 3]> = (0..120).map(|_| g.point(dim)).collect();
    let displacements: Vec<[f64; 3]> = sources
        .iter()
        .map(|p| {
            [
                0.1 * (3.0 * p[0]).sin(),
                0.05 * p[1] * p[0],
                if dim == 3 { 0.02 * p[2] } else { 0.0 },
            ]
        })
        .collect();
    let targets: Vec<[f64; 3]> = (0..300).map(|_| g.point(dim)).collect();
    Case {
        kernel,
        shape,
        radius,
        degree,
        dim,
        sources,
        displacements,
        targets,
    }
}

fn as_json(c: &Case) -> Value {
    let pts = |v: &[[f64; 3]]| -> Vec<Vec<f64>> { v.iter().map(|p| p[..c.dim].to_vec()).collect() };
    json!({
        "kernel": c.kernel,
        "epsilon": c.shape,
        "radius": c.radius,
        "degree": c.degree,
        "sources": pts(&c.sources),
        "displacements": pts(&c.displacements),
        "targets": pts(&c.targets),
    })
}

fn ours(c: &Case) -> Vec<[f64; 3]> {
    let settings = settings(c);
    let field = rbf::fit(&settings, &c.sources, &c.displacements)
        .unwrap_or_else(|e| panic!("{}: {e}", c.kernel));
    let mut out = vec![[0.0; 3]; c.targets.len()];
    field.eval(&c.targets, &mut out);
    out
}

fn settings(c: &Case) -> RbfSettings {
    RbfSettings {
        kernel: Kernel::from_name(c.kernel, c.shape, c.radius).expect("kernel"),
        polynomial: match c.degree {
            1 => Polynomial::Linear,
            0 => Polynomial::Constant,
            _ => Polynomial::None,
        },
        dimension: c.dim,
    }
}

fn assert_close(what: &str, ours: &[[f64; 3]], theirs: &Value, dim: usize, scale: f64) {
    let t = floats(theirs);
    assert_eq!(t.len(), ours.len() * dim, "{what}: values");
    let mut worst: f64 = 0.0;
    for (i, o) in ours.iter().enumerate() {
        for k in 0..dim {
            worst = worst.max((o[k] - t[i * dim + k]).abs());
        }
    }
    // The bar: the same displacement to 1e-8 (displacements here are about 0.1).
    assert!(
        worst <= 1e-8,
        "{what}: largest difference {worst:.3e} (displacements up to {scale:.3e})"
    );
}

#[test]
fn every_kernel_matches_scipy_or_a_dense_solve() {
    let Some(python) = oracle_python() else {
        return;
    };
    let mut cases = Vec::new();
    let mut seed = 7;
    for dim in [3, 2] {
        for (kernel, shape) in [
            ("linear", 1.0),
            ("cubic", 1.0),
            ("quintic", 1.0),
            ("tps", 1.0),
            ("mq", 2.0),
            ("imq", 2.0),
            ("iq", 2.0),
            // Narrow enough that the system is well conditioned in 2D too: a flat
            // gaussian's matrix is so ill-conditioned that two exact solvers differ.
            ("gaussian", 5.0),
        ] {
            seed += 1;
            cases.push(case(kernel, shape, None, 1, dim, seed));
        }
        for (kernel, shape) in [("imq", 3.0), ("iq", 3.0), ("gaussian", 5.0)] {
            for degree in [-1, 0] {
                seed += 1;
                cases.push(case(kernel, shape, None, degree, dim, seed));
            }
        }
        for kernel in ["wendland-c0", "wendland-c2", "wendland-c4", "wendland-c6"] {
            for degree in [1, -1] {
                seed += 1;
                cases.push(case(kernel, 1.0, Some(0.6), degree, dim, seed));
            }
        }
    }
    let tmp = tempfile::tempdir().expect("tmp");
    let file = tmp.path().join("cases.json");
    std::fs::write(
        &file,
        serde_json::to_string(&cases.iter().map(as_json).collect::<Vec<_>>()).expect("json"),
    )
    .expect("write");
    let answers = oracle(&python, "rbf", &[file]);
    for (c, theirs) in cases.iter().zip(answers.as_array().expect("answers")) {
        let what = format!("{} degree {} in {}D", c.kernel, c.degree, c.dim);
        let scale = c
            .displacements
            .iter()
            .flatten()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        assert_close(&what, &ours(c), theirs, c.dim, scale);
    }
}

#[test]
fn greedy_with_zero_tolerance_uses_every_source_and_the_full_field() {
    // Positive definite (growing Cholesky), conditionally positive definite with a
    // linear or constant term (growing Cholesky of the projected kernel), in 3D and 2D.
    // (A sharper mq in 2D: at shape 2 the 120 sources make it so flat that two exact
    // interpolants differ by 2e-8 between the sources.)
    for (kernel, degree, dim) in [
        ("gaussian", 1, 3),
        ("tps", 1, 3),
        ("cubic", 1, 3),
        ("mq", 1, 3),
        ("linear", 1, 3),
        ("mq", 0, 3),
        ("linear", 0, 3),
        ("tps", 1, 2),
        ("cubic", 1, 2),
        ("mq", 0, 2),
    ] {
        let kernel_name = kernel;
        let shape = if dim == 2 && kernel == "mq" { 4.0 } else { 2.0 };
        let c = case(kernel, shape, None, degree, dim, 99);
        let settings = settings(&c);
        let full = rbf::fit(&settings, &c.sources, &c.displacements).expect("full");
        let greedy = meshmorph_morph::greedy::fit(
            &settings,
            &GreedySettings {
                tolerance: 0.0,
                max_centres: 10_000,
                residual_correction: true,
            },
            &c.sources,
            &c.displacements,
        )
        .expect("greedy");
        assert_eq!(
            greedy.centres().len(),
            c.sources.len(),
            "{kernel_name} degree {degree} {dim}D"
        );
        let (mut a, mut b) = (
            vec![[0.0; 3]; c.targets.len()],
            vec![[0.0; 3]; c.targets.len()],
        );
        full.eval(&c.targets, &mut a);
        greedy.eval(&c.targets, &mut b);
        let worst = a
            .iter()
            .flatten()
            .zip(b.iter().flatten())
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-8,
            "{kernel_name} degree {degree} {dim}D: greedy differs from the full fit by {worst:e}"
        );
        // A loose tolerance stops early, and still meets it at every source.
        let loose = meshmorph_morph::greedy::fit(
            &settings,
            &GreedySettings {
                tolerance: 0.05,
                max_centres: 10_000,
                residual_correction: true,
            },
            &c.sources,
            &c.displacements,
        )
        .expect("greedy");
        assert!(
            loose.centres().len() < c.sources.len(),
            "{kernel_name} degree {degree} {dim}D: {} centres",
            loose.centres().len()
        );
        let mut at = vec![[0.0; 3]; c.sources.len()];
        loose.eval(&c.sources, &mut at);
        let dmax = c
            .displacements
            .iter()
            .map(|d| (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt())
            .fold(0.0, f64::max);
        for (v, d) in at.iter().zip(&c.displacements) {
            let e = ((v[0] - d[0]).powi(2) + (v[1] - d[1]).powi(2) + (v[2] - d[2]).powi(2)).sqrt();
            assert!(
                e <= 0.05 * dmax * (1.0 + 1e-9),
                "{kernel_name} degree {degree} {dim}D: error {e} above the tolerance"
            );
        }
    }
}

#[test]
fn kernels_that_need_a_polynomial_say_so() {
    for (kernel, poly) in [
        ("tps", Polynomial::None),
        ("cubic", Polynomial::Constant),
        ("linear", Polynomial::None),
    ] {
        let settings = RbfSettings {
            kernel: Kernel::from_name(kernel, 1.0, None).expect("kernel"),
            polynomial: poly,
            dimension: 3,
        };
        let c = case(kernel, 1.0, None, 1, 3, 5);
        let err = rbf::fit(&settings, &c.sources, &c.displacements).expect_err("ill-posed");
        assert!(
            err.to_string().contains("needs at least"),
            "{kernel}: {err}"
        );
    }
    let _ = PathBuf::new();
}
