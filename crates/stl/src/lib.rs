//! # meshmorph-stl
//!
//! STL, ASCII and binary, read and written. STL stores each triangle's three
//! corners on their own; reading merges coincident corners into shared points
//! (exactly by default, or within a distance with [`read_stl`]'s `tolerance`), so
//! the mesh is connected. ASCII files with several `solid`s give a cell set per
//! solid. Writing a volume mesh writes its boundary surface
//! (`meshmorph_core::surface`), triangulated.
//!
//! Written by hand rather than with stl_io: stl_io parses ASCII coordinates into
//! `f32` (ASCII STL often carries more digits) and its errors carry no line or byte
//! offset, which every meshmorph reader must give.
//!
//! # References
//! The STL format as described by 3D Systems' "StereoLithography Interface
//! Specification" (1989): 80-byte header, u32 count, 50 bytes a triangle.

use std::collections::{BTreeMap, HashMap};
use std::io::Write;

use meshmorph_core::surface::{as_surface, triangles};
use meshmorph_core::{
    CellBlock, CellType, FormatError, FormatInfo, Input, Mesh, MeshFormat, MeshParts, ReadOptions,
    WriteOptions,
};

/// Corner positions to shared points.
struct Merger {
    tolerance: f64,
    exact: HashMap<[u64; 3], usize>,
    grid: HashMap<[i64; 3], Vec<usize>>,
    points: Vec<[f64; 3]>,
}

impl Merger {
    fn new(tolerance: f64) -> Self {
        Merger {
            tolerance,
            exact: HashMap::new(),
            grid: HashMap::new(),
            points: Vec::new(),
        }
    }

    fn add(&mut self, p: [f64; 3]) -> usize {
        if self.tolerance <= 0.0 {
            let key = p.map(|x| (x + 0.0).to_bits());
            let next = self.points.len();
            let i = *self.exact.entry(key).or_insert(next);
            if i == next {
                self.points.push(p);
            }
            return i;
        }
        let cell = p.map(|x| (x / self.tolerance).floor() as i64);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    // Huge coordinates saturate the cell index: neighbours must too.
                    let key = [
                        cell[0].saturating_add(dx),
                        cell[1].saturating_add(dy),
                        cell[2].saturating_add(dz),
                    ];
                    if let Some(list) = self.grid.get(&key) {
                        for &i in list {
                            let q = self.points[i];
                            let d2 = (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>();
                            if d2 <= self.tolerance * self.tolerance {
                                return i;
                            }
                        }
                    }
                }
            }
        }
        let i = self.points.len();
        self.points.push(p);
        self.grid.entry(cell).or_default().push(i);
        i
    }
}

fn err_line(data: &[u8], pos: usize, message: impl Into<String>) -> FormatError {
    let line = 1 + data[..pos.min(data.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count() as u64;
    let mut e = FormatError::at_line(line, Some("STL".into()), message);
    if let FormatError::Parse { location, .. } = &mut e {
        location.byte_offset = Some(pos as u64);
    }
    e
}

/// Read an STL file, merging corners closer than `tolerance` (0: identical only).
pub fn read_stl(data: &[u8], tolerance: f64) -> Result<Mesh, FormatError> {
    let binary_size = |n: u32| 84u64 + 50 * u64::from(n);
    let count = data
        .get(80..84)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
    let ascii = data.trim_ascii_start().starts_with(b"solid");
    let binary = matches!(count, Some(n) if binary_size(n) == data.len() as u64);
    let mut merger = Merger::new(tolerance);
    let mut conn = Vec::new();
    let mut sets: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    if binary || !ascii {
        let n = count.ok_or_else(|| {
            FormatError::at_byte(
                data.len() as u64,
                Some("STL header".into()),
                "shorter than an STL header (84 bytes)",
            )
        })?;
        if binary_size(n) != data.len() as u64 {
            return Err(FormatError::at_byte(
                80,
                Some("STL header".into()),
                format!(
                    "a binary STL of {n} triangles has {} bytes, this file {}",
                    binary_size(n),
                    data.len()
                ),
            ));
        }
        for t in 0..n as usize {
            let at = 84 + 50 * t + 12;
            for v in 0..3 {
                let mut p = [0.0; 3];
                for (k, slot) in p.iter_mut().enumerate() {
                    let o = at + 12 * v + 4 * k;
                    *slot = f64::from(f32::from_le_bytes([
                        data[o],
                        data[o + 1],
                        data[o + 2],
                        data[o + 3],
                    ]));
                }
                if !p.iter().all(|x| x.is_finite()) {
                    return Err(FormatError::at_byte(
                        (at + 12 * v) as u64,
                        Some(format!("triangle {t}")),
                        "a corner is not finite",
                    ));
                }
                conn.push(merger.add(p));
            }
        }
    } else {
        let text = String::from_utf8_lossy(data);
        let mut solid: Option<String> = None;
        // Whether the last `solid` was closed by its `endsolid`.
        let mut closed = false;
        let mut pos = 0usize;
        let mut corners: Vec<usize> = Vec::with_capacity(3);
        for line in text.split_inclusive('\n') {
            let start = pos;
            pos += line.len();
            let mut words = line.split_whitespace();
            let Some(key) = words.next() else { continue };
            match key.to_ascii_lowercase().as_str() {
                "solid" => {
                    solid = Some(words.collect::<Vec<_>>().join(" "));
                    closed = false;
                }
                "endsolid" => closed = true,
                "vertex" => {
                    let mut p = [0.0; 3];
                    for slot in p.iter_mut() {
                        let w = words.next().ok_or_else(|| {
                            err_line(data, start, "a vertex needs three coordinates")
                        })?;
                        *slot = lexical_core::parse::<f64>(w.as_bytes())
                            .ok()
                            .filter(|x: &f64| x.is_finite())
                            .ok_or_else(|| {
                                err_line(data, start, format!("not a finite number: {w:?}"))
                            })?;
                    }
                    corners.push(merger.add(p));
                }
                "endloop" => {
                    if corners.len() != 3 {
                        return Err(err_line(
                            data,
                            start,
                            format!("a facet has {} vertices, not 3", corners.len()),
                        ));
                    }
                    if let Some(name) = solid.as_ref().filter(|n| !n.is_empty()) {
                        sets.entry(name.clone()).or_default().push(conn.len() / 3);
                    }
                    conn.append(&mut corners);
                }
                "facet" | "outer" | "endfacet" => {}
                other => return Err(err_line(data, start, format!("unexpected {other:?}"))),
            }
        }
        if !corners.is_empty() {
            return Err(err_line(data, data.len(), "the file ends inside a facet"));
        }
        if solid.is_none() {
            return Err(err_line(data, 0, "no 'solid' line"));
        }
        if !closed {
            return Err(err_line(
                data,
                data.len(),
                "the file ends without 'endsolid': was it cut short?",
            ));
        }
    }
    let cells = if conn.is_empty() {
        Vec::new()
    } else {
        vec![CellBlock::new(CellType::Triangle, conn)?]
    };
    Ok(Mesh::try_new(MeshParts {
        points: merger.points,
        cells,
        cell_sets: sets,
        ..MeshParts::default()
    })?)
}

fn normal(a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> [f64; 3] {
    let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
    let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
    let n = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if l > 0.0 {
        n.map(|x| x / l)
    } else {
        [0.0; 3]
    }
}

/// Write the triangles of a mesh (its boundary surface when it has 3D cells).
pub fn write_stl(mesh: &Mesh, out: &mut dyn Write, binary: bool) -> Result<(), FormatError> {
    let surface = as_surface(mesh)?;
    let mesh: &Mesh = &surface;
    let tris = triangles(mesh);
    let p = mesh.points();
    if binary {
        let mut header = [0u8; 80];
        let text = b"meshmorph binary STL";
        header[..text.len()].copy_from_slice(text);
        out.write_all(&header)?;
        let n = u32::try_from(tris.len()).map_err(|_| {
            FormatError::Unsupported("more triangles than binary STL can count".into())
        })?;
        out.write_all(&n.to_le_bytes())?;
        let mut rec = [0u8; 50];
        for t in &tris {
            let values = normal(p[t[0]], p[t[1]], p[t[2]])
                .into_iter()
                .chain(t.iter().flat_map(|&i| p[i]));
            for (k, v) in values.enumerate() {
                rec[4 * k..4 * k + 4].copy_from_slice(&(v as f32).to_le_bytes());
            }
            out.write_all(&rec)?;
        }
        return Ok(());
    }
    let mut s = String::with_capacity(tris.len() * 200 + 64);
    s.push_str("solid meshmorph\n");
    for t in &tris {
        let n = normal(p[t[0]], p[t[1]], p[t[2]]);
        s.push_str(&format!(
            "  facet normal {:e} {:e} {:e}\n    outer loop\n",
            n[0], n[1], n[2]
        ));
        for &i in t {
            s.push_str(&format!(
                "      vertex {:e} {:e} {:e}\n",
                p[i][0], p[i][1], p[i][2]
            ));
        }
        s.push_str("    endloop\n  endfacet\n");
        if s.len() > 1 << 20 {
            out.write_all(s.as_bytes())?;
            s.clear();
        }
    }
    s.push_str("endsolid meshmorph\n");
    out.write_all(s.as_bytes())?;
    Ok(())
}

/// The registry entry for STL.
pub struct StlFormat;

static INFO: FormatInfo = FormatInfo {
    name: "stl",
    description: "STL triangles (ASCII and binary); volume meshes write their boundary",
    extensions: &["stl"],
    can_read: true,
    can_write: true,
    write_options: &[("format", "binary (default) or ascii")],
    read_options: &[(
        "tolerance",
        "merge corners closer than this distance (default 0: identical corners only)",
    )],
    surface_only: true,
};

impl MeshFormat for StlFormat {
    fn info(&self) -> &FormatInfo {
        &INFO
    }
    fn score(&self, head: &[u8]) -> u8 {
        if head.trim_ascii_start().starts_with(b"solid") {
            50
        } else {
            0
        }
    }
    fn read(&self, input: Input<'_>) -> Result<Mesh, FormatError> {
        read_stl(input.data, 0.0)
    }
    fn read_with(&self, input: Input<'_>, options: &ReadOptions) -> Result<Mesh, FormatError> {
        options.check_known_read(&INFO)?;
        read_stl(input.data, options.non_negative("tolerance", 0.0)?)
    }
    fn write(
        &self,
        mesh: &Mesh,
        out: &mut dyn Write,
        options: &WriteOptions,
    ) -> Result<(), FormatError> {
        options.check_known(&INFO)?;
        let binary = options.choice("format", &["binary", "ascii"], "binary")? == "binary";
        write_stl(mesh, out, binary)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn merges_shared_corners_and_within_a_tolerance() {
        let text = b"solid two\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nfacet normal 0 0 1\nouter loop\nvertex 1 0 0\nvertex 1 1 0\nvertex 0 1.0000001 0\nendloop\nendfacet\nendsolid two\n";
        let exact = read_stl(text, 0.0).expect("read");
        assert_eq!(exact.points().len(), 5);
        assert_eq!(exact.cell_sets()["two"], vec![0, 1]);
        let merged = read_stl(text, 1e-6).expect("read");
        assert_eq!(merged.points().len(), 4);
        assert_eq!(merged.cells()[0].cell(1), &[1, 3, 2]);
    }

    /// Found by cargo fuzz: a corner near f64's limit, merged with a tolerance,
    /// overflowed the grid cell index.
    #[test]
    fn regression_fuzz_huge_coordinate_with_a_tolerance() {
        let text = b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 1e308 -1e308 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid\n";
        assert_eq!(read_stl(text, 1e-3).expect("read").points().len(), 3);
    }

    #[test]
    fn binary_round_trip_and_bad_sizes() {
        let m = read_stl(b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid\n", 0.0).expect("read");
        let mut bin = Vec::new();
        write_stl(&m, &mut bin, true).expect("write");
        assert_eq!(bin.len(), 84 + 50);
        let back = read_stl(&bin, 0.0).expect("read binary");
        assert_eq!(back.points(), m.points());
        assert!(read_stl(&bin[..100], 0.0).is_err());
        assert!(read_stl(b"solid x\nvertex 1 2\n", 0.0).is_err());
    }
}
