//! Each element's linear-elastic material as the deck gives it: the element's
//! property (PSHELL or PSOLID, by its PID) names a MAT1, whose E and NU (the missing
//! one of E, G, NU from the other two, as Nastran does: G = E / (2 (1 + NU))); a
//! PSHELL also gives the thickness T.

use std::collections::HashMap;

use crate::model::BulkData;

/// Young's modulus, Poisson's ratio and (shells) thickness of one element.
pub use meshmorph_core::stated::CellMaterial as ElementMaterial;

/// E and NU of a MAT1 from whichever two of E, G, NU it gives; E alone means NU = 0.
fn elastic(e: Option<f64>, g: Option<f64>, nu: Option<f64>) -> Option<(f64, f64)> {
    match (e, g, nu) {
        (Some(e), _, Some(nu)) => Some((e, nu)),
        (Some(e), Some(g), None) if g != 0.0 => Some((e, e / (2.0 * g) - 1.0)),
        (Some(e), None, None) => Some((e, 0.0)),
        (None, Some(g), Some(nu)) => Some((2.0 * (1.0 + nu) * g, nu)),
        _ => None,
    }
}

/// The material of each property id the deck defines through PSHELL or PSOLID and
/// MAT1; properties whose material is missing or not a MAT1 are left out.
pub fn property_materials(model: &BulkData) -> HashMap<u64, ElementMaterial> {
    let mat1: HashMap<u64, (f64, f64)> = model
        .mat1s
        .iter()
        .filter_map(|m| Some((m.mid, elastic(m.e, m.g, m.nu)?)))
        .collect();
    let mut out = HashMap::new();
    for p in &model.pshells {
        if let Some(&(e, nu)) = p.mid1.and_then(|m| mat1.get(&m)) {
            out.insert(
                p.pid,
                ElementMaterial {
                    youngs_modulus: e,
                    poisson: nu,
                    thickness: p.thickness,
                },
            );
        }
    }
    for p in &model.psolids {
        if let Some(&(e, nu)) = mat1.get(&p.mid) {
            out.insert(
                p.pid,
                ElementMaterial {
                    youngs_modulus: e,
                    poisson: nu,
                    thickness: None,
                },
            );
        }
    }
    out
}

/// Per cell of `mesh` (read from the deck), its material through the cell's
/// `property_id`; `None` where the deck gives none (or the mesh has no PIDs).
pub fn cell_materials(
    model: &BulkData,
    mesh: &meshmorph_core::Mesh,
) -> Vec<Option<ElementMaterial>> {
    let by_property = property_materials(model);
    let Some(pids) = mesh
        .cell_data()
        .iter()
        .find(|f| f.name == meshmorph_core::names::PROPERTY_ID && f.components == 1)
    else {
        return vec![None; mesh.cell_count()];
    };
    (0..mesh.cell_count())
        .map(|c| {
            let pid = pids.values.get_f64(c);
            (pid >= 0.0)
                .then(|| by_property.get(&(pid as u64)).cloned())
                .flatten()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nu_follows_from_e_and_g_and_e_from_g_and_nu() {
        let (e, nu) = elastic(Some(210e9), Some(80e9), None).expect("E, G");
        assert_eq!(e, 210e9);
        assert!((nu - 0.3125).abs() < 1e-15);
        let (e, nu) = elastic(None, Some(80e9), Some(0.25)).expect("G, NU");
        assert!((e - 200e9).abs() < 1e-3 && nu == 0.25);
        assert_eq!(elastic(Some(1.0), None, None), Some((1.0, 0.0)));
        assert_eq!(elastic(None, Some(1.0), None), None);
    }
}
