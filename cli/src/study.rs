//! `meshmorph study`: morph one mesh by several methods at increasing fractions of
//! one motion and compare the quality (a table, JSON, and an HTML page with plots
//! from meshmorph-quality's study renderer). Wiring only.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{bail, Context};
use meshmorph_core::Mesh;
use meshmorph_io::Registry;
use meshmorph_quality::study::{render_study_html, Study};

use crate::morph::{background_points, chosen, motion_from_spec, MethodArgs};

#[derive(clap::Args, Debug)]
pub struct StudyArgs {
    /// The mesh to morph.
    pub input: PathBuf,
    /// The motion spec (TOML), scaled by each extent.
    #[arg(long, visible_alias = "parameters", value_name = "SPEC.toml")]
    pub motion: PathBuf,
    /// Sweep one number of the spec, a design variable, instead of scaling the
    /// whole motion: PATH=START:STOP:N or PATH=V1,V2,... (the table's extent
    /// column is the value), e.g. --sweep "ffd[0].moves[0].by[2]=0:0.1:5".
    #[arg(long, value_name = "PATH=START:STOP:N")]
    pub sweep: Option<String>,
    /// Methods to compare, comma separated (any of `morph --method`).
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "rbf,delaunay-graph,rbf-msa,quaternion"
    )]
    pub methods: Vec<String>,
    /// Extents START:STOP:N: N + 1 evenly spaced fractions of the motion, both
    /// ends included (angles scale too); or a list, e.g. a flapping cycle
    /// 0,0.71,1,0.71,0,-0.71,-1,-0.71,0. Each morph starts from the mesh as read.
    #[arg(long, default_value = "0:1:10", value_name = "START:STOP:N")]
    pub scale: String,
    /// Increments per morph (overrides the spec's `steps`).
    #[arg(long)]
    pub steps: Option<usize>,
    /// Write the study as a self-contained HTML page with plots (- for standard
    /// output).
    #[arg(long, value_name = "FILE")]
    pub html: Option<PathBuf>,
    /// Write the study as JSON (- for standard output).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Input format (overrides the extension): see `meshmorph formats`.
    #[arg(long)]
    pub from: Option<String>,
    /// Read option KEY=VALUE.
    #[arg(short = 'I', long = "read-option", value_name = "KEY=VALUE")]
    pub read_options: Vec<String>,
    #[command(flatten)]
    pub how: MethodArgs,
}

/// START:STOP:N as its N + 1 values, or a comma-separated list of values.
fn extents(text: &str, flag: &str) -> anyhow::Result<Vec<f64>> {
    if text.contains(',') || !text.contains(':') {
        let values: Vec<f64> = text
            .split(',')
            .map(|v| {
                v.trim()
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite())
                    .with_context(|| format!("{flag} value {v:?} is not a number"))
            })
            .collect::<anyhow::Result<_>>()?;
        return Ok(values);
    }
    let parts: Vec<&str> = text.split(':').collect();
    let [start, stop, n] = parts[..] else {
        bail!("{flag} must be START:STOP:N, not {text:?}");
    };
    let start: f64 = start
        .trim()
        .parse()
        .with_context(|| format!("{flag} start {start:?}"))?;
    let stop: f64 = stop
        .trim()
        .parse()
        .with_context(|| format!("{flag} stop {stop:?}"))?;
    let n: usize = n
        .trim()
        .parse()
        .with_context(|| format!("{flag} count {n:?}"))?;
    if n == 0 || !start.is_finite() || !stop.is_finite() {
        bail!("{flag} needs finite ends and N >= 1, not {text:?}");
    }
    Ok((0..=n)
        .map(|k| start + (stop - start) * k as f64 / n as f64)
        .collect())
}

/// Each method's mesh at its largest extent, as report pictures on one colour
/// range so the methods compare at a glance.
fn study_pictures(largest: &[(String, f64, Mesh)]) -> anyhow::Result<Vec<String>> {
    let values: Vec<f64> = largest
        .iter()
        .flat_map(|(_, _, m)| {
            meshmorph_quality::cell_values(m, "scaled_jacobian").unwrap_or_default()
        })
        .collect();
    let range = meshmorph_render::value_range(&values, None);
    largest
        .iter()
        .map(|(method, extent, mesh)| {
            let (p, caption) = meshmorph_render::page::quality_picture(mesh, (360, 270), range)?;
            Ok(meshmorph_render::page::figure(
                &p,
                &format!("{method} at extent {extent}: {caption}"),
            ))
        })
        .collect()
}

pub fn run(registry: &Registry, args: &StudyArgs) -> anyhow::Result<ExitCode> {
    let read_options = crate::parse_options(&args.read_options)?;
    let mut run = crate::new_run();
    run.input(&args.input)?;
    run.input(&args.motion)?;
    let outputs =
        crate::quality::declare_outputs(&mut run, &[args.html.as_ref(), args.json.as_ref()])?;
    let mesh =
        registry.read_into_run(&mut run, &args.input, args.from.as_deref(), &read_options)?;
    let dimension = mesh.dimension() as usize;
    // The motions (one, or one per swept value), and per row: the extent or swept
    // value it shows, its motion, and the extent that motion is scaled by.
    let sweep = match &args.sweep {
        None => None,
        Some(sweep) => match sweep.split_once('=') {
            Some((variable, values)) => Some((variable.trim(), values)),
            None => bail!("--sweep must be PATH=START:STOP:N, not {sweep:?}"),
        },
    };
    // The spec's `then` (the method after its FFD boxes), the same for every value.
    let mut then: Option<String> = None;
    let (motions, points): (Vec<meshmorph_morph::BoundaryMotion>, Vec<(f64, usize, f64)>) =
        match sweep {
            None => {
                let spec = motion_from_spec(registry, &mut run, &args.motion, &mesh, args.steps)?;
                then = spec.then;
                let rows = extents(&args.scale, "--scale")?
                    .into_iter()
                    .map(|e| (e, 0, e))
                    .collect();
                (vec![spec.motion], rows)
            }
            Some((variable, values)) => {
                let (mut motions, mut rows) = (Vec::new(), Vec::new());
                for v in extents(values, "--sweep")? {
                    let spec = meshmorph_api::motion_with_value(
                        registry,
                        &args.motion,
                        variable,
                        v,
                        &mesh,
                        args.steps,
                    )?;
                    for f in &spec.files {
                        run.input(f)?;
                    }
                    rows.push((v, motions.len(), 1.0));
                    then = spec.then;
                    motions.push(spec.motion);
                }
                (motions, rows)
            }
        };
    let background = background_points(registry, &mut run, &args.how)?;
    let mut rows = Vec::new();
    // Each method's mesh at its largest extent that morphed, for the page's pictures.
    let mut largest: Vec<(String, f64, Mesh)> = Vec::new();
    let mut failed = false;
    let json_to_stdout = crate::quality::any_to_stdout(&[args.html.as_ref(), args.json.as_ref()]);
    // Every method and its options checked before the first morph: a typo in the
    // last one must not cost the time of the others.
    // `ffd` with the spec's `then = "rbf"` is `ffd+rbf`.
    let names: Vec<String> = args
        .methods
        .iter()
        .map(|m| meshmorph_morph::spec::method_after_ffd(then.as_deref(), m))
        .collect();
    let methods: Vec<_> = names
        .iter()
        .map(|name| chosen(name, &args.how, dimension, background.clone()))
        .collect::<anyhow::Result<_>>()?;
    // The boundary facets, for the methods that turn sources with their surface:
    // found once, not per method and motion.
    let facets = methods
        .iter()
        .any(|m| m.needs_facets())
        .then(|| meshmorph_morph::boundary_facets(&mesh));
    for (name, method) in names.iter().zip(methods) {
        let bases: Vec<meshmorph_morph::BoundaryMotion> = motions
            .iter()
            .map(|m| {
                let mut base = m.clone();
                if let (true, Some(f)) = (method.needs_facets(), &facets) {
                    base.facets = f.clone();
                }
                base
            })
            .collect();
        for &(extent, motion, scale) in &points {
            let done =
                meshmorph_api::study::morph_at_extent(&mesh, name, &method, &bases[motion], scale);
            let mut row = done.row;
            row.extent = extent;
            match done.outcome {
                Ok(moved) => {
                    if args.html.is_some() {
                        match largest.iter_mut().find(|(m, _, _)| m == name) {
                            Some(slot) if extent.abs() > slot.1.abs() => {
                                *slot = (name.clone(), extent, moved)
                            }
                            Some(_) => {}
                            None => largest.push((name.clone(), extent, moved)),
                        }
                    }
                }
                Err(e) => {
                    failed = true;
                    // With the flag that mends it, as `morph` says it.
                    row.error = Some(crate::error_text(&anyhow::Error::new(e)));
                }
            }
            let line = format!(
                "{:<28} extent {:>8.4}  min SJ {:>8}  mean SJ {:>8}  inverted {:>6}  {:.3} s{}",
                row.method,
                row.extent,
                row.min_scaled_jacobian
                    .map_or("-".into(), |v| format!("{v:.4}")),
                row.mean_scaled_jacobian
                    .map_or("-".into(), |v| format!("{v:.4}")),
                row.inverted,
                row.seconds,
                row.error
                    .as_ref()
                    .map_or(String::new(), |e| format!("  error: {e}"))
            );
            // The table is the output, unless JSON goes to standard output.
            if json_to_stdout {
                say!("{line}");
            } else {
                println!("{line}");
            }
            rows.push(row);
        }
    }
    let pictures = if args.html.is_some() {
        study_pictures(&largest)?
    } else {
        Vec::new()
    };
    let study = Study {
        sweep: sweep.map(|(variable, _)| variable.to_string()),
        input: args.input.display().to_string(),
        motion: args.motion.display().to_string(),
        methods: names.clone(),
        rows,
        pictures,
    };
    if let Some(id) = outputs[0] {
        run.stage_bytes(id, render_study_html(&study).as_bytes())?;
    }
    let json = serde_json::to_string_pretty(&study)? + "\n";
    if let Some(id) = outputs[1] {
        run.stage_bytes(id, json.as_bytes())?;
    }
    run.commit()?;
    // 1 when a morph failed or folded a cell, as `morph` does.
    let folded = study.rows.iter().any(|r| r.inverted > 0);
    Ok(if failed || folded {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn extents_include_both_ends() {
        assert_eq!(
            super::extents("0:1:4", "--scale").expect("scale"),
            [0.0, 0.25, 0.5, 0.75, 1.0]
        );
        assert!(super::extents("0:1", "--scale").is_err());
        assert_eq!(
            super::extents("0, 1,-0.5", "--scale").expect("list"),
            [0.0, 1.0, -0.5]
        );
        assert!(super::extents("0,x", "--scale").is_err());
        assert!(super::extents("0:1:0", "--scale").is_err());
    }
}
