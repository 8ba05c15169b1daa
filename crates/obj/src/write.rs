//! The OBJ writer: `v` lines, then one `o` per cell set when the sets partition the
//! cells, `f`, `l` and `p` records. A volume mesh writes its boundary surface.

use std::io::Write;

use meshmorph_core::surface::as_surface;
use meshmorph_core::{CellType, FormatError, Mesh};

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
        let corners = b.cell_type().corner_count().unwrap_or(usize::MAX);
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
