//! # meshmorph-abaqus
//!
//! Abaqus input decks (`.inp`), read, written and rewritten in place.
//!
//! - The deck ([`deck`]): keywords in any case, comments, continued keyword lines,
//!   `*INCLUDE` and `INPUT=` files.
//! - The mesh ([`read`]): `*NODE` (with `NSET=`), `*ELEMENT` of the types
//!   [`elements`] knows (C3D4, C3D10, C3D8 and C3D8R, C3D20, C3D6, C3D15, C3D5,
//!   CPS3/4/6/8, CPE*, CAX*, S3, S4, S4R, S8R, STRI65, B31, B32, T3D2, ... by shape),
//!   `*NSET` and `*ELSET` (lists, other sets, `GENERATE`), `*PART` / `*ASSEMBLY` /
//!   `*INSTANCE` with each instance's translation and rotation applied. Every
//!   other keyword is counted as kept: a deck written back as a deck keeps it.
//! - Writing ([`write`]): a flat deck of the mesh's nodes, elements and sets.
//! - In place ([`DeckSource`]): only `*NODE` lines change, each taken back into
//!   its part's frame; an included file of nodes is changed in a copy beside the
//!   output, which the copied `*INCLUDE` then names (as for a Nastran deck).
//!
//! Written by hand: no maintained Rust crate reads Abaqus decks; the format is
//! comma-separated lines under `*KEYWORD` lines.
//!
//! # References
//! Abaqus Keywords Reference Guide (`*NODE`, `*ELEMENT`, `*NSET`, `*ELSET`,
//! `*INCLUDE`, `*PART`, `*INSTANCE`: translation, then rotation about the axis
//! through two points); Abaqus Analysis User's Guide, element libraries (node
//! numbering); meshio's `abaqus` reader.

pub mod deck;
pub mod elements;
pub mod read;
pub mod write;

use std::path::Path;

use meshmorph_core::{
    FormatError, FormatInfo, Input, Mesh, MeshFormat, ReadNotes, ReadOptions, Rewritten, Source,
    WriteOptions,
};

pub use deck::{parse_deck, Deck};
pub use read::{model_to_mesh, read_model, Model};
pub use write::write_deck;

use deck::{Both, Files};
use read::ModelReader;

/// What a read says besides the mesh: the files it read, the keywords it kept.
fn notes_of(files: &Files, model: &Model, notes: Vec<String>) -> ReadNotes {
    ReadNotes {
        files: files.0.iter().skip(1).flatten().cloned().collect(),
        left_out: model
            .kept
            .iter()
            .map(|(k, n)| format!("*{k} {n}"))
            .collect(),
        kept: model
            .kept
            .iter()
            .map(|(k, n)| (format!("*{k}"), *n))
            .collect(),
        notes,
        ..ReadNotes::default()
    }
}

/// A deck read whole, for a rewrite in place: its keywords and text, model (every
/// node's line kept), mesh, each point's origin and what the read said.
pub fn read_deck(
    path: Option<&Path>,
    data: Vec<u8>,
) -> Result<(Deck, Model, Mesh, Vec<read::PointOrigin>, ReadNotes), FormatError> {
    let mut deck = Deck::default();
    let mut reader = ModelReader::new(true);
    let files = deck::scan_bytes(path, data, &mut Both(&mut deck, &mut reader))?;
    let mut model = reader.into_model(&files)?;
    let (mesh, origins, notes) = model_to_mesh(&files, &mut model)?;
    let read = notes_of(&files, &model, notes);
    Ok((deck, model, mesh, origins, read))
}

/// Read a deck straight into a [`Mesh`] (includes resolved against the working
/// folder).
pub fn read_mesh(data: &[u8]) -> Result<Mesh, FormatError> {
    let mut reader = ModelReader::new(false);
    let read = deck::scan_bytes(None, data.to_vec(), &mut reader)
        .and_then(|files| mesh_of(&files, reader));
    match read {
        Ok((mesh, _)) => Ok(mesh),
        // Again keeping lines, for an error that names its line.
        Err(_) => Ok(read_deck(None, data.to_vec())?.2),
    }
}

/// A deck file streamed into a mesh: no text kept, nor any line (so that the read
/// holds about the mesh alone); on an error it is read again keeping lines, so
/// that the error names its line.
pub fn read_mesh_file(path: &Path) -> Result<(Mesh, ReadNotes), FormatError> {
    let streamed = |keep_lines: bool| {
        let mut reader = ModelReader::new(keep_lines);
        let files = deck::scan_file(path, &mut reader)?;
        mesh_of(&files, reader)
    };
    streamed(false).or_else(|_| streamed(true))
}

fn mesh_of(files: &Files, reader: ModelReader) -> Result<(Mesh, ReadNotes), FormatError> {
    let mut model = reader.into_model(files)?;
    let (mesh, _, notes) = model_to_mesh(files, &mut model)?;
    Ok((mesh, notes_of(files, &model, notes)))
}

/// A deck opened for an in-place morph.
pub struct DeckSource {
    deck: Deck,
    model: Model,
    origins: Vec<read::PointOrigin>,
}

impl Source for DeckSource {
    fn rewrite_points(
        &self,
        mesh: &Mesh,
        output: &Path,
        options: &WriteOptions,
        is_free: &dyn Fn(&Path) -> bool,
    ) -> Result<Rewritten, FormatError> {
        options.check_known(&INFO)?;
        let files = write::rewrite_nodes(
            &self.deck,
            &self.model,
            &self.origins,
            mesh,
            output,
            is_free,
        )?;
        Ok(Rewritten {
            files,
            notes: Vec::new(),
        })
    }

    /// The `*BOUNDARY` lines' nodes and motion, as one set (see
    /// [`read::boundary_motion`]).
    fn stated_motion(
        &self,
        set: Option<u64>,
    ) -> Result<meshmorph_core::stated::StatedMotion, meshmorph_core::stated::StatedMotionError>
    {
        use meshmorph_core::stated::StatedMotionError;
        match set {
            None | Some(1) => read::boundary_motion(&self.model),
            Some(s) => Err(StatedMotionError::NoSuchSet {
                set: s,
                sets: vec![1],
            }),
        }
    }

    /// A deck to a deck: its text as it was, every keyword kept, its `*INCLUDE`s
    /// read into it (so that the output stands alone).
    fn rewrite(
        &self,
        out: &mut dyn std::io::Write,
        options: &WriteOptions,
    ) -> Option<Result<(), FormatError>> {
        Some((|| {
            options.check_known(&INFO)?;
            let io = |e| FormatError::Io {
                path: None,
                source: e,
            };
            write_inlined(&self.deck, 0, out).map_err(io)
        })())
    }
}

/// File `f` of the deck with its `*INCLUDE` lines replaced by the files they read.
fn write_inlined(deck: &Deck, f: usize, out: &mut dyn std::io::Write) -> std::io::Result<()> {
    let text = &deck.files[f].text;
    let mut at = 0;
    let mut includes: Vec<(usize, usize, usize)> = deck
        .files
        .iter()
        .enumerate()
        .filter_map(|(g, file)| {
            let k = &deck.keywords[file.included_by?];
            (k.at.file == f && k.name == "INCLUDE").then_some((k.at.start, k.at.end, g))
        })
        .collect();
    includes.sort_unstable();
    for (start, end, g) in includes {
        out.write_all(&text.as_bytes()[at..start])?;
        writeln!(out, "** {} (included)", text[start..end].trim())?;
        write_inlined(deck, g, out)?;
        at = end;
    }
    out.write_all(&text.as_bytes()[at..])
}

/// The registry entry for Abaqus decks.
pub struct AbaqusFormat;

static INFO: FormatInfo = FormatInfo {
    name: "abaqus",
    description: "Abaqus input deck (parts, instances, sets, includes)",
    extensions: &["inp"],
    can_read: true,
    can_write: true,
    write_options: &[],
    read_options: &[],
    surface_only: false,
};

impl MeshFormat for AbaqusFormat {
    fn info(&self) -> &FormatInfo {
        &INFO
    }

    /// A deck opens with a `*HEADING`, `*NODE` or `*PART` keyword line (after
    /// `**` comments).
    fn score(&self, head: &[u8]) -> u8 {
        let first = head
            .split(|&b| b == b'\n')
            .map(|l| l.trim_ascii())
            .find(|l| !l.is_empty() && !l.starts_with(b"**"));
        match first {
            Some(l) if l.starts_with(b"*") => {
                let name: Vec<u8> = l[1..]
                    .iter()
                    .take_while(|b| b.is_ascii_alphabetic() || **b == b' ')
                    .filter(|b| **b != b' ')
                    .map(u8::to_ascii_uppercase)
                    .collect();
                match name.as_slice() {
                    b"HEADING" | b"NODE" | b"PART" | b"INCLUDE" | b"PREPRINT" => 80,
                    _ => 20,
                }
            }
            _ => 0,
        }
    }

    fn read(&self, input: Input<'_>) -> Result<Mesh, FormatError> {
        match input.path {
            Some(path) => Ok(read_deck(Some(path), input.data.to_vec())?.2),
            None => read_mesh(input.data),
        }
    }

    fn read_path(&self, path: &Path) -> Result<Mesh, FormatError> {
        Ok(read_mesh_file(path)?.0)
    }

    fn read_path_noted(
        &self,
        path: &Path,
        options: &ReadOptions,
    ) -> Result<(Mesh, ReadNotes), FormatError> {
        options.check_known_read(&INFO)?;
        read_mesh_file(path)
    }

    fn open_source(
        &self,
        path: &Path,
        options: &ReadOptions,
    ) -> Option<Result<(Mesh, ReadNotes, Box<dyn Source>), FormatError>> {
        Some((|| {
            options.check_known_read(&INFO)?;
            let data = meshmorph_core::files::read_format_input(path)?;
            let (deck, model, mesh, origins, notes) = read_deck(Some(path), data)?;
            let source: Box<dyn Source> = Box::new(DeckSource {
                deck,
                model,
                origins,
            });
            Ok((mesh, notes, source))
        })())
    }

    fn write_noted(
        &self,
        mesh: &Mesh,
        out: &mut dyn std::io::Write,
        options: &WriteOptions,
    ) -> Result<Vec<String>, FormatError> {
        options.check_known(&INFO)?;
        write_deck(mesh, out)
    }

    fn write(
        &self,
        mesh: &Mesh,
        out: &mut dyn std::io::Write,
        options: &WriteOptions,
    ) -> Result<(), FormatError> {
        self.write_noted(mesh, out, options).map(|_| ())
    }
}
