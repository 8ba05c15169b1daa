//! Opening the files a read is given, safely: only regular files are read, and
//! nothing blocks. A FIFO, device, folder or socket named as a mesh, an INCLUDE, a
//! displacement file or a glTF buffer is refused with a message instead of hanging
//! on an open with no writer (a FIFO) or reading forever (`/dev/zero`).
//!
//! The file is opened with `O_NONBLOCK` (an open of a FIFO then returns at once) and
//! its kind is taken from the open descriptor, so there is no window between the
//! check and the read. `O_NONBLOCK` has no effect on regular files.

use std::fs::File;
use std::io::{self, Read};
use std::path::Path;

/// What a path is when it is not a regular file, for messages.
fn not_a_file(meta: &std::fs::Metadata) -> Option<&'static str> {
    let t = meta.file_type();
    if t.is_file() {
        return None;
    }
    if t.is_dir() {
        return Some("a folder");
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if t.is_fifo() {
            return Some("a FIFO (named pipe)");
        }
        if t.is_socket() {
            return Some("a socket");
        }
        if t.is_char_device() || t.is_block_device() {
            return Some("a device");
        }
    }
    Some("not a regular file")
}

/// Open `path` for reading if it is a regular file (symlinks followed); an error of
/// kind `InvalidInput` ("is a FIFO (named pipe), not a file") otherwise.
pub fn open_input(path: &Path) -> io::Result<File> {
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path)?;
    match not_a_file(&file.metadata()?) {
        None => Ok(file),
        Some(what) => Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("is {what}, not a file"),
        )),
    }
}

/// [`read_input`], its error a format's read error naming the file.
pub fn read_format_input(path: &Path) -> Result<Vec<u8>, crate::FormatError> {
    read_input(path).map_err(|e| format_io_error(path, e))
}

/// [`open_input`], its error a format's read error naming the file: for readers
/// that stream a file rather than read it whole.
pub fn open_format_input(path: &Path) -> Result<File, crate::FormatError> {
    open_input(path).map_err(|e| format_io_error(path, e))
}

/// An I/O error of reading `path`, as a format's read error.
pub fn format_io_error(path: &Path, source: io::Error) -> crate::FormatError {
    crate::FormatError::Io {
        path: Some(path.to_path_buf()),
        source,
    }
}

/// The whole of a regular file (see [`open_input`]). The buffer is reserved from the
/// file's size with `try_reserve`, so a size the machine cannot hold is an error, not
/// an abort.
pub fn read_input(path: &Path) -> io::Result<Vec<u8>> {
    let mut file = open_input(path)?;
    let size = file.metadata()?.len();
    let mut data = crate::buffer::try_with_capacity(usize::try_from(size).unwrap_or(usize::MAX))
        .map_err(|_| {
            io::Error::new(
                io::ErrorKind::OutOfMemory,
                format!("{size} bytes do not fit in memory"),
            )
        })?;
    file.read_to_end(&mut data)?;
    Ok(data)
}

/// The bytes a text reader reads from a stream at a time (a block grows past it only
/// for a longer line).
pub const LINE_BLOCK: usize = 4 << 20;

/// Read `reader` to its end in blocks of whole lines (about [`LINE_BLOCK`] bytes
/// each; the last may end without a line end), handing each to `block` with the
/// offset of its first byte: a text format's reader streams its file this way
/// rather than holding it whole. A read error goes through `io`; `block`'s error
/// ends the read.
pub fn read_line_blocks<E>(
    mut reader: impl Read,
    io: impl Fn(io::Error) -> E,
    mut block: impl FnMut(&[u8], usize) -> Result<(), E>,
) -> Result<(), E> {
    let mut buf = vec![0u8; LINE_BLOCK];
    let mut filled = 0;
    let mut base = 0usize;
    loop {
        if filled == buf.len() {
            buf.resize(buf.len() * 2, 0);
        }
        let n = match reader.read(&mut buf[filled..]) {
            Ok(n) => n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(io(e)),
        };
        let start = filled;
        filled += n;
        if n == 0 {
            return block(&buf[..filled], base);
        }
        let Some(last) = buf[start..filled].iter().rposition(|&b| b == b'\n') else {
            continue;
        };
        let end = start + last + 1;
        block(&buf[..end], base)?;
        buf.copy_within(end..filled, 0);
        filled -= end;
        base += end;
    }
}

/// The name a copy of `path` takes in `folder` when a rewrite must change it (an
/// included file with moved points): the first of `NAME.morphed.EXT`,
/// `NAME.morphed1.EXT`, ... that is not in `taken` and that `is_free` accepts (the
/// caller's say: not an input of the run, not a file it did not create).
pub fn morphed_copy_name(
    folder: &Path,
    path: &Path,
    taken: &[std::path::PathBuf],
    is_free: impl Fn(&Path) -> bool,
) -> std::path::PathBuf {
    let stem = path
        .file_stem()
        .map_or("include".into(), |s| s.to_string_lossy().into_owned());
    let ext = path.extension().map(|e| e.to_string_lossy().into_owned());
    let mut n = 0;
    loop {
        let base = if n == 0 {
            format!("{stem}.morphed")
        } else {
            format!("{stem}.morphed{n}")
        };
        let p = folder.join(match &ext {
            Some(e) => format!("{base}.{e}"),
            None => base,
        });
        if !taken.contains(&p) && is_free(&p) {
            return p;
        }
        n += 1;
    }
}

/// [`read_input`] as UTF-8 text.
pub fn read_input_text(path: &Path) -> io::Result<String> {
    String::from_utf8(read_input(path)?)
        .map_err(|_| io::Error::new(io::ErrorKind::InvalidData, "is not UTF-8 text"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folders_and_fifos_are_refused_without_blocking() {
        let dir = std::env::temp_dir().join(format!("meshmorph-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let e = open_input(&dir).expect_err("a folder");
        assert_eq!(e.kind(), io::ErrorKind::InvalidInput);
        assert!(e.to_string().contains("a folder"), "{e}");
        #[cfg(unix)]
        {
            let fifo = dir.join("pipe");
            let _ = std::fs::remove_file(&fifo);
            let made = std::process::Command::new("mkfifo").arg(&fifo).status();
            if made.is_ok_and(|s| s.success()) {
                let e = read_input(&fifo).expect_err("a FIFO");
                assert!(e.to_string().contains("FIFO"), "{e}");
            }
            let e = read_input(Path::new("/dev/zero")).expect_err("a device");
            assert!(e.to_string().contains("device"), "{e}");
        }
        let file = dir.join("a.txt");
        std::fs::write(&file, "text").expect("write");
        assert_eq!(read_input_text(&file).expect("file"), "text");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
