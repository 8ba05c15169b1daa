//! The OBJ reader: one pass over the lines (`\` joins a line to the next), `v`
//! records as points in file order, `f`, `l` and `p` as cells, `o` and `g` as cell
//! sets; every other keyword (`vt`, `vn`, `usemtl`, `s`, ...) is skipped.

use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap};

use meshmorph_core::{CellBlock, CellType, FormatError, Mesh, MeshParts};

/// How to read an OBJ file.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ObjReadOptions {
    /// Split quads and polygons into triangles, fanned from each face's first
    /// corner (which suits the convex faces OBJ exporters write).
    pub triangulate: bool,
    /// Merge vertices at the same position into one point (first one kept).
    pub merge: bool,
}

/// Read an OBJ file: polygons kept as they are, every `v` its own point.
pub fn read_obj(data: &[u8]) -> Result<Mesh, FormatError> {
    read_obj_with(data, ObjReadOptions::default())
}

/// Read an OBJ file with options.
pub fn read_obj_with(data: &[u8], options: ObjReadOptions) -> Result<Mesh, FormatError> {
    let mut r = Reader::default();
    let mut line_no = 0u64;
    let mut rest = data;
    while !rest.is_empty() {
        let first = line_no + 1;
        let (line, lines) = logical_line(&mut rest);
        line_no += lines;
        r.line(&line, first, options.triangulate)?;
    }
    r.finish(options.merge)
}

/// The next line, continuations (`\` before the end of line) joined, and how many
/// physical lines it took.
fn logical_line<'a>(rest: &mut &'a [u8]) -> (Cow<'a, [u8]>, u64) {
    let mut joined: Option<Vec<u8>> = None;
    let mut lines = 0;
    loop {
        let end = rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
        let mut line = &rest[..end];
        *rest = rest.get(end + 1..).unwrap_or(&[]);
        lines += 1;
        if line.last() == Some(&b'\r') {
            line = &line[..line.len() - 1];
        }
        let continued = line.last() == Some(&b'\\') && !rest.is_empty();
        if continued {
            line = &line[..line.len() - 1];
        }
        match (&mut joined, continued) {
            (None, false) => return (Cow::Borrowed(line), lines),
            (None, true) => joined = Some(line.to_vec()),
            (Some(j), _) => {
                j.push(b' ');
                j.extend_from_slice(line);
                if !continued {
                    break;
                }
            }
        }
    }
    (Cow::Owned(joined.unwrap_or_default()), lines)
}

#[derive(Default)]
struct Reader {
    points: Vec<[f64; 3]>,
    /// Connectivity of the fixed-size cells by type, in the order types are met.
    runs: Vec<(CellType, Vec<usize>)>,
    polygons: Vec<usize>,
    polygon_offsets: Vec<usize>,
    /// Each cell read, as (type, index among its type's cells).
    order: Vec<(CellType, usize)>,
    /// Cell sets, as positions in `order`.
    sets: BTreeMap<String, Vec<usize>>,
    group: Option<String>,
    nodes: Vec<usize>,
}

fn words(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(u8::is_ascii_whitespace)
        .filter(|w| !w.is_empty())
        .take_while(|w| !w.starts_with(b"#"))
}

fn text(w: &[u8]) -> Cow<'_, str> {
    String::from_utf8_lossy(w)
}

impl Reader {
    fn line(&mut self, line: &[u8], at: u64, triangulate: bool) -> Result<(), FormatError> {
        let mut w = words(line);
        let Some(keyword) = w.next() else {
            return Ok(());
        };
        let error = |message: String| FormatError::at_line(at, Some(text(keyword).into()), message);
        match keyword {
            b"v" => {
                let mut p = [0.0; 3];
                for x in p.iter_mut() {
                    *x = w
                        .next()
                        .and_then(|t| std::str::from_utf8(t).ok()?.parse::<f64>().ok())
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| error("a vertex needs three finite coordinates".into()))?;
                }
                self.points.push(p);
            }
            b"f" | b"l" | b"p" => {
                let (least, what) = match keyword {
                    b"f" => (3, "a face"),
                    b"l" => (2, "a line"),
                    _ => (1, "a point element"),
                };
                self.nodes.clear();
                for item in w {
                    let index = item.split(|&b| b == b'/').next().unwrap_or(b"");
                    let count = self.points.len() as i64;
                    let resolved = std::str::from_utf8(index)
                        .ok()
                        .and_then(|t| t.parse::<i64>().ok())
                        .map(|i| if i < 0 { count + i } else { i - 1 })
                        .filter(|i| (0..count).contains(i))
                        .ok_or_else(|| {
                            error(format!("{:?} is not a vertex defined before", text(item)))
                        })?;
                    self.nodes.push(resolved as usize);
                }
                let n = self.nodes.len();
                if n < least {
                    return Err(error(format!(
                        "{what} with {n} vertices (it needs {least} or more)"
                    )));
                }
                let nodes = std::mem::take(&mut self.nodes);
                match keyword {
                    b"f" if triangulate && n > 3 => {
                        for k in 1..n - 1 {
                            self.cell(CellType::Triangle, &[nodes[0], nodes[k], nodes[k + 1]]);
                        }
                    }
                    b"f" => {
                        let t = match n {
                            3 => CellType::Triangle,
                            4 => CellType::Quad,
                            _ => CellType::Polygon,
                        };
                        self.cell(t, &nodes);
                    }
                    b"l" => {
                        for pair in nodes.windows(2) {
                            self.cell(CellType::Line, pair);
                        }
                    }
                    _ => {
                        for &v in &nodes {
                            self.cell(CellType::Vertex, &[v]);
                        }
                    }
                }
                self.nodes = nodes;
            }
            b"o" | b"g" => {
                let name: Vec<&[u8]> = w.collect();
                let name = text(&name.join(&b' ')).into_owned();
                self.group = (!name.is_empty()).then_some(name);
            }
            _ => {}
        }
        Ok(())
    }

    fn cell(&mut self, t: CellType, nodes: &[usize]) {
        let index = if t == CellType::Polygon {
            if self.polygon_offsets.is_empty() {
                self.polygon_offsets.push(0);
            }
            self.polygons.extend_from_slice(nodes);
            self.polygon_offsets.push(self.polygons.len());
            self.polygon_offsets.len() - 2
        } else {
            let k = match self.runs.iter().position(|r| r.0 == t) {
                Some(k) => k,
                None => {
                    self.runs.push((t, Vec::new()));
                    self.runs.len() - 1
                }
            };
            let run = &mut self.runs[k].1;
            run.extend_from_slice(nodes);
            run.len() / nodes.len() - 1
        };
        if let Some(g) = &self.group {
            self.sets
                .entry(g.clone())
                .or_default()
                .push(self.order.len());
        }
        self.order.push((t, index));
    }

    fn finish(self, merge: bool) -> Result<Mesh, FormatError> {
        let Reader {
            mut points,
            mut runs,
            mut polygons,
            polygon_offsets,
            order,
            sets,
            ..
        } = self;
        if merge {
            let mut seen: HashMap<[u64; 3], usize> = HashMap::new();
            let mut kept = Vec::new();
            let map: Vec<usize> = points
                .iter()
                .map(|p| {
                    *seen
                        .entry(p.map(|x| (x + 0.0).to_bits()))
                        .or_insert_with(|| {
                            kept.push(*p);
                            kept.len() - 1
                        })
                })
                .collect();
            points = kept;
            for n in runs
                .iter_mut()
                .flat_map(|r| r.1.iter_mut())
                .chain(polygons.iter_mut())
            {
                *n = map[*n];
            }
        }
        // Blocks by type, in the order types were met; each read cell's index.
        let mut cells = Vec::new();
        let mut start: HashMap<CellType, usize> = HashMap::new();
        let mut total = 0;
        for (t, conn) in runs {
            let n = conn.len() / t.node_count().unwrap_or(1);
            start.insert(t, total);
            total += n;
            cells.push(CellBlock::new(t, conn)?);
        }
        if polygon_offsets.len() > 1 {
            start.insert(CellType::Polygon, total);
            cells.push(CellBlock::polygons(polygons, polygon_offsets)?);
        }
        let global: Vec<usize> = order
            .iter()
            .map(|(t, i)| start.get(t).copied().unwrap_or(0) + i)
            .collect();
        let cell_sets = sets
            .into_iter()
            .map(|(name, members)| {
                let mut m: Vec<usize> = members.into_iter().map(|k| global[k]).collect();
                m.sort_unstable();
                (name, m)
            })
            .collect();
        Ok(Mesh::try_new(MeshParts {
            points,
            cells,
            cell_sets,
            ..MeshParts::default()
        })?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn polygons_kept_groups_as_sets_and_a_located_error() {
        let text = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 1.5 0\no square\nf 1 2 3 4\no roof\nf 4 3 5\n";
        let m = read_obj(text).expect("read");
        assert_eq!(m.points().len(), 5);
        assert_eq!(m.cell_count(), 2);
        assert_eq!(m.cell_sets()["square"].len(), 1);
        assert_eq!(m.cell_sets()["roof"].len(), 1);
        let e = read_obj(b"v 0 0 0\nv 1 0 0\nf 1 2 9\n")
            .expect_err("bad index")
            .to_string();
        assert!(e.contains("line 3"), "{e}");
    }

    /// Issue 17: a seam (two `v` records at one position) stays two points, in file
    /// order, unless `merge` asks otherwise; negative indices, continuations,
    /// texture and normal indices, polylines and point elements.
    #[test]
    fn every_vertex_record_is_a_point_of_its_own() {
        let text = b"# seam\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 1 0 0\nv 2 0 0\nv 2 1 0\nvt 0 0\n\
g left\nf 1/1 2/1 3/1\ng right\nf -3//1 -2//1 \\\n -1//1\nl 1 2 5\np 3 6\n";
        let m = read_obj(text).expect("read");
        assert_eq!(m.points().len(), 6);
        assert_eq!(m.points()[3], [1.0, 0.0, 0.0]);
        let tri = &m.cells()[0];
        assert_eq!(tri.cell(0), &[0, 1, 2]);
        assert_eq!(tri.cell(1), &[3, 4, 5]);
        let counts = m.cell_counts();
        assert_eq!(counts[&CellType::Line], 2);
        assert_eq!(counts[&CellType::Vertex], 2);
        assert_eq!(m.cell_sets()["left"], vec![0]);
        assert_eq!(m.cell_sets()["right"].len(), 5);
        let merged = read_obj_with(
            text,
            ObjReadOptions {
                merge: true,
                ..Default::default()
            },
        )
        .expect("merged");
        assert_eq!(merged.points().len(), 5);
        assert_eq!(merged.cells()[0].cell(1), &[1, 3, 4]);
        let e = read_obj(b"v 0 0 nan\n").expect_err("nan").to_string();
        assert!(e.contains("line 1") && e.contains("finite"), "{e}");
        let e = read_obj(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n")
            .expect_err("two corners")
            .to_string();
        assert!(e.contains("line 4") && e.contains("3 or more"), "{e}");
    }
}
