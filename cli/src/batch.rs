//! `convert --batch`: every mesh under the given files, folders and globs, converted
//! in parallel (rayon), each failure reported and the rest carried on. The folder
//! structure below each folder input is kept under `--out-dir`; outputs that exist
//! are left alone (and counted as skipped) unless `--force`, so a re-run converts what
//! is new. Exit code 2 when any file could not be read or written, as in `audit`.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Mutex;

use indicatif::ProgressStyle;
use meshmorph_io::Registry;
use rayon::prelude::*;
use serde::Serialize;

pub(crate) struct Job {
    pub inputs: Vec<PathBuf>,
    pub from: Option<String>,
    pub to: Option<String>,
    pub options: Vec<String>,
    pub read_options: Vec<String>,
    pub out_dir: Option<PathBuf>,
    pub recursive: bool,
    pub follow: bool,
    pub jobs: Option<usize>,
    pub shard: Option<meshmorph_api::shard::Shard>,
    pub force: bool,
    pub json: bool,
    /// Verify each output against this reference once written.
    pub verify: Option<String>,
}

#[derive(Serialize)]
struct Done {
    input: String,
    output: String,
    points: usize,
    cells: usize,
}

#[derive(Serialize)]
struct Failed {
    input: String,
    error: String,
}

#[derive(Serialize)]
struct Summary {
    converted: Vec<Done>,
    /// Outputs that existed and were left alone (no `--force`): a re-run of a batch
    /// converts what is new.
    skipped: Vec<String>,
    failed: Vec<Failed>,
}

pub(crate) fn run(registry: &Registry, job: &Job) -> anyhow::Result<ExitCode> {
    let to = job
        .to
        .as_deref()
        .ok_or_else(|| anyhow::anyhow!("--batch needs --to FORMAT"))?;
    let out_dir = job
        .out_dir
        .as_deref()
        .ok_or_else(|| anyhow::anyhow!("--batch needs --out-dir DIR"))?;
    let format = registry.by_name(to)?;
    // A format whose mesh is a folder (an OpenFOAM case) writes one per input,
    // named as the input without its extension.
    let ext = match format.writes_folders() {
        true => "",
        false => format.info().extensions.first().copied().unwrap_or(to),
    };
    let options = crate::parse_options(&job.options)?;
    let read_options = crate::parse_options(&job.read_options)?;
    let mut found = crate::walk::expand_said(registry, &job.inputs, job.recursive, job.follow)?;
    let (files, _) = crate::take_shard(found.files, |(f, _)| f.as_path(), job.shard);
    // Folders that could not be listed are every shard's; the first reports them.
    if job.shard.is_some_and(|s| s.index > 0) {
        found.unreadable.clear();
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(job.jobs.unwrap_or(0))
        .build()?;
    // indicatif draws nothing when standard error is not a terminal.
    let bar = crate::progress_bar(files.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} {wide_msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let done = Mutex::new(Vec::new());
    let skipped = Mutex::new(Vec::new());
    let failed = Mutex::new(Vec::new());
    pool.install(|| {
        files.par_iter().for_each(|(file, base)| {
            let relative = file.strip_prefix(base).unwrap_or(file);
            let output = out_dir.join(relative).with_extension(ext);
            if output.exists() && !job.force {
                skipped
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .push(output.display().to_string());
                bar.inc(1);
                return;
            }
            let result = (|| -> anyhow::Result<Done> {
                if let Some(parent) = output.parent() {
                    std::fs::create_dir_all(parent)?;
                }
                // Each conversion is a run of its own: its output may not be its
                // input (an --out-dir over the inputs with the same extension).
                let mut run = crate::new_run();
                run.input(file)?;
                let id = run.output(&output)?;
                let converted = registry.convert_into_run(
                    &mut run,
                    file,
                    job.from.as_deref(),
                    &read_options,
                    id,
                    Some(to),
                    &options,
                )?;
                let mesh = converted.mesh;
                crate::print_warnings(&mut run);
                crate::note_surface(registry, &mesh, &output, Some(to));
                run.commit()?;
                crate::note_left_out(file, &output, &converted.left_out);
                if let Some(r) = &job.verify {
                    crate::verify::written(registry, &output, r).map_err(anyhow::Error::msg)?;
                }
                Ok(Done {
                    input: file.display().to_string(),
                    output: output.display().to_string(),
                    points: mesh.points().len(),
                    cells: mesh.cell_count(),
                })
            })();
            match result {
                Ok(d) => done.lock().unwrap_or_else(|e| e.into_inner()).push(d),
                Err(e) => failed
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .push(Failed {
                        input: file.display().to_string(),
                        error: crate::error_text(&e),
                    }),
            }
            bar.set_message(file.display().to_string());
            bar.inc(1);
        });
    });
    bar.finish_and_clear();
    let mut summary = Summary {
        converted: done.into_inner().unwrap_or_else(|e| e.into_inner()),
        skipped: skipped.into_inner().unwrap_or_else(|e| e.into_inner()),
        failed: failed.into_inner().unwrap_or_else(|e| e.into_inner()),
    };
    summary.skipped.sort();
    summary
        .failed
        .extend(found.unreadable.iter().map(|(p, e)| Failed {
            input: p.display().to_string(),
            error: format!("{}: cannot read the folder: {e}", p.display()),
        }));
    summary.converted.sort_by(|a, b| a.input.cmp(&b.input));
    summary.failed.sort_by(|a, b| a.input.cmp(&b.input));
    if job.json {
        outln!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        for d in &summary.converted {
            say!(
                "{} -> {}: {} points, {} cells",
                d.input,
                d.output,
                d.points,
                d.cells
            );
        }
        say!(
            "{} converted, {} skipped (their outputs exist; --force replaces them), {} failed",
            summary.converted.len(),
            summary.skipped.len(),
            summary.failed.len()
        );
        for f in &summary.failed {
            eprintln!("failed: {}", f.error);
        }
    }
    // Exit codes as everywhere: a file that could not be read or written is 2.
    Ok(if summary.failed.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(2)
    })
}
