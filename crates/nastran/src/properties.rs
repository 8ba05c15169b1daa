//! The properties and materials a deck written from another format needs to be a
//! deck: a PID per cell, and one property card (PSOLID for solids, PSHELL for
//! shells, PBAR, PBEAM, PROD or PTUBE for lines, as their cards need) and one MAT1
//! per PID.
//!
//! A cell's PID is the first of these that the mesh holds: its `property_id`
//! (a Nastran deck's PID), its Gmsh physical group (`gmsh:physical`), its Fluent
//! zone (`fluent:zone`), the cell set it is in (sets in name order, numbered from
//! 1; cells in none get the next number), else 1. A PID's cells of lower
//! dimension than its others (a physical group of faces and volumes) get a PID of
//! their own, since a PID has one property card. Values the mesh does not hold
//! (E, NU, RHO, thickness, area) come from the write options or are placeholders,
//! and the writer says which.

use std::collections::{BTreeMap, BTreeSet};

use meshmorph_core::{names, Mesh};

use crate::model::{BulkData, ElementKind, Mat1, Origin, Pshell, Psolid, RawCard};
use crate::value::OwnedValue;

/// What the writer makes of what a mesh lacks.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeckOptions {
    /// Write a property card and a MAT1 per PID (a full deck); off for bulk data
    /// to INCLUDE from a deck that has them.
    pub properties: bool,
    /// E, NU, RHO of every MAT1.
    pub material: Option<[f64; 3]>,
    /// Every PSHELL's thickness.
    pub thickness: Option<f64>,
    /// Every PROD's cross-section area.
    pub area: Option<f64>,
    /// Vertex cells as CONM2 (true) or left out.
    pub vertices: bool,
    /// Line cells as CROD (true) or left out.
    pub lines: bool,
}

impl Default for DeckOptions {
    /// Cards for every cell, no property cards: bulk data as the mesh has it.
    fn default() -> Self {
        DeckOptions {
            properties: false,
            material: None,
            thickness: None,
            area: None,
            vertices: true,
            lines: true,
        }
    }
}

/// Each cell's PID (by the rule in the module doc) and where the PIDs came from.
pub(crate) fn cell_pids(mesh: &Mesh) -> (Vec<u64>, &'static str) {
    let n = mesh.cell_count();
    for (name, what) in [
        (names::PROPERTY_ID, "property_id"),
        (names::GMSH_PHYSICAL, "the Gmsh physical groups"),
        (names::FLUENT_ZONE, "the Fluent zones"),
    ] {
        if let Some(f) = mesh.cell_field(name).filter(|f| f.components == 1) {
            let pids: Vec<u64> = (0..n)
                .map(|c| f.values.get_f64(c))
                .map(|v| {
                    if v >= 1.0 && v.fract() == 0.0 {
                        v as u64
                    } else {
                        0
                    }
                })
                .collect();
            if pids.iter().any(|&p| p > 0) {
                // Cells without one (gmsh:physical 0) share the next free PID.
                let spare = pids.iter().max().copied().unwrap_or(0) + 1;
                let pids = pids.into_iter().map(|p| if p == 0 { spare } else { p });
                return (pids.collect(), what);
            }
        }
    }
    if !mesh.cell_sets().is_empty() {
        let mut pids = vec![0u64; n];
        for (k, members) in mesh.cell_sets().values().enumerate() {
            for &c in members {
                if pids[c] == 0 {
                    pids[c] = k as u64 + 1;
                }
            }
        }
        let spare = mesh.cell_sets().len() as u64 + 1;
        for p in pids.iter_mut().filter(|p| **p == 0) {
            *p = spare;
        }
        return (pids, "the cell sets");
    }
    (vec![1; n], "one PID for all")
}

/// Give a PID's cells of lower dimension than its highest a PID of their own.
/// `dims[c]` is cell `c`'s dimension; returns what was split, for a note.
pub(crate) fn split_by_dimension(pids: &mut [u64], dims: &[u8]) -> Vec<String> {
    let mut highest: BTreeMap<u64, u8> = BTreeMap::new();
    for (&p, &d) in pids.iter().zip(dims) {
        let h = highest.entry(p).or_insert(d);
        *h = (*h).max(d);
    }
    let mut next = highest.keys().max().copied().unwrap_or(0) + 1;
    let mut fresh: BTreeMap<(u64, u8), u64> = BTreeMap::new();
    for (p, &d) in pids.iter_mut().zip(dims) {
        if d < highest[p] {
            *p = *fresh.entry((*p, d)).or_insert_with(|| {
                next += 1;
                next - 1
            });
        }
    }
    fresh
        .into_iter()
        .map(|((p, d), q)| format!("PID {p}'s {d}D cells are PID {q} (a PID has one property)"))
        .collect()
}

/// The property card a PID of elements of `kinds` gets: the card of the kind
/// that comes first in [`ElementKind::ALL`] (shells, then solids, then lines).
fn property_card(kinds: &BTreeSet<ElementKind>) -> Option<&'static str> {
    use ElementKind::*;
    kinds.iter().find_map(|k| match k {
        Ctria3 | Ctria6 | Ctriar | Cquad4 | Cquad8 | Cquadr => Some("PSHELL"),
        Cshear => Some("PSHEAR"),
        Ctetra | Cpyram | Cpenta | Chexa => Some("PSOLID"),
        Cbar => Some("PBAR"),
        Cbeam => Some("PBEAM"),
        Crod => Some("PROD"),
        Ctube => Some("PTUBE"),
        Cvisc => Some("PVISC"),
        Conrod | Conm2 => None,
    })
}

/// A property card and a MAT1 (MID = PID) for each PID of elements `kinds`, with
/// the notes of the placeholder values used.
pub(crate) fn add_properties(
    model: &mut BulkData,
    kinds: &BTreeMap<u64, BTreeSet<ElementKind>>,
    options: &DeckOptions,
    notes: &mut Vec<String>,
) {
    const PLACEHOLDER_MATERIAL: [f64; 3] = [1.0, 0.3, 1.0];
    let [e, nu, rho] = options.material.unwrap_or(PLACEHOLDER_MATERIAL);
    let thickness = options.thickness.unwrap_or(1.0);
    let area = options.area.unwrap_or(1.0);
    let (mut thick, mut sections) = (false, false);
    let origin = Origin::default();
    let raw = |model: &mut BulkData, name: &str, fields: String| {
        model.unsupported.push(RawCard {
            name: name.into(),
            text: format!("{name},{fields}"),
            origin,
        })
    };
    // The one material of a PID (MID = PID).
    let mat1 = |mid: u64| Mat1 {
        mid,
        e: Some(e),
        g: None,
        nu: Some(nu),
        extra: vec![OwnedValue::Real(rho)],
        origin,
    };
    for (&pid, ks) in kinds {
        let Some(card) = property_card(ks) else {
            // A CONROD has no property but names its material.
            if ks.contains(&ElementKind::Conrod) {
                sections = true;
                model.mat1s.push(mat1(pid));
            }
            continue;
        };
        let (a, t) = (real(area), real(thickness));
        match card {
            "PSOLID" => model.psolids.push(Psolid {
                pid,
                mid: pid,
                extra: Vec::new(),
                origin,
            }),
            "PSHELL" => {
                thick = true;
                model.pshells.push(Pshell {
                    pid,
                    mid1: Some(pid),
                    thickness: Some(thickness),
                    // MID2 for bending, as a plate needs.
                    extra: vec![OwnedValue::Int(pid as i64)],
                    origin,
                });
            }
            "PSHEAR" => {
                thick = true;
                raw(model, card, format!("{pid},{pid},{t}"));
            }
            // A, I1, I2, J (PBEAM: A, I1, I2, I12, J): a solid square of area A.
            "PBAR" | "PBEAM" => {
                sections = true;
                let i = real(area * area / 12.0);
                let j = real(0.1406 * area * area);
                let i12 = if card == "PBEAM" { ",0." } else { "" };
                raw(model, card, format!("{pid},{pid},{a},{i},{i}{i12},{j}"));
            }
            "PROD" => {
                sections = true;
                raw(model, card, format!("{pid},{pid},{a}"));
            }
            "PTUBE" => {
                sections = true;
                // The outer diameter of a solid rod of area A.
                let od = real((4.0 * area / std::f64::consts::PI).sqrt());
                raw(model, card, format!("{pid},{pid},{od}"));
            }
            // A damper has no material.
            _ => {
                raw(model, card, format!("{pid},0."));
                continue;
            }
        }
        model.mat1s.push(mat1(pid));
    }
    if model.mat1s.is_empty() {
        return;
    }
    if options.material.is_none() {
        notes.push(format!(
            "{} MAT1 with placeholder values E {e}, NU {nu}, RHO {rho} (the write option \
             material=E,NU,RHO gives them)",
            model.mat1s.len()
        ));
    }
    if thick && options.thickness.is_none() {
        notes.push(
            "PSHELL and PSHEAR thickness 1 is a placeholder (the write option thickness=T \
             gives it)"
                .into(),
        );
    }
    if sections && options.area.is_none() {
        notes.push(
            "PROD, PBAR, PBEAM, PTUBE and CONROD sections are placeholders of area 1 (the \
             write option area=A gives it; I and J are a square's of that area)"
                .into(),
        );
    }
}

/// A real as a free field takes it: eight significant digits at most (16
/// characters fit a field), always with a point or an exponent.
fn real(v: f64) -> String {
    let short = format!("{v}");
    if short.len() <= 12 && short.parse::<f64>() == Ok(v) {
        return if short.contains(['.', 'e', 'E']) {
            short
        } else {
            format!("{short}.")
        };
    }
    let e = format!("{v:.7e}");
    let (m, x) = e.split_once('e').unwrap_or((&e, "0"));
    let m = m.trim_end_matches('0');
    let m = if m.ends_with('.') {
        format!("{m}0")
    } else {
        m.to_string()
    };
    format!("{m}e{x}")
}
