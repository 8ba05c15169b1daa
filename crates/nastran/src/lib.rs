//! # meshmorph-nastran
//!
//! Nastran bulk data, read into a native card model ([`BulkData`]) that round-trips,
//! and converted to and from `core::Mesh`.
//!
//! - Fields: small (8 columns), large (16 columns, `GRID*` and `*` continuations)
//!   and free (commas), tabs, explicit (`+`, `*`) and implicit (blank first field)
//!   continuations; columns past 72 ignored; `$` comments; `BEGIN BULK` optional
//!   (the text before it is kept verbatim as the header); `ENDDATA`; `INCLUDE`
//!   relative to the including file, quoted, split over lines.
//! - Cards modelled: GRID, CORD1R/C/S, CORD2R/C/S, CBAR, CBEAM, CROD, CTUBE, CVISC,
//!   CONROD, CTRIA3, CTRIA6, CTRIAR, CQUAD4, CQUAD8, CQUADR, CSHEAR, CTETRA, CPYRAM,
//!   CPENTA, CHEXA, CONM2, PSHELL, PSOLID, MAT1, SPC, SPC1, SPCD. Every other card
//!   (scalar elements CELAS/CDAMP/CMASS among them) is kept verbatim in
//!   [`BulkData::unsupported`] and written back as it was, in the deck's order
//!   ([`BulkData::order`]); a conversion to a mesh format names what it leaves out.
//! - CROD, CTUBE and CVISC may hold a second element in fields 6-9 (COSMIC
//!   NASTRAN's format); CONM2 ids are apart from element ids, as in Nastran.
//! - Reading gives located errors (`deck.bdf:812: CHEXA 1034: field 5: expected an
//!   integer, found "1.5"`), never a panic.
//! - The f06 displacement table writer is in [`f06`].
//!
//! # References
//! MSC Nastran Quick Reference Guide (bulk data entry formats and the cards above).

pub mod cards;
pub mod convert;
pub mod coord;
pub mod error;
pub mod f06;
pub mod materials;
pub mod mesh_reader;
pub mod model;
pub mod patch;
pub mod properties;
pub mod reader;
pub mod spc;
pub mod value;
pub mod writer;

use std::io::Write;
use std::path::Path;

use meshmorph_core::{
    FormatError, FormatInfo, Input, Mesh, MeshFormat, ReadNotes, ReadOptions, Rewritten,
    RewrittenFile, Source, WriteOptions,
};

pub use convert::{bulk_data_to_mesh, mesh_to_bulk_data, mesh_to_deck, set_basic_positions};
pub use error::{ErrorKind, NastranError};
pub use mesh_reader::{read_mesh, read_mesh_file, MeshRead};
pub use model::BulkData;
pub use patch::{patch_grid_positions, DeckPatch};
pub use properties::DeckOptions;
pub use reader::{read_bulk_data, read_bulk_data_file};
pub use writer::{write_bulk_data, FieldFormat};

/// A deck without a single GRID or element is not a mesh (and is most likely not a
/// deck at all).
fn mesh_of(read: MeshRead, path: Option<&Path>) -> Result<Mesh, FormatError> {
    if read.mesh.points().is_empty() && read.mesh.cells().is_empty() {
        return Err(NastranError {
            file: path.map(Into::into),
            line: 1,
            card: None,
            field: None,
            kind: ErrorKind::NoMesh,
        }
        .into());
    }
    Ok(read.mesh)
}

fn field_format(options: &WriteOptions) -> Result<FieldFormat, FormatError> {
    Ok(
        match options.choice("field", &["small", "large", "free"], "small")? {
            "large" => FieldFormat::Large,
            "free" => FieldFormat::Free,
            _ => FieldFormat::Small,
        },
    )
}

/// What a deck read learnt besides the mesh: what it holds that the mesh does not,
/// the INCLUDEd files, its warnings and the cards kept but not modelled.
fn notes_of(read: &mut MeshRead) -> ReadNotes {
    ReadNotes {
        left_out: read.left_out(),
        files: std::mem::take(&mut read.files)
            .into_iter()
            .skip(1)
            .collect(),
        warnings: std::mem::take(&mut read.warnings),
        notes: Vec::new(),
        kept: std::mem::take(&mut read.unsupported),
    }
}

/// A deck read into its card model once, for an in-place morph: the mesh comes
/// from the model, the morphed deck is the deck's own text with only the moved
/// GRIDs' coordinate fields changed, and the SPC sets and materials are the
/// model's.
pub struct DeckSource {
    pub deck: BulkData,
}

impl Source for DeckSource {
    /// Each moved GRID in its own field format and CP system; included files that
    /// hold moved GRIDs copied beside the output. With a `field` option the deck is
    /// written anew in that field format instead, every card kept, INCLUDEs
    /// inlined.
    fn rewrite_points(
        &self,
        mesh: &Mesh,
        output: &Path,
        options: &WriteOptions,
        is_free: &dyn Fn(&Path) -> bool,
    ) -> Result<Rewritten, FormatError> {
        options.check_known(&INFO)?;
        let ids = mesh
            .point_ids()
            .ok_or_else(|| FormatError::Unsupported("the morphed deck lost its GRID ids".into()))?;
        let position: std::collections::HashMap<u64, [f64; 3]> = ids
            .iter()
            .copied()
            .zip(mesh.points().iter().copied())
            .collect();
        let source = self.deck.files.0.first().cloned().unwrap_or_default();
        if options.get("field").is_some() {
            let mut deck = self.deck.clone();
            set_basic_positions(&mut deck, |id| position.get(&id).copied())?;
            let mut bytes = Vec::new();
            write_bulk_data(&deck, &mut bytes, field_format(options)?)?;
            return Ok(Rewritten {
                files: vec![RewrittenFile {
                    source,
                    output: output.to_path_buf(),
                    bytes,
                }],
                notes: Vec::new(),
            });
        }
        let patch =
            patch_grid_positions(&self.deck, output, |id| position.get(&id).copied(), is_free)?;
        let mut notes = Vec::new();
        if !patch.widened.is_empty() {
            let list: Vec<String> = patch.widened.iter().take(20).map(u64::to_string).collect();
            notes.push(format!(
                "{} GRIDs widened to large field to hold their new position: {}{}",
                patch.widened.len(),
                list.join(", "),
                if patch.widened.len() > 20 {
                    ", ..."
                } else {
                    ""
                }
            ));
        }
        Ok(Rewritten {
            files: patch
                .files
                .into_iter()
                .map(|f| RewrittenFile {
                    source: f.source,
                    output: f.output,
                    bytes: f.text,
                })
                .collect(),
            notes,
        })
    }

    /// Deck to deck: every card in the deck's order, INCLUDEs inlined; modelled
    /// cards in the asked field format, the others as they were written.
    fn rewrite(
        &self,
        out: &mut dyn Write,
        options: &WriteOptions,
    ) -> Option<Result<(), FormatError>> {
        Some((|| {
            options.check_known(&INFO)?;
            let format = field_format(options)?;
            let mut model = self.deck.clone();
            if options.choice("deck", &["full", "bulk"], "full")? == "full" {
                if model.header.is_empty() {
                    model.header = vec!["CEND".to_string()];
                }
                model.begin_bulk = true;
            } else {
                model.header.clear();
                model.begin_bulk = false;
            }
            write_bulk_data(&model, out, format)?;
            Ok(())
        })())
    }

    fn stated_motion(
        &self,
        set: Option<u64>,
    ) -> Result<meshmorph_core::stated::StatedMotion, meshmorph_core::stated::StatedMotionError>
    {
        spc::spc_motion(&self.deck, set)
    }

    fn cell_materials(&self, mesh: &Mesh) -> Vec<Option<meshmorph_core::stated::CellMaterial>> {
        materials::cell_materials(&self.deck, mesh)
    }
}

/// The registry entry for Nastran bulk data.
pub struct NastranFormat;

static INFO: FormatInfo = FormatInfo {
    name: "nastran",
    description: "Nastran bulk data (small, large and free field)",
    extensions: &["bdf", "nas", "dat", "blk", "bulk", "inc", "pch"],
    can_read: true,
    can_write: true,
    write_options: &[
        ("field", "small (default), large or free"),
        (
            "deck",
            "full (default: CEND, BEGIN BULK, and a property card and MAT1 per PID) or bulk \
             (the mesh's cards only, to INCLUDE)",
        ),
        (
            "material",
            "E,NU,RHO of every MAT1 written (default: placeholders 1,0.3,1, said)",
        ),
        (
            "thickness",
            "every PSHELL's thickness (default: placeholder 1, said)",
        ),
        ("area", "every PROD's area (default: placeholder 1, said)"),
        (
            "vertices",
            "conm2 (default: vertex cells as massless CONM2) or skip",
        ),
        ("lines", "keep (default: line cells as CROD) or skip"),
    ],
    read_options: &[],
    surface_only: false,
};

impl MeshFormat for NastranFormat {
    fn info(&self) -> &FormatInfo {
        &INFO
    }

    fn score(&self, head: &[u8]) -> u8 {
        let text = String::from_utf8_lossy(head).to_ascii_uppercase();
        if text.contains("BEGIN BULK") {
            return 90;
        }
        let cards = text
            .lines()
            .filter(|l| {
                [
                    "GRID", "CQUAD", "CTRIA", "CHEXA", "CTETRA", "CPENTA", "CBAR", "CORD2",
                    "PSHELL", "SOL ",
                ]
                .iter()
                .any(|c| l.starts_with(c))
            })
            .count();
        if cards > 0 {
            60
        } else {
            0
        }
    }

    fn read(&self, input: Input<'_>) -> Result<Mesh, FormatError> {
        mesh_of(read_mesh(input.data, input.path)?, input.path)
    }

    fn read_path(&self, path: &Path) -> Result<Mesh, FormatError> {
        mesh_of(read_mesh_file(path)?, Some(path))
    }

    fn read_path_noted(
        &self,
        path: &Path,
        options: &meshmorph_core::ReadOptions,
    ) -> Result<(Mesh, meshmorph_core::ReadNotes), FormatError> {
        options.check_known_read(&INFO)?;
        let mut read = read_mesh_file(path)?;
        let notes = notes_of(&mut read);
        Ok((mesh_of(read, Some(path))?, notes))
    }

    /// The deck's card model, read once; its mesh and notes as
    /// [`MeshFormat::read_path_noted`] gives them.
    fn open_source(
        &self,
        path: &Path,
        options: &ReadOptions,
    ) -> Option<Result<(Mesh, ReadNotes, Box<dyn Source>), FormatError>> {
        Some((|| {
            options.check_known_read(&INFO)?;
            let deck = read_bulk_data_file(path)?;
            let mut read = MeshRead::of_model_ref(&deck)?;
            let notes = notes_of(&mut read);
            let source: Box<dyn Source> = Box::new(DeckSource { deck });
            Ok((mesh_of(read, Some(path))?, notes, source))
        })())
    }

    fn write(
        &self,
        mesh: &Mesh,
        out: &mut dyn Write,
        options: &WriteOptions,
    ) -> Result<(), FormatError> {
        self.write_noted(mesh, out, options).map(|_| ())
    }

    /// A full deck (the default) has a property card and a MAT1 per PID, so that
    /// Nastran and pyNastran take it as it is; bulk data (`deck=bulk`) has the
    /// mesh's cards only, to INCLUDE from a deck that defines them.
    fn write_noted(
        &self,
        mesh: &Mesh,
        out: &mut dyn Write,
        options: &WriteOptions,
    ) -> Result<Vec<String>, FormatError> {
        options.check_known(&INFO)?;
        let format = field_format(options)?;
        let full = options.choice("deck", &["full", "bulk"], "full")? == "full";
        let positive = |key: &str| -> Result<Option<f64>, FormatError> {
            options
                .get(key)
                .map(|_| options.non_negative(key, 0.0))
                .transpose()
        };
        let material = match options.get("material") {
            None => None,
            Some(v) => {
                let parts: Vec<f64> = v
                    .split(',')
                    .map(|x| x.trim().parse::<f64>().ok().filter(|x| x.is_finite()))
                    .collect::<Option<_>>()
                    .filter(|p: &Vec<f64>| p.len() == 3)
                    .ok_or_else(|| {
                        FormatError::Unsupported(format!(
                            "option material={v}: expected E,NU,RHO (three numbers)"
                        ))
                    })?;
                Some([parts[0], parts[1], parts[2]])
            }
        };
        let deck_options = DeckOptions {
            properties: full,
            material,
            thickness: positive("thickness")?,
            area: positive("area")?,
            vertices: options.choice("vertices", &["conm2", "skip"], "conm2")? == "conm2",
            lines: options.choice("lines", &["keep", "skip"], "keep")? == "keep",
        };
        let (mut model, notes) = mesh_to_deck(mesh, &deck_options)
            .map_err(|e| FormatError::Unsupported(e.to_string()))?;
        if full {
            // The smallest deck that Nastran's readers accept as one: an empty
            // executive and case control.
            model.header = vec!["CEND".to_string()];
            model.begin_bulk = true;
        }
        write_bulk_data(&model, out, format)?;
        Ok(notes)
    }
}
