//! What a file states besides its mesh that a morph can use, in the file's own
//! terms but no format's types: which nodes its constraints hold and how far they
//! move them (a Nastran deck's SPC, SPC1 and SPCD cards; an Abaqus deck's
//! `*BOUNDARY`), and the linear-elastic material of each cell (a deck's MAT1
//! through the cell's property). A format states them through its
//! [`Source`](crate::Source); the morph crate turns them into boundary motion and
//! element stiffness without knowing which file they came from.

/// One constraint set's nodes by id, each with its prescribed translation or
/// `None` (held fixed).
#[derive(Debug, Clone, PartialEq)]
pub struct StatedMotion {
    /// The set's id (a deck's SPC SID).
    pub set: u64,
    pub nodes: Vec<(u64, Option<[f64; 3]>)>,
}

/// Why a file states no motion to use.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StatedMotionError {
    /// The file has no constraint at all; `records` names what would have held one
    /// ("SPC or SPC1 cards").
    #[error("no {records} to drive the morph")]
    NoConstraints { records: &'static str },
    #[error("no constraint set {set} (the file has {sets:?})")]
    NoSuchSet { set: u64, sets: Vec<u64> },
    #[error("the file has constraint sets {sets:?}: pick one")]
    SeveralSets { sets: Vec<u64> },
}

/// Young's modulus, Poisson's ratio and (shells) thickness of one cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellMaterial {
    pub youngs_modulus: f64,
    pub poisson: f64,
    /// A shell's thickness; `None` for solids.
    pub thickness: Option<f64>,
}
