//! The native bulk data model: the cards meshmorph understands, typed, and every
//! other card kept verbatim.

use crate::value::OwnedValue;

/// Where a card came from. Not part of the model's value: two models that differ
/// only in where their cards were read compare equal.
#[derive(Debug, Clone, Copy, Default)]
pub struct Origin {
    /// Index into [`BulkData::files`].
    pub file: u32,
    /// 1-based line of the card's first line.
    pub line: u64,
}

impl PartialEq for Origin {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// `GRID ID CP X1 X2 X3 CD PS SEID`.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    pub id: u64,
    /// Coordinate system the position is given in (0 = basic).
    pub cp: u64,
    pub position: [f64; 3],
    /// Coordinate system of the displacements (0 = basic).
    pub cd: u64,
    pub ps: Option<i64>,
    pub seid: Option<i64>,
    pub origin: Origin,
}

/// The kind of a coordinate system: rectangular, cylindrical or spherical.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CoordKind {
    Rectangular,
    Cylindrical,
    Spherical,
}

impl CoordKind {
    pub fn letter(self) -> char {
        match self {
            CoordKind::Rectangular => 'R',
            CoordKind::Cylindrical => 'C',
            CoordKind::Spherical => 'S',
        }
    }
}

/// How a coordinate system is defined.
#[derive(Debug, Clone, PartialEq)]
pub enum CoordDefinition {
    /// CORD2x: origin A, a point B on the z axis and C in the xz plane, all in
    /// system `rid`.
    Points {
        rid: u64,
        a: [f64; 3],
        b: [f64; 3],
        c: [f64; 3],
    },
    /// CORD1x: the same three points as GRIDs.
    Grids { g1: u64, g2: u64, g3: u64 },
}

/// One coordinate system (a CORD1x card defines one or two of these).
#[derive(Debug, Clone, PartialEq)]
pub struct Coord {
    pub id: u64,
    pub kind: CoordKind,
    pub definition: CoordDefinition,
    pub origin: Origin,
}

/// Element cards, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ElementKind {
    Ctria3,
    Ctria6,
    Ctriar,
    Cquad4,
    Cquad8,
    Cquadr,
    Cshear,
    Ctetra,
    Cpyram,
    Cpenta,
    Chexa,
    Cbar,
    Cbeam,
    Crod,
    Ctube,
    Cvisc,
    Conrod,
    Conm2,
}

impl ElementKind {
    pub const ALL: [ElementKind; 18] = [
        ElementKind::Ctria3,
        ElementKind::Ctria6,
        ElementKind::Ctriar,
        ElementKind::Cquad4,
        ElementKind::Cquad8,
        ElementKind::Cquadr,
        ElementKind::Cshear,
        ElementKind::Ctetra,
        ElementKind::Cpyram,
        ElementKind::Cpenta,
        ElementKind::Chexa,
        ElementKind::Cbar,
        ElementKind::Cbeam,
        ElementKind::Crod,
        ElementKind::Ctube,
        ElementKind::Cvisc,
        ElementKind::Conrod,
        ElementKind::Conm2,
    ];

    pub fn name(self) -> &'static str {
        use ElementKind::*;
        match self {
            Ctria3 => "CTRIA3",
            Ctria6 => "CTRIA6",
            Ctriar => "CTRIAR",
            Cquad4 => "CQUAD4",
            Cquad8 => "CQUAD8",
            Cquadr => "CQUADR",
            Cshear => "CSHEAR",
            Ctetra => "CTETRA",
            Cpyram => "CPYRAM",
            Cpenta => "CPENTA",
            Chexa => "CHEXA",
            Cbar => "CBAR",
            Cbeam => "CBEAM",
            Crod => "CROD",
            Ctube => "CTUBE",
            Cvisc => "CVISC",
            Conrod => "CONROD",
            Conm2 => "CONM2",
        }
    }

    pub fn from_name(name: &str) -> Option<ElementKind> {
        use ElementKind::*;
        // A match, not a search over ALL: this runs once per card of a deck.
        Some(match name {
            "CTRIA3" => Ctria3,
            "CTRIA6" => Ctria6,
            "CTRIAR" => Ctriar,
            "CQUAD4" => Cquad4,
            "CQUAD8" => Cquad8,
            "CQUADR" => Cquadr,
            "CSHEAR" => Cshear,
            "CTETRA" => Ctetra,
            "CPYRAM" => Cpyram,
            "CPENTA" => Cpenta,
            "CHEXA" => Chexa,
            "CBAR" => Cbar,
            "CBEAM" => Cbeam,
            "CROD" => Crod,
            "CTUBE" => Ctube,
            "CVISC" => Cvisc,
            "CONROD" => Conrod,
            "CONM2" => Conm2,
            _ => return None,
        })
    }

    /// Whether a card may hold a second element in fields 6-9 (`CROD 60 5 1 11 61
    /// 6 2 12` is CRODs 60 and 61), as COSMIC NASTRAN defined these cards.
    pub fn two_per_card(self) -> bool {
        matches!(
            self,
            ElementKind::Crod | ElementKind::Ctube | ElementKind::Cvisc
        )
    }

    /// Whether the card's id is in the mass elements' id space rather than the
    /// elements': a CONM2 may share its id with an element, as in Nastran and
    /// pyNastran.
    pub fn is_mass(self) -> bool {
        matches!(self, ElementKind::Conm2)
    }

    /// Whether field 2 is a property id (CONROD has G1 there, CONM2 G).
    pub fn has_pid(self) -> bool {
        !matches!(self, ElementKind::Conrod | ElementKind::Conm2)
    }

    /// The most node fields the card has, starting after EID (and PID).
    pub fn max_nodes(self) -> usize {
        use ElementKind::*;
        match self {
            Ctria3 | Ctriar => 3,
            Ctria6 => 6,
            Cquad4 | Cquadr | Cshear => 4,
            Cquad8 => 8,
            Ctetra => 10,
            Cpyram => 13,
            Cpenta => 15,
            Chexa => 20,
            Cbar | Cbeam | Crod | Ctube | Cvisc | Conrod => 2,
            Conm2 => 1,
        }
    }

    /// Node counts the card may have: the corner count and the full count, for cards
    /// whose midside nodes are optional.
    pub fn allowed_nodes(self) -> &'static [usize] {
        use ElementKind::*;
        match self {
            Ctria6 => &[3, 6],
            Cquad8 => &[4, 8],
            Ctetra => &[4, 10],
            Cpyram => &[5, 13],
            Cpenta => &[6, 15],
            Chexa => &[8, 20],
            Ctria3 | Ctriar => &[3],
            Cquad4 | Cquadr | Cshear => &[4],
            Cbar | Cbeam | Crod | Ctube | Cvisc | Conrod => &[2],
            Conm2 => &[1],
        }
    }
}

/// An element. `nodes` are the card's node fields in Nastran order, 0 where a
/// midside field is blank; `extra` are the fields after the nodes, kept as read so
/// that the card round-trips (orientation vectors, THETA, ZOFFS, masses, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct Element {
    pub kind: ElementKind,
    pub id: u64,
    /// Property id, `None` for CONROD and CONM2.
    pub pid: Option<u64>,
    pub nodes: Vec<u64>,
    pub extra: Vec<OwnedValue>,
    pub origin: Origin,
}

impl Element {
    /// The nodes the mesh uses: all of them when every midside node is given, else
    /// the corners only (VTK has no partly quadratic cells; the card keeps them all).
    pub fn mesh_nodes(&self) -> &[u64] {
        let corners = self.kind.allowed_nodes()[0];
        if self.nodes.iter().all(|&n| n != 0) {
            &self.nodes
        } else {
            &self.nodes[..corners]
        }
    }
}

/// `PSHELL PID MID1 T MID2 12I/T**3 MID3 TS/T NSM Z1 Z2 MID4`.
#[derive(Debug, Clone, PartialEq)]
pub struct Pshell {
    pub pid: u64,
    pub mid1: Option<u64>,
    pub thickness: Option<f64>,
    /// Fields from MID2 on, as read.
    pub extra: Vec<OwnedValue>,
    pub origin: Origin,
}

/// `PSOLID PID MID CORDM IN STRESS ISOP FCTN`.
#[derive(Debug, Clone, PartialEq)]
pub struct Psolid {
    pub pid: u64,
    pub mid: u64,
    /// Fields from CORDM on, as read.
    pub extra: Vec<OwnedValue>,
    pub origin: Origin,
}

/// `MAT1 MID E G NU RHO A TREF GE ST SC SS MCSID`.
#[derive(Debug, Clone, PartialEq)]
pub struct Mat1 {
    pub mid: u64,
    pub e: Option<f64>,
    pub g: Option<f64>,
    pub nu: Option<f64>,
    /// Fields from RHO on, as read.
    pub extra: Vec<OwnedValue>,
    pub origin: Origin,
}

/// One constrained grid of an SPC or SPCD card: components (e.g. `123`) and the
/// enforced value.
#[derive(Debug, Clone, PartialEq)]
pub struct Constraint {
    pub grid: u64,
    pub components: i64,
    pub value: f64,
}

/// `SPC SID G1 C1 D1 G2 C2 D2`.
#[derive(Debug, Clone, PartialEq)]
pub struct Spc {
    pub sid: u64,
    pub constraints: Vec<Constraint>,
    pub origin: Origin,
}

/// `SPC1 SID C G1 G2 ...` (with `THRU` ranges expanded).
#[derive(Debug, Clone, PartialEq)]
pub struct Spc1 {
    pub sid: u64,
    pub components: i64,
    pub grids: Vec<u64>,
    pub origin: Origin,
}

/// `SPCD SID G1 C1 D1 G2 C2 D2`: enforced displacements.
#[derive(Debug, Clone, PartialEq)]
pub struct Spcd {
    pub sid: u64,
    pub constraints: Vec<Constraint>,
    pub origin: Origin,
}

/// A card meshmorph does not model, kept as the text it was read from.
#[derive(Debug, Clone, PartialEq)]
pub struct RawCard {
    pub name: String,
    /// The card's lines, verbatim (comment lines between them included).
    pub text: String,
    pub origin: Origin,
}

/// A whole deck: the text before `BEGIN BULK` and the bulk data cards.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct BulkData {
    /// Executive and case control, verbatim, up to (not including) `BEGIN BULK`.
    pub header: Vec<String>,
    /// Whether the deck had a `BEGIN BULK` line.
    pub begin_bulk: bool,
    pub grids: Vec<Grid>,
    pub coords: Vec<Coord>,
    pub elements: Vec<Element>,
    pub pshells: Vec<Pshell>,
    pub psolids: Vec<Psolid>,
    pub mat1s: Vec<Mat1>,
    pub spcs: Vec<Spc>,
    pub spc1s: Vec<Spc1>,
    pub spcds: Vec<Spcd>,
    pub unsupported: Vec<RawCard>,
    /// The cards in the order the deck gave them (INCLUDEs in place), as indices
    /// into the lists above; empty for a model not read from a deck, which is
    /// written list by list. Not part of the model's value.
    pub order: CardOrder,
    /// The files the deck was read from: the main file first, then INCLUDEs in the
    /// order met. Not part of the model's value.
    pub files: SourceFiles,
    /// What the reader let pass but a user should hear of (a deck without
    /// ENDDATA). Not part of the model's value.
    pub warnings: Warnings,
}

/// Which list of [`BulkData`] a card is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CardList {
    Grid,
    Coord,
    Element,
    Pshell,
    Psolid,
    Mat1,
    Spc,
    Spcd,
    Spc1,
    Unsupported,
}

/// The order of a deck's cards: (list, index in it) per card. Compares equal to
/// any other.
#[derive(Debug, Clone, Default)]
pub struct CardOrder(pub Vec<(CardList, u32)>);

impl PartialEq for CardOrder {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// A reader's warnings; compares equal to any other.
#[derive(Debug, Clone, Default)]
pub struct Warnings(pub Vec<String>);

impl PartialEq for Warnings {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

/// Paths of the files a deck was read from; compares equal to any other.
#[derive(Debug, Clone, Default)]
pub struct SourceFiles(pub Vec<std::path::PathBuf>);

impl PartialEq for SourceFiles {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl BulkData {
    /// How many cards the lists hold (a CORD1 card of two systems counts twice,
    /// as in [`BulkData::order`]).
    pub fn card_count(&self) -> usize {
        self.grids.len()
            + self.coords.len()
            + self.elements.len()
            + self.pshells.len()
            + self.psolids.len()
            + self.mat1s.len()
            + self.spcs.len()
            + self.spcds.len()
            + self.spc1s.len()
            + self.unsupported.len()
    }

    /// Counts of unmodelled cards by name, sorted by name.
    pub fn unsupported_counts(&self) -> std::collections::BTreeMap<String, usize> {
        let mut counts = std::collections::BTreeMap::new();
        for c in &self.unsupported {
            *counts.entry(c.name.clone()).or_insert(0) += 1;
        }
        counts
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn names_round_trip() {
        for k in super::ElementKind::ALL {
            assert_eq!(super::ElementKind::from_name(k.name()), Some(k));
        }
        assert_eq!(super::ElementKind::from_name("CELAS1"), None);
    }
}
