//! # meshmorph-obj
//!
//! Wavefront OBJ through tobj (with `f64` positions): faces keep their arity
//! (triangles, quads, polygons), `l` lines and `p` points come as line and vertex
//! cells, and each object or group (`o`, `g`) is a cell set. tobj hands each model
//! its own copy of the positions it uses; identical positions are merged back into
//! shared points. tobj's errors carry no line, so on an error the file is scanned
//! for the first `v` or `f` line that does not parse, and that line is named.
//!
//! The writer is by hand (tobj only reads): `v` lines, then one `o` per cell set
//! when the sets partition the cells, `f`, `l` and `p` records. A volume mesh writes
//! its boundary surface.
//!
//! # References
//! Wavefront Technologies, "Object Files (.obj)", Appendix B1 of the Advanced
//! Visualizer manual.

use std::collections::{BTreeMap, HashMap};
use std::io::Write;

use meshmorph_core::surface::as_surface;
use meshmorph_core::{
    CellBlock, CellType, FormatError, FormatInfo, Input, Mesh, MeshFormat, MeshParts, ReadOptions,
    WriteOptions,
};

/// Read an OBJ file, polygons kept as they are.
pub fn read_obj(data: &[u8]) -> Result<Mesh, FormatError> {
    read_obj_with(data, false)
}

/// Read an OBJ file; with `triangulate`, quads and polygons are split into
/// triangles (tobj's fan from each face's first corner, which suits the convex
/// faces OBJ exporters write).
pub fn read_obj_with(data: &[u8], triangulate: bool) -> Result<Mesh, FormatError> {
    check_element_sizes(data)?;
    let options = tobj::LoadOptions {
        triangulate,
        single_index: false,
        ignore_points: false,
        ignore_lines: false,
    };
    let mut reader = std::io::Cursor::new(data);
    let (models, _) = tobj::load_obj_buf(&mut reader, &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| locate(data, &e.to_string()))?;
    let mut points: Vec<[f64; 3]> = Vec::new();
    let mut seen: HashMap<[u64; 3], usize> = HashMap::new();
    let mut runs: Vec<(CellType, Vec<usize>)> = Vec::new();
    let mut polygons: Vec<usize> = Vec::new();
    let mut polygon_offsets = vec![0];
    let mut sets: BTreeMap<String, Vec<Vec<usize>>> = BTreeMap::new();
    // Cells are grouped by type at the end; remember each one's (type, position).
    let mut order: Vec<(CellType, usize)> = Vec::new();
    for model in &models {
        let m = &model.mesh;
        let local: Vec<usize> = m
            .positions
            .chunks_exact(3)
            .map(|c| {
                let p = [c[0], c[1], c[2]];
                let next = points.len();
                let i = *seen.entry(p.map(|x| (x + 0.0).to_bits())).or_insert(next);
                if i == next {
                    points.push(p);
                }
                i
            })
            .collect();
        let arities: Vec<usize> = if m.face_arities.is_empty() {
            vec![3; m.indices.len() / 3]
        } else {
            m.face_arities.iter().map(|&a| a as usize).collect()
        };
        let mut at = 0;
        for a in arities {
            let nodes: Vec<usize> = m
                .indices
                .get(at..at + a)
                .ok_or_else(|| locate(data, "a face refers past the indices"))?
                .iter()
                .map(|&k| {
                    local
                        .get(k as usize)
                        .copied()
                        .ok_or_else(|| locate(data, "a face refers to a missing vertex"))
                })
                .collect::<Result<_, _>>()?;
            at += a;
            let t = match a {
                1 => CellType::Vertex,
                2 => CellType::Line,
                3 => CellType::Triangle,
                4 => CellType::Quad,
                _ => CellType::Polygon,
            };
            let index = if t == CellType::Polygon {
                polygons.extend(&nodes);
                polygon_offsets.push(polygons.len());
                polygon_offsets.len() - 2
            } else {
                let run = match runs.iter_mut().find(|r| r.0 == t) {
                    Some(r) => r,
                    None => {
                        runs.push((t, Vec::new()));
                        runs.last_mut().ok_or_else(|| locate(data, "internal"))?
                    }
                };
                let n = run.1.len() / a;
                run.1.extend(&nodes);
                n
            };
            order.push((t, index));
            if !model.name.is_empty() && model.name != "unnamed_object" {
                sets.entry(model.name.clone())
                    .or_default()
                    .push(vec![order.len() - 1]);
            }
        }
    }
    // Blocks in a fixed type order; global cell index of each read cell.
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
            let mut m: Vec<usize> = members.into_iter().flatten().map(|k| global[k]).collect();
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

/// Every `f` has three corners or more, every `l` two, every `p` one: tobj takes an
/// empty `f` as a polygon of no corner.
fn check_element_sizes(data: &[u8]) -> Result<(), FormatError> {
    for (n, line) in data.split(|b| *b == b'\n').enumerate() {
        let (least, what) = match line.first() {
            Some(b'f') => (3, "a face"),
            Some(b'l') => (2, "a line"),
            Some(b'p') => (1, "a point element"),
            _ => continue,
        };
        if line.get(1).is_some_and(|b| !b.is_ascii_whitespace()) {
            continue; // another keyword (`fo`, `lod`)
        }
        let corners = line[1..]
            .split(|b| b.is_ascii_whitespace())
            .take_while(|w| !w.starts_with(b"#"))
            .filter(|w| !w.is_empty())
            .count();
        if corners < least {
            return Err(FormatError::at_line(
                n as u64 + 1,
                Some(String::from_utf8_lossy(&line[..1]).into_owned()),
                format!("{what} with {corners} vertices (it needs {least} or more)"),
            ));
        }
    }
    Ok(())
}

/// The first `v` or `f` line that does not parse, named with tobj's message.
fn locate(data: &[u8], message: &str) -> FormatError {
    let text = String::from_utf8_lossy(data);
    let mut vertices = 0usize;
    for (n, line) in text.lines().enumerate() {
        let mut w = line.split_whitespace();
        match w.next() {
            Some("v") => {
                let ok = w.clone().count() >= 3
                    && w.take(3)
                        .all(|x| x.parse::<f64>().is_ok_and(f64::is_finite));
                if !ok {
                    return FormatError::at_line(
                        n as u64 + 1,
                        Some("v".into()),
                        format!("{message}: a vertex needs three finite coordinates"),
                    );
                }
                vertices += 1;
            }
            Some("f") | Some("l") | Some("p") => {
                for item in w {
                    let first = item.split('/').next().unwrap_or("");
                    let ok = first
                        .parse::<i64>()
                        .is_ok_and(|i| i != 0 && i.unsigned_abs() as usize <= vertices);
                    if !ok {
                        return FormatError::at_line(
                            n as u64 + 1,
                            Some("f".into()),
                            format!("{message}: {item:?} is not a vertex defined before"),
                        );
                    }
                }
            }
            _ => {}
        }
    }
    FormatError::at_line(1, Some("OBJ".into()), message.to_string())
}

/// Write an OBJ file (a volume mesh as its boundary surface).
pub fn write_obj(mesh: &Mesh, out: &mut dyn Write) -> Result<(), FormatError> {
    let surface = as_surface(mesh)?;
    let mesh: &Mesh = &surface;
    let mut s = String::with_capacity(mesh.points().len() * 60 + 64);
    s.push_str("# written by meshmorph\n");
    for p in mesh.points() {
        s.push_str(&format!("v {:?} {:?} {:?}\n", p[0], p[1], p[2]));
    }
    // Objects for the cell sets when every cell is in exactly one.
    let n = mesh.cell_count();
    let mut owner: Vec<Option<&str>> = vec![None; n];
    let mut partition = !mesh.cell_sets().is_empty();
    for (name, members) in mesh.cell_sets() {
        for &m in members {
            if owner[m].is_some() {
                partition = false;
            }
            owner[m] = Some(name);
        }
    }
    partition &= owner.iter().all(Option::is_some);
    let mut current: Option<&str> = None;
    let mut cell = 0;
    for b in mesh.cells() {
        let key = match b.cell_type() {
            CellType::Vertex => "p",
            CellType::Line | CellType::Line3 => "l",
            _ => "f",
        };
        let corners = match b.cell_type() {
            CellType::Line3 => 2,
            CellType::Triangle6 => 3,
            CellType::Quad8 | CellType::Quad9 => 4,
            _ => usize::MAX,
        };
        for c in b.iter() {
            if partition && current != owner[cell] {
                current = owner[cell];
                s.push_str(&format!("o {}\n", current.unwrap_or("")));
            }
            s.push_str(key);
            for &i in &c[..corners.min(c.len())] {
                s.push_str(&format!(" {}", i + 1));
            }
            s.push('\n');
            cell += 1;
        }
        if s.len() > 1 << 20 {
            out.write_all(s.as_bytes())?;
            s.clear();
        }
    }
    out.write_all(s.as_bytes())?;
    Ok(())
}

/// The registry entry for OBJ.
pub struct ObjFormat;

static INFO: FormatInfo = FormatInfo {
    name: "obj",
    description: "Wavefront OBJ (faces, lines, points); volume meshes write their boundary",
    extensions: &["obj"],
    can_read: true,
    can_write: true,
    write_options: &[],
    read_options: &[("triangulate", "no (default: polygons kept) or yes")],
    surface_only: true,
};

impl MeshFormat for ObjFormat {
    fn info(&self) -> &FormatInfo {
        &INFO
    }
    fn score(&self, head: &[u8]) -> u8 {
        let text = String::from_utf8_lossy(head);
        if text.lines().any(|l| l.starts_with("v ")) && text.lines().any(|l| l.starts_with("f ")) {
            40
        } else {
            0
        }
    }
    fn read(&self, input: Input<'_>) -> Result<Mesh, FormatError> {
        read_obj(input.data)
    }
    fn read_with(&self, input: Input<'_>, options: &ReadOptions) -> Result<Mesh, FormatError> {
        options.check_known_read(&INFO)?;
        let triangulate = options.choice("triangulate", &["no", "yes"], "no")? == "yes";
        read_obj_with(input.data, triangulate)
    }
    fn write(
        &self,
        mesh: &Mesh,
        out: &mut dyn Write,
        options: &WriteOptions,
    ) -> Result<(), FormatError> {
        options.check_known(&INFO)?;
        write_obj(mesh, out)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn polygons_kept_groups_as_sets_and_a_located_error() {
        let text = b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 1.5 0\no square\nf 1 2 3 4\no roof\nf 4 3 5\n";
        let m = super::read_obj(text).expect("read");
        assert_eq!(m.points().len(), 5);
        assert_eq!(m.cell_count(), 2);
        assert_eq!(m.cell_sets()["square"].len(), 1);
        assert_eq!(m.cell_sets()["roof"].len(), 1);
        let e = super::read_obj(b"v 0 0 0\nv 1 0 0\nf 1 2 9\n")
            .expect_err("bad index")
            .to_string();
        assert!(e.contains("line 3"), "{e}");
    }
}
