//! Read and write throughput of each format on the same mesh, in process.
//! `cargo bench -p meshmorph-benches --bench formats` (MESHMORPH_BENCH_N sets the
//! block size, default 100: 1 M hexahedra). Peers: scripts/bench_formats.py.

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use meshmorph_core::WriteOptions;
use meshmorph_io::Registry;

fn files(dir: &std::path::Path) -> Vec<(&'static str, PathBuf, WriteOptions)> {
    vec![
        ("nastran small", dir.join("m.bdf"), WriteOptions::new()),
        (
            "nastran free",
            dir.join("m_free.bdf"),
            WriteOptions::new().with("field", "free"),
        ),
        (
            "vtu raw",
            dir.join("m_raw.vtu"),
            WriteOptions::new().with("encoding", "raw"),
        ),
        ("vtu base64", dir.join("m_b64.vtu"), WriteOptions::new()),
        (
            "vtu zlib",
            dir.join("m_zlib.vtu"),
            WriteOptions::new()
                .with("encoding", "raw")
                .with("compress", "zlib"),
        ),
        ("vtk binary", dir.join("m.vtk"), WriteOptions::new()),
    ]
}

fn bench(c: &mut Criterion) {
    let n: usize = std::env::var("MESHMORPH_BENCH_N")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100);
    let mesh = meshmorph_benches::hex_block(n);
    let registry = Registry::default();
    let dir = tempfile::tempdir().expect("tempdir");
    let mut group = c.benchmark_group(format!("read {} hexahedra", n * n * n));
    group.sample_size(10);
    for (name, path, opts) in files(dir.path()) {
        registry.write(&mesh, &path, None, &opts).expect("write");
        let bytes = std::fs::metadata(&path).expect("size").len();
        group.throughput(Throughput::Bytes(bytes));
        group.bench_function(name, |b| {
            b.iter(|| registry.read(&path, None).expect("read"))
        });
    }
    group.finish();
    let mut group = c.benchmark_group(format!("write {} hexahedra", n * n * n));
    group.sample_size(10);
    for (name, path, opts) in files(dir.path()) {
        let bytes = std::fs::metadata(&path).expect("size").len();
        group.throughput(Throughput::Bytes(bytes));
        group.bench_function(name, |b| {
            b.iter(|| registry.write(&mesh, &path, None, &opts).expect("write"))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
