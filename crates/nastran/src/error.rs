//! The reader's typed error, located by file, line, card and field.

use std::fmt;
use std::path::PathBuf;

use meshmorph_core::{FormatError, Location};

/// What went wrong on a card.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ErrorKind {
    #[error("expected an integer, found {0:?}")]
    ExpectedInteger(String),
    #[error("expected a positive id, found {0:?}")]
    ExpectedId(String),
    #[error("expected a real, found {0:?}")]
    ExpectedReal(String),
    #[error("a value is required here")]
    Missing,
    #[error("the real {0} is not finite")]
    NonFinite(String),
    #[error("GRID {id} is defined twice (first on line {first_line})")]
    DuplicateGrid { id: u64, first_line: u64 },
    #[error("element {id} is defined twice (first on line {first_line})")]
    DuplicateElement { id: u64, first_line: u64 },
    #[error("refers to GRID {0}, which the deck does not define")]
    MissingGrid(u64),
    #[error("refers to coordinate system {0}, which the deck does not define")]
    MissingCoord(u64),
    #[error("coordinate systems {0} refer to each other in a cycle")]
    CoordCycle(String),
    #[error("the points defining the coordinate system are collinear or coincident")]
    DegenerateCoord,
    #[error("{given} corner nodes given; {kind} needs {allowed}")]
    NodeCount {
        kind: &'static str,
        given: usize,
        allowed: &'static str,
    },
    #[error("the line ends with the continuation marker {0:?}, but no continuation line follows")]
    UnterminatedContinuation(String),
    #[error("a NUL byte at byte {0}: this is a binary file, not a Nastran deck")]
    Binary(u64),
    #[error("no GRID or element cards: is this a Nastran deck?")]
    NoMesh,
    #[error("the deck has BEGIN BULK and ends in the middle of a line, without ENDDATA: it was cut short")]
    NoEnddata,
    #[error("the continuation has no card to continue")]
    OrphanContinuation,
    #[error("the quoted path is never closed")]
    UnterminatedInclude,
    #[error("cannot read {path:?}: {message}")]
    Include { path: String, message: String },
    #[error("INCLUDE files nest more than {0} deep")]
    IncludeDepth(usize),
    #[error("INCLUDE cycle: {0}")]
    IncludeCycle(String),
    #[error("{0} is included twice: its cards would be defined twice")]
    IncludedTwice(String),
    #[error("a free-field line has {fields} fields; at most {most} fit on one line{}",
        if *most == 6 { " of a large-field card (name*)" } else { "" })]
    FreeFieldTooLong { fields: usize, most: usize },
    #[error("THRU range {0} to {1} is empty or too long")]
    BadThru(i64, i64),
    #[error("the deck does not make a valid mesh: {0}")]
    InvalidMesh(String),
}

/// A located reader error: `plate.bdf:812: CHEXA 1034: field 5: expected an integer`.
#[derive(Debug, Clone, PartialEq)]
pub struct NastranError {
    pub file: Option<PathBuf>,
    pub line: u64,
    /// Card name and, when known, its id (`CHEXA 1034`).
    pub card: Option<String>,
    /// Field index on the card, continuous over continuations, the name being 0
    /// (pyNastran's numbering).
    pub field: Option<usize>,
    pub kind: ErrorKind,
}

impl fmt::Display for NastranError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(file) = &self.file {
            write!(f, "{}:", file.display())?;
        } else {
            write!(f, "line ")?;
        }
        write!(f, "{}: ", self.line)?;
        if let Some(card) = &self.card {
            write!(f, "{card}: ")?;
        }
        if let Some(field) = self.field {
            write!(f, "field {field}: ")?;
        }
        write!(f, "{}", self.kind)
    }
}

impl std::error::Error for NastranError {}

impl From<NastranError> for FormatError {
    fn from(e: NastranError) -> Self {
        let context = match (&e.card, e.field) {
            (Some(c), Some(f)) => Some(format!("{c}: field {f}")),
            (Some(c), None) => Some(c.clone()),
            (None, Some(f)) => Some(format!("field {f}")),
            (None, None) => None,
        };
        FormatError::Parse {
            location: Location {
                file: e.file,
                line: Some(e.line),
                byte_offset: None,
                context,
            },
            message: e.kind.to_string(),
        }
    }
}
