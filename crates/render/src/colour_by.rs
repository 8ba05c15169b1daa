//! What a user asks a picture to be coloured by, and the values that gives.
//!
//! `quality:MEASURE` is a quality measure per cell (VTK's Verdict measures and the
//! CFD checks, as `meshmorph quality` writes them); any other name is a point or
//! cell array of the mesh (points first, as ParaView lists them), drawn by
//! magnitude when it has several components, or by one component as `NAME[k]`.
//! `displacement` is the point vector a morph writes.

use std::fmt;
use std::str::FromStr;

use meshmorph_core::{Field, Mesh};

use crate::scene::Colouring;

/// A colouring request, parsed.
#[derive(Debug, Clone, PartialEq)]
pub enum ColourBy {
    Quality(String),
    /// A mesh array, by magnitude or by one component.
    Field {
        name: String,
        component: Option<usize>,
    },
}

impl FromStr for ColourBy {
    type Err = String;
    fn from_str(s: &str) -> Result<ColourBy, String> {
        let s = s.trim();
        if let Some(m) = s.strip_prefix("quality:") {
            if !meshmorph_quality::all_names().contains(&m) {
                return Err(format!("'{m}' is not a quality measure"));
            }
            return Ok(ColourBy::Quality(m.to_string()));
        }
        if s.is_empty() {
            return Err("an empty field name".into());
        }
        if let Some(head) = s.strip_suffix(']') {
            if let Some((name, k)) = head.rsplit_once('[') {
                let k = k
                    .parse()
                    .map_err(|_| format!("'{s}': the component in [] is not a number"))?;
                return Ok(ColourBy::Field {
                    name: name.to_string(),
                    component: Some(k),
                });
            }
        }
        Ok(ColourBy::Field {
            name: s.to_string(),
            component: None,
        })
    }
}

impl fmt::Display for ColourBy {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ColourBy::Quality(m) => write!(f, "quality:{m}"),
            ColourBy::Field {
                name,
                component: None,
            } => f.write_str(name),
            ColourBy::Field {
                name,
                component: Some(k),
            } => write!(f, "{name}[{k}]"),
        }
    }
}

impl ColourBy {
    /// The per-cell or per-point values of this request on `mesh`.
    pub fn colouring(&self, mesh: &Mesh) -> Result<Colouring, String> {
        match self {
            ColourBy::Quality(m) => {
                let values = meshmorph_quality::cell_values(mesh, m).map_err(|e| e.to_string())?;
                if values.iter().all(|v| v.is_nan()) {
                    return Err(format!("no cell of this mesh has the measure {m}"));
                }
                Ok(Colouring::Cells {
                    label: m.clone(),
                    values,
                })
            }
            ColourBy::Field { name, component } => {
                let (field, on_points) = match (mesh.point_field(name), mesh.cell_field(name)) {
                    (Some(f), _) => (f, true),
                    (None, Some(f)) => (f, false),
                    (None, None) => return Err(self.missing(mesh)),
                };
                let values = field_values(field, *component)?;
                let label = self.to_string();
                Ok(if on_points {
                    Colouring::Points { label, values }
                } else {
                    Colouring::Cells { label, values }
                })
            }
        }
    }

    fn missing(&self, mesh: &Mesh) -> String {
        let names: Vec<&str> = mesh
            .point_data()
            .iter()
            .chain(mesh.cell_data())
            .map(|f| f.name.as_str())
            .collect();
        let list = if names.is_empty() {
            "it has none".to_string()
        } else {
            format!("it has {}", names.join(", "))
        };
        format!("the mesh has no point or cell array '{self}' ({list}; or quality:MEASURE)")
    }
}

/// One value per entity: the component asked for, else the magnitude.
fn field_values(field: &Field, component: Option<usize>) -> Result<Vec<f64>, String> {
    let n = field.components.max(1);
    let count = field.entities();
    match component {
        Some(k) if k >= n => Err(format!(
            "'{}' has {n} components: [{k}] is past them",
            field.name
        )),
        Some(k) => Ok((0..count)
            .map(|e| field.values.get_f64(e * n + k))
            .collect()),
        None if n == 1 => Ok((0..count).map(|e| field.values.get_f64(e)).collect()),
        None => Ok((0..count)
            .map(|e| {
                (0..n)
                    .map(|k| field.values.get_f64(e * n + k).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .collect()),
    }
}

/// The cells a picture outlines in red: the inverted ones.
pub fn inverted_cells(mesh: &Mesh) -> Vec<usize> {
    meshmorph_quality::inverted_cells(mesh)
        .iter()
        .enumerate()
        .filter_map(|(i, &bad)| bad.then_some(i))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testutil::two_quads;

    #[test]
    fn requests_parse() {
        assert_eq!(
            "quality:scaled_jacobian".parse(),
            Ok(ColourBy::Quality("scaled_jacobian".into()))
        );
        assert!("quality:beauty".parse::<ColourBy>().is_err());
        assert_eq!(
            "displacement[2]".parse(),
            Ok(ColourBy::Field {
                name: "displacement".into(),
                component: Some(2)
            })
        );
    }

    #[test]
    fn vectors_by_magnitude_or_component() {
        let mut mesh = two_quads();
        let d: Vec<f64> = (0..6)
            .flat_map(|i| [3.0 * i as f64, 4.0 * i as f64, 0.0])
            .collect();
        mesh.set_point_field(Field::f64("displacement", 3, d))
            .expect("field");
        let by: ColourBy = "displacement".parse().expect("parse");
        match by.colouring(&mesh).expect("colouring") {
            Colouring::Points { values, .. } => assert_eq!(values[2], 10.0),
            other => panic!("{other:?}"),
        }
        let by: ColourBy = "displacement[1]".parse().expect("parse");
        match by.colouring(&mesh).expect("colouring") {
            Colouring::Points { values, .. } => assert_eq!(values[2], 8.0),
            other => panic!("{other:?}"),
        }
        let err = "pressure"
            .parse::<ColourBy>()
            .expect("parse")
            .colouring(&mesh);
        assert!(err
            .expect_err("no such field")
            .contains("it has displacement"));
    }

    #[test]
    fn quality_per_cell() {
        let by: ColourBy = "quality:area".parse().expect("parse");
        match by.colouring(&two_quads()).expect("colouring") {
            Colouring::Cells { values, .. } => assert_eq!(values, vec![1.0, 1.0]),
            other => panic!("{other:?}"),
        }
    }
}
