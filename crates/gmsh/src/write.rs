//! Writing `.msh` 4.1 and 2.2, ASCII and binary.
//!
//! Entities come from the `gmsh:geometrical` and `gmsh:physical` cell fields when
//! the mesh has them (a mesh read from Gmsh), else one entity per cell block.
//! Physical names come from the cell sets whose cells all carry one physical tag.
//! A mesh without `gmsh:physical` (from Fluent, Nastran, VTK) has its cell sets as
//! physical groups: each set, in name order, whose cells share one dimension and
//! are in no earlier set, is a group tagged by its position.
//! All nodes go in one block, of the first entity of the highest dimension.

use std::collections::BTreeMap;
use std::io::Write;

use meshmorph_core::{FormatError, Mesh};

use crate::{by_cell, GEOMETRICAL, PHYSICAL};

struct Block<'a> {
    dim: i32,
    entity: i32,
    physical: i32,
    gmsh_type: i32,
    order: Option<&'static [usize]>,
    cells: Vec<(u64, &'a [usize])>,
}

fn field_i64(mesh: &Mesh, name: &str) -> Option<Vec<i64>> {
    let f = mesh.cell_field(name)?;
    (f.components == 1).then(|| {
        (0..f.entities())
            .map(|i| f.values.get_f64(i) as i64)
            .collect()
    })
}

/// Blocks of (entity, element type), in cell order; `phys` is each cell's
/// physical tag.
fn blocks<'a>(mesh: &'a Mesh, phys: &Option<Vec<i64>>) -> Result<Vec<Block<'a>>, FormatError> {
    let geo = field_i64(mesh, GEOMETRICAL);
    let ids = mesh.element_ids();
    if ids.as_ref().is_some_and(|ids| ids.contains(&0)) {
        // Gmsh drops such an element without a word when it reads the file.
        return Err(FormatError::Unsupported(
            "Gmsh element tags must be positive, and this mesh has an element 0".into(),
        ));
    }
    let mut out: Vec<Block> = Vec::new();
    let mut cell = 0usize;
    for (b, block) in mesh.cells().iter().enumerate() {
        let et = by_cell(block.cell_type()).ok_or_else(|| {
            FormatError::Unsupported(format!(
                "Gmsh has no element type for {} cells",
                block.cell_type()
            ))
        })?;
        let dim = i32::from(block.cell_type().dimension());
        for nodes in block.iter() {
            let entity = geo.as_ref().map_or(b as i32 + 1, |g| g[cell] as i32);
            let physical = phys.as_ref().map_or(0, |p| p[cell] as i32);
            let id = ids.as_ref().map_or(cell as u64 + 1, |ids| ids[cell]);
            match out.last_mut() {
                Some(last)
                    if last.entity == entity
                        && last.dim == dim
                        && last.gmsh_type == et.gmsh
                        && last.physical == physical =>
                {
                    last.cells.push((id, nodes))
                }
                _ => out.push(Block {
                    dim,
                    entity,
                    physical,
                    gmsh_type: et.gmsh,
                    order: et.order,
                    cells: vec![(id, nodes)],
                }),
            }
            cell += 1;
        }
    }
    Ok(out)
}

/// A physical group's dimension, tag and name.
type PhysicalName = (i32, i32, String);

/// Each cell's physical tag and the physical names, `(dimension, tag, name)`:
/// from `gmsh:physical` and the sets whose cells share one tag (and dimension), or,
/// without that field, from the cell sets (see the module doc).
fn physical_tags(mesh: &Mesh) -> (Option<Vec<i64>>, Vec<PhysicalName>) {
    let mut dims = Vec::with_capacity(mesh.cell_count());
    for b in mesh.cells() {
        dims.extend(std::iter::repeat_n(
            i32::from(b.cell_type().dimension()),
            b.len(),
        ));
    }
    let Some(phys) = field_i64(mesh, PHYSICAL) else {
        if mesh.cell_sets().is_empty() {
            return (None, Vec::new());
        }
        let mut tags = vec![0i64; mesh.cell_count()];
        let mut names = Vec::new();
        for (name, members) in mesh.cell_sets() {
            let Some(&first) = members.first() else {
                continue;
            };
            let d = dims[first];
            if members.iter().all(|&m| tags[m] == 0 && dims[m] == d) {
                let tag = names.len() as i64 + 1;
                for &m in members {
                    tags[m] = tag;
                }
                names.push((d, tag as i32, name.clone()));
            }
        }
        return (Some(tags), names);
    };
    let mut out = Vec::new();
    for (name, members) in mesh.cell_sets() {
        let Some(&first) = members.first() else {
            continue;
        };
        let (p, d) = (phys[first], dims[first]);
        if p != 0
            && members.iter().all(|&m| phys[m] == p && dims[m] == d)
            && !name.starts_with("gmsh_physical_")
        {
            out.push((d, p as i32, name.clone()));
        }
    }
    (Some(phys), out)
}

/// Gmsh node order from VTK's: `gmsh[order[k]] = vtk[k]`.
fn gmsh_nodes(order: Option<&[usize]>, vtk: &[usize], ids: &[u64], out: &mut Vec<u64>) {
    out.clear();
    out.resize(vtk.len(), 0);
    for (k, &p) in vtk.iter().enumerate() {
        let slot = order.map_or(k, |o| o[k]);
        out[slot] = ids[p];
    }
}

struct Out<'a> {
    w: &'a mut dyn Write,
    binary: bool,
}

impl Out<'_> {
    fn size(&mut self, v: u64) -> std::io::Result<()> {
        if self.binary {
            self.w.write_all(&v.to_le_bytes())
        } else {
            write!(self.w, "{v} ")
        }
    }
    fn int(&mut self, v: i32) -> std::io::Result<()> {
        if self.binary {
            self.w.write_all(&v.to_le_bytes())
        } else {
            write!(self.w, "{v} ")
        }
    }
    fn real(&mut self, v: f64) -> std::io::Result<()> {
        if self.binary {
            self.w.write_all(&v.to_le_bytes())
        } else {
            write!(self.w, "{v:?} ")
        }
    }
    fn end_line(&mut self) -> std::io::Result<()> {
        if self.binary {
            Ok(())
        } else {
            writeln!(self.w)
        }
    }
}

/// Write a mesh as `.msh` 4.1 (or 2.2 with `v22`), ASCII or binary.
pub fn write_msh(
    mesh: &Mesh,
    w: &mut dyn Write,
    v22: bool,
    binary: bool,
) -> Result<(), FormatError> {
    let (phys, names) = physical_tags(mesh);
    let blocks = blocks(mesh, &phys)?;
    let ids: Vec<u64> = match mesh.point_ids() {
        Some(ids) => ids.to_vec(),
        None => (1..=mesh.points().len() as u64).collect(),
    };
    if ids.contains(&0) {
        return Err(FormatError::Unsupported(
            "Gmsh node tags must be positive".into(),
        ));
    }
    writeln!(
        w,
        "$MeshFormat\n{} {} 8",
        if v22 { "2.2" } else { "4.1" },
        u8::from(binary)
    )?;
    if binary {
        w.write_all(&1i32.to_le_bytes())?;
        writeln!(w)?;
    }
    writeln!(w, "$EndMeshFormat")?;

    if !names.is_empty() {
        writeln!(w, "$PhysicalNames\n{}", names.len())?;
        for (d, p, n) in &names {
            writeln!(w, "{d} {p} \"{n}\"")?;
        }
        writeln!(w, "$EndPhysicalNames")?;
    }
    let mut out = Out { w, binary };
    if v22 {
        write22(&mut out, mesh, &ids, &blocks)?;
    } else {
        write41(&mut out, mesh, &ids, &blocks)?;
    }
    Ok(())
}

fn write22(o: &mut Out, mesh: &Mesh, ids: &[u64], blocks: &[Block]) -> Result<(), FormatError> {
    let narrow = |v: u64| {
        i32::try_from(v).map_err(|_| {
            FormatError::Unsupported(format!("tag {v} does not fit Gmsh 2.2's 32-bit integers"))
        })
    };
    writeln!(o.w, "$Nodes\n{}", mesh.points().len())?;
    for (p, &id) in mesh.points().iter().zip(ids) {
        if o.binary {
            o.int(narrow(id)?)?;
            for &x in p {
                o.real(x)?;
            }
        } else {
            writeln!(o.w, "{id} {:?} {:?} {:?}", p[0], p[1], p[2])?;
        }
    }
    if o.binary {
        writeln!(o.w)?;
    }
    writeln!(
        o.w,
        "$EndNodes\n$Elements\n{}",
        blocks.iter().map(|b| b.cells.len()).sum::<usize>()
    )?;
    let mut nodes = Vec::new();
    for b in blocks {
        if o.binary {
            o.int(b.gmsh_type)?;
            o.int(narrow(b.cells.len() as u64)?)?;
            o.int(2)?;
        }
        for &(id, vtk) in &b.cells {
            gmsh_nodes(b.order, vtk, ids, &mut nodes);
            if o.binary {
                o.int(narrow(id)?)?;
                o.int(b.physical)?;
                o.int(b.entity)?;
                for &n in &nodes {
                    o.int(narrow(n)?)?;
                }
            } else {
                write!(o.w, "{id} {} 2 {} {}", b.gmsh_type, b.physical, b.entity)?;
                for &n in &nodes {
                    write!(o.w, " {n}")?;
                }
                writeln!(o.w)?;
            }
        }
    }
    if o.binary {
        writeln!(o.w)?;
    }
    writeln!(o.w, "$EndElements")?;
    Ok(())
}

fn write41(o: &mut Out, mesh: &Mesh, ids: &[u64], blocks: &[Block]) -> Result<(), FormatError> {
    // Entities by dimension, with their physical tags.
    let mut entities: [BTreeMap<i32, Vec<i32>>; 4] = Default::default();
    for b in blocks {
        let e = entities[b.dim.clamp(0, 3) as usize]
            .entry(b.entity)
            .or_default();
        if b.physical != 0 && !e.contains(&b.physical) {
            e.push(b.physical);
        }
    }
    let node_entity = (0..4)
        .rev()
        .find_map(|d| entities[d].keys().next().map(|&t| (d as i32, t)));
    let node_entity = match node_entity {
        Some(e) => e,
        None => {
            entities[0].insert(1, Vec::new());
            (0, 1)
        }
    };
    let bounds = mesh.bounds().unwrap_or([[0.0; 3]; 2]);
    writeln!(o.w, "$Entities")?;
    for d in &entities {
        o.size(d.len() as u64)?;
    }
    o.end_line()?;
    for (dim, list) in entities.iter().enumerate() {
        for (&tag, phys) in list {
            o.int(tag)?;
            let reals: Vec<f64> = if dim == 0 {
                bounds[0].to_vec()
            } else {
                bounds.iter().flatten().copied().collect()
            };
            for r in reals {
                o.real(r)?;
            }
            o.size(phys.len() as u64)?;
            for &p in phys {
                o.int(p)?;
            }
            if dim > 0 {
                o.size(0)?;
            }
            o.end_line()?;
        }
    }
    if o.binary {
        writeln!(o.w)?;
    }
    writeln!(o.w, "$EndEntities\n$Nodes")?;
    let n = mesh.points().len() as u64;
    let (min, max) = (
        ids.iter().copied().min().unwrap_or(0),
        ids.iter().copied().max().unwrap_or(0),
    );
    for v in [u64::from(n > 0), n, min, max] {
        o.size(v)?;
    }
    o.end_line()?;
    if n > 0 {
        o.int(node_entity.0)?;
        o.int(node_entity.1)?;
        o.int(0)?;
        o.size(n)?;
        o.end_line()?;
        for &id in ids {
            o.size(id)?;
            o.end_line()?;
        }
        for p in mesh.points() {
            for &x in p {
                o.real(x)?;
            }
            o.end_line()?;
        }
    }
    if o.binary {
        writeln!(o.w)?;
    }
    writeln!(o.w, "$EndNodes\n$Elements")?;
    let total: usize = blocks.iter().map(|b| b.cells.len()).sum();
    let all_ids = blocks.iter().flat_map(|b| b.cells.iter().map(|c| c.0));
    let (min, max) = all_ids.fold((u64::MAX, 0), |(a, b), id| (a.min(id), b.max(id)));
    for v in [
        blocks.len() as u64,
        total as u64,
        if total == 0 { 0 } else { min },
        max,
    ] {
        o.size(v)?;
    }
    o.end_line()?;
    let mut nodes = Vec::new();
    for b in blocks {
        o.int(b.dim)?;
        o.int(b.entity)?;
        o.int(b.gmsh_type)?;
        o.size(b.cells.len() as u64)?;
        o.end_line()?;
        for &(id, vtk) in &b.cells {
            gmsh_nodes(b.order, vtk, ids, &mut nodes);
            o.size(id)?;
            for &n in &nodes {
                o.size(n)?;
            }
            o.end_line()?;
        }
    }
    if o.binary {
        writeln!(o.w)?;
    }
    writeln!(o.w, "$EndElements")?;
    Ok(())
}
