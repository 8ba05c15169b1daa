//! `quality` (a mesh with one cell array per measure) and `audit` (statistics and
//! checks over many files, as text, JSON, CSV and HTML). The measures and the
//! statistics are meshmorph-quality's; this wires files to them.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;
use indicatif::ProgressStyle;
use meshmorph_api::audit::AuditOptions;
use meshmorph_core::Mesh;
use meshmorph_io::Registry;
use meshmorph_quality::audit::{self, Report, Threshold};

/// The measures written or audited when `--metrics` is not given (the library's
/// list, comma-joined for the flag's default).
pub(crate) static DEFAULT_METRICS: std::sync::LazyLock<String> =
    std::sync::LazyLock::new(|| meshmorph_api::audit::DEFAULT_METRICS.join(","));

#[derive(Args)]
pub(crate) struct QualityArgs {
    /// The mesh to measure.
    pub input: PathBuf,
    /// Output mesh (a format that keeps cell data: .vtu, .vtk, .msh).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Comma-separated measures, or `all` (see `meshmorph measures`).
    #[arg(long, default_value = DEFAULT_METRICS.as_str(), value_name = "LIST")]
    pub metrics: String,
    /// Input format (overrides the extension): see `meshmorph formats`.
    #[arg(long)]
    pub from: Option<String>,
    /// Output format (overrides the extension): see `meshmorph formats`.
    #[arg(long)]
    pub to: Option<String>,
    /// Read option KEY=VALUE, repeatable (see `meshmorph formats`).
    #[arg(short = 'I', long = "read-option", value_name = "KEY=VALUE")]
    pub read_options: Vec<String>,
    /// Write option KEY=VALUE, repeatable (see `meshmorph formats`).
    #[arg(short = 'O', long = "option", value_name = "KEY=VALUE")]
    pub options: Vec<String>,
}

#[derive(Args)]
pub(crate) struct AuditArgs {
    /// Mesh files, folders (their files of known mesh extensions) or glob patterns.
    #[arg(required = true, value_name = "PATH")]
    pub paths: Vec<PathBuf>,
    /// Look into subfolders of folder inputs.
    #[arg(long)]
    pub recursive: bool,
    /// Enter symlinked folders (each folder once).
    #[arg(long)]
    pub follow: bool,
    /// Comma-separated measures, or `all`.
    #[arg(long, default_value = DEFAULT_METRICS.as_str(), value_name = "LIST")]
    pub metrics: String,
    /// Write the report as JSON (`-` for standard output).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Write one CSV row per file and measure (`-` for standard output).
    #[arg(long, value_name = "FILE")]
    pub csv: Option<PathBuf>,
    /// Write a self-contained HTML report (`-` for standard output).
    #[arg(long, value_name = "FILE")]
    pub html: Option<PathBuf>,
    /// In the HTML report, a picture of each file coloured by scaled Jacobian with
    /// its inverted and worst cells outlined (a volume cut through its worst cell).
    #[arg(long, requires = "html")]
    pub pictures: bool,
    /// Fail a file with any cell breaking MEASURE<VALUE (also <=, >, >=); repeatable.
    #[arg(long = "fail-if", value_name = "MEASURE<VALUE")]
    pub fail_if: Vec<String>,
    /// Files at once (default: one per core).
    #[arg(long, value_name = "N")]
    pub jobs: Option<usize>,
    /// volume: measure only the cells of the mesh's highest dimension (a volume
    /// mesh's boundary faces are left out); all: those, and the lower-dimension cells
    /// apart, as MEASURE:boundary.
    #[arg(long, default_value = "volume", value_parser = ["volume", "all"])]
    pub cells: String,
    /// Input format (overrides the extension): see `meshmorph formats`.
    #[arg(long)]
    pub from: Option<String>,
    /// Read option KEY=VALUE, repeatable (see `meshmorph formats`).
    #[arg(short = 'I', long = "read-option", value_name = "KEY=VALUE")]
    pub read_options: Vec<String>,
    /// Audit only shard I of N of the inputs (I from 1), balanced by file size, or
    /// `auto` in a Slurm array job; its --json is a part for --merge.
    #[arg(long, value_name = "I/N|auto", value_parser = crate::parse_shard)]
    pub shard: Option<meshmorph_api::shard::Shard>,
    /// PATHS are the --json reports of every shard of one sharded audit: write
    /// the report the whole audit gives (--json, --csv, --html; without pictures).
    #[arg(long, conflicts_with_all = ["shard", "pictures", "recursive", "follow", "fail_if"])]
    pub merge: bool,
}

fn metric_list(list: &str) -> Vec<&str> {
    list.split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect()
}

pub(crate) fn quality(registry: &Registry, args: &QualityArgs) -> anyhow::Result<ExitCode> {
    let read_options = crate::parse_options(&args.read_options)?;
    let options = crate::parse_options(&args.options)?;
    let names = metric_list(&args.metrics);
    let mut run = crate::new_run();
    run.input(&args.input)?;
    let out = run.output(&args.output)?;
    let mesh =
        registry.read_into_run(&mut run, &args.input, args.from.as_deref(), &read_options)?;
    let measured = meshmorph_api::measure(mesh, &names)?;
    // Measures no cell of this mesh has would be arrays of NaN: left out, and said.
    if !measured.left_out.is_empty() {
        say!(
            "meshmorph: no cell of {} has {}: not written",
            args.input.display(),
            measured.left_out.join(", ")
        );
    }
    let summary: Vec<String> = measured
        .ranges
        .iter()
        .map(|(n, lo, hi)| format!("  {n:<24} {lo:>12.6} .. {hi:<12.6}"))
        .collect();
    let mesh = measured.mesh;
    registry.stage(&mesh, &mut run, out, args.to.as_deref(), &options)?;
    crate::print_warnings(&mut run);
    run.commit()?;
    if args.output != Path::new("-") {
        say!(
            "{} -> {}: {} cells, {} measures (min .. max):",
            args.input.display(),
            args.output.display(),
            mesh.cell_count(),
            summary.len()
        );
        for line in summary {
            say!("{line}");
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// The outputs `paths` of `run`, declared; `-` is standard output (one of them at
/// most).
pub(crate) fn declare_outputs(
    run: &mut meshmorph_io::Outputs,
    paths: &[Option<&PathBuf>],
) -> anyhow::Result<Vec<Option<meshmorph_io::OutputId>>> {
    paths
        .iter()
        .map(|p| p.map(|p| run.output(p)).transpose().map_err(Into::into))
        .collect()
}

/// Whether any of `paths` is `-`: then that report is the command's output, and its
/// text summary goes to stderr or nowhere.
pub(crate) fn any_to_stdout(paths: &[Option<&PathBuf>]) -> bool {
    paths.iter().flatten().any(|p| p.as_os_str() == "-")
}

fn csv_text(report: &Report) -> anyhow::Result<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record([
        "path",
        "status",
        "cells",
        "inverted",
        "measure",
        "measured_cells",
        "min",
        "p01",
        "p50",
        "mean",
        "p99",
        "max",
        "outside_acceptable",
    ])?;
    let opt = |v: Option<f64>| v.map_or(String::new(), |x| x.to_string());
    for f in &report.files {
        let Some(a) = &f.audit else {
            w.write_record([
                f.path.as_str(),
                &f.status,
                "",
                "",
                "",
                "",
                "",
                "",
                "",
                "",
                "",
                "",
                "",
            ])?;
            continue;
        };
        let cells = a.cells.values().sum::<usize>().to_string();
        let inverted = a.inverted.to_string();
        for (name, m) in a.metrics.iter().filter(|(_, m)| m.cells > 0) {
            w.write_record([
                f.path.clone(),
                f.status.to_string(),
                cells.clone(),
                inverted.clone(),
                name.clone(),
                m.cells.to_string(),
                opt(m.min),
                opt(m.p01),
                opt(m.p50),
                opt(m.mean),
                opt(m.p99),
                opt(m.max),
                m.outside_acceptable
                    .map_or(String::new(), |n| n.to_string()),
            ])?;
        }
    }
    Ok(String::from_utf8(w.into_inner()?)?)
}

fn print_text(report: &Report) -> anyhow::Result<()> {
    let num = audit::number;
    for f in &report.files {
        match (&f.audit, &f.error) {
            (_, Some(e)) => outln!("{}: error: {e}", f.path),
            (Some(a), None) => {
                let cells: Vec<String> = a.cells.iter().map(|(t, n)| format!("{n} {t}")).collect();
                outln!(
                    "{}: {} ({}; {} inverted)",
                    f.path,
                    f.status,
                    cells.join(", "),
                    a.inverted
                );
                for c in &f.failed_checks {
                    outln!("  failed: {c}");
                }
                for w in &f.warnings {
                    outln!("  warning: {w}");
                }
                for (name, m) in &a.metrics {
                    if m.cells == 0 {
                        continue;
                    }
                    outln!(
                        "  {name:<22} min {:>10}  p50 {:>10}  mean {:>10}  max {:>10}  outside {}",
                        num(m.min),
                        num(m.p50),
                        num(m.mean),
                        num(m.max),
                        m.outside_acceptable.map_or("-".into(), |n| n.to_string())
                    );
                }
            }
            (None, None) => {}
        }
    }
    let s = &report.summary;
    outln!(
        "{} files: {} ok, {} failed, {} unreadable; {} cells, {} inverted",
        s.files,
        s.ok,
        s.failed,
        s.error,
        s.cells,
        s.inverted
    );
    Ok(())
}

pub(crate) fn audit(registry: &Registry, args: &AuditArgs) -> anyhow::Result<ExitCode> {
    if args.merge {
        return merge(args);
    }
    let thresholds: Vec<Threshold> = args
        .fail_if
        .iter()
        .map(|s| s.parse::<Threshold>().map_err(anyhow::Error::msg))
        .collect::<anyhow::Result<_>>()?;
    let options = AuditOptions {
        metrics: metric_list(&args.metrics)
            .into_iter()
            .map(String::from)
            .collect(),
        thresholds,
        scope: if args.cells == "all" {
            audit::CellScope::All
        } else {
            audit::CellScope::Volume
        },
        format: args.from.clone(),
        read_options: crate::parse_options(&args.read_options)?,
        strict: crate::new_run().strict(),
    };
    options.check()?;
    let mut found = crate::walk::expand_said(registry, &args.paths, args.recursive, args.follow)?;
    let listed: Vec<PathBuf> = found.files.into_iter().map(|(f, _)| f).collect();
    let whole = listed.len() + found.unreadable.len();
    let (files, mut positions) = crate::take_shard(listed, |f| f.as_path(), args.shard);
    // Folders that could not be listed are every shard's; the first reports them,
    // after the files.
    match args.shard {
        Some(s) if s.index > 0 => found.unreadable.clear(),
        _ => positions.extend(whole - found.unreadable.len()..whole),
    }
    let mut run = crate::new_run();
    for f in &files {
        // A file that is no file (a FIFO) is reported with the audit's results.
        let _ = run.input(f);
    }
    let outputs = declare_outputs(
        &mut run,
        &[args.json.as_ref(), args.csv.as_ref(), args.html.as_ref()],
    )?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.jobs.unwrap_or(0))
        .build()?;
    // indicatif draws nothing when standard error is not a terminal.
    let bar = crate::progress_bar(files.len() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} {wide_msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let picture =
        |mesh: &Mesh| match meshmorph_render::page::quality_picture(mesh, (480, 360), None) {
            Ok((p, caption)) => meshmorph_render::page::figure(&p, &caption),
            Err(e) => format!(
                "<p>no picture: {}</p>",
                meshmorph_core::markup::xml_escape(&e.to_string())
            ),
        };
    let picture: Option<&meshmorph_api::audit::Picture> = match args.pictures {
        true => Some(&picture),
        false => None,
    };
    let done = |file: &Path| {
        bar.set_message(file.display().to_string());
        bar.inc(1);
    };
    let audited =
        pool.install(|| meshmorph_api::audit::audit(registry, &files, &options, picture, &done))?;
    bar.finish_and_clear();
    for f in &audited.read {
        run.input(f)?;
    }
    for (file, deck) in &audited.included {
        say!("{}: audited as part of {deck}", file.display());
    }
    // The reports leave out the files audited as part of another.
    let included: std::collections::HashSet<&Path> =
        audited.included.iter().map(|(f, _)| f.as_path()).collect();
    let mut k = 0;
    positions.retain(|_| {
        let keep = files.get(k).is_none_or(|f| !included.contains(f.as_path()));
        k += 1;
        keep
    });
    let mut files_reported = audited.report.files;
    // Folders the walk could not read are reported as unreadable files.
    files_reported.extend(found.unreadable.iter().map(|(p, e)| {
        meshmorph_api::audit::unreadable(
            p.display().to_string(),
            format!("cannot read the folder: {e}"),
        )
    }));
    let mut report = Report::new(files_reported);
    report.shard = args.shard.map(|s| audit::ShardPart {
        index: s.index + 1,
        count: s.count,
        of: whole,
        positions,
    });
    write_report(run, &report, args, outputs)
}

/// `audit --merge`: the parts of a sharded audit (each shard's --json) as the
/// whole audit's report. Every shard must be there, once, from one audit.
fn merge(args: &AuditArgs) -> anyhow::Result<ExitCode> {
    let mut run = crate::new_run();
    let mut parts: Vec<(&PathBuf, audit::ShardPart, Report)> = Vec::new();
    for path in &args.paths {
        run.input(path)?;
        let text = meshmorph_core::files::read_input(path)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        let mut report: Report = serde_json::from_slice(&text)
            .map_err(|e| anyhow::anyhow!("{}: not an audit's JSON report: {e}", path.display()))?;
        let part = report.shard.take().ok_or_else(|| {
            anyhow::anyhow!(
                "{}: a whole audit's report, not a shard's (audit --shard I/N --json FILE)",
                path.display()
            )
        })?;
        if part.positions.len() != report.files.len() {
            anyhow::bail!(
                "{}: {} files but {} positions: not as an audit writes it",
                path.display(),
                report.files.len(),
                part.positions.len()
            );
        }
        parts.push((path, part, report));
    }
    let (count, of) = match parts.first() {
        Some((_, p, _)) => (p.count, p.of),
        None => anyhow::bail!("--merge needs the shards' reports"),
    };
    let mut given: Vec<Option<&PathBuf>> = vec![None; count];
    for (path, part, _) in &parts {
        if part.count != count || part.of != of {
            anyhow::bail!(
                "{}: shard {}/{} of {} inputs, but {} is of {count} shards of {of} inputs:                  not parts of one audit",
                path.display(),
                part.index,
                part.count,
                part.of,
                parts[0].0.display()
            );
        }
        let slot = part
            .index
            .checked_sub(1)
            .and_then(|i| given.get_mut(i))
            .ok_or_else(|| {
                anyhow::anyhow!("{}: shard {} of {count}", path.display(), part.index)
            })?;
        if let Some(first) = slot.replace(path) {
            anyhow::bail!(
                "shard {}/{count} given twice: {} and {}",
                part.index,
                first.display(),
                path.display()
            );
        }
    }
    let missing: Vec<String> = (1..=count)
        .filter(|i| given[i - 1].is_none())
        .map(|i| i.to_string())
        .collect();
    if !missing.is_empty() {
        anyhow::bail!(
            "shard {} of {count} missing: the merge would leave out their files",
            missing.join(", ")
        );
    }
    let mut files: Vec<(usize, audit::FileReport)> = Vec::new();
    for (_, part, report) in parts {
        files.extend(part.positions.into_iter().zip(report.files));
    }
    files.sort_by_key(|(at, _)| *at);
    if let Some(w) = files.windows(2).find(|w| w[0].0 == w[1].0) {
        anyhow::bail!("two shards both hold input {} ({})", w[0].0, w[0].1.path);
    }
    let report = Report::new(files.into_iter().map(|(_, f)| f).collect());
    let outputs = declare_outputs(
        &mut run,
        &[args.json.as_ref(), args.csv.as_ref(), args.html.as_ref()],
    )?;
    write_report(run, &report, args, outputs)
}

/// The report written to the outputs asked for (or printed), and the exit code
/// of its files: 2 when one could not be read, 1 when one failed a check.
fn write_report(
    mut run: meshmorph_io::Outputs,
    report: &Report,
    args: &AuditArgs,
    outputs: Vec<Option<meshmorph_io::OutputId>>,
) -> anyhow::Result<ExitCode> {
    let to_stdout = any_to_stdout(&[args.json.as_ref(), args.csv.as_ref(), args.html.as_ref()]);
    if let Some(id) = outputs[0] {
        let json = serde_json::to_string_pretty(report)?;
        run.stage_bytes(id, (json + "\n").as_bytes())?;
    }
    if let Some(id) = outputs[1] {
        run.stage_bytes(id, csv_text(report)?.as_bytes())?;
    }
    if let Some(id) = outputs[2] {
        run.stage_bytes(id, audit::render_html(report).as_bytes())?;
    }
    run.commit()?;
    if !to_stdout {
        print_text(report)?;
    }
    let s = &report.summary;
    Ok(if s.error > 0 {
        ExitCode::from(2)
    } else if s.failed > 0 {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

pub(crate) fn list_measures(json: bool) -> anyhow::Result<ExitCode> {
    #[derive(serde::Serialize)]
    struct Row {
        name: &'static str,
        shape: &'static str,
        acceptable: Option<(f64, f64)>,
        normal: Option<(f64, f64)>,
        higher_is_worse: bool,
    }
    let mut rows: Vec<Row> = meshmorph_quality::measures::all()
        .iter()
        .map(|m| Row {
            name: m.name,
            shape: m.shape.name(),
            acceptable: m.acceptable,
            normal: m.normal,
            higher_is_worse: audit::higher_is_worse(m.name),
        })
        .collect();
    for (name, lo, hi) in meshmorph_quality::cfd::CHECKS {
        rows.push(Row {
            name,
            shape: "cfd",
            acceptable: Some((lo, hi)),
            normal: None,
            higher_is_worse: audit::higher_is_worse(name),
        });
    }
    if json {
        // An unbounded end (infinity) comes out as null.
        let text = serde_json::to_string_pretty(&rows)?;
        outln!("{text}");
        return Ok(ExitCode::SUCCESS);
    }
    let range = |r: Option<(f64, f64)>| match r {
        None => "-".to_string(),
        Some((a, b)) => format!("[{a}, {b}]").replace("inf", "\u{221e}"),
    };
    outln!(
        "{:<24} {:<11} {:<22} {:<22} worse",
        "measure",
        "shape",
        "acceptable",
        "normal"
    );
    for r in &rows {
        outln!(
            "{:<24} {:<11} {:<22} {:<22} {}",
            r.name,
            r.shape,
            range(r.acceptable),
            range(r.normal),
            if r.higher_is_worse { "higher" } else { "lower" }
        );
    }
    Ok(ExitCode::SUCCESS)
}
