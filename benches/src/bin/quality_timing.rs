//! Times meshmorph's quality measures in process, for scripts/bench_quality.py:
//! `quality_timing FILE REPEAT MEASURE...` reads FILE once, then for each measure
//! runs `meshmorph_quality::cell_values` REPEAT times and prints the median seconds
//! as JSON (`{"read": s, "measures": {name: s}}`).

use std::path::PathBuf;
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let usage = "usage: quality_timing FILE REPEAT MEASURE...";
    let file = PathBuf::from(args.next().ok_or(usage)?);
    let repeat: usize = args.next().ok_or(usage)?.parse()?;
    let names: Vec<String> = args.collect();
    let t = Instant::now();
    let mesh = meshmorph_io::Registry::default().read(&file, None)?;
    let read = t.elapsed().as_secs_f64();
    let mut out = serde_json::Map::new();
    for name in &names {
        let mut times = Vec::with_capacity(repeat);
        for _ in 0..repeat.max(1) {
            let t = Instant::now();
            let v = meshmorph_quality::cell_values(&mesh, name)?;
            times.push(t.elapsed().as_secs_f64());
            std::hint::black_box(v);
        }
        out.insert(name.clone(), serde_json::json!(median(times)));
    }
    println!(
        "{}",
        serde_json::json!({"read": read, "cells": mesh.cell_count(), "measures": out})
    );
    Ok(())
}
