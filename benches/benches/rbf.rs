//! The thin-plate-spline RBF on issue 5's 100 k case, in process: the fit on S
//! scattered boundary sources and the evaluation at every node of a 46^3 block (103,823
//! nodes), and the quality summary that `morph` measures before and after.
//! `cargo bench -p meshmorph-benches --bench rbf` (MESHMORPH_BENCH_N sets the block's
//! cells per side, default 46; MESHMORPH_BENCH_SOURCES the sources, default 1000).
//! The whole-process comparison with scipy is scripts/bench_morph.py.

use criterion::{criterion_group, criterion_main, Criterion};
use meshmorph_morph::kernel::{Kernel, ThinPlateSpline};
use meshmorph_morph::rbf::{fit, Polynomial, RbfSettings};

fn env(name: &str, default: usize) -> usize {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn bench(c: &mut Criterion) {
    let n = env("MESHMORPH_BENCH_N", 46);
    let sources = env("MESHMORPH_BENCH_SOURCES", 1000);
    let mesh = meshmorph_benches::hex_block(n);
    let points = mesh.points().to_vec();
    let (centres, displacements) = meshmorph_benches::boundary_sources(n, &points, sources);
    let settings = RbfSettings {
        kernel: Kernel::ThinPlateSpline(ThinPlateSpline { shape: 1.0 }),
        polynomial: Polynomial::Linear,
        dimension: 3,
    };
    let mut group = c.benchmark_group(format!(
        "tps, {} sources, {} nodes",
        centres.len(),
        points.len()
    ));
    group.sample_size(10);
    group.bench_function("fit", |b| {
        b.iter(|| fit(&settings, &centres, &displacements).expect("fit"))
    });
    let rbf = fit(&settings, &centres, &displacements).expect("fit");
    let mut out = vec![[0.0; 3]; points.len()];
    group.bench_function("evaluate", |b| b.iter(|| rbf.eval(&points, &mut out)));
    group.bench_function("quality summary", |b| {
        b.iter(|| meshmorph_quality::summary(&mesh))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
