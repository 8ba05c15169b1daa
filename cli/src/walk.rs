//! The files that `audit` and `convert --batch` work on: files as given, folders'
//! files of a known mesh extension (subfolders' too with `--recursive`), and glob
//! patterns' matches. A folder that is one mesh (an OpenFOAM case) is listed as a
//! file, named or met in a walk, and not entered.
//!
//! Symlinked folders are not entered unless `--follow`, and then each folder is
//! entered once (by device and inode), so a link back up the tree is no cycle. A
//! file reached twice (named twice, by a link, or by a pattern and a folder) is
//! listed once. A folder that cannot be read is reported and the walk goes on.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use meshmorph_io::Registry;

/// What a walk found.
#[derive(Debug, Default)]
pub(crate) struct Found {
    /// (file, the folder it was found under: outputs keep the path below it).
    pub files: Vec<(PathBuf, PathBuf)>,
    /// Folders (or entries) that could not be read, with why.
    pub unreadable: Vec<(PathBuf, String)>,
    /// Symlinked folders left alone (no `--follow`).
    pub skipped_links: Vec<PathBuf>,
}

/// A file's identity, to list it once.
fn identity(meta: &std::fs::Metadata, path: &Path) -> (u64, u64, PathBuf) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        let _ = path;
        (meta.dev(), meta.ino(), PathBuf::new())
    }
    #[cfg(not(unix))]
    {
        let _ = meta;
        (
            0,
            0,
            path.canonicalize().unwrap_or_else(|_| path.to_path_buf()),
        )
    }
}

struct Walk<'a> {
    registry: &'a Registry,
    recursive: bool,
    follow: bool,
    seen_files: HashSet<(u64, u64, PathBuf)>,
    seen_folders: HashSet<(u64, u64, PathBuf)>,
    found: Found,
}

impl Walk<'_> {
    fn file(&mut self, path: PathBuf, base: PathBuf) {
        // A file whose metadata cannot be read is still listed: its read reports why.
        if let Ok(meta) = std::fs::metadata(&path) {
            if !self.seen_files.insert(identity(&meta, &path)) {
                return;
            }
        }
        self.found.files.push((path, base));
    }

    fn folder(&mut self, dir: &Path, base: &Path) {
        match std::fs::metadata(dir) {
            Ok(meta) => {
                if !self.seen_folders.insert(identity(&meta, dir)) {
                    return;
                }
            }
            Err(e) => {
                self.found
                    .unreadable
                    .push((dir.to_path_buf(), e.to_string()));
                return;
            }
        }
        let entries = match std::fs::read_dir(dir) {
            Ok(list) => list,
            Err(e) => {
                self.found
                    .unreadable
                    .push((dir.to_path_buf(), e.to_string()));
                return;
            }
        };
        let mut paths: Vec<(PathBuf, bool)> = Vec::new();
        for entry in entries {
            match entry {
                Ok(e) => {
                    let link = e.file_type().is_ok_and(|t| t.is_symlink());
                    paths.push((e.path(), link));
                }
                Err(e) => self
                    .found
                    .unreadable
                    .push((dir.to_path_buf(), e.to_string())),
            }
        }
        paths.sort();
        for (p, link) in paths {
            if self.registry.is_mesh_folder(&p) {
                self.file(p, base.to_path_buf());
            } else if p.is_dir() {
                if link && !self.follow {
                    self.found.skipped_links.push(p);
                } else if self.recursive {
                    self.folder(&p, base);
                }
            } else if known_extension(self.registry, &p) {
                self.file(p, base.to_path_buf());
            }
        }
    }
}

pub(crate) fn known_extension(registry: &Registry, p: &Path) -> bool {
    let Some(ext) = p
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
    else {
        return false;
    };
    registry
        .formats()
        .any(|f| f.info().can_read && f.info().extensions.contains(&ext.as_str()))
}

/// Every file under `inputs` (see the module doc). A path that is neither a file,
/// a folder nor a pattern is an error.
pub(crate) fn expand(
    registry: &Registry,
    inputs: &[PathBuf],
    recursive: bool,
    follow: bool,
) -> anyhow::Result<Found> {
    let mut walk = Walk {
        registry,
        recursive,
        follow,
        seen_files: HashSet::new(),
        seen_folders: HashSet::new(),
        found: Found::default(),
    };
    for input in inputs {
        let text = input.to_string_lossy();
        if registry.is_mesh_folder(input) {
            let base = input.parent().map(Path::to_path_buf).unwrap_or_default();
            walk.file(input.clone(), base);
        } else if input.is_dir() {
            walk.folder(input, input);
        } else if input.exists() || std::fs::symlink_metadata(input).is_ok() {
            let base = input.parent().map(Path::to_path_buf).unwrap_or_default();
            walk.file(input.clone(), base);
        } else if text.contains(['*', '?', '[']) {
            let mut matched: Vec<PathBuf> = glob::glob(&text)?
                .filter_map(Result::ok)
                .filter(|p| p.is_file())
                .collect();
            matched.sort();
            for f in matched {
                let base = f.parent().map(Path::to_path_buf).unwrap_or_default();
                walk.file(f, base);
            }
        } else {
            anyhow::bail!("{}: no such file or folder", input.display());
        }
    }
    Ok(walk.found)
}

/// [`expand`], saying on stderr which symlinked folders it left alone; finding no
/// file at all (and no unreadable folder) is an error.
pub(crate) fn expand_said(
    registry: &Registry,
    inputs: &[PathBuf],
    recursive: bool,
    follow: bool,
) -> anyhow::Result<Found> {
    let found = expand(registry, inputs, recursive, follow)?;
    for link in &found.skipped_links {
        say!(
            "meshmorph: {}: a symlinked folder, not entered (--follow enters it)",
            link.display()
        );
    }
    if found.files.is_empty() && found.unreadable.is_empty() {
        anyhow::bail!("no mesh files found");
    }
    Ok(found)
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;

    #[test]
    fn links_are_followed_once_and_files_listed_once() {
        let dir = tempfile::tempdir().expect("tempdir");
        let d = dir.path();
        std::fs::create_dir(d.join("sub")).expect("sub");
        std::fs::write(d.join("sub/a.vtu"), "x").expect("a");
        std::fs::write(d.join("b.stl"), "x").expect("b");
        std::fs::write(d.join("notes.txt"), "x").expect("notes");
        std::os::unix::fs::symlink(d, d.join("sub/up")).expect("cycle");
        std::os::unix::fs::symlink(d.join("b.stl"), d.join("sub/b_again.stl")).expect("twin");
        let registry = Registry::default();
        let names = |f: &Found| -> Vec<String> {
            f.files
                .iter()
                .map(|(p, _)| p.strip_prefix(d).expect("under").display().to_string())
                .collect()
        };
        let plain = expand(&registry, &[d.to_path_buf()], true, false).expect("walk");
        assert_eq!(names(&plain), vec!["b.stl", "sub/a.vtu"]);
        assert_eq!(plain.skipped_links, vec![d.join("sub/up")]);
        let followed = expand(&registry, &[d.to_path_buf()], true, true).expect("walk");
        assert_eq!(names(&followed), vec!["b.stl", "sub/a.vtu"]);
        // Named twice: once.
        let twice = expand(
            &registry,
            &[d.join("b.stl"), d.join("sub/b_again.stl")],
            false,
            false,
        )
        .expect("walk");
        assert_eq!(twice.files.len(), 1);
    }
}
