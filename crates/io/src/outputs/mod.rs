//! The one write path: every file a command writes goes through an [`Outputs`].
//!
//! A run first declares what it reads ([`Outputs::input`]) and what it will write
//! ([`Outputs::output`]), before any work. Each output is checked then:
//!
//! - against every input, by device and inode with symlinks followed, so `x`,
//!   `./x`, a hard link to `x` and a symlink to `x` are one file: an output that is
//!   an input is refused unless the caller allowed that input to be replaced
//!   ([`Outputs::allow_replacing`]); inputs found while reading (a deck's INCLUDEs)
//!   are checked the same way when they are declared;
//! - against the run's other outputs (two outputs may not be one file);
//! - for its folder (it must exist) and its kind: a regular file is replaced by a
//!   temporary renamed over it; a device or FIFO (`/dev/null`) is opened and
//!   written in place, never replaced; a symlink writes its target and stays a
//!   symlink; a read-only file (no write bit) is refused, even for root, since a
//!   rename would silently replace what its owner marked as not to be changed; a
//!   folder or socket is refused.
//!
//! Writing is all or nothing. [`Outputs::stage`] writes an output's whole content
//! to a temporary beside its target (`.NAME.meshmorph-XXXXXX.tmp`), or to memory for
//! standard output and devices. [`Outputs::commit`] writes standard output and
//! devices first, then renames every temporary over its target, having hard-linked
//! each file it replaces to a backup (`.NAME.meshmorph-XXXXXX.bak`): if any rename
//! fails, the files renamed so far are put back from their backups and the new
//! ones removed. An `Outputs` dropped without a commit removes its temporaries, and
//! so does a SIGINT, SIGTERM or SIGHUP (see [`signals`]). Only a kill -9 (or a
//! power cut) can leave a `.NAME.meshmorph-*.tmp` or `.bak` file behind; the target
//! itself is never torn.
//!
//! A format whose mesh is a folder of files (an OpenFOAM case) stages them all
//! under one output ([`Outputs::stage_files`]): each file is checked as an output
//! is, the folders it needs are made at commit (and removed again if the commit
//! fails), and the files are renamed into place with the rest, all or nothing.
//!
//! No fsync: the renames already guarantee that no target is ever half written;
//! durability across a power cut would cost seconds per file.

mod identity;
pub mod signals;

use std::fs::Permissions;
use std::io::Write;
use std::path::{Path, PathBuf};

use identity::{folder_of, normalized, FileId, Kind};
use meshmorph_core::FormatError;

/// A file that cannot be read or written as asked.
#[derive(Debug, thiserror::Error)]
#[error("{}: {kind}", path.display())]
pub struct FileError {
    pub path: PathBuf,
    pub kind: FileErrorKind,
}

#[derive(Debug, thiserror::Error)]
pub enum FileErrorKind {
    #[error("is the input {}: refusing to write over it", .0.display())]
    IsInput(PathBuf),
    #[error("is also the output {}: one run cannot write a file twice", .0.display())]
    SameOutput(PathBuf),
    #[error("is also written to {}: refusing to write over an input", .0.display())]
    InputIsOutput(PathBuf),
    #[error("the folder {} does not exist", .0.display())]
    NoFolder(PathBuf),
    #[error("is {}, not a file", .0.noun())]
    NotAFile(KindName),
    #[error("is read-only: not replaced")]
    ReadOnly,
    #[error("is a symlink to {}, which does not exist", .0.display())]
    DanglingLink(PathBuf),
    #[error("standard output is already an output of this run")]
    StdoutTwice,
    #[error("{0}")]
    Io(#[source] std::io::Error),
}

/// The kind of a file that is not a regular file, for messages.
#[derive(Debug, Clone, Copy)]
pub struct KindName(Kind);

impl KindName {
    fn noun(self) -> &'static str {
        self.0.noun()
    }
}

impl FileError {
    fn new(path: &Path, kind: FileErrorKind) -> FileError {
        FileError {
            path: path.to_path_buf(),
            kind,
        }
    }
}

/// Where an output's bytes go.
#[derive(Debug)]
enum Target {
    Stdout,
    /// Written in place at commit (a device or FIFO).
    InPlace(PathBuf),
    /// Replaced by a temporary renamed over it; `path` is the symlink's target
    /// when the output named a symlink.
    File {
        path: PathBuf,
        permissions: Option<Permissions>,
    },
    /// A folder, written through [`Outputs::stage_files`] only.
    Folder,
}

#[derive(Debug)]
enum Content {
    Bytes(Vec<u8>),
    Temporary(tempfile::TempPath),
    /// The files of a folder output, written to temporaries at commit.
    Files(Vec<StagedFile>),
}

/// One file of a folder output (see [`Outputs::stage_files`]).
#[derive(Debug)]
struct StagedFile {
    /// As named, for messages.
    named: PathBuf,
    /// The file written (a symlink's target).
    path: PathBuf,
    permissions: Option<Permissions>,
    bytes: Vec<u8>,
}

#[derive(Debug)]
struct Planned {
    /// As the caller named it, for messages.
    named: PathBuf,
    target: Target,
    /// The file it will be: the existing file's identity, else its normalized path.
    key: Key,
    content: Option<Content>,
}

#[derive(Debug, Clone, PartialEq, Eq)]
enum Key {
    Stdout,
    Existing(FileId),
    New(PathBuf),
}

/// An output declared with [`Outputs::output`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct OutputId(usize);

/// The files one run reads and writes (see the module doc), and the warnings its
/// reads gave.
#[derive(Debug, Default)]
pub struct Outputs {
    inputs: Vec<(PathBuf, FileId)>,
    replaceable: Vec<FileId>,
    /// Folders (canonical) whose files may be replaced (a case morphed in place).
    replaceable_folders: Vec<PathBuf>,
    planned: Vec<Planned>,
    strict: bool,
    warnings: Vec<String>,
    notes: Vec<String>,
}

/// Check that `path` names a regular file (symlinks followed) that can be read
/// without blocking: FIFOs, devices, folders and sockets are refused. `-` is
/// standard input and always passes.
pub fn check_input(path: &Path) -> Result<(), FileError> {
    if path == Path::new("-") {
        return Ok(());
    }
    regular_metadata(path).map(|_| ())
}

/// The metadata of the regular file `path` names (symlinks followed); a FIFO,
/// device, folder or socket is an error.
fn regular_metadata(path: &Path) -> Result<std::fs::Metadata, FileError> {
    let meta = std::fs::metadata(path).map_err(|e| FileError::new(path, FileErrorKind::Io(e)))?;
    match Kind::of(&meta) {
        Kind::Regular => Ok(meta),
        kind => Err(FileError::new(
            path,
            FileErrorKind::NotAFile(KindName(kind)),
        )),
    }
}

impl Outputs {
    pub fn new() -> Outputs {
        Outputs::default()
    }

    /// Declare a file the run reads (`-`, standard input, is skipped). It must be a
    /// regular file, or a folder (a case whose files the read declares one by
    /// one), and no output declared so far may be it.
    pub fn input(&mut self, path: &Path) -> Result<(), FileError> {
        if path == Path::new("-") {
            return Ok(());
        }
        let meta = match std::fs::metadata(path) {
            Ok(m) if m.is_dir() => m,
            _ => regular_metadata(path)?,
        };
        let id = FileId::of(path, &meta);
        if !self.replaceable.contains(&id) {
            if let Some(p) = self
                .planned
                .iter()
                .find(|p| p.key == Key::Existing(id.clone()))
            {
                return Err(FileError::new(
                    path,
                    FileErrorKind::InputIsOutput(p.named.clone()),
                ));
            }
        }
        if !self.inputs.iter().any(|(_, i)| *i == id) {
            self.inputs.push((path.to_path_buf(), id));
        }
        Ok(())
    }

    /// Take what a reader lets pass with a warning as an error instead.
    pub fn set_strict(&mut self, strict: bool) {
        self.strict = strict;
    }

    pub fn strict(&self) -> bool {
        self.strict
    }

    /// Note a read's warning, as `path: warning`.
    pub fn warn(&mut self, path: &Path, warning: String) {
        self.warnings.push(format!("{}: {warning}", path.display()));
    }

    /// Note what a read did that loses nothing but a user should hear of.
    pub fn note(&mut self, path: &Path, note: String) {
        self.notes.push(format!("{}: {note}", path.display()));
    }

    /// The notes since the last call.
    pub fn take_notes(&mut self) -> Vec<String> {
        std::mem::take(&mut self.notes)
    }

    /// The warnings noted since the last call.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.warnings)
    }

    /// The inputs declared so far, as they were named.
    pub fn inputs(&self) -> Vec<PathBuf> {
        self.inputs.iter().map(|(p, _)| p.clone()).collect()
    }

    /// Let the run replace this input (a morph with `--overwrite`). Declare it as an
    /// input first.
    pub fn allow_replacing(&mut self, input: &Path) {
        if let Ok(meta) = std::fs::metadata(input) {
            self.replaceable.push(FileId::of(input, &meta));
            // A case folder: every file in it may be replaced.
            if meta.is_dir() {
                if let Ok(c) = input.canonicalize() {
                    self.replaceable_folders.push(c);
                }
            }
        }
    }

    /// Whether the input with identity `id`, at `path`, may be replaced.
    fn replaceable_input(&self, id: &FileId, path: &Path) -> bool {
        self.replaceable.contains(id)
            || path.canonicalize().is_ok_and(|c| {
                self.replaceable_folders
                    .iter()
                    .any(|folder| c.starts_with(folder))
            })
    }

    /// Whether `path` is free for a new output: not an input, not a declared
    /// output, and (unless `existing_ok`) not an existing file.
    pub fn is_free(&self, path: &Path, existing_ok: bool) -> bool {
        match std::fs::metadata(path) {
            Ok(meta) => {
                let id = FileId::of(path, &meta);
                existing_ok
                    && !self.inputs.iter().any(|(_, i)| *i == id)
                    && !self
                        .planned
                        .iter()
                        .any(|p| p.key == Key::Existing(id.clone()))
            }
            Err(_) => {
                let key = Key::New(normalized(path));
                !self.planned.iter().any(|p| p.key == key)
            }
        }
    }

    /// Declare a file the run will write (`-` for standard output). Every check of
    /// the module doc is made now, before any work.
    pub fn output(&mut self, path: &Path) -> Result<OutputId, FileError> {
        let err = |kind| FileError::new(path, kind);
        let (target, key) = if path == Path::new("-") {
            if self.planned.iter().any(|p| p.key == Key::Stdout) {
                return Err(err(FileErrorKind::StdoutTwice));
            }
            (Target::Stdout, Key::Stdout)
        } else {
            let folder = folder_of(path);
            if !folder.is_dir() {
                return Err(err(FileErrorKind::NoFolder(folder)));
            }
            let link = std::fs::symlink_metadata(path)
                .ok()
                .filter(|m| m.file_type().is_symlink());
            match std::fs::metadata(path) {
                Ok(meta) => {
                    let id = FileId::of(path, &meta);
                    if let Some((input, _)) = self
                        .inputs
                        .iter()
                        .find(|(_, i)| *i == id && !self.replaceable.contains(i))
                    {
                        return Err(err(FileErrorKind::IsInput(input.clone())));
                    }
                    let resolved = if link.is_some() {
                        path.canonicalize().map_err(|e| err(FileErrorKind::Io(e)))?
                    } else {
                        path.to_path_buf()
                    };
                    let target = match Kind::of(&meta) {
                        Kind::Regular if meta.permissions().readonly() => {
                            return Err(err(FileErrorKind::ReadOnly))
                        }
                        Kind::Regular => Target::File {
                            path: resolved,
                            permissions: Some(meta.permissions()),
                        },
                        Kind::CharDevice | Kind::Fifo => Target::InPlace(resolved),
                        Kind::Directory => Target::Folder,
                        kind => return Err(err(FileErrorKind::NotAFile(KindName(kind)))),
                    };
                    (target, Key::Existing(id))
                }
                Err(_) if link.is_some() => {
                    let to = std::fs::read_link(path).unwrap_or_default();
                    return Err(err(FileErrorKind::DanglingLink(to)));
                }
                Err(_) => (
                    Target::File {
                        path: path.to_path_buf(),
                        permissions: None,
                    },
                    Key::New(normalized(path)),
                ),
            }
        };
        // A folder the run cannot write in (permissions, a read-only file system)
        // is found now, before any work, by making and removing a temporary there.
        let probe_in = match &target {
            Target::File { path: target, .. } => Some(folder_of(target)),
            Target::Folder => Some(path.to_path_buf()),
            _ => None,
        };
        if let Some(folder) = probe_in {
            tempfile::Builder::new()
                .prefix(".meshmorph-probe-")
                .tempfile_in(folder)
                .map_err(|e| err(FileErrorKind::Io(std::io::Error::from(e.kind()))))?;
        }
        if let Some(p) = self.planned.iter().find(|p| p.key == key) {
            return Err(err(FileErrorKind::SameOutput(p.named.clone())));
        }
        self.planned.push(Planned {
            named: path.to_path_buf(),
            target,
            key,
            content: None,
        });
        Ok(OutputId(self.planned.len() - 1))
    }

    /// The path an output was declared with.
    pub fn path(&self, id: OutputId) -> &Path {
        &self.planned[id.0].named
    }

    /// Write an output's whole content through `body`, to its temporary (or memory).
    /// Nothing reaches the target before [`Outputs::commit`]. Staging an output
    /// again replaces what was staged.
    pub fn stage(
        &mut self,
        id: OutputId,
        body: impl FnOnce(&mut dyn Write) -> Result<(), FormatError>,
    ) -> Result<(), FormatError> {
        let planned = &mut self.planned[id.0];
        let named = planned.named.clone();
        let io = |e: std::io::Error| FormatError::Io {
            path: Some(named.clone()),
            source: e,
        };
        // Drop (and so remove) an earlier temporary first.
        if let Some(Content::Temporary(t)) = planned.content.take() {
            signals::untrack(&t);
        }
        let content = match &planned.target {
            Target::Folder => {
                return Err(FormatError::Unsupported(format!(
                    "{} is a folder: a format that writes one file cannot write it",
                    named.display()
                )))
            }
            Target::Stdout | Target::InPlace(_) => {
                let mut bytes = Vec::new();
                body(&mut bytes)?;
                Content::Bytes(bytes)
            }
            Target::File { path, permissions } => {
                let name = path
                    .file_name()
                    .map_or("output".into(), |n| n.to_string_lossy().into_owned());
                // tempfile's error names the temporary; the user named the output,
                // which `io` adds.
                let file = tempfile::Builder::new()
                    .prefix(&format!(".{name}.meshmorph-"))
                    .suffix(".tmp")
                    .tempfile_in(folder_of(path))
                    .map_err(|e| io(std::io::Error::from(e.kind())))?;
                let temp = file.into_temp_path();
                signals::track(&temp);
                let written = (|| {
                    let file = std::fs::OpenOptions::new()
                        .write(true)
                        .open(&temp)
                        .map_err(io)?;
                    let mut writer = std::io::BufWriter::with_capacity(1 << 20, file);
                    body(&mut writer)?;
                    let file = writer.into_inner().map_err(|e| io(e.into_error()))?;
                    // Temporaries are created private (0600); the output should not
                    // be: keep the mode of a file being replaced, else the usual 0644.
                    let mode = match permissions {
                        Some(p) => p.clone(),
                        None => default_permissions(&file).map_err(io)?,
                    };
                    file.set_permissions(mode).map_err(io)
                })();
                if let Err(e) = written {
                    signals::untrack(&temp);
                    return Err(e);
                }
                Content::Temporary(temp)
            }
        };
        planned.content = Some(content);
        Ok(())
    }

    /// Stage the output `id` as several files (a format whose mesh is a folder of
    /// them): each checked now as [`Outputs::output`] checks a file (not an input
    /// unless allowed, not twice, a regular file or new, not read-only), written
    /// at commit with the folders it needs. The output's own path names the folder
    /// (or a file of it); the files may lie anywhere under it.
    pub fn stage_files(
        &mut self,
        id: OutputId,
        files: Vec<(PathBuf, Vec<u8>)>,
    ) -> Result<(), FileError> {
        let mut staged: Vec<StagedFile> = Vec::with_capacity(files.len());
        for (path, bytes) in files {
            let err = |kind| FileError::new(&path, kind);
            let (resolved, permissions) = match std::fs::metadata(&path) {
                Ok(meta) => {
                    let id = FileId::of(&path, &meta);
                    if let Some((input, _)) = self
                        .inputs
                        .iter()
                        .find(|(_, i)| *i == id && !self.replaceable_input(i, &path))
                    {
                        return Err(err(FileErrorKind::IsInput(input.clone())));
                    }
                    match Kind::of(&meta) {
                        Kind::Regular if meta.permissions().readonly() => {
                            return Err(err(FileErrorKind::ReadOnly))
                        }
                        Kind::Regular => (
                            path.canonicalize().map_err(|e| err(FileErrorKind::Io(e)))?,
                            Some(meta.permissions()),
                        ),
                        kind => return Err(err(FileErrorKind::NotAFile(KindName(kind)))),
                    }
                }
                Err(_) if std::fs::symlink_metadata(&path).is_ok() => {
                    let to = std::fs::read_link(&path).unwrap_or_default();
                    return Err(err(FileErrorKind::DanglingLink(to)));
                }
                Err(_) => (path.clone(), None),
            };
            if staged.iter().any(|s| s.path == resolved) {
                return Err(err(FileErrorKind::SameOutput(path.clone())));
            }
            staged.push(StagedFile {
                named: path,
                path: resolved,
                permissions,
                bytes,
            });
        }
        let planned = &mut self.planned[id.0];
        if let Some(Content::Temporary(t)) = planned.content.take() {
            signals::untrack(&t);
        }
        planned.target = Target::Folder;
        planned.content = Some(Content::Files(staged));
        Ok(())
    }

    /// Stage the bytes of a text or report.
    pub fn stage_bytes(&mut self, id: OutputId, bytes: &[u8]) -> Result<(), FormatError> {
        let named = self.planned[id.0].named.clone();
        self.stage(id, |w| {
            w.write_all(bytes).map_err(|e| FormatError::Io {
                path: Some(named),
                source: e,
            })
        })
    }

    /// Write every staged output to its target: all of them, or (on any failure)
    /// none of the files, which are left as they were. Outputs declared but never
    /// staged are not written.
    pub fn commit(mut self) -> Result<(), FormatError> {
        // Standard output and devices first: they cannot be undone, and are the
        // likelier to fail (a full device, a closed pipe). The signal list is not
        // locked yet: an open of a FIFO without a reader may block here, and a
        // SIGTERM must still remove the temporaries.
        for p in &mut self.planned {
            let Some(Content::Bytes(bytes)) = &p.content else {
                continue;
            };
            let named = p.named.clone();
            let io = |e: std::io::Error| FormatError::Io {
                path: (named != Path::new("-")).then(|| named.clone()),
                source: e,
            };
            match &p.target {
                Target::Stdout => {
                    let mut out = std::io::stdout().lock();
                    out.write_all(bytes).and_then(|_| out.flush()).map_err(io)?;
                }
                Target::InPlace(path) => {
                    let mut f = std::fs::OpenOptions::new()
                        .write(true)
                        .open(path)
                        .map_err(io)?;
                    f.write_all(bytes).and_then(|_| f.flush()).map_err(io)?;
                }
                Target::File { .. } | Target::Folder => {}
            }
            p.content = None;
        }
        // A folder output's files go to temporaries now, in the folders they need.
        let mut made_folders: Vec<PathBuf> = Vec::new();
        let mut renames: Vec<(PathBuf, PathBuf, tempfile::TempPath)> = Vec::new();
        let mut prepared = Ok(());
        for p in &mut self.planned {
            match p.content.take() {
                Some(Content::Files(files)) => {
                    for f in files {
                        match temporary_for(&f, &mut made_folders) {
                            Ok(temp) => renames.push((f.named, f.path, temp)),
                            Err(e) => {
                                prepared = Err(FormatError::Io {
                                    path: Some(f.named),
                                    source: e,
                                });
                                break;
                            }
                        }
                    }
                }
                Some(Content::Temporary(temp)) => {
                    if let Target::File { path, .. } = &p.target {
                        renames.push((p.named.clone(), path.clone(), temp));
                    }
                }
                other => p.content = other,
            }
            if prepared.is_err() {
                break;
            }
        }
        if let Err(e) = prepared {
            for (_, _, temp) in renames {
                signals::untrack(&temp);
            }
            remove_made(&made_folders);
            return Err(e);
        }
        // Then the files: back up, rename, and undo on the first failure, with the
        // signal list locked so that a signal waits for the renames to end.
        let mut live = signals::live();
        let mut done: Vec<(PathBuf, Option<PathBuf>)> = Vec::new();
        let mut failure = None;
        let mut left: Vec<tempfile::TempPath> = Vec::new();
        let mut renames = renames.into_iter();
        for (named, path, temp) in renames.by_ref() {
            let path = &path;
            // Without a backup (a file system without hard links) the rename still
            // happens; only its undo is lost.
            let backup = path.exists().then(|| backup_of(path).ok()).flatten();
            if let Some(b) = &backup {
                live.push(b.clone());
            }
            match std::fs::rename(&temp, path) {
                Ok(()) => {
                    signals::untrack_in(&mut live, &temp);
                    let _ = temp.keep();
                    done.push((path.clone(), backup));
                }
                Err(e) => {
                    signals::untrack_in(&mut live, &temp);
                    if let Some(b) = &backup {
                        let _ = std::fs::remove_file(b);
                        signals::untrack_in(&mut live, b);
                    }
                    failure = Some((named, e));
                    break;
                }
            }
        }
        if let Some((named, e)) = failure {
            for (path, backup) in done.into_iter().rev() {
                match backup {
                    Some(b) => {
                        let _ = std::fs::rename(&b, &path);
                        signals::untrack_in(&mut live, &b);
                    }
                    None => {
                        let _ = std::fs::remove_file(&path);
                    }
                }
            }
            left.extend(renames.map(|(_, _, t)| t));
            for t in &left {
                signals::untrack_in(&mut live, t);
            }
            drop(left);
            remove_made(&made_folders);
            return Err(FormatError::Io {
                path: Some(named),
                source: e,
            });
        }
        for (_, backup) in done {
            if let Some(b) = backup {
                let _ = std::fs::remove_file(&b);
                signals::untrack_in(&mut live, &b);
            }
        }
        Ok(())
    }
}

impl Drop for Outputs {
    fn drop(&mut self) {
        for p in &mut self.planned {
            if let Some(Content::Temporary(t)) = p.content.take() {
                signals::untrack(&t);
            }
        }
    }
}

/// A temporary beside `file`'s target holding its bytes, with the mode it should
/// have; the folders it needs are made, each new one added to `made`.
fn temporary_for(
    file: &StagedFile,
    made: &mut Vec<PathBuf>,
) -> std::io::Result<tempfile::TempPath> {
    let folder = folder_of(&file.path);
    let mut missing = Vec::new();
    let mut f = folder.as_path();
    while !f.as_os_str().is_empty() && !f.exists() {
        missing.push(f.to_path_buf());
        match f.parent() {
            Some(p) => f = p,
            None => break,
        }
    }
    std::fs::create_dir_all(&folder)?;
    made.extend(missing.into_iter().rev());
    let name = file
        .path
        .file_name()
        .map_or("output".into(), |n| n.to_string_lossy().into_owned());
    let mut temp = tempfile::Builder::new()
        .prefix(&format!(".{name}.meshmorph-"))
        .suffix(".tmp")
        .tempfile_in(&folder)?;
    signals::track(temp.path());
    let written = (|| {
        temp.write_all(&file.bytes)?;
        let mode = match &file.permissions {
            Some(p) => p.clone(),
            None => default_permissions(temp.as_file())?,
        };
        temp.as_file().set_permissions(mode)
    })();
    if let Err(e) = written {
        signals::untrack(temp.path());
        return Err(e);
    }
    Ok(temp.into_temp_path())
}

/// Remove the folders a failed commit made, deepest first (only while empty).
fn remove_made(made: &[PathBuf]) {
    for folder in made.iter().rev() {
        let _ = std::fs::remove_dir(folder);
    }
}

/// A hard link to `path` under a fresh backup name beside it.
fn backup_of(path: &Path) -> std::io::Result<PathBuf> {
    let name = path
        .file_name()
        .map_or("output".into(), |n| n.to_string_lossy().into_owned());
    let folder = folder_of(path);
    for _ in 0..16 {
        let reserved = tempfile::Builder::new()
            .prefix(&format!(".{name}.meshmorph-"))
            .suffix(".bak")
            .tempfile_in(&folder)?
            .into_temp_path();
        let backup = reserved.to_path_buf();
        // The reserved name is freed, then taken by the link; a clash in between
        // (another process) makes the link fail, and another name is tried.
        reserved.close()?;
        match std::fs::hard_link(path, &backup) {
            Ok(()) => return Ok(backup),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
            Err(e) => return Err(e),
        }
    }
    Err(std::io::Error::other("no free backup name"))
}

#[cfg(unix)]
fn default_permissions(_file: &std::fs::File) -> std::io::Result<Permissions> {
    use std::os::unix::fs::PermissionsExt;
    Ok(Permissions::from_mode(0o644))
}

#[cfg(not(unix))]
fn default_permissions(file: &std::fs::File) -> std::io::Result<Permissions> {
    Ok(file.metadata()?.permissions())
}

#[cfg(test)]
mod tests;
