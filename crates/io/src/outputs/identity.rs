//! What a path is on disk: its kind (regular file, device, FIFO, directory, symlink)
//! and its identity (device and inode), so that `./x`, `x`, a hard link to `x` and a
//! symlink to `x` are all known to be the same file.

use std::path::{Path, PathBuf};

/// A file's identity: device and inode on Unix, the canonical path elsewhere.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub(crate) enum FileId {
    #[cfg(unix)]
    Inode { dev: u64, ino: u64 },
    #[cfg_attr(unix, allow(dead_code))]
    Path(PathBuf),
}

impl FileId {
    /// The identity of what `path` names (symlinks followed).
    #[cfg_attr(unix, allow(unused_variables))]
    pub(crate) fn of(path: &Path, meta: &std::fs::Metadata) -> FileId {
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt;
            FileId::Inode {
                dev: meta.dev(),
                ino: meta.ino(),
            }
        }
        #[cfg(not(unix))]
        {
            FileId::Path(path.canonicalize().unwrap_or_else(|_| path.to_path_buf()))
        }
    }
}

/// The kinds of file a path can name, as the write guard tells them apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Regular,
    Directory,
    /// A character device (`/dev/null`, a terminal).
    CharDevice,
    /// A block device (a disk): never written.
    BlockDevice,
    Fifo,
    Socket,
}

impl Kind {
    pub(crate) fn of(meta: &std::fs::Metadata) -> Kind {
        let t = meta.file_type();
        if t.is_file() {
            return Kind::Regular;
        }
        if t.is_dir() {
            return Kind::Directory;
        }
        #[cfg(unix)]
        {
            use std::os::unix::fs::FileTypeExt;
            if t.is_fifo() {
                return Kind::Fifo;
            }
            if t.is_socket() {
                return Kind::Socket;
            }
            if t.is_char_device() {
                return Kind::CharDevice;
            }
        }
        Kind::BlockDevice
    }

    /// As said in messages: "is a FIFO".
    pub(crate) fn noun(self) -> &'static str {
        match self {
            Kind::Regular => "a file",
            Kind::Directory => "a folder",
            Kind::CharDevice => "a device",
            Kind::BlockDevice => "a block device",
            Kind::Fifo => "a FIFO (named pipe)",
            Kind::Socket => "a socket",
        }
    }
}

/// `path` made absolute and free of `.`/`..` and symlinks in its folder part, for
/// comparing outputs that do not exist yet (`out/a.vtu` and `./out/a.vtu`).
pub(crate) fn normalized(path: &Path) -> PathBuf {
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let folder = folder.canonicalize().unwrap_or(folder);
    match path.file_name() {
        Some(name) => folder.join(name),
        None => folder,
    }
}

/// The folder a file in `path` lives in (`.` for a bare name).
pub(crate) fn folder_of(path: &Path) -> PathBuf {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}
