//! The boundary motion a deck states: the nodes of one SPC set (SPC and SPC1 cards
//! of that SID) held, each moved by its SPCD (components 1 to 3; the others, the
//! rotations, do not move a node) or fixed. The seed's default morph reads this.

use std::collections::{BTreeMap, HashMap};

use crate::model::BulkData;

/// One SPC set's nodes by GRID id, each with its SPCD translation or `None`
/// (fixed).
pub use meshmorph_core::stated::StatedMotion as SpcMotion;
/// Why a deck states no motion to use (no SPC or SPC1 card, no such set, several
/// sets and none chosen).
pub use meshmorph_core::stated::StatedMotionError as SpcError;

/// What a deck lacks when it has no SPC or SPC1 card.
const RECORDS: &str = "SPC or SPC1 cards";

/// The motion of SPC set `sid` (the deck's only set when `None`).
pub fn spc_motion(deck: &BulkData, sid: Option<u64>) -> Result<SpcMotion, SpcError> {
    let mut sets: BTreeMap<u64, Vec<u64>> = BTreeMap::new();
    for s in &deck.spcs {
        sets.entry(s.sid)
            .or_default()
            .extend(s.constraints.iter().map(|c| c.grid));
    }
    for s in &deck.spc1s {
        sets.entry(s.sid)
            .or_default()
            .extend(s.grids.iter().copied());
    }
    let names = |sets: &BTreeMap<u64, Vec<u64>>| sets.keys().copied().collect::<Vec<_>>();
    let sid = match sid {
        _ if sets.is_empty() => return Err(SpcError::NoConstraints { records: RECORDS }),
        Some(s) if sets.contains_key(&s) => s,
        Some(s) => {
            return Err(SpcError::NoSuchSet {
                set: s,
                sets: names(&sets),
            })
        }
        None if sets.len() == 1 => *sets.keys().next().unwrap_or(&0),
        None => return Err(SpcError::SeveralSets { sets: names(&sets) }),
    };
    let mut displacement: HashMap<u64, [f64; 3]> = HashMap::new();
    for s in &deck.spcds {
        for c in &s.constraints {
            let d = displacement.entry(c.grid).or_insert([0.0; 3]);
            for digit in c.components.to_string().chars() {
                if let Some(k) = digit.to_digit(10).filter(|k| (1..=3).contains(k)) {
                    d[k as usize - 1] = c.value;
                }
            }
        }
    }
    let mut nodes = sets.remove(&sid).unwrap_or_default();
    nodes.sort_unstable();
    nodes.dedup();
    Ok(SpcMotion {
        set: sid,
        nodes: nodes
            .into_iter()
            .map(|g| (g, displacement.get(&g).copied()))
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn deck() -> BulkData {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/plate_spcd.bdf");
        crate::read_bulk_data_file(&path).expect("deck")
    }

    #[test]
    fn the_only_set_with_its_spcd() {
        let m = spc_motion(&deck(), None).expect("motion");
        assert_eq!(m.set, 1);
        assert_eq!(m.nodes.len(), 10);
        // GRID 1 is held; GRID 5 moves by its SPCD, 0.1 along x.
        assert_eq!(m.nodes.iter().find(|n| n.0 == 1), Some(&(1, None)));
        assert_eq!(
            m.nodes.iter().find(|n| n.0 == 5),
            Some(&(5, Some([0.1, 0.0, 0.0])))
        );
    }

    #[test]
    fn a_missing_set_names_the_sets() {
        assert_eq!(
            spc_motion(&deck(), Some(9)),
            Err(SpcError::NoSuchSet {
                set: 9,
                sets: vec![1]
            })
        );
        assert_eq!(
            spc_motion(&BulkData::default(), None),
            Err(SpcError::NoConstraints { records: RECORDS })
        );
    }
}
