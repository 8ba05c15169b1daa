//! Abaqus element types and the cells they are: one table, read both ways.
//!
//! Abaqus numbers the nodes of its continuum, shell and beam elements as VTK does
//! (corners, then mid-side nodes edge by edge), so connectivity passes through.
//! Variants of one shape (reduced integration `R`, hybrid `H`, incompatible modes
//! `I`, modified `M`, ...) read as their shape; the writer takes the name the
//! table marks for the mesh's dimension.

use meshmorph_core::CellType;

/// `(Abaqus type prefix, cell type, written for)`: a type matches a prefix when the
/// rest of its name is letters, perhaps then a `5` after them (`C3D8R`, `C3D8RH`,
/// `S4R5`; not `C3D45`), longer
/// prefixes first where one starts another. The writer takes the prefix marked for
/// the mesh's dimension (`ANY`, `PLANAR` for a 2D mesh, `SPATIAL` for a 3D one).
const TYPES: &[(&str, CellType, Written)] = {
    use CellType::*;
    use Written::*;
    &[
        ("C3D10", Tetra10, Any),
        ("C3D20", Hexahedron20, Any),
        ("C3D15", Wedge15, Any),
        ("C3D4", Tetra, Any),
        ("C3D8", Hexahedron, Any),
        ("C3D6", Wedge, Any),
        ("C3D5", Pyramid, Any),
        ("CPS3", Triangle, Planar),
        ("CPE3", Triangle, No),
        ("CAX3", Triangle, No),
        ("S3", Triangle, Spatial),
        ("M3D3", Triangle, No),
        ("STRI3", Triangle, No),
        ("CPS4", Quad, Planar),
        ("CPE4", Quad, No),
        ("CAX4", Quad, No),
        ("S4", Quad, Spatial),
        ("M3D4", Quad, No),
        ("CPS6", Triangle6, Planar),
        ("CPE6", Triangle6, No),
        ("CAX6", Triangle6, No),
        ("STRI65", Triangle6, Spatial),
        ("S6", Triangle6, No),
        ("CPS8", Quad8, Planar),
        ("CPE8", Quad8, No),
        ("CAX8", Quad8, No),
        ("S8R", Quad8, Spatial),
        ("T3D2", Line, Spatial),
        ("T2D2", Line, Planar),
        ("B31", Line, No),
        ("B21", Line, No),
        ("T3D3", Line3, Spatial),
        ("T2D3", Line3, Planar),
        ("B32", Line3, No),
        ("B22", Line3, No),
    ]
};

/// For which meshes a table entry is the name written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Written {
    Any,
    Planar,
    Spatial,
    No,
}

/// The cell an Abaqus element type is, or `None` for one meshmorph does not model
/// (springs, masses, connectors, user elements).
pub fn cell_type(abaqus: &str) -> Option<CellType> {
    let upper = abaqus.to_ascii_uppercase();
    TYPES.iter().find_map(|(prefix, t, _)| {
        let rest = upper.strip_prefix(prefix)?;
        // Letters (R, H, I, M, T, ...), and shells' five-degree-of-freedom `5`.
        let letters = match rest.strip_suffix('5') {
            Some(l) if !l.is_empty() => l,
            _ => rest,
        };
        letters
            .chars()
            .all(|c| c.is_ascii_alphabetic())
            .then_some(*t)
    })
}

/// The Abaqus type written for a cell type (from [`TYPES`]): solids as C3D*, 2D
/// shapes as plane stress elements in a 2D mesh and shells in a 3D one, lines as
/// trusses.
pub fn abaqus_type(t: CellType, mesh_dimension: u8) -> Option<&'static str> {
    let wanted = if mesh_dimension == 2 {
        Written::Planar
    } else {
        Written::Spatial
    };
    TYPES
        .iter()
        .find(|(_, x, w)| *x == t && (*w == Written::Any || *w == wanted))
        .map(|(name, _, _)| *name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variants_read_as_their_shape_and_written_names_read_back() {
        assert_eq!(cell_type("c3d8r"), Some(CellType::Hexahedron));
        assert_eq!(cell_type("C3D10M"), Some(CellType::Tetra10));
        assert_eq!(cell_type("S4R"), Some(CellType::Quad));
        assert_eq!(cell_type("S4R5"), Some(CellType::Quad));
        assert_eq!(cell_type("C3D45"), None);
        assert_eq!(cell_type("SPRINGA"), None);
        for (_, t, _) in TYPES {
            for dim in [2, 3] {
                let name = abaqus_type(*t, dim).expect("written");
                assert_eq!(cell_type(name), Some(*t), "{name}");
            }
        }
    }
}
