//! A file read by meshmorph and by an independent reader (the first of the
//! candidate references that can), and the two readings compared
//! ([`meshmorph_verify::compare`]).

use std::path::Path;

use meshmorph_core::Mesh;
use meshmorph_io::Registry;
use meshmorph_verify::{Comparison, Reference, VerifyError};

/// What verifying one file found.
#[derive(Debug)]
pub enum Verified {
    /// A reference read it: the comparison (differences empty when they agree).
    Compared { ours: Mesh, comparison: Comparison },
    /// meshmorph read it but no reference could (none installed, or each failed):
    /// the last reason.
    NoReference { ours: Mesh, reason: String },
    /// meshmorph could not read it.
    Unreadable(String),
}

/// Read `path` with meshmorph and with the first of `candidates` that can (`python`
/// the interpreter with the reference's package, when given), and compare.
pub fn verify_file(
    registry: &Registry,
    python: Option<&Path>,
    path: &Path,
    candidates: &[Reference],
) -> Verified {
    let ours = match registry.read(path, None) {
        Ok(m) => m,
        Err(e) => return Verified::Unreadable(e.to_string()),
    };
    let mut last = None;
    for &r in candidates {
        let Some(program) = r.interpreter(python) else {
            let install = r.install();
            last = Some(match r {
                Reference::Paraview => VerifyError::NoPvpython { install },
                _ => VerifyError::NoPython { install },
            });
            continue;
        };
        match meshmorph_verify::load(&program, r, path) {
            Ok(theirs) => {
                let comparison = meshmorph_verify::compare(&ours, &theirs, r);
                return Verified::Compared { ours, comparison };
            }
            Err(e) => last = Some(e),
        }
    }
    Verified::NoReference {
        ours,
        reason: last.map_or("no reference reader for this file".into(), |e| {
            e.to_string()
        }),
    }
}
