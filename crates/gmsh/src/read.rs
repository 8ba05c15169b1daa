//! Reading `.msh` 2.2, 4.0 and 4.1, ASCII and binary.
//!
//! 4.0 differs from 4.1 in its layout only (Gmsh's reference manual, "MSH file
//! format version 4.0"; meshio's `_gmsh40`): point entities carry a bounding box,
//! node and element blocks start with the entity's tag before its dimension, a
//! node's tag is on its coordinates' line, and binary tags are 32-bit.

use std::collections::{BTreeMap, HashMap};

use meshmorph_core::{CellBlock, Field, FormatError, Mesh, MeshParts};

use crate::{by_gmsh, GEOMETRICAL, PHYSICAL};

struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
    section: &'static str,
}

impl<'a> Cursor<'a> {
    fn err(&self, message: impl Into<String>) -> FormatError {
        let line = 1 + self.data[..self.pos.min(self.data.len())]
            .iter()
            .filter(|&&b| b == b'\n')
            .count() as u64;
        let mut e = FormatError::at_line(line, Some(self.section.to_string()), message);
        if let FormatError::Parse { location, .. } = &mut e {
            location.byte_offset = Some(self.pos as u64);
        }
        e
    }

    fn skip_space(&mut self) {
        while self.pos < self.data.len() && self.data[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
    }

    /// The next line, trimmed (`None` at the end).
    fn line(&mut self) -> Option<&'a str> {
        self.skip_space();
        if self.pos >= self.data.len() {
            return None;
        }
        let start = self.pos;
        let end = self.data[start..]
            .iter()
            .position(|&b| b == b'\n')
            .map_or(self.data.len(), |i| start + i);
        self.pos = end;
        Some(
            std::str::from_utf8(&self.data[start..end])
                .unwrap_or("")
                .trim(),
        )
    }

    fn token(&mut self) -> Result<&'a [u8], FormatError> {
        self.skip_space();
        let start = self.pos;
        while self.pos < self.data.len() && !self.data[self.pos].is_ascii_whitespace() {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(self.err("the file ends inside the section"));
        }
        Ok(&self.data[start..self.pos])
    }

    fn int(&mut self) -> Result<i64, FormatError> {
        let t = self.token()?;
        lexical_core::parse::<i64>(t).map_err(|_| {
            self.err(format!(
                "expected an integer, found {:?}",
                String::from_utf8_lossy(t)
            ))
        })
    }

    fn count(&mut self) -> Result<usize, FormatError> {
        let v = self.int()?;
        usize::try_from(v).map_err(|_| self.err(format!("expected a count, found {v}")))
    }

    fn real(&mut self) -> Result<f64, FormatError> {
        let t = self.token()?;
        lexical_core::parse::<f64>(t).map_err(|_| {
            self.err(format!(
                "expected a number, found {:?}",
                String::from_utf8_lossy(t)
            ))
        })
    }

    fn bytes(&mut self, n: usize) -> Result<&'a [u8], FormatError> {
        let b = self
            .data
            .get(self.pos..self.pos.saturating_add(n))
            .ok_or_else(|| self.err(format!("binary data ends early ({n} bytes wanted)")))?;
        self.pos += n;
        Ok(b)
    }

    fn bin_i32(&mut self) -> Result<i32, FormatError> {
        let b = self.bytes(4)?;
        Ok(i32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }

    fn bin_u64(&mut self) -> Result<u64, FormatError> {
        let b = self.bytes(8)?;
        let mut a = [0u8; 8];
        a.copy_from_slice(b);
        Ok(u64::from_le_bytes(a))
    }

    fn bin_f64(&mut self) -> Result<f64, FormatError> {
        Ok(f64::from_bits(self.bin_u64()?))
    }

    /// A binary count (size_t), bounded by what the rest of the file could hold.
    fn bin_count(&mut self, bytes_each: usize) -> Result<usize, FormatError> {
        let n = self.bin_u64()?;
        let room = (self.data.len() - self.pos) / bytes_each.max(1);
        usize::try_from(n)
            .ok()
            .filter(|&n| n <= room)
            .ok_or_else(|| self.err(format!("a count of {n} does not fit in the file")))
    }

    /// A node's x y z, then its `extra` parametric coordinates skipped.
    fn position(&mut self, binary: bool, extra: usize) -> Result<[f64; 3], FormatError> {
        let mut value = || if binary { self.bin_f64() } else { self.real() };
        let p = [value()?, value()?, value()?];
        for _ in 0..extra {
            value()?;
        }
        Ok(p)
    }

    /// Binary data starts right after the newline that ends its header line: step
    /// over exactly that (skipping whitespace could eat data bytes).
    fn newline(&mut self) {
        if self.data.get(self.pos) == Some(&b'\r') {
            self.pos += 1;
        }
        if self.data.get(self.pos) == Some(&b'\n') {
            self.pos += 1;
        }
    }

    /// Skip to the line `$End<name>`.
    fn end_section(&mut self, name: &str) -> Result<(), FormatError> {
        let marker = format!("$End{name}");
        while let Some(l) = self.line() {
            if l == marker {
                return Ok(());
            }
        }
        Err(self.err(format!("no {marker}")))
    }
}

/// Elements of one type and entity as read, nodes still as tags.
struct RawBlock {
    gmsh_type: i32,
    dim: i32,
    entity: i32,
    /// 2.2 gives each element its physical tag; 4.1 gives it through the entity.
    physical: Option<i32>,
    ids: Vec<u64>,
    nodes: Vec<u64>,
}

#[derive(Default)]
struct Elements {
    blocks: Vec<RawBlock>,
}

/// Read a `.msh` file.
pub fn read_msh(data: &[u8]) -> Result<Mesh, FormatError> {
    read_msh_noted(data).map(|(mesh, _)| mesh)
}

/// Read a `.msh` file, with what the read did that a user should hear of (14-node
/// pyramids read as 13-node ones).
pub fn read_msh_noted(data: &[u8]) -> Result<(Mesh, Vec<String>), FormatError> {
    let mut c = Cursor {
        data,
        pos: 0,
        section: "MeshFormat",
    };
    if c.line() != Some("$MeshFormat") {
        return Err(c.err("not a Gmsh file (no $MeshFormat)"));
    }
    let header = c.line().ok_or_else(|| c.err("no version line"))?;
    let words: Vec<&str> = header.split_whitespace().collect();
    let version = words.first().copied().unwrap_or("");
    let (v41, v40) = match version {
        "4.1" => (true, false),
        "4" | "4.0" => (true, true),
        "2.2" | "2" | "2.1" | "2.0" => (false, false),
        other => {
            return Err(c.err(format!(
                "version {other} is not supported (2.2, 4.0 and 4.1 are)"
            )))
        }
    };
    let binary = words.get(1) == Some(&"1");
    if words.get(2).is_some_and(|w| *w != "8") {
        return Err(c.err("only 8-byte data is supported"));
    }
    if binary {
        c.newline();
        if c.bin_i32()? != 1 {
            return Err(c.err("big-endian binary files are not supported"));
        }
    }
    c.end_section("MeshFormat")?;
    let mut names: HashMap<(i32, i32), String> = HashMap::new();
    let mut entity_physicals: HashMap<(i32, i32), Vec<i32>> = HashMap::new();
    let mut node_tags: Vec<u64> = Vec::new();
    let mut points: Vec<[f64; 3]> = Vec::new();
    let mut elements = Elements::default();
    let mut saw_elements = false;
    while let Some(l) = c.line() {
        match l {
            "$PhysicalNames" => {
                c.section = "PhysicalNames";
                let n = c.count()?;
                for _ in 0..n.min(data.len()) {
                    let line = c.line().ok_or_else(|| c.err("the section ends early"))?;
                    let mut parts = line.splitn(3, ' ');
                    let dim = parts
                        .next()
                        .and_then(|p| p.parse().ok())
                        .ok_or_else(|| c.err("bad physical name"))?;
                    let tag = parts
                        .next()
                        .and_then(|p| p.parse().ok())
                        .ok_or_else(|| c.err("bad physical name"))?;
                    let name = parts
                        .next()
                        .unwrap_or("")
                        .trim()
                        .trim_matches('"')
                        .to_string();
                    names.insert((dim, tag), name);
                }
                c.end_section("PhysicalNames")?;
            }
            "$Entities" if v41 => {
                c.section = "Entities";
                read_entities(&mut c, binary, v40, &mut entity_physicals)?;
                c.end_section("Entities")?;
            }
            "$Nodes" => {
                c.section = "Nodes";
                if v40 {
                    read_nodes40(&mut c, binary, &mut node_tags, &mut points)?;
                } else if v41 {
                    read_nodes41(&mut c, binary, &mut node_tags, &mut points)?;
                } else {
                    read_nodes22(&mut c, binary, &mut node_tags, &mut points)?;
                }
                c.end_section("Nodes")?;
            }
            "$Elements" => {
                saw_elements = true;
                c.section = "Elements";
                if v40 {
                    read_elements40(&mut c, binary, &mut elements)?;
                } else if v41 {
                    read_elements41(&mut c, binary, &mut elements)?;
                } else {
                    read_elements22(&mut c, binary, &mut elements)?;
                }
                c.end_section("Elements")?;
            }
            other if other.starts_with('$') && !other.starts_with("$End") => {
                let name = other[1..].to_string();
                c.end_section(&name)?;
            }
            _ => {}
        }
    }
    if !saw_elements {
        c.section = "Elements";
        return Err(c.err("no $Elements section: was the file cut short?"));
    }
    build(
        c,
        node_tags,
        points,
        elements,
        &names,
        &entity_physicals,
        v41,
    )
}

fn read_entities(
    c: &mut Cursor,
    binary: bool,
    v40: bool,
    out: &mut HashMap<(i32, i32), Vec<i32>>,
) -> Result<(), FormatError> {
    if binary {
        c.newline();
    }
    let counts: Vec<usize> = if binary {
        (0..4).map(|_| c.bin_count(4)).collect::<Result<_, _>>()?
    } else {
        (0..4).map(|_| c.count()).collect::<Result<_, _>>()?
    };
    for (dim, &n) in counts.iter().enumerate() {
        for _ in 0..n {
            let tag = if binary {
                c.bin_i32()?
            } else {
                c.int()? as i32
            };
            // A point is X Y Z in 4.1, a bounding box in 4.0.
            let reals = if dim == 0 && !v40 { 3 } else { 6 };
            for _ in 0..reals {
                if binary {
                    c.bin_f64()?;
                } else {
                    c.real()?;
                }
            }
            let nphys = if binary { c.bin_count(4)? } else { c.count()? };
            let mut phys = Vec::with_capacity(nphys.min(64));
            for _ in 0..nphys {
                phys.push(if binary {
                    c.bin_i32()?
                } else {
                    c.int()? as i32
                });
            }
            if dim > 0 {
                let nbound = if binary { c.bin_count(4)? } else { c.count()? };
                for _ in 0..nbound {
                    if binary {
                        c.bin_i32()?;
                    } else {
                        c.int()?;
                    }
                }
            }
            out.insert((dim as i32, tag), phys);
        }
    }
    Ok(())
}

fn read_nodes41(
    c: &mut Cursor,
    binary: bool,
    tags: &mut Vec<u64>,
    points: &mut Vec<[f64; 3]>,
) -> Result<(), FormatError> {
    if binary {
        c.newline();
    }
    let (blocks, total) = if binary {
        let b = c.bin_count(1)?;
        let n = c.bin_count(1)?;
        c.bin_u64()?;
        c.bin_u64()?;
        (b, n)
    } else {
        let b = c.count()?;
        let n = c.count()?;
        c.int()?;
        c.int()?;
        (b, n)
    };
    tags.reserve(total.min(c.data.len() / 8));
    points.reserve(total.min(c.data.len() / 8));
    for _ in 0..blocks {
        let (parametric, n, dim) = if binary {
            let dim = c.bin_i32()?;
            c.bin_i32()?;
            let p = c.bin_i32()?;
            (p != 0, c.bin_count(32)?, dim)
        } else {
            let dim = c.int()?;
            c.int()?;
            let p = c.int()?;
            (p != 0, c.count()?, dim as i32)
        };
        let extra = if parametric {
            dim.clamp(0, 3) as usize
        } else {
            0
        };
        let first = tags.len();
        if binary && extra == 0 {
            // One slice for the block's tags and one for its coordinates.
            let t = c.bytes(n * 8)?;
            tags.extend(
                t.chunks_exact(8)
                    .map(|b| u64::from_le_bytes(b.try_into().unwrap_or_default())),
            );
            let x = c.bytes(n * 24)?;
            points.extend(x.chunks_exact(24).map(|b| {
                let f = |k: usize| {
                    f64::from_le_bytes(b[8 * k..8 * k + 8].try_into().unwrap_or_default())
                };
                [f(0), f(1), f(2)]
            }));
            continue;
        }
        for _ in 0..n {
            tags.push(if binary {
                c.bin_u64()?
            } else {
                c.count()? as u64
            });
        }
        for _ in 0..n {
            points.push(c.position(binary, extra)?);
        }
        debug_assert_eq!(points.len() - first, n);
    }
    Ok(())
}

/// 4.0's `$Nodes`: `blocks nodes`, then per block `entity dim parametric n` and a
/// line `tag x y z [u v w]` per node (binary: i32 tag, f64 coordinates).
fn read_nodes40(
    c: &mut Cursor,
    binary: bool,
    tags: &mut Vec<u64>,
    points: &mut Vec<[f64; 3]>,
) -> Result<(), FormatError> {
    if binary {
        c.newline();
    }
    let (blocks, total) = if binary {
        (c.bin_count(1)?, c.bin_count(1)?)
    } else {
        (c.count()?, c.count()?)
    };
    tags.reserve(total.min(c.data.len() / 8));
    points.reserve(total.min(c.data.len() / 8));
    for _ in 0..blocks {
        let (dim, parametric, n) = if binary {
            c.bin_i32()?;
            let dim = c.bin_i32()?;
            let p = c.bin_i32()?;
            (dim, p != 0, c.bin_count(28)?)
        } else {
            c.int()?;
            let dim = c.int()? as i32;
            let p = c.int()?;
            (dim, p != 0, c.count()?)
        };
        let extra = if parametric {
            dim.clamp(0, 3) as usize
        } else {
            0
        };
        for _ in 0..n {
            let tag = if binary {
                let t = c.bin_i32()?;
                u64::try_from(t).map_err(|_| c.err(format!("node tag {t}")))?
            } else {
                c.count()? as u64
            };
            tags.push(tag);
            points.push(c.position(binary, extra)?);
        }
    }
    Ok(())
}

fn read_nodes22(
    c: &mut Cursor,
    binary: bool,
    tags: &mut Vec<u64>,
    points: &mut Vec<[f64; 3]>,
) -> Result<(), FormatError> {
    let n = c.count()?;
    if binary {
        c.newline();
    }
    for _ in 0..n.min(c.data.len()) {
        if binary {
            let t = c.bin_i32()?;
            tags.push(u64::try_from(t).map_err(|_| c.err(format!("node tag {t}")))?);
            points.push([c.bin_f64()?, c.bin_f64()?, c.bin_f64()?]);
        } else {
            tags.push(c.count()? as u64);
            points.push([c.real()?, c.real()?, c.real()?]);
        }
    }
    Ok(())
}

fn node_count(c: &Cursor, gmsh_type: i32) -> Result<usize, FormatError> {
    let t = by_gmsh(gmsh_type)
        .ok_or_else(|| c.err(format!("element type {gmsh_type} is not supported")))?;
    Ok(t.file_nodes())
}

fn read_elements41(c: &mut Cursor, binary: bool, out: &mut Elements) -> Result<(), FormatError> {
    if binary {
        c.newline();
    }
    let blocks = if binary {
        let b = c.bin_count(1)?;
        for _ in 0..3 {
            c.bin_u64()?;
        }
        b
    } else {
        let b = c.count()?;
        for _ in 0..3 {
            c.int()?;
        }
        b
    };
    for _ in 0..blocks {
        let (dim, tag, t, n) = if binary {
            let dim = c.bin_i32()?;
            let tag = c.bin_i32()?;
            let t = c.bin_i32()?;
            let k = node_count(c, t)?;
            (dim, tag, t, c.bin_count(8 * (k + 1))?)
        } else {
            let dim = c.int()? as i32;
            let tag = c.int()? as i32;
            let t = c.int()? as i32;
            (dim, tag, t, c.count()?)
        };
        let k = node_count(c, t)?;
        let mut ids = Vec::with_capacity(n.min(c.data.len()));
        let mut conn = Vec::with_capacity((n * k).min(c.data.len()));
        if binary {
            // The block's tags and nodes as one slice of u64.
            let data = c.bytes(n * (k + 1) * 8)?;
            for row in data.chunks_exact((k + 1) * 8) {
                let v = |j: usize| {
                    u64::from_le_bytes(row[8 * j..8 * j + 8].try_into().unwrap_or_default())
                };
                ids.push(v(0));
                conn.extend((1..=k).map(v));
            }
            out.blocks.push(RawBlock {
                gmsh_type: t,
                dim,
                entity: tag,
                physical: None,
                ids,
                nodes: conn,
            });
            continue;
        }
        for _ in 0..n {
            ids.push(if binary {
                c.bin_u64()?
            } else {
                c.count()? as u64
            });
            for _ in 0..k {
                conn.push(if binary {
                    c.bin_u64()?
                } else {
                    c.count()? as u64
                });
            }
        }
        out.blocks.push(RawBlock {
            gmsh_type: t,
            dim,
            entity: tag,
            physical: None,
            ids,
            nodes: conn,
        });
    }
    Ok(())
}

/// 4.0's `$Elements`: `blocks elements`, then per block `entity dim type n` and a
/// row `tag node...` per element (binary: i32 throughout).
fn read_elements40(c: &mut Cursor, binary: bool, out: &mut Elements) -> Result<(), FormatError> {
    if binary {
        c.newline();
    }
    let blocks = if binary {
        let b = c.bin_count(1)?;
        c.bin_u64()?;
        b
    } else {
        let b = c.count()?;
        c.int()?;
        b
    };
    let tag_of =
        |c: &Cursor, t: i32| u64::try_from(t).map_err(|_| c.err(format!("a negative tag {t}")));
    for _ in 0..blocks {
        let (entity, dim, t) = if binary {
            (c.bin_i32()?, c.bin_i32()?, c.bin_i32()?)
        } else {
            (c.int()? as i32, c.int()? as i32, c.int()? as i32)
        };
        let k = node_count(c, t)?;
        let n = if binary {
            c.bin_count(4 * (k + 1))?
        } else {
            c.count()?
        };
        let mut ids = Vec::with_capacity(n.min(c.data.len()));
        let mut conn = Vec::with_capacity((n * k).min(c.data.len()));
        for _ in 0..n {
            for j in 0..=k {
                let v = if binary {
                    let v = c.bin_i32()?;
                    tag_of(c, v)?
                } else {
                    c.count()? as u64
                };
                if j == 0 {
                    ids.push(v);
                } else {
                    conn.push(v);
                }
            }
        }
        out.blocks.push(RawBlock {
            gmsh_type: t,
            dim,
            entity,
            physical: None,
            ids,
            nodes: conn,
        });
    }
    Ok(())
}

fn read_elements22(c: &mut Cursor, binary: bool, out: &mut Elements) -> Result<(), FormatError> {
    let n = c.count()?;
    let push =
        |out: &mut Elements, t: i32, phys: i32, geo: i32, id: u64, nodes: &[u64], dim: i32| {
            match out.blocks.last_mut() {
                Some(b) if b.gmsh_type == t && b.entity == geo && b.physical == Some(phys) => {
                    b.ids.push(id);
                    b.nodes.extend_from_slice(nodes);
                }
                _ => out.blocks.push(RawBlock {
                    gmsh_type: t,
                    dim,
                    entity: geo,
                    physical: Some(phys),
                    ids: vec![id],
                    nodes: nodes.to_vec(),
                }),
            }
        };
    // One element, as both encodings give it: its first tag is its physical group,
    // its second its entity.
    let record = |out: &mut Elements, t: i32, tags: &[i32], id: u64, nodes: &[u64]| {
        let dim = i32::from(by_gmsh(t).map_or(0, |e| e.cell_type.dimension()));
        push(
            out,
            t,
            tags.first().copied().unwrap_or(0),
            tags.get(1).copied().unwrap_or(0),
            id,
            nodes,
            dim,
        );
    };
    let mut nodes = Vec::new();
    if binary {
        c.newline();
        let mut read = 0;
        while read < n {
            let t = c.bin_i32()?;
            let count =
                usize::try_from(c.bin_i32()?).map_err(|_| c.err("negative element count"))?;
            let ntags = usize::try_from(c.bin_i32()?).map_err(|_| c.err("negative tag count"))?;
            let k = node_count(c, t)?;
            if count == 0 || count > n - read {
                return Err(c.err("bad element block header"));
            }
            for _ in 0..count {
                let id = c.bin_i32()? as u64;
                let mut tags = Vec::with_capacity(ntags.min(16));
                for _ in 0..ntags {
                    tags.push(c.bin_i32()?);
                }
                nodes.clear();
                for _ in 0..k {
                    nodes.push(c.bin_i32()? as u64);
                }
                record(out, t, &tags, id, &nodes);
            }
            read += count;
        }
        return Ok(());
    }
    for _ in 0..n.min(c.data.len()) {
        let id = c.count()? as u64;
        let t = c.int()? as i32;
        let ntags = c.count()?;
        let mut tags = Vec::with_capacity(ntags.min(16));
        for _ in 0..ntags {
            tags.push(c.int()? as i32);
        }
        let k = node_count(c, t)?;
        nodes.clear();
        for _ in 0..k {
            nodes.push(c.count()? as u64);
        }
        record(out, t, &tags, id, &nodes);
    }
    Ok(())
}

/// Node tag to index: a table when tags are dense (Gmsh numbers nodes 1..n), a hash
/// map otherwise.
enum TagIndex {
    Dense(Vec<u32>),
    Sparse(HashMap<u64, usize>),
}

impl TagIndex {
    /// `None` when a tag repeats.
    fn new(tags: &[u64]) -> Option<TagIndex> {
        let max = tags.iter().copied().max().unwrap_or(0) as usize;
        if max < 4 * tags.len() + 1024 && tags.len() < u32::MAX as usize {
            let mut t = vec![u32::MAX; max + 1];
            for (i, &tag) in tags.iter().enumerate() {
                let slot = &mut t[tag as usize];
                if *slot != u32::MAX {
                    return None;
                }
                *slot = i as u32;
            }
            Some(TagIndex::Dense(t))
        } else {
            let m: HashMap<u64, usize> = tags.iter().enumerate().map(|(i, &t)| (t, i)).collect();
            (m.len() == tags.len()).then_some(TagIndex::Sparse(m))
        }
    }

    fn get(&self, tag: u64) -> Option<usize> {
        match self {
            TagIndex::Dense(t) => t
                .get(tag as usize)
                .filter(|&&i| i != u32::MAX)
                .map(|&i| i as usize),
            TagIndex::Sparse(m) => m.get(&tag).copied(),
        }
    }
}

fn build(
    c: Cursor,
    node_tags: Vec<u64>,
    points: Vec<[f64; 3]>,
    elements: Elements,
    names: &HashMap<(i32, i32), String>,
    entity_physicals: &HashMap<(i32, i32), Vec<i32>>,
    v41: bool,
) -> Result<(Mesh, Vec<String>), FormatError> {
    let index = TagIndex::new(&node_tags).ok_or_else(|| c.err("a node tag is used twice"))?;
    let mut cells: Vec<CellBlock> = Vec::new();
    let mut physical = Vec::new();
    let mut geometrical = Vec::new();
    let mut sets: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    let mut cell = 0usize;
    let mut dropped: Vec<(i32, usize)> = Vec::new();
    for RawBlock {
        gmsh_type: t,
        dim,
        entity: tag,
        physical: phys,
        ids,
        nodes: conn,
    } in elements.blocks
    {
        let et = by_gmsh(t).ok_or_else(|| c.err(format!("element type {t} is not supported")))?;
        let k = et.file_nodes().max(1);
        if et.dropped > 0 {
            dropped.push((t, ids.len()));
        }
        let mut vtk = Vec::with_capacity(conn.len());
        for (nodes, id) in conn.chunks_exact(k).zip(&ids) {
            let mut local = [0usize; 27];
            for (slot, tag) in local.iter_mut().zip(nodes) {
                *slot = index.get(*tag).ok_or_else(|| {
                    c.err(format!(
                        "element {id} refers to node {tag}, which is not defined"
                    ))
                })?;
            }
            match et.order {
                Some(order) => vtk.extend(order.iter().map(|&o| local[o])),
                None => vtk.extend_from_slice(&local[..k]),
            }
        }
        let physicals: Vec<i32> = match phys {
            Some(p) if p != 0 => vec![p],
            Some(_) => Vec::new(),
            None if v41 => entity_physicals
                .get(&(dim, tag))
                .cloned()
                .unwrap_or_default(),
            None => Vec::new(),
        };
        for &p in &physicals {
            let name = names
                .get(&(dim, p))
                .cloned()
                .unwrap_or_else(|| format!("gmsh_physical_{dim}_{p}"));
            sets.entry(name).or_default().extend(cell..cell + ids.len());
        }
        physical.extend(std::iter::repeat_n(
            i64::from(physicals.first().copied().unwrap_or(0)),
            ids.len(),
        ));
        geometrical.extend(std::iter::repeat_n(i64::from(tag), ids.len()));
        cell += ids.len();
        let block = CellBlock::new(et.cell_type, vtk)
            .and_then(|b| b.with_ids(ids))
            .map_err(|e| c.err(e.to_string()))?;
        cells.push(block);
    }
    let cell_data = if cell == 0 {
        Vec::new()
    } else {
        vec![
            Field::i64(PHYSICAL, 1, physical),
            Field::i64(GEOMETRICAL, 1, geometrical),
        ]
    };
    let mesh = Mesh::try_new(MeshParts {
        points,
        point_ids: Some(node_tags),
        cells,
        cell_data,
        cell_sets: sets,
        ..MeshParts::default()
    })
    .map_err(|e| c.err(e.to_string()))?;
    let pyramids: usize = dropped.iter().map(|&(_, n)| n).sum();
    let notes = if pyramids > 0 {
        vec![format!(
            "{pyramids} 14-node pyramids read as 13-node pyramids (no VTK cell holds the \
             base's centre node, which stays a point of the mesh)"
        )]
    } else {
        Vec::new()
    };
    Ok((mesh, notes))
}
