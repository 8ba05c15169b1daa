//! What a mesh cell cannot say of its element card, kept as cell arrays so that a
//! deck converted to VTU and back keeps its cards:
//!
//! - `nastran:card`: the card, as its 1-based position in [`ElementKind::ALL`]
//!   (`CTRIA3` 1 ... `CONM2` 18); present only when some element is not the card a
//!   writer would choose for its cell (a CBAR or CQUADR, a CTRIA6 without its
//!   midside nodes).
//! - `nastran:orientation`: a CBAR's or CBEAM's orientation vector X1 X2 X3 (0 0 0,
//!   no vector, where the card gives none or gives a grid);
//! - `nastran:g0`: the orientation grid G0 instead (0 where none);
//! - `nastran:offsets`: the end offsets W1A W2A W3A W1B W2B W3B (0 where blank).
//!
//! Readers collect the exceptions only (most elements are the default card and
//! have no orientation), so a deck of CQUAD4 and CHEXA reads with no extra array.

use meshmorph_core::{CellType, Field};

use crate::convert::element_kind_for;
use crate::model::ElementKind;
use crate::value::{OwnedValue, Value};

pub const CARD: &str = "nastran:card";
pub const ORIENTATION: &str = "nastran:orientation";
pub const G0: &str = "nastran:g0";
pub const OFFSETS: &str = "nastran:offsets";

/// The card of a `nastran:card` code (`None` for a code out of the table).
pub fn kind_of_code(code: i64) -> Option<ElementKind> {
    usize::try_from(code - 1)
        .ok()
        .and_then(|i| ElementKind::ALL.get(i).copied())
}

fn code_of(kind: ElementKind) -> i64 {
    ElementKind::ALL
        .iter()
        .position(|&k| k == kind)
        .map_or(0, |i| i as i64 + 1)
}

/// The exceptions met while reading, by cell index.
#[derive(Debug, Default)]
pub(crate) struct CardArrays {
    cards: Vec<(usize, i64)>,
    orientation: Vec<(usize, [f64; 3])>,
    g0: Vec<(usize, i64)>,
    offsets: Vec<(usize, [f64; 6])>,
}

fn real(v: Value) -> f64 {
    match v {
        Value::Real(r) => r,
        Value::Int(i) => i as f64,
        _ => 0.0,
    }
}

/// A field of the card model's `extra` list, as a parsed value.
pub(crate) fn extra_value(extra: &[OwnedValue], k: usize) -> Value<'_> {
    match extra.get(k) {
        Some(OwnedValue::Int(i)) => Value::Int(*i),
        Some(OwnedValue::Real(r)) => Value::Real(*r),
        Some(OwnedValue::Text(t)) => Value::Text(t),
        _ => Value::Blank,
    }
}

impl CardArrays {
    /// Note element `cell`, of `kind`, read as `cell_type`; `after(k)` is the k-th
    /// field after its nodes.
    pub(crate) fn push<'a>(
        &mut self,
        cell: usize,
        kind: ElementKind,
        cell_type: CellType,
        after: impl Fn(usize) -> Value<'a>,
    ) {
        if element_kind_for(cell_type) != Some(kind) {
            self.cards.push((cell, code_of(kind)));
        }
        if matches!(kind, ElementKind::Cbar | ElementKind::Cbeam) {
            match after(0) {
                Value::Int(g) => self.g0.push((cell, g)),
                Value::Real(x) => self
                    .orientation
                    .push((cell, [x, real(after(1)), real(after(2))])),
                _ => {}
            }
            let w: [f64; 6] = std::array::from_fn(|k| real(after(6 + k)));
            if w.iter().any(|&x| x != 0.0) {
                self.offsets.push((cell, w));
            }
        }
    }

    /// Join the next piece of a deck, whose cells start at `shift`.
    pub(crate) fn append(&mut self, other: CardArrays, shift: usize) {
        let moved = |v: Vec<(usize, i64)>| v.into_iter().map(move |(c, x)| (c + shift, x));
        self.cards.extend(moved(other.cards));
        self.g0.extend(moved(other.g0));
        self.orientation
            .extend(other.orientation.into_iter().map(|(c, x)| (c + shift, x)));
        self.offsets
            .extend(other.offsets.into_iter().map(|(c, x)| (c + shift, x)));
    }

    /// The arrays, for cells of `types` (one per cell, in order).
    pub(crate) fn into_fields(self, types: impl Iterator<Item = CellType>) -> Vec<Field> {
        let types: Vec<CellType> = if self.cards.is_empty()
            && self.orientation.is_empty()
            && self.g0.is_empty()
            && self.offsets.is_empty()
        {
            return Vec::new();
        } else {
            types.collect()
        };
        let n = types.len();
        let mut out = Vec::new();
        if !self.cards.is_empty() {
            let mut codes: Vec<i64> = types
                .iter()
                .map(|&t| element_kind_for(t).map_or(0, code_of))
                .collect();
            for (c, code) in self.cards {
                codes[c] = code;
            }
            out.push(Field::i64(CARD, 1, codes));
        }
        if !self.orientation.is_empty() {
            let mut v = vec![0.0; 3 * n];
            for (c, x) in self.orientation {
                v[3 * c..3 * c + 3].copy_from_slice(&x);
            }
            out.push(Field::f64(ORIENTATION, 3, v));
        }
        if !self.g0.is_empty() {
            let mut v = vec![0i64; n];
            for (c, g) in self.g0 {
                v[c] = g;
            }
            out.push(Field::i64(G0, 1, v));
        }
        if !self.offsets.is_empty() {
            let mut v = vec![0.0; 6 * n];
            for (c, w) in self.offsets {
                v[6 * c..6 * c + 6].copy_from_slice(&w);
            }
            out.push(Field::f64(OFFSETS, 6, v));
        }
        out
    }
}

/// The fields after a CBAR's or CBEAM's nodes, from the arrays of cell `cell`
/// (`None` when the cell has neither orientation nor offsets there).
pub(crate) fn bar_fields(
    orientation: Option<&Field>,
    g0: Option<&Field>,
    offsets: Option<&Field>,
    cell: usize,
) -> Vec<OwnedValue> {
    let mut out = vec![OwnedValue::Blank; 12];
    let g = g0.map_or(0.0, |f| f.values.get_f64(cell));
    if g >= 1.0 {
        out[0] = OwnedValue::Int(g as i64);
    } else if let Some(f) = orientation.filter(|f| f.components == 3) {
        let x: [f64; 3] = std::array::from_fn(|k| f.values.get_f64(3 * cell + k));
        if x.iter().all(|v| v.is_finite()) && x.iter().any(|&v| v != 0.0) {
            for (k, &v) in x.iter().enumerate() {
                out[k] = OwnedValue::Real(v);
            }
        }
    }
    if let Some(f) = offsets.filter(|f| f.components == 6) {
        for k in 0..6 {
            let w = f.values.get_f64(6 * cell + k);
            if w != 0.0 && w.is_finite() {
                out[6 + k] = OwnedValue::Real(w);
            }
        }
    }
    while matches!(out.last(), Some(OwnedValue::Blank)) {
        out.pop();
    }
    out
}
