//! An audit of many files: each read (with every file it opens), measured over
//! its cells, checked for inverted cells and the thresholds given, and the whole
//! reported as the command line's JSON ([`Report`]). A file that cannot be read is
//! a report with status `error`, never the end of the audit; a file another file
//! of the audit includes (a deck's INCLUDE) is audited as part of that deck only.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use meshmorph_core::{Mesh, ReadOptions};
use meshmorph_io::{Outputs, Registry};
use meshmorph_quality::audit::{self, CellScope, FileReport, Report, Threshold};
use rayon::prelude::*;

use crate::ApiError;

/// The measures an audit (and `quality`) reports when none are named.
pub const DEFAULT_METRICS: &[&str] = &[
    "scaled_jacobian",
    "jacobian",
    "aspect_ratio",
    "condition",
    "shape",
    "skew",
    "min_angle",
    "max_angle",
    "area",
    "volume",
    "orthogonal_quality",
    "equiangle_skewness",
    "non_orthogonality",
    "face_skewness",
    "cell_aspect_ratio",
];

/// What to measure and check, and how to read the files.
#[derive(Debug, Clone, Default)]
pub struct AuditOptions {
    /// Measure names (see `meshmorph_quality::all_names`), or `all`.
    pub metrics: Vec<String>,
    /// A file fails when any cell breaks one of these.
    pub thresholds: Vec<Threshold>,
    pub scope: CellScope,
    /// The format, when not from the extension and content.
    pub format: Option<String>,
    pub read_options: ReadOptions,
    /// A reader's warning (a deck without ENDDATA) is an error.
    pub strict: bool,
}

impl AuditOptions {
    /// Every metric named is a measure (or `all`).
    pub fn check(&self) -> Result<(), ApiError> {
        for n in &self.metrics {
            if n != "all" && !meshmorph_quality::all_names().contains(&n.as_str()) {
                return Err(ApiError::Measure(meshmorph_quality::UnknownMeasure(
                    n.clone(),
                )));
            }
        }
        Ok(())
    }
}

/// A file's picture for the report, as an HTML fragment (a caller's renderer).
pub type Picture = dyn Fn(&Mesh) -> String + Sync;

/// An audit: the report, every file read (the files named and those they
/// include), and the files audited as part of another (`(file, the deck)`).
#[derive(Debug, Clone)]
pub struct Audited {
    pub report: Report,
    pub read: Vec<PathBuf>,
    pub included: Vec<(PathBuf, String)>,
}

/// A report of a file that could not be read (or a folder that could not be
/// listed): status `error` with the reason.
pub fn unreadable(path: String, error: String) -> FileReport {
    FileReport {
        path,
        status: "error".into(),
        error: Some(error),
        failed_checks: Vec::new(),
        warnings: Vec::new(),
        audit: None,
        picture: None,
    }
}

/// One file's report and the files its read opened.
pub fn audit_file(
    registry: &Registry,
    path: &Path,
    options: &AuditOptions,
    picture: Option<&Picture>,
) -> (FileReport, Vec<PathBuf>) {
    let display = path.display().to_string();
    let mut run = Outputs::new();
    run.set_strict(options.strict);
    let mesh = match registry.read_into_run(
        &mut run,
        path,
        options.format.as_deref(),
        &options.read_options,
    ) {
        Ok(m) => m,
        Err(e) => return (unreadable(display, e.to_string()), Vec::new()),
    };
    let read = run.inputs();
    let warnings = run.take_warnings();
    let names: Vec<&str> = options.metrics.iter().map(String::as_str).collect();
    let mut report =
        match audit::audit_mesh_scoped(&mesh, &names, &options.thresholds, options.scope) {
            Ok((a, broken)) => {
                let mut failed = Vec::new();
                if a.inverted > 0 {
                    failed.push(format!("inverted cells: {}", a.inverted));
                }
                for (t, n) in options.thresholds.iter().zip(broken) {
                    if n > 0 {
                        failed.push(format!("{t}: {n} cells"));
                    }
                }
                FileReport {
                    path: display,
                    status: if failed.is_empty() { "ok" } else { "failed" }.into(),
                    error: None,
                    failed_checks: failed,
                    warnings,
                    audit: Some(a),
                    picture: None,
                }
            }
            Err(e) => unreadable(display, e.to_string()),
        };
    if let (Some(picture), true) = (picture, report.audit.is_some()) {
        report.picture = Some(picture(&mesh));
    }
    (report, read)
}

/// Audit `files` in parallel (on the current rayon pool), `done` told of each as
/// it finishes; the reports in the files' order.
pub fn audit(
    registry: &Registry,
    files: &[PathBuf],
    options: &AuditOptions,
    picture: Option<&Picture>,
    done: &(dyn Fn(&Path) + Sync),
) -> Result<Audited, ApiError> {
    options.check()?;
    let reports = Mutex::new(Vec::with_capacity(files.len()));
    files.par_iter().enumerate().for_each(|(k, file)| {
        let (r, read) = audit_file(registry, file, options, picture);
        reports
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push((k, r, read));
        done(file);
    });
    let mut reports = reports.into_inner().unwrap_or_else(|e| e.into_inner());
    reports.sort_by_key(|(k, _, _)| *k);
    let canonical = |p: &Path| p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
    let mut including: std::collections::HashMap<PathBuf, String> = Default::default();
    for (k, _, read) in &reports {
        let own = canonical(&files[*k]);
        for f in read.iter().map(|f| canonical(f)).filter(|f| *f != own) {
            including
                .entry(f)
                .or_insert_with(|| files[*k].display().to_string());
        }
    }
    let mut read_all = Vec::new();
    let mut included = Vec::new();
    let mut kept = Vec::with_capacity(reports.len());
    for (k, r, read) in reports {
        read_all.extend(read);
        match including.get(&canonical(&files[k])) {
            Some(deck) => included.push((files[k].clone(), deck.clone())),
            None => kept.push(r),
        }
    }
    Ok(Audited {
        report: Report::new(kept),
        read: read_all,
        included,
    })
}
