//! `meshmorph verify`: each file read by meshmorph and by an independent reader,
//! the differences printed (the comparison is `meshmorph_verify`'s).

use std::path::Path;
use std::process::ExitCode;

use meshmorph_io::Registry;
use meshmorph_verify::{Against, Comparison, Reference};
use serde::Serialize;

#[derive(Serialize)]
struct Entry {
    path: String,
    /// "agrees", "differs" or "unreadable".
    status: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    comparison: Option<Comparison>,
    #[serde(skip_serializing_if = "Option::is_none")]
    against: Option<Against>,
    #[serde(skip_serializing_if = "Option::is_none")]
    error: Option<String>,
}

/// What `verify` was asked.
pub(crate) struct Options<'a> {
    pub reference: &'a str,
    pub python: Option<&'a Path>,
    pub against: Option<&'a Path>,
    pub json: Option<&'a Path>,
    /// Files checked at once (default: one per core).
    pub jobs: Option<usize>,
}

/// What `--reference` and `--verify` take: `auto`, then every reader's name.
pub(crate) fn reference_names() -> Vec<&'static str> {
    std::iter::once("auto").chain(Reference::names()).collect()
}

pub(crate) fn run(
    registry: &Registry,
    paths: &[std::path::PathBuf],
    options: &Options,
) -> anyhow::Result<ExitCode> {
    let (reference, json) = (options.reference, options.json);
    let original = match options.against {
        Some(p) => Some(registry.read(p, None)?),
        None => None,
    };
    let one = |path: &std::path::PathBuf| {
        let candidates = Reference::candidates(reference, path);
        let against = |output: &meshmorph_core::Mesh, entry: &mut Entry| {
            if let Some(input) = &original {
                entry.against = Some(meshmorph_verify::against(output, input));
            }
        };
        let mut entry = check(registry, options.python, path, &candidates, against);
        if let Some(a) = &entry.against {
            if !a.differences.is_empty() && entry.status == "agrees" {
                entry.status = "differs";
            }
        }
        entry
    };
    // Files at once (each its own Python), in the order given.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(options.jobs.unwrap_or(0))
        .build()?;
    let entries: Vec<Entry> = pool.install(|| {
        use rayon::prelude::*;
        paths.par_iter().map(one).collect()
    });
    for e in &entries {
        match (&e.comparison, &e.error) {
            (Some(c), _) if c.differences.is_empty() => say!(
                "{}: agrees with {} ({} points, {} cells, {} arrays)",
                e.path,
                c.reader,
                c.points,
                c.cells,
                c.arrays
            ),
            (Some(c), _) => {
                eprintln!("{}: differs from {}:", e.path, c.reader);
                for d in &c.differences {
                    eprintln!("  {d}");
                }
            }
            (None, Some(err)) => eprintln!("meshmorph: {err}"),
            (None, None) => {}
        }
        if let Some(a) = &e.against {
            let sj = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.4}"));
            say!(
                "  against the input: largest move {:.4e}, min scaled Jacobian {} -> {}, \
                 inverted cells {} -> {}",
                a.max_move,
                sj(a.min_scaled_jacobian_before),
                sj(a.min_scaled_jacobian_after),
                a.inverted_before,
                a.inverted_after
            );
            for d in &a.differences {
                eprintln!("  {d}");
            }
        }
    }
    if let Some(out) = json {
        let text = serde_json::to_string_pretty(&entries)? + "\n";
        if out == Path::new("-") {
            outln!("{}", text.trim_end());
        } else {
            meshmorph_io::write_atomically(out, |w| {
                w.write_all(text.as_bytes())
                    .map_err(|e| meshmorph_core::FormatError::Io {
                        path: Some(out.to_path_buf()),
                        source: e,
                    })
            })?;
        }
    }
    Ok(if entries.iter().any(|e| e.status == "unreadable") {
        ExitCode::from(2)
    } else if entries.iter().any(|e| e.status == "differs") {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// Read `path` with meshmorph and the first of `candidates` that can; `also` sees
/// meshmorph's reading once the entry is made (for `--against`), so the file is read
/// once.
fn check(
    registry: &Registry,
    python: Option<&Path>,
    path: &Path,
    candidates: &[Reference],
    also: impl FnOnce(&meshmorph_core::Mesh, &mut Entry),
) -> Entry {
    use meshmorph_api::verify::Verified;
    let entry = |status, comparison, error| Entry {
        path: path.display().to_string(),
        status,
        comparison,
        against: None,
        error,
    };
    match meshmorph_api::verify::verify_file(registry, python, path, candidates) {
        Verified::Unreadable(e) => entry("unreadable", None, Some(e)),
        Verified::Compared { ours, comparison } => {
            let status = if comparison.differences.is_empty() {
                "agrees"
            } else {
                "differs"
            };
            let mut e = entry(status, Some(comparison), None);
            also(&ours, &mut e);
            e
        }
        Verified::NoReference { ours, reason } => {
            let mut e = entry("unreadable", None, Some(reason));
            also(&ours, &mut e);
            e
        }
    }
}

/// Verify a file just written (`--verify`): `Ok` when the reference reads it as
/// meshmorph does, else what differs or why it could not be read.
pub(crate) fn written(registry: &Registry, path: &Path, reference: &str) -> Result<(), String> {
    let candidates = Reference::candidates(reference, path);
    let e = check(registry, None, path, &candidates, |_, _| {});
    match (e.comparison, e.error) {
        (Some(c), _) if c.differences.is_empty() => {
            say!("{}: verified, agrees with {}", e.path, c.reader);
            Ok(())
        }
        (Some(c), _) => Err(format!(
            "{}: verify: differs from {}: {}",
            e.path,
            c.reader,
            c.differences.join("; ")
        )),
        (None, err) => Err(format!("{}: verify: {}", e.path, err.unwrap_or_default())),
    }
}
