//! POLYDATA's four cell sections (verts, lines, polys, strips) to and from the
//! unstructured layout. Poly-vertices and poly-lines are split into vertices and
//! segments and triangle strips into triangles, since the model has no such cells;
//! cell data is then repeated for each piece.

use meshmorph_core::CellType;

use crate::grid::VtkCells;

/// One section: `cells + 1` offsets and connectivity.
#[derive(Debug, Clone, Default)]
pub struct PolySection {
    pub offsets: Vec<usize>,
    pub connectivity: Vec<usize>,
}

impl PolySection {
    pub fn from_offsets(offsets: Vec<usize>, connectivity: Vec<usize>) -> Self {
        PolySection {
            offsets,
            connectivity,
        }
    }

    fn cells(&self) -> impl Iterator<Item = &[usize]> + '_ {
        self.offsets
            .windows(2)
            .map(move |w| self.connectivity.get(w[0]..w[1]).unwrap_or(&[]))
    }
}

#[derive(Debug, Clone, Default)]
pub struct PolySections {
    pub verts: Option<PolySection>,
    pub lines: Option<PolySection>,
    pub polys: Option<PolySection>,
    pub strips: Option<PolySection>,
}

impl PolySections {
    /// Unstructured cells, with `source[i]` the polydata cell each came from, and
    /// a note of the cells split (`None` when none was).
    pub fn into_cells_with_source(self) -> Result<(VtkCells, Vec<usize>, Option<String>), String> {
        let mut out = VtkCells {
            offsets: vec![0],
            ..VtkCells::default()
        };
        let mut source = Vec::new();
        let mut index = 0usize;
        // (cells split, pieces) of poly-vertices, poly-lines and strips.
        let mut split = [(0usize, 0usize); 3];
        let push = |out: &mut VtkCells,
                    t: CellType,
                    nodes: &[usize],
                    src: usize,
                    source: &mut Vec<usize>| {
            out.types.push(t.vtk_id());
            out.connectivity.extend_from_slice(nodes);
            out.offsets.push(out.connectivity.len());
            source.push(src);
        };
        if let Some(s) = &self.verts {
            for c in s.cells() {
                for &p in c {
                    push(&mut out, CellType::Vertex, &[p], index, &mut source);
                }
                if c.len() > 1 {
                    split[0] = (split[0].0 + 1, split[0].1 + c.len());
                }
                index += 1;
            }
        }
        if let Some(s) = &self.lines {
            for c in s.cells() {
                for w in c.windows(2) {
                    push(&mut out, CellType::Line, w, index, &mut source);
                }
                if c.len() > 2 {
                    split[1] = (split[1].0 + 1, split[1].1 + c.len() - 1);
                }
                index += 1;
            }
        }
        if let Some(s) = &self.polys {
            for c in s.cells() {
                let t = match c.len() {
                    0..=2 => return Err(format!("polygon {index} has {} points", c.len())),
                    3 => CellType::Triangle,
                    4 => CellType::Quad,
                    _ => CellType::Polygon,
                };
                push(&mut out, t, c, index, &mut source);
                index += 1;
            }
        }
        if let Some(s) = &self.strips {
            for c in s.cells() {
                for k in 0..c.len().saturating_sub(2) {
                    let tri = if k % 2 == 0 {
                        [c[k], c[k + 1], c[k + 2]]
                    } else {
                        [c[k + 1], c[k], c[k + 2]]
                    };
                    push(&mut out, CellType::Triangle, &tri, index, &mut source);
                }
                split[2] = (split[2].0 + 1, split[2].1 + c.len().saturating_sub(2));
                index += 1;
            }
        }
        let note = crate::grid::composite_note(&[
            ("poly-vertex", split[0].0, "vertex cells", split[0].1),
            ("poly-line", split[1].0, "lines", split[1].1),
            ("triangle strip", split[2].0, "triangles", split[2].1),
        ]);
        Ok((out, source, note))
    }

    pub fn into_cells(self) -> Result<VtkCells, String> {
        self.into_cells_with_source().map(|(c, _, _)| c)
    }
}
