//! The one way a format plugs in: the object-safe [`MeshFormat`] trait.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use crate::{FormatError, Mesh};

/// What a format is called and how it is recognised.
#[derive(Debug, Clone)]
pub struct FormatInfo {
    /// Short name used by `--from` / `--to` (`nastran`, `vtu`).
    pub name: &'static str,
    pub description: &'static str,
    /// Extensions without the dot, lower case.
    pub extensions: &'static [&'static str],
    pub can_read: bool,
    pub can_write: bool,
    /// Write options the format understands, as `(key, meaning)`.
    pub write_options: &'static [(&'static str, &'static str)],
    /// A surface format: a volume mesh is written as its boundary surface.
    pub surface_only: bool,
}

/// The bytes of one input, and its path when it came from a file (needed to resolve
/// relative includes).
#[derive(Debug, Clone, Copy)]
pub struct Input<'a> {
    pub path: Option<&'a Path>,
    pub data: &'a [u8],
}

/// Format-specific write options, `key=value` pairs from the command line
/// (`--option field=large`). Each format lists the keys it takes in
/// [`FormatInfo::write_options`] and rejects the rest.
#[derive(Debug, Clone, Default)]
pub struct WriteOptions {
    values: BTreeMap<String, String>,
}

impl WriteOptions {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn set(&mut self, key: impl Into<String>, value: impl Into<String>) -> &mut Self {
        self.values.insert(key.into(), value.into());
        self
    }

    pub fn with(mut self, key: impl Into<String>, value: impl Into<String>) -> Self {
        self.set(key, value);
        self
    }

    pub fn get(&self, key: &str) -> Option<&str> {
        self.values.get(key).map(String::as_str)
    }

    /// Fail on any key the format does not know.
    pub fn check_known(&self, info: &FormatInfo) -> Result<(), FormatError> {
        for key in self.values.keys() {
            if !info.write_options.iter().any(|(k, _)| k == key) {
                let known: Vec<&str> = info.write_options.iter().map(|(k, _)| *k).collect();
                return Err(FormatError::Unsupported(format!(
                    "{} does not take the write option {key:?} (it takes: {})",
                    info.name,
                    if known.is_empty() {
                        "none".to_string()
                    } else {
                        known.join(", ")
                    }
                )));
            }
        }
        Ok(())
    }

    /// The value of `key` among `choices`, or `default` when unset.
    pub fn choice<'a>(
        &'a self,
        key: &str,
        choices: &[&'a str],
        default: &'a str,
    ) -> Result<&'a str, FormatError> {
        match self.get(key) {
            None => Ok(default),
            Some(v) if choices.contains(&v) => Ok(v),
            Some(v) => Err(FormatError::Unsupported(format!(
                "write option {key}={v}: expected one of {}",
                choices.join(", ")
            ))),
        }
    }
}

/// A mesh file format. Object-safe so that the registry can hold `Box<dyn MeshFormat>`.
pub trait MeshFormat: Send + Sync {
    fn info(&self) -> &FormatInfo;

    /// How sure the format is, from the first bytes of a file, that the file is its
    /// own: 0 (not mine) to 100 (a magic marker matched).
    fn score(&self, head: &[u8]) -> u8;

    fn read(&self, input: Input<'_>) -> Result<Mesh, FormatError>;

    /// Read a file. The default reads it whole and calls [`MeshFormat::read`];
    /// formats that can stream (text formats, large files) override it.
    fn read_path(&self, path: &std::path::Path) -> Result<Mesh, FormatError> {
        let data = std::fs::read(path).map_err(|e| FormatError::Io {
            path: Some(path.to_path_buf()),
            source: e,
        })?;
        self.read(Input {
            path: Some(path),
            data: &data,
        })
    }

    fn write(
        &self,
        mesh: &Mesh,
        out: &mut dyn Write,
        options: &WriteOptions,
    ) -> Result<(), FormatError> {
        let _ = (mesh, out, options);
        Err(FormatError::Unsupported(format!(
            "{} cannot be written",
            self.info().name
        )))
    }
}
