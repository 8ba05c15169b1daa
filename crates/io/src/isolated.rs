//! Reading a file in a child process, for the formats whose reader is a C library
//! that a corrupt file can crash ([`MeshFormat::crash_prone`]: CGNS, whose libhdf5
//! 1.10 over-reads its heap on a corrupt attribute message). The child's crash is
//! then that file's error, and a batch goes on past it.
//!
//! The child is a program the caller names ([`Isolation`]: the meshmorph binary
//! running its hidden `__read-isolated` command, which calls [`serve`]). It reads the
//! file with its own registry, in-process, and writes to its standard output one
//! line of JSON, the read's notes or its error; the mesh it writes as a `.vtu` with
//! raw appended data (which holds every point, cell, id, field and set of the model)
//! to a scratch file the parent named (`--to`), or after the line when none is
//! named. The parent reads the file's arrays straight into the mesh: a pipe would
//! have it hold the whole VTU's bytes beside the mesh it builds from them (1.66 times
//! a million-cell mesh at its peak, against 1.5 at most for a reader). The cost is
//! the VTU's encoding and decoding and a process start: a few tenths of a second on
//! a million cells.

use std::collections::BTreeMap;
use std::ffi::OsString;
use std::io::Write;
use std::path::{Path, PathBuf};

use meshmorph_core::{
    FormatError, Location, Mesh, MeshFormat, ReadNotes, ReadOptions, WriteOptions,
};
use serde::{Deserialize, Serialize};

/// The program (and its first arguments) that reads a file for [`serve`].
#[derive(Debug, Clone)]
pub struct Isolation {
    program: PathBuf,
    args: Vec<OsString>,
}

impl Isolation {
    /// Run `program args... --format NAME [-I KEY=VALUE]... PATH` to read a file.
    pub fn new(
        program: impl Into<PathBuf>,
        args: impl IntoIterator<Item = impl Into<OsString>>,
    ) -> Isolation {
        Isolation {
            program: program.into(),
            args: args.into_iter().map(Into::into).collect(),
        }
    }
}

/// An environment variable for tests: `abort` makes [`serve`] abort before it
/// reads, as a crashing C library would.
pub const FAULT_VARIABLE: &str = "MESHMORPH_FAULT_ISOLATED_READ";

/// The first line of the child's output.
#[derive(Debug, Serialize, Deserialize)]
enum Header {
    Read {
        files: Vec<PathBuf>,
        warnings: Vec<String>,
        left_out: Vec<String>,
        notes: Vec<String>,
        kept: BTreeMap<String, usize>,
        /// A structured grid's lattice, which a `.vtu` does not hold.
        structure: Option<[usize; 3]>,
    },
    Failed {
        kind: String,
        message: String,
        line: Option<u64>,
        byte_offset: Option<u64>,
        context: Option<String>,
    },
}

fn header_of(result: &Result<(Mesh, ReadNotes), FormatError>) -> Header {
    match result {
        Ok((mesh, n)) => Header::Read {
            files: n.files.clone(),
            warnings: n.warnings.clone(),
            left_out: n.left_out.clone(),
            notes: n.notes.clone(),
            kept: n.kept.clone(),
            structure: mesh.structure(),
        },
        Err(FormatError::Parse { location, message }) => Header::Failed {
            kind: "parse".into(),
            message: message.clone(),
            line: location.line,
            byte_offset: location.byte_offset,
            context: location.context.clone(),
        },
        Err(e) => Header::Failed {
            kind: match e {
                FormatError::Unsupported(_) => "unsupported",
                FormatError::Io { .. } => "io",
                _ => "mesh",
            }
            .into(),
            // The path is the parent's to add (it knows the file).
            message: match e {
                FormatError::Unsupported(m) => m.clone(),
                FormatError::Io { source, .. } => source.to_string(),
                FormatError::InvalidMesh { source, .. } => format!("invalid mesh: {source}"),
                FormatError::Parse { message, .. } => message.clone(),
            },
            line: None,
            byte_offset: None,
            context: None,
        },
    }
}

/// The child's side: read `path` as `format` with `registry` (which must not
/// isolate), and write the header and the mesh to `out`. Returns the exit code:
/// 0 read, 2 not.
pub fn serve(
    registry: &crate::Registry,
    format: &str,
    path: &Path,
    options: &ReadOptions,
    mesh_to: Option<&Path>,
    out: &mut dyn Write,
) -> i32 {
    if std::env::var(FAULT_VARIABLE).as_deref() == Ok("abort") {
        std::process::abort();
    }
    let result = registry
        .by_name(format)
        .map_err(|e| FormatError::Unsupported(e.to_string()))
        .and_then(|f| f.read_path_noted(path, options));
    let header = header_of(&result);
    let mut text = serde_json::to_string(&header).unwrap_or_default();
    text.push('\n');
    if out.write_all(text.as_bytes()).is_err() {
        return 2;
    }
    match result {
        Ok((mesh, _)) => {
            let raw = WriteOptions::new().with("encoding", "raw");
            let vtu = meshmorph_vtk::XmlVtkFormat::UNSTRUCTURED;
            let written = match mesh_to {
                // The parent's own scratch file, made empty for this.
                Some(to) => std::fs::OpenOptions::new()
                    .write(true)
                    .truncate(true)
                    .open(to)
                    .map_err(|e| FormatError::Io {
                        path: Some(to.to_path_buf()),
                        source: e,
                    })
                    .and_then(|f| {
                        let mut w = std::io::BufWriter::with_capacity(1 << 20, f);
                        vtu.write(&mesh, &mut w, &raw)?;
                        w.flush().map_err(|e| FormatError::Io {
                            path: Some(to.to_path_buf()),
                            source: e,
                        })
                    }),
                None => vtu.write(&mesh, out, &raw),
            };
            match written {
                Ok(()) if out.flush().is_ok() => 0,
                _ => 2,
            }
        }
        Err(_) => 2,
    }
}

/// The parent's side: `path` read as `format` by the child program.
pub(crate) fn read_in_child(
    isolation: &Isolation,
    format: &dyn MeshFormat,
    path: &Path,
    options: &ReadOptions,
) -> Result<(Mesh, ReadNotes), FormatError> {
    let name = format.info().name;
    let scratch = meshmorph_core::scratch::ScratchFile::new("isolated", ".vtu").map_err(|e| {
        FormatError::Io {
            path: Some(std::env::temp_dir()),
            source: e,
        }
    })?;
    let mut command = std::process::Command::new(&isolation.program);
    command
        .args(&isolation.args)
        .arg("--format")
        .arg(name)
        .arg("--to")
        .arg(scratch.path());
    for (k, v) in options.iter() {
        command.arg("-I").arg(format!("{k}={v}"));
    }
    let output = command
        .arg("--")
        .arg(path)
        .stdin(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .output()
        .map_err(|e| FormatError::Io {
            path: Some(isolation.program.clone()),
            source: e,
        })?;
    let crashed = |how: String| FormatError::Parse {
        location: Location::default(),
        message: format!(
            "the {name} reader ({}) crashed on this file ({how}): the file is corrupt",
            match name {
                "cgns" => "libhdf5",
                _ => "a C library",
            }
        ),
    };
    let newline = output.stdout.iter().position(|&b| b == b'\n');
    let header: Option<Header> =
        newline.and_then(|n| serde_json::from_slice(&output.stdout[..n]).ok());
    let Some(header) = header else {
        return Err(crashed(exit_text(&output.status)));
    };
    match header {
        Header::Failed {
            kind,
            message,
            line,
            byte_offset,
            context,
        } => Err(match kind.as_str() {
            "unsupported" => FormatError::Unsupported(message),
            "io" => FormatError::Io {
                path: Some(path.to_path_buf()),
                source: std::io::Error::other(message),
            },
            _ => FormatError::Parse {
                location: Location {
                    file: None,
                    line,
                    byte_offset,
                    context,
                },
                message,
            },
        }),
        Header::Read {
            files,
            warnings,
            left_out,
            notes,
            kept,
            structure,
        } => {
            if !output.status.success() {
                return Err(crashed(exit_text(&output.status)));
            }
            let grid =
                meshmorph_vtk::read_xml_file(scratch.path()).map_err(|e| FormatError::Parse {
                    location: Location::default(),
                    message: format!("the isolated reader's mesh did not read back: {e}"),
                })?;
            let mesh = grid.into_mesh().map_err(|m| FormatError::Parse {
                location: Location::default(),
                message: format!("the isolated reader's mesh did not read back: {m}"),
            })?;
            let mesh = match structure {
                Some(dims) => {
                    let mut parts = mesh.into_parts();
                    parts.structure = Some(dims);
                    Mesh::try_new(parts)?
                }
                None => mesh,
            };
            Ok((
                mesh,
                ReadNotes {
                    files,
                    warnings,
                    left_out,
                    notes,
                    kept,
                },
            ))
        }
    }
}

fn exit_text(status: &std::process::ExitStatus) -> String {
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(signal) = status.signal() {
            return format!("signal {signal}");
        }
    }
    match status.code() {
        Some(c) => format!("exit code {c}"),
        None => "no exit code".into(),
    }
}
