//! Writing a [`Mesh`] as SU2, and rewriting an SU2 file's points in place.

use std::collections::BTreeMap;
use std::io::Write;

use meshmorph_core::text::round_trip_real as real;
use meshmorph_core::{CellType, FormatError, Mesh};

use crate::code_of;

fn io(e: std::io::Error) -> FormatError {
    FormatError::Io {
        path: None,
        source: e,
    }
}

/// Write `mesh` as SU2 (see the crate doc); what the writer chose is returned.
pub fn write_su2(mesh: &Mesh, out: &mut dyn Write) -> Result<Vec<String>, FormatError> {
    let dim = mesh.dimension();
    if dim < 2 {
        return Err(FormatError::Unsupported(
            "an SU2 mesh is 2D or 3D, and this mesh has no 2D or 3D cells".into(),
        ));
    }
    let mut notes = Vec::new();
    let mut cell_ref: Vec<(usize, usize)> = Vec::with_capacity(mesh.cell_count());
    for (b, block) in mesh.cells().iter().enumerate() {
        cell_ref.extend((0..block.len()).map(|i| (b, i)));
    }
    let kind = |c: usize| mesh.cells()[cell_ref[c].0].cell_type();
    let mut skipped: BTreeMap<CellType, usize> = BTreeMap::new();
    let mut volume = Vec::new();
    let mut surface = Vec::new();
    for c in 0..cell_ref.len() {
        let t = kind(c);
        let linear = code_of(t).is_some();
        match t.dimension() {
            d if d == dim && linear => volume.push(c),
            d if d + 1 == dim && linear => surface.push(c),
            _ => *skipped.entry(t).or_default() += 1,
        }
    }
    for (t, n) in skipped {
        notes.push(format!("{n} {t} cells not written (SU2 holds linear cells of the mesh's dimension and its boundary)"));
    }
    // Markers: the first cell set holding only boundary cells, else the face group.
    let boundary_only: Vec<(&String, &Vec<usize>)> = mesh
        .cell_sets()
        .iter()
        .filter(|(_, cells)| cells.iter().all(|&c| kind(c).dimension() + 1 == dim))
        .collect();
    let mut set_of = vec![usize::MAX; cell_ref.len()];
    for (s, (_, cells)) in boundary_only.iter().enumerate().rev() {
        for &c in cells.iter() {
            set_of[c] = s;
        }
    }
    let group = [
        "gmsh:physical",
        meshmorph_core::names::PROPERTY_ID,
        meshmorph_core::names::FLUENT_ZONE,
    ]
    .into_iter()
    .find_map(|n| mesh.cell_field(n));
    let mut markers: Vec<(String, Vec<usize>)> = Vec::new();
    for &c in &surface {
        let tag = match set_of[c] {
            usize::MAX => match group {
                Some(f) => format!("group_{}", f.values.get_f64(c) as i64),
                None => "boundary".to_string(),
            },
            s => boundary_only[s].0.clone(),
        };
        match markers.iter_mut().find(|(t, _)| *t == tag) {
            Some((_, list)) => list.push(c),
            None => markers.push((tag, vec![c])),
        }
    }

    let mut w = std::io::BufWriter::with_capacity(1 << 16, out);
    let element = |w: &mut dyn Write, c: usize, index: Option<usize>| -> std::io::Result<()> {
        let (b, i) = cell_ref[c];
        let block = &mesh.cells()[b];
        let mut line = format!("{}", code_of(block.cell_type()).unwrap_or(0));
        for &p in block.cell(i) {
            line.push_str(&format!(" {p}"));
        }
        if let Some(k) = index {
            line.push_str(&format!(" {k}"));
        }
        writeln!(w, "{line}")
    };
    writeln!(
        w,
        "% written by meshmorph\nNDIME= {dim}\nNELEM= {}",
        volume.len()
    )
    .map_err(io)?;
    for (k, &c) in volume.iter().enumerate() {
        element(&mut w, c, Some(k)).map_err(io)?;
    }
    writeln!(w, "NPOIN= {}", mesh.points().len()).map_err(io)?;
    for (k, p) in mesh.points().iter().enumerate() {
        let coords: Vec<String> = p[..dim as usize].iter().map(|&v| real(v)).collect();
        writeln!(w, "{} {k}", coords.join(" ")).map_err(io)?;
    }
    writeln!(w, "NMARK= {}", markers.len()).map_err(io)?;
    for (tag, cells) in &markers {
        writeln!(w, "MARKER_TAG= {tag}\nMARKER_ELEMS= {}", cells.len()).map_err(io)?;
        for &c in cells {
            element(&mut w, c, None).map_err(io)?;
        }
    }
    w.flush().map_err(io)?;
    Ok(notes)
}

/// `data` (an SU2 file) again with its points at `points` (every zone's, in file
/// order): each point line's coordinates rewritten as shortest round-trip text,
/// the index after them and every other line as they were.
pub fn rewrite_points(data: &[u8], points: &[[f64; 3]]) -> Result<Vec<u8>, FormatError> {
    let mut out = Vec::with_capacity(data.len() + data.len() / 4);
    let mut dimension = 3usize;
    let mut left = 0usize;
    let mut next = 0usize;
    for (i, raw) in data.split_inclusive(|&b| b == b'\n').enumerate() {
        let text = raw.trim_ascii();
        let content = match text.iter().position(|&b| b == b'%') {
            Some(p) => &text[..p],
            None => text,
        };
        if left > 0 && !content.is_empty() {
            left -= 1;
            let p = points.get(next).ok_or_else(|| {
                FormatError::at_line(
                    i as u64 + 1,
                    Some("NPOIN".into()),
                    format!("more points in the file than the mesh's {}", points.len()),
                )
            })?;
            next += 1;
            // The tokens after the coordinates (the index) are kept as they were.
            let mut rest = content;
            for _ in 0..dimension {
                rest = rest.trim_ascii_start();
                let end = rest
                    .iter()
                    .position(|b| b.is_ascii_whitespace())
                    .unwrap_or(rest.len());
                rest = &rest[end..];
            }
            let coords: Vec<String> = p[..dimension].iter().map(|&v| real(v)).collect();
            out.extend(coords.join(" ").as_bytes());
            out.extend(rest);
            out.extend(&text[content.len()..]);
            if raw.ends_with(b"\r\n") {
                out.extend(b"\r\n");
            } else if raw.ends_with(b"\n") {
                out.push(b'\n');
            }
            continue;
        }
        out.extend(raw);
        if let Some(eq) = content.iter().position(|&b| b == b'=') {
            let (key, value) = (content[..eq].trim_ascii(), content[eq + 1..].trim_ascii());
            let first = value
                .split(|b| b.is_ascii_whitespace())
                .next()
                .unwrap_or(b"");
            let n = lexical_core::parse::<usize>(first).unwrap_or(0);
            match key {
                b"NDIME" => dimension = n.clamp(2, 3),
                b"NPOIN" => left = n,
                _ => {}
            }
        }
    }
    if next != points.len() {
        return Err(FormatError::Unsupported(format!(
            "the file has {next} points and the mesh {}: not the file's mesh",
            points.len()
        )));
    }
    Ok(out)
}
