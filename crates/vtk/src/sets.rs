//! Named point and cell sets in VTK files, as ParaView shows them: each set is an
//! index into a name table. Sets that share no member go into one integer array
//! (`meshmorph:cell_set`, `meshmorph:point_set`: the 1-based position of the
//! member's set in the table, 0 for none); sets that overlap go into further
//! layers (`meshmorph:cell_set_2`, ...). Each layer's names are a FieldData table
//! named after it with `_names` (`meshmorph:cell_set_names`): the names' bytes, a 0
//! after each, every set listed, empty ones too (written as bytes, not VTK's String
//! arrays, which meshio refuses). Reading turns the layers back into sets and drops
//! the arrays. See `docs/names-in-vtk.md`.

use std::collections::BTreeMap;

use meshmorph_core::{Field, FieldValues};

pub const CELL_SET: &str = "meshmorph:cell_set";
pub const POINT_SET: &str = "meshmorph:point_set";
const NAMES: &str = "_names";

/// A name table as bytes: each string's UTF-8 bytes and a 0 after it.
pub fn table_bytes(strings: &[String]) -> Vec<u8> {
    strings.iter().flat_map(|s| s.bytes().chain([0])).collect()
}

/// The strings of a byte table (see [`table_bytes`]).
pub fn table_strings(bytes: &[u8]) -> Vec<String> {
    let mut strings: Vec<String> = bytes
        .split(|&b| b == 0)
        .map(|t| String::from_utf8_lossy(t).into_owned())
        .collect();
    // The last string's 0 leaves an empty piece after it.
    if bytes.last() == Some(&0) {
        strings.pop();
    }
    strings
}

/// One layer: the array (its name and a value per entity) and its name table.
#[derive(Debug, Clone, PartialEq)]
pub struct SetLayer {
    pub array: Field,
    pub table: (String, Vec<String>),
}

fn layer_name(base: &str, k: usize) -> String {
    if k == 0 {
        base.to_string()
    } else {
        format!("{base}_{}", k + 1)
    }
}

/// The layers of `sets` over `n` entities, named from `base`.
pub fn encode(sets: &BTreeMap<String, Vec<usize>>, n: usize, base: &str) -> Vec<SetLayer> {
    let mut layers: Vec<(Vec<i64>, Vec<String>)> = Vec::new();
    for (name, members) in sets {
        let members: Vec<usize> = members.iter().copied().filter(|&m| m < n).collect();
        let free = |values: &Vec<i64>| members.iter().all(|&m| values[m] == 0);
        let k = match layers.iter().position(|(v, _)| free(v)) {
            Some(k) => k,
            None => {
                layers.push((vec![0; n], Vec::new()));
                layers.len() - 1
            }
        };
        let (values, names) = &mut layers[k];
        names.push(name.clone());
        let code = names.len() as i64;
        for m in members {
            values[m] = code;
        }
    }
    named_layers(layers, base)
}

/// [`encode`] with each set's layer given (`layer_of`, as
/// [`meshmorph_core::disjoint::layering`] gives it from the whole mesh's
/// overlaps, which is where [`encode`] puts each set).
pub fn encode_layered(
    sets: &BTreeMap<String, Vec<usize>>,
    n: usize,
    base: &str,
    layer_of: &[usize],
) -> Vec<SetLayer> {
    let layers = layer_of.iter().copied().max().map_or(0, |m| m + 1);
    let mut out: Vec<(Vec<i64>, Vec<String>)> = vec![(vec![0; n], Vec::new()); layers];
    for ((name, members), &k) in sets.iter().zip(layer_of) {
        let (values, names) = &mut out[k];
        names.push(name.clone());
        let code = names.len() as i64;
        for &m in members.iter().filter(|&&m| m < n) {
            values[m] = code;
        }
    }
    named_layers(out, base)
}

/// Each layer's codes and names as its array (named by [`layer_name`]) and its
/// table of names.
fn named_layers(layers: Vec<(Vec<i64>, Vec<String>)>, base: &str) -> Vec<SetLayer> {
    layers
        .into_iter()
        .enumerate()
        .map(|(k, (values, names))| {
            let name = layer_name(base, k);
            SetLayer {
                table: (format!("{name}{NAMES}"), names),
                array: Field::i64(name, 1, values),
            }
        })
        .collect()
}

/// The layers of a mesh's point sets and of its cell sets.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Layers {
    pub points: Vec<SetLayer>,
    pub cells: Vec<SetLayer>,
}

/// The layers of `mesh`'s sets.
pub fn mesh_layers(mesh: &meshmorph_core::Mesh) -> Layers {
    Layers {
        points: encode(mesh.point_sets(), mesh.points().len(), POINT_SET),
        cells: encode(mesh.cell_sets(), mesh.cell_count(), CELL_SET),
    }
}

impl Layers {
    /// The layers at the entities `points` and `cells` (indices into what the
    /// layers cover), every name table whole: a piece's layers, laid out as the
    /// whole mesh's are.
    pub fn restricted(&self, points: &[usize], cells: &[usize]) -> Layers {
        let at = |layers: &[SetLayer], keep: &[usize]| -> Vec<SetLayer> {
            layers
                .iter()
                .map(|l| {
                    let values = match &l.array.values {
                        FieldValues::I64(v) => keep.iter().map(|&i| v[i]).collect(),
                        FieldValues::F64(v) => keep.iter().map(|&i| v[i] as i64).collect(),
                    };
                    SetLayer {
                        array: Field::i64(l.array.name.clone(), 1, values),
                        table: l.table.clone(),
                    }
                })
                .collect()
        };
        Layers {
            points: at(&self.points, points),
            cells: at(&self.cells, cells),
        }
    }
}

/// The sets of the layers named from `base` among `fields` (which loses them) and
/// `tables` (the FieldData string arrays). A layer without its table stays an
/// ordinary array.
pub fn decode(
    fields: &mut Vec<Field>,
    tables: &[(String, Vec<String>)],
    base: &str,
) -> BTreeMap<String, Vec<usize>> {
    let mut sets = BTreeMap::new();
    for k in 0.. {
        let name = layer_name(base, k);
        let Some(names) = tables
            .iter()
            .find(|(t, _)| *t == format!("{name}{NAMES}"))
            .map(|(_, n)| n)
        else {
            break;
        };
        let Some(at) = fields
            .iter()
            .position(|f| f.name == name && f.components == 1)
        else {
            break;
        };
        let field = fields.remove(at);
        // A code out of the table (or fractional) is no set's.
        let t = names.len();
        let code = |i: usize| -> usize {
            match &field.values {
                FieldValues::I64(v) => usize::try_from(v[i]).unwrap_or(0),
                FieldValues::F64(v) if v[i].fract() == 0.0 && v[i] >= 1.0 => v[i] as usize,
                FieldValues::F64(_) => 0,
            }
        };
        let n = field.entities();
        // Counted first, so that each set is allocated once at its size.
        let mut counts = vec![0usize; t + 1];
        for i in 0..n {
            let c = code(i);
            if c <= t {
                counts[c] += 1;
            }
        }
        let mut members: Vec<Vec<usize>> =
            counts[1..].iter().map(|&k| Vec::with_capacity(k)).collect();
        for i in 0..n {
            let c = code(i);
            if (1..=t).contains(&c) {
                members[c - 1].push(i);
            }
        }
        for (name, m) in names.iter().zip(members) {
            sets.insert(name.clone(), m);
        }
    }
    sets
}

#[cfg(test)]
mod tests {
    use super::*;
    use meshmorph_core::disjoint::{layering, overlaps};

    #[test]
    fn overlapping_sets_take_layers_and_come_back() {
        let sets: BTreeMap<String, Vec<usize>> = [
            ("a".to_string(), vec![0, 1]),
            ("b".to_string(), vec![2]),
            ("c".to_string(), vec![1, 2]),
            ("empty".to_string(), vec![]),
        ]
        .into_iter()
        .collect();
        let layers = encode(&sets, 4, CELL_SET);
        assert_eq!(layers.len(), 2);
        assert_eq!(layers[0].table.1, vec!["a", "b", "empty"]);
        assert_eq!(layers[1].array.name, "meshmorph:cell_set_2");
        let mut fields: Vec<Field> = layers.iter().map(|l| l.array.clone()).collect();
        let tables: Vec<(String, Vec<String>)> = layers.iter().map(|l| l.table.clone()).collect();
        assert_eq!(decode(&mut fields, &tables, CELL_SET), sets);
        assert!(fields.is_empty());
    }

    /// Two pieces, each seeing only its members, lay the sets out as the whole
    /// mesh does when given the whole mesh's overlaps (their own or-ed).
    #[test]
    fn pieces_given_the_whole_overlaps_lay_sets_out_as_the_whole() {
        let whole: BTreeMap<String, Vec<usize>> = [
            ("a".to_string(), vec![0, 1, 4]),
            ("b".to_string(), vec![2, 5]),
            ("c".to_string(), vec![1, 2]),
            ("d".to_string(), vec![3, 4, 5]),
        ]
        .into_iter()
        .collect();
        let part = |keep: &[usize]| -> BTreeMap<String, Vec<usize>> {
            whole
                .iter()
                .map(|(k, v)| {
                    (
                        k.clone(),
                        v.iter().copied().filter(|m| keep.contains(m)).collect(),
                    )
                })
                .collect()
        };
        let (left, right) = (part(&[0, 1, 2]), part(&[3, 4, 5]));
        let mut overlap = overlaps(&left, 6);
        for (o, r) in overlap.iter_mut().zip(overlaps(&right, 6)) {
            *o |= r;
        }
        assert_eq!(overlap, overlaps(&whole, 6));
        let layer_of = layering(&overlap, whole.len());
        let names = |layers: Vec<SetLayer>| -> Vec<Vec<String>> {
            layers.into_iter().map(|l| l.table.1).collect()
        };
        assert_eq!(
            names(encode_layered(&left, 6, CELL_SET, &layer_of)),
            names(encode(&whole, 6, CELL_SET))
        );
        assert_eq!(
            names(encode_layered(&right, 6, CELL_SET, &layer_of)),
            names(encode(&whole, 6, CELL_SET))
        );
        // Alone, a piece would lay them out otherwise.
        assert_ne!(
            names(encode(&left, 6, CELL_SET)),
            names(encode(&whole, 6, CELL_SET))
        );
    }
}
