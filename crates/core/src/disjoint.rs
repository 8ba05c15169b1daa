//! Sets grouped into layers of sets that share no member: a format that stores a
//! set as a value per entity (VTK's arrays, see meshmorph-vtk's `sets`) needs one
//! layer per such group. Each set goes into the first layer none of whose sets it
//! overlaps (a greedy colouring of the overlap graph, in the sets' order), so
//! pieces of a mesh written apart lay their sets out alike when each is given
//! the whole mesh's overlaps, the or of every piece's.

use std::collections::BTreeMap;

/// Per set of `sets` (in their order), the layer a writer puts it in, from
/// which pairs of sets share a member (`overlap[i * count + j]`, `count` sets):
/// each set in the first layer none of whose sets it overlaps. Pieces written
/// apart, each seeing only its members, agree on the whole mesh's layout when
/// given the whole mesh's overlaps (or-ed over the pieces' [`overlaps`]).
pub fn layering(overlap: &[bool], count: usize) -> Vec<usize> {
    let mut layer_of: Vec<usize> = Vec::with_capacity(count);
    for i in 0..count {
        let clashes = |layer: usize| {
            (0..i).any(|j| {
                layer_of[j] == layer && overlap.get(i * count + j).copied().unwrap_or(true)
            })
        };
        let layer = (0..).find(|&l| !clashes(l)).unwrap_or(0);
        layer_of.push(layer);
    }
    layer_of
}

/// Which pairs of `sets` (over `n` entities) share a member, as [`layering`] reads
/// them.
pub fn overlaps(sets: &BTreeMap<String, Vec<usize>>, n: usize) -> Vec<bool> {
    let count = sets.len();
    let mut out = vec![false; count * count];
    let mut memberships: Vec<(usize, usize)> = sets
        .values()
        .enumerate()
        .flat_map(|(i, members)| members.iter().filter(|&&m| m < n).map(move |&m| (m, i)))
        .collect();
    memberships.sort_unstable();
    memberships.dedup();
    for group in memberships.chunk_by(|a, b| a.0 == b.0) {
        for (a, &(_, i)) in group.iter().enumerate() {
            for &(_, j) in &group[a + 1..] {
                out[i * count + j] = true;
                out[j * count + i] = true;
            }
        }
    }
    out
}
