//! glTF to a mesh: buffers resolved (the GLB blob, `data:` URIs, files inside the
//! glTF's folder), primitives of mode triangles, lines and points, node transforms
//! applied, positions in float or, with `KHR_mesh_quantization`, integer
//! (normalized or not) components.

use std::path::{Component, Path, PathBuf};

use base64::Engine;
use meshmorph_core::{CellBlock, CellType, FormatError, Mesh, MeshParts};

use crate::check::{bad, check_references, component_size};

/// The file a buffer's URI names. URIs are percent-decoded and resolved against
/// the glTF's folder; unless `external`, one that is absolute, has a scheme, or
/// climbs out of that folder (`..`, or a symlink inside it that leads out) is
/// refused: a glTF from elsewhere must not read the machine's other files as
/// coordinates.
fn buffer_path(
    base: Option<&Path>,
    uri: &str,
    index: usize,
    external: bool,
) -> Result<PathBuf, FormatError> {
    let decoded = percent_decode(uri);
    let refuse = |why: &str| {
        Err(bad(format!(
            "buffer {index}: the URI {uri:?} {why}; only files inside the glTF's folder are \
             read unless external files are allowed (read option external=yes)"
        )))
    };
    let relative = Path::new(&decoded);
    let scheme = decoded.split_once(':').is_some_and(|(s, _)| {
        s.len() > 1
            && s.chars()
                .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
    });
    let folder = base.unwrap_or(Path::new("."));
    let path = folder.join(relative);
    if external {
        return Ok(path);
    }
    if scheme {
        return refuse("has a scheme");
    }
    if relative.is_absolute()
        || relative
            .components()
            .any(|c| matches!(c, Component::RootDir | Component::Prefix(_)))
    {
        return refuse("is absolute");
    }
    if relative.components().any(|c| c == Component::ParentDir) {
        return refuse("climbs out of the folder with ..");
    }
    if let (Ok(inside), Ok(target)) = (folder.canonicalize(), path.canonicalize()) {
        if !target.starts_with(&inside) {
            return refuse("leads out of the folder through a symlink");
        }
    }
    Ok(path)
}

/// `%XX` escapes decoded (a URI's spaces are `%20`); anything else kept.
fn percent_decode(uri: &str) -> String {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = |b: u8| (b as char).to_digit(16);
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let (Some(h), Some(l)) = (hex(bytes[i + 1]), hex(bytes[i + 2])) {
                out.push((h * 16 + l) as u8);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// An integer POSITION accessor (`KHR_mesh_quantization`) as floats: normalized
/// components mapped as the glTF specification says (`max(c / 127, -1)` for bytes,
/// `c / 255` for unsigned bytes, likewise for shorts), others taken as they are
/// (the node's transform then scales them).
fn quantized_positions(
    accessor: &gltf::Accessor,
    buffers: &[Vec<u8>],
) -> Result<Vec<[f64; 3]>, FormatError> {
    let index = accessor.index();
    let view = accessor.view().ok_or_else(|| {
        bad(format!(
            "accessor {index}: integer positions without a bufferView"
        ))
    })?;
    let c = match accessor.data_type() {
        gltf::accessor::DataType::I8 => 5120,
        gltf::accessor::DataType::U8 => 5121,
        gltf::accessor::DataType::I16 => 5122,
        gltf::accessor::DataType::U16 => 5123,
        gltf::accessor::DataType::U32 => 5125,
        gltf::accessor::DataType::F32 => 5126,
    };
    let size = component_size(c).unwrap_or(4) as usize;
    let stride = view.stride().unwrap_or(3 * size);
    let buffer = buffers
        .get(view.buffer().index())
        .ok_or_else(|| bad(format!("accessor {index}: its buffer is missing")))?;
    let start = view.offset() + accessor.offset();
    let normalized = accessor.normalized();
    let mut out = Vec::with_capacity(accessor.count());
    for e in 0..accessor.count() {
        let at = start + e * stride;
        let mut p = [0.0; 3];
        for (k, v) in p.iter_mut().enumerate() {
            let o = at + k * size;
            let b = buffer.get(o..o + size).ok_or_else(|| {
                bad(format!(
                    "accessor {index}: element {e} runs past its buffer"
                ))
            })?;
            *v = match c {
                5120 => {
                    let x = b[0] as i8 as f64;
                    if normalized {
                        (x / 127.0).max(-1.0)
                    } else {
                        x
                    }
                }
                5121 => {
                    let x = b[0] as f64;
                    if normalized {
                        x / 255.0
                    } else {
                        x
                    }
                }
                5122 => {
                    let x = i16::from_le_bytes([b[0], b[1]]) as f64;
                    if normalized {
                        (x / 32767.0).max(-1.0)
                    } else {
                        x
                    }
                }
                5123 => {
                    let x = u16::from_le_bytes([b[0], b[1]]) as f64;
                    if normalized {
                        x / 65535.0
                    } else {
                        x
                    }
                }
                _ => f32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f64,
            };
        }
        out.push(p);
    }
    Ok(out)
}

type Matrix = [[f64; 4]; 4];

fn multiply(a: &Matrix, b: &Matrix) -> Matrix {
    let mut m = [[0.0; 4]; 4];
    for (c, col) in m.iter_mut().enumerate() {
        for (r, v) in col.iter_mut().enumerate() {
            *v = (0..4).map(|k| a[k][r] * b[c][k]).sum();
        }
    }
    m
}

/// Read a `.gltf` or `.glb` (`base`, the glTF's folder, resolves buffer files; with
/// `external`, URIs may name files outside it).
pub fn read_gltf(data: &[u8], base: Option<&Path>, external: bool) -> Result<Mesh, FormatError> {
    Ok(read_gltf_listing(data, base, external)?.0)
}

/// [`read_gltf`], and the buffer files it read.
pub fn read_gltf_listing(
    data: &[u8],
    base: Option<&Path>,
    external: bool,
) -> Result<(Mesh, Vec<PathBuf>), FormatError> {
    let mut files = Vec::new();
    let checked = check_references(data)?;
    // The crate's validation refuses KHR_mesh_quantization, which it does not know;
    // check_references has made the checks its readers need.
    let g = if checked.quantized {
        gltf::Gltf::from_slice_without_validation(data)
    } else {
        gltf::Gltf::from_slice(data)
    }
    .map_err(|e| bad(e.to_string()))?;
    let mut buffers: Vec<Vec<u8>> = Vec::new();
    for b in g.buffers() {
        let bytes = match b.source() {
            gltf::buffer::Source::Bin => g
                .blob
                .clone()
                .ok_or_else(|| bad("the binary chunk is missing"))?,
            gltf::buffer::Source::Uri(uri) => match uri.strip_prefix("data:") {
                Some(rest) => {
                    let (_, payload) = rest
                        .split_once(',')
                        .ok_or_else(|| bad("a data URI without ','"))?;
                    base64::engine::general_purpose::STANDARD
                        .decode(payload)
                        .map_err(|e| bad(format!("buffer {}: {e}", b.index())))?
                }
                None => {
                    let path = buffer_path(base, uri, b.index(), external)?;
                    files.push(path.clone());
                    meshmorph_core::files::read_input(&path).map_err(|e| FormatError::Io {
                        path: Some(path),
                        source: e,
                    })?
                }
            },
        };
        if bytes.len() < b.length() {
            return Err(bad(format!(
                "buffer {} holds {} bytes, it declares {}",
                b.index(),
                bytes.len(),
                b.length()
            )));
        }
        buffers.push(bytes);
    }
    let mut points: Vec<[f64; 3]> = Vec::new();
    let mut runs: Vec<(CellType, Vec<usize>)> = Vec::new();
    let mut members: Vec<(String, CellType, usize, usize)> = Vec::new();
    let identity: Matrix = [
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ];
    // (node, transform to basic) for every node with a mesh, scene by scene.
    let mut stack: Vec<(gltf::Node, Matrix)> = Vec::new();
    let scenes: Vec<gltf::Scene> = g.scenes().collect();
    if scenes.is_empty() {
        stack.extend(g.nodes().map(|n| (n, identity)));
    } else {
        for s in &scenes {
            stack.extend(s.nodes().map(|n| (n, identity)));
        }
    }
    let mut visited = 0usize;
    let mut placed: Vec<(gltf::Mesh, Matrix)> = Vec::new();
    while let Some((node, parent)) = stack.pop() {
        visited += 1;
        if visited > 1_000_000 {
            return Err(bad("the node tree does not end (a cycle?)"));
        }
        let local = node.transform().matrix().map(|c| c.map(f64::from));
        let world = multiply(&parent, &local);
        if let Some(m) = node.mesh() {
            placed.push((m, world));
        }
        stack.extend(node.children().map(|c| (c, world)));
    }
    if g.nodes().len() == 0 {
        placed.extend(g.meshes().map(|m| (m, identity)));
    }
    for (mesh, world) in placed {
        let name = mesh
            .name()
            .map_or_else(|| format!("mesh_{}", mesh.index()), str::to_string);
        for prim in mesh.primitives() {
            let reader = prim.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
            let base = points.len();
            let accessor = prim
                .get(&gltf::Semantic::Positions)
                .ok_or_else(|| bad(format!("{name}: a primitive without POSITION")))?;
            let positions: Vec<[f64; 3]> = if accessor.data_type() == gltf::accessor::DataType::F32
            {
                reader
                    .read_positions()
                    .ok_or_else(|| bad(format!("{name}: a primitive without POSITION")))?
                    .map(|p| p.map(f64::from))
                    .collect()
            } else {
                quantized_positions(&accessor, &buffers)?
            };
            for p in positions {
                let q: [f64; 3] = std::array::from_fn(|r| {
                    (0..3).map(|k| world[k][r] * p[k]).sum::<f64>() + world[3][r]
                });
                if !q.iter().all(|x| x.is_finite()) {
                    return Err(bad(format!("{name}: a position is not finite")));
                }
                points.push(q);
            }
            let count = points.len() - base;
            let indices: Vec<usize> = match reader.read_indices() {
                Some(i) => i.into_u32().map(|i| i as usize).collect(),
                None => (0..count).collect(),
            };
            if let Some(&i) = indices.iter().find(|&&i| i >= count) {
                return Err(bad(format!(
                    "{name}: index {i} beyond the primitive's {count} positions"
                )));
            }
            let (t, k) = match prim.mode() {
                gltf::mesh::Mode::Triangles => (CellType::Triangle, 3),
                gltf::mesh::Mode::Lines => (CellType::Line, 2),
                gltf::mesh::Mode::Points => (CellType::Vertex, 1),
                other => return Err(FormatError::Unsupported(format!("{name}: primitive mode {other:?} is not read (triangles, lines and points are)"))),
            };
            let run = match runs.iter_mut().position(|r| r.0 == t) {
                Some(i) => i,
                None => {
                    runs.push((t, Vec::new()));
                    runs.len() - 1
                }
            };
            let first = runs[run].1.len() / k;
            runs[run]
                .1
                .extend(indices.chunks_exact(k).flatten().map(|&i| base + i));
            members.push((name.clone(), t, first, runs[run].1.len() / k));
        }
    }
    let mut cells = Vec::new();
    let mut start = std::collections::HashMap::new();
    let mut total = 0;
    for (t, conn) in runs {
        start.insert(t, total);
        total += conn.len() / t.node_count().unwrap_or(1);
        cells.push(CellBlock::new(t, conn)?);
    }
    let mut sets: std::collections::BTreeMap<String, Vec<usize>> =
        std::collections::BTreeMap::new();
    for (name, t, a, b) in members {
        let s = start.get(&t).copied().unwrap_or(0);
        sets.entry(name).or_default().extend(s + a..s + b);
    }
    for v in sets.values_mut() {
        v.sort_unstable();
    }
    let mesh = Mesh::try_new(MeshParts {
        points,
        cells,
        cell_sets: sets,
        ..MeshParts::default()
    })?;
    Ok((mesh, files))
}
