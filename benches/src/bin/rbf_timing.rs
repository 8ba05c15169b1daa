//! Times an RBF fit and evaluation (thin-plate spline unless KERNEL is given) in process, for A/B runs of two
//! builds on a noisy machine: `rbf_timing N SOURCES REPEAT [KERNEL]` fits SOURCES boundary
//! nodes of an N^3-cell block and evaluates at every node REPEAT times, and prints
//! the minimum and median seconds of each as JSON. RAYON_NUM_THREADS=1 for one core.

use std::time::Instant;

use meshmorph_morph::kernel::{Kernel, ThinPlateSpline};
use meshmorph_morph::rbf::{fit, Polynomial, RbfSettings};

fn summary(mut v: Vec<f64>) -> serde_json::Value {
    v.sort_by(f64::total_cmp);
    serde_json::json!({ "min": v[0], "median": v[v.len() / 2] })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let usage = "usage: rbf_timing N SOURCES REPEAT [KERNEL]";
    let n: usize = args.next().ok_or(usage)?.parse()?;
    let sources: usize = args.next().ok_or(usage)?.parse()?;
    let repeat: usize = args.next().ok_or(usage)?.parse::<usize>()?.max(1);
    let kernel = match args.next() {
        Some(name) => Kernel::from_name(&name, 1.0, None)?,
        None => Kernel::ThinPlateSpline(ThinPlateSpline { shape: 1.0 }),
    };
    let points = meshmorph_benches::hex_block(n).points().to_vec();
    let (centres, displacements) = meshmorph_benches::boundary_sources(n, &points, sources);
    let settings = RbfSettings {
        kernel,
        polynomial: Polynomial::Linear,
        dimension: 3,
    };
    let (mut fits, mut evals) = (Vec::new(), Vec::new());
    let mut out = vec![[0.0; 3]; points.len()];
    for _ in 0..repeat {
        let t = Instant::now();
        let rbf = fit(&settings, &centres, &displacements)?;
        fits.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        rbf.eval(&points, &mut out);
        evals.push(t.elapsed().as_secs_f64());
    }
    let json = serde_json::json!({
        "nodes": points.len(),
        "sources": centres.len(),
        "fit": summary(fits),
        "evaluate": summary(evals),
        "check": out[out.len() / 3],
    });
    println!("{json}");
    Ok(())
}
