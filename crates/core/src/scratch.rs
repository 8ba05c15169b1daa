//! The list of files that exist only while a run writes (its staged outputs, their
//! backups, a format's scratch file), so that a signal's cleanup can remove them.
//!
//! meshmorph-io's `remove_temporaries_on_signals` removes every path listed here when
//! SIGINT, SIGTERM or SIGHUP stops the run. The list lives in core because a format
//! crate may need a scratch file of its own (HDF5 writes only to a path it can seek
//! in) and knows nothing of the io crate.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

static LIVE: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// The listed paths, locked: a commit holds the lock while it renames, so a signal's
/// cleanup waits for the commit to end.
pub fn live() -> MutexGuard<'static, Vec<PathBuf>> {
    LIVE.lock().unwrap_or_else(|e| e.into_inner())
}

/// List `path` until [`untrack`] (or [`untrack_in`]) takes it off.
pub fn track(path: &Path) {
    live().push(path.to_path_buf());
}

/// Take `path` off a list already locked.
pub fn untrack_in(list: &mut Vec<PathBuf>, path: &Path) {
    if let Some(i) = list.iter().position(|p| p == path) {
        list.swap_remove(i);
    }
}

/// Take `path` off the list.
pub fn untrack(path: &Path) {
    untrack_in(&mut live(), path);
}

/// A scratch file in the system's temporary folder, listed for the signal's cleanup
/// from its creation until it is dropped, when it is removed.
pub struct ScratchFile {
    path: tempfile::TempPath,
}

impl ScratchFile {
    /// A new, empty file named `.meshmorph-{what}-XXXXXX{suffix}`.
    pub fn new(what: &str, suffix: &str) -> std::io::Result<ScratchFile> {
        let path = tempfile::Builder::new()
            .prefix(&format!(".meshmorph-{what}-"))
            .suffix(suffix)
            .tempfile()?
            .into_temp_path();
        track(&path);
        Ok(ScratchFile { path })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for ScratchFile {
    fn drop(&mut self) {
        // Removed before it leaves the list, so a signal between the two finds it
        // gone (tempfile's own removal after this one finds nothing either).
        let _ = std::fs::remove_file(&self.path);
        untrack(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scratch_file_is_listed_while_it_lives_and_removed_after() {
        let scratch = ScratchFile::new("test", ".bin").expect("scratch");
        let path = scratch.path().to_path_buf();
        assert!(path.exists());
        assert!(path
            .file_name()
            .is_some_and(|n| n.to_string_lossy().starts_with(".meshmorph-test-")));
        assert!(live().contains(&path));
        drop(scratch);
        assert!(!path.exists());
        assert!(!live().contains(&path));
    }
}
