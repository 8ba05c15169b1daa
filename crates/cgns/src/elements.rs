//! CGNS element types and the cells they are: one table, read both ways, with the
//! node order each needs.
//!
//! CGNS numbers linear cells as VTK does. Its serendipity hexahedron and prism
//! list the vertical edges' mid-nodes before the top face's (VTK: top face's
//! first), so those two are permuted; the rest pass through. Types meshmorph does
//! not model (PYRA_14, PENTA_18, HEXA_27's CGNS order, ...) are refused.

use meshmorph_core::CellType;

/// `(CGNS ElementType_t value, cell type, VTK node k = CGNS node perm[k])`, the
/// permutation empty when it is the identity.
const TYPES: &[(i64, CellType, &[usize])] = {
    use CellType::*;
    &[
        (2, Vertex, &[]),
        (3, Line, &[]),
        (4, Line3, &[]),
        (5, Triangle, &[]),
        (6, Triangle6, &[]),
        (7, Quad, &[]),
        (8, Quad8, &[]),
        (9, Quad9, &[]),
        (10, Tetra, &[]),
        (11, Tetra10, &[]),
        (12, Pyramid, &[]),
        (21, Pyramid13, &[]),
        (14, Wedge, &[]),
        (
            15,
            Wedge15,
            &[0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 13, 14, 9, 10, 11],
        ),
        (17, Hexahedron, &[]),
        (
            18,
            Hexahedron20,
            &[
                0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 16, 17, 18, 19, 12, 13, 14, 15,
            ],
        ),
    ]
};

/// `MIXED`, `NGON_n` and `NFACE_n`.
pub const MIXED: i64 = 20;
pub const NGON: i64 = 22;
pub const NFACE: i64 = 23;

pub fn cell_type(code: i64) -> Option<CellType> {
    TYPES
        .iter()
        .find(|(c, _, _)| *c == code)
        .map(|(_, t, _)| *t)
}

pub fn code(t: CellType) -> Option<i64> {
    TYPES.iter().find(|(_, x, _)| *x == t).map(|(c, _, _)| *c)
}

/// A CGNS-ordered cell's nodes in VTK's order.
pub fn to_vtk(t: CellType, nodes: &mut [usize]) {
    if let Some((_, _, perm)) = TYPES
        .iter()
        .find(|(_, x, _)| *x == t)
        .filter(|(_, _, p)| !p.is_empty())
    {
        let cgns = nodes.to_vec();
        for (k, &p) in perm.iter().enumerate() {
            nodes[k] = cgns[p];
        }
    }
}

/// A VTK-ordered cell's nodes in CGNS's order.
pub fn to_cgns(t: CellType, nodes: &mut [usize]) {
    if let Some((_, _, perm)) = TYPES
        .iter()
        .find(|(_, x, _)| *x == t)
        .filter(|(_, _, p)| !p.is_empty())
    {
        let vtk = nodes.to_vec();
        for (k, &p) in perm.iter().enumerate() {
            nodes[p] = vtk[k];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn permutations_invert() {
        for t in [CellType::Wedge15, CellType::Hexahedron20, CellType::Tetra] {
            let n = t.node_count().expect("fixed");
            let mut v: Vec<usize> = (0..n).collect();
            to_cgns(t, &mut v);
            to_vtk(t, &mut v);
            assert_eq!(v, (0..n).collect::<Vec<_>>(), "{t}");
        }
    }
}
