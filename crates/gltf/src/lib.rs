//! # meshmorph-gltf
//!
//! glTF 2.0, read through the gltf crate and written by hand.
//!
//! Reading: `.gltf` with external or data-URI buffers, and `.glb`; every mesh
//! primitive of mode triangles, lines or points; u8/u16/u32 indices; node
//! transforms composed down the scene tree and applied to the positions. Each mesh
//! (by name, else `mesh_<n>`) is a cell set. Buffers are resolved here (the GLB
//! blob, `data:` URIs, files relative to the glTF) so that the crate's `import`
//! feature, which pulls in an image decoder, is not needed.
//!
//! Writing: one mesh of up to three primitives (triangles, lines, points), float
//! positions with their bounds, u32 indices, one buffer (a data URI in `.gltf`, the
//! BIN chunk in `.glb`). Quads and polygons are fanned into triangles and a volume
//! mesh writes its boundary surface. The JSON is built with serde_json: a dozen
//! fixed keys read more plainly than gltf-json's typed builder.
//!
//! # References
//! Khronos Group, "glTF 2.0 Specification".

use std::io::Write;
use std::path::Path;

use base64::Engine;
use meshmorph_core::surface::{as_surface, triangles};
use meshmorph_core::{
    CellBlock, CellType, FormatError, FormatInfo, Input, Mesh, MeshFormat, MeshParts, WriteOptions,
};

fn bad(message: impl Into<String>) -> FormatError {
    FormatError::at_byte(0, Some("glTF".into()), message)
}

/// Check the index references of the JSON before the gltf crate sees it: gltf-json
/// 1.4's validation indexes `accessors` by a primitive's POSITION without a bounds
/// check, and panics on a file where it is out of range (found by cargo fuzz).
fn check_references(data: &[u8]) -> Result<(), FormatError> {
    let json: &[u8] = if data.starts_with(b"glTF") {
        // The header's total length must cover the header and the JSON chunk's header
        // (gltf 1.4 subtracts 12 from it unchecked).
        let total = data
            .get(8..12)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
        if !total.is_some_and(|t| (20..=data.len()).contains(&t)) {
            return Err(FormatError::at_byte(
                8,
                Some("GLB header".into()),
                "the GLB length does not match the file",
            ));
        }
        let len = data
            .get(12..16)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
        match len.and_then(|n| data.get(20..20usize.saturating_add(n))) {
            Some(j) => j,
            None => return Err(bad("the GLB JSON chunk runs past the end of the file")),
        }
    } else {
        data
    };
    // glTF JSON is UTF-8 JSON; what serde_json rejects is not glTF (the gltf crate
    // is more lenient, and its validation then meets unchecked references).
    let v: serde_json::Value = serde_json::from_slice(json).map_err(|e| {
        FormatError::at_line(
            e.line() as u64,
            Some("glTF JSON".into()),
            format!("not valid JSON: {e}"),
        )
    })?;
    let len = |key: &str| v.get(key).and_then(|a| a.as_array()).map_or(0, Vec::len);
    let (accessors, meshes, nodes) = (len("accessors"), len("meshes"), len("nodes"));
    let within = |x: &serde_json::Value, n: usize| x.as_u64().is_none_or(|i| (i as usize) < n);
    let fail = |what: &str| {
        Err(bad(format!(
            "{what} refers to an index that does not exist"
        )))
    };
    let views = v
        .get("bufferViews")
        .and_then(|a| a.as_array())
        .cloned()
        .unwrap_or_default();
    let accessor_list = v
        .get("accessors")
        .and_then(|a| a.as_array())
        .cloned()
        .unwrap_or_default();
    // What the crate's readers assume of an accessor (debug-asserted there): its
    // type and component type, a view that exists, a stride of one element at least.
    let accessor_ok =
        |i: &serde_json::Value, types: &[&str], components: &[u64], size: u64| -> bool {
            let Some(a) = i.as_u64().and_then(|i| accessor_list.get(i as usize)) else {
                return true;
            };
            let t = a.get("type").and_then(|t| t.as_str()).unwrap_or("");
            let c = a.get("componentType").and_then(|c| c.as_u64()).unwrap_or(0);
            let size = size
                * if c == 5121 {
                    1
                } else if c == 5123 {
                    2
                } else {
                    4
                };
            let count = a.get("count").and_then(|c| c.as_u64()).unwrap_or(0);
            let offset = a.get("byteOffset").and_then(|o| o.as_u64()).unwrap_or(0);
            let view_ok = match a.get("bufferView").and_then(|b| b.as_u64()) {
                None => true,
                Some(b) => views.get(b as usize).is_some_and(|view| {
                    let stride = view
                        .get("byteStride")
                        .and_then(|s| s.as_u64())
                        .unwrap_or(size);
                    let length = view.get("byteLength").and_then(|l| l.as_u64()).unwrap_or(0);
                    // The last element must end inside the view (checked: the crate's own
                    // arithmetic overflows on hostile counts and strides).
                    let end = stride
                        .checked_mul(count.saturating_sub(1))
                        .and_then(|x| x.checked_add(offset))
                        .and_then(|x| x.checked_add(size));
                    stride >= size && end.is_some_and(|e| e <= length)
                }),
            };
            types.contains(&t) && components.contains(&c) && count >= 1 && view_ok
        };
    for m in v
        .get("meshes")
        .and_then(|m| m.as_array())
        .into_iter()
        .flatten()
    {
        for p in m
            .get("primitives")
            .and_then(|p| p.as_array())
            .into_iter()
            .flatten()
        {
            let attrs = p.get("attributes").and_then(|a| a.as_object());
            if attrs.is_some_and(|a| a.values().any(|x| !within(x, accessors)))
                || p.get("indices").is_some_and(|x| !within(x, accessors))
            {
                return fail("a primitive");
            }
            if attrs
                .and_then(|a| a.get("POSITION"))
                .is_some_and(|x| !accessor_ok(x, &["VEC3"], &[5126], 3))
            {
                return Err(bad("POSITION must be a float VEC3 accessor"));
            }
            if p.get("indices")
                .is_some_and(|x| !accessor_ok(x, &["SCALAR"], &[5121, 5123, 5125], 1))
            {
                return Err(bad("indices must be an unsigned SCALAR accessor"));
            }
        }
    }
    for n in v
        .get("nodes")
        .and_then(|n| n.as_array())
        .into_iter()
        .flatten()
    {
        if n.get("mesh").is_some_and(|x| !within(x, meshes))
            || n.get("children")
                .and_then(|c| c.as_array())
                .is_some_and(|c| c.iter().any(|x| !within(x, nodes)))
        {
            return fail("a node");
        }
    }
    Ok(())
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

/// Read a `.gltf` or `.glb` (`base` resolves external buffer files).
pub fn read_gltf(data: &[u8], base: Option<&Path>) -> Result<Mesh, FormatError> {
    check_references(data)?;
    let g = gltf::Gltf::from_slice(data).map_err(|e| bad(e.to_string()))?;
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
                    let path = base.unwrap_or(Path::new(".")).join(uri);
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
            let positions = reader
                .read_positions()
                .ok_or_else(|| bad(format!("{name}: a primitive without POSITION")))?;
            for p in positions {
                let p = p.map(f64::from);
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
    Ok(Mesh::try_new(MeshParts {
        points,
        cells,
        cell_sets: sets,
        ..MeshParts::default()
    })?)
}

/// Write a mesh as `.gltf` (JSON with a data-URI buffer) or `.glb`.
pub fn write_gltf(mesh: &Mesh, out: &mut dyn Write, glb: bool) -> Result<(), FormatError> {
    let surface = as_surface(mesh)?;
    let mesh: &Mesh = &surface;
    let mut bin: Vec<u8> = Vec::new();
    let (mut min, mut max) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for p in mesh.points() {
        for k in 0..3 {
            let v = p[k] as f32;
            min[k] = min[k].min(v);
            max[k] = max[k].max(v);
            bin.extend_from_slice(&v.to_le_bytes());
        }
    }
    let mut views = vec![
        serde_json::json!({"buffer": 0, "byteOffset": 0, "byteLength": bin.len(), "target": 34962}),
    ];
    let mut accessors = vec![serde_json::json!({
        "bufferView": 0, "componentType": 5126, "count": mesh.points().len(), "type": "VEC3",
        "min": if mesh.points().is_empty() { vec![0.0; 3] } else { min.to_vec() },
        "max": if mesh.points().is_empty() { vec![0.0; 3] } else { max.to_vec() },
    })];
    let mut primitives = Vec::new();
    let tris: Vec<u32> = triangles(mesh)
        .iter()
        .flatten()
        .map(|&i| i as u32)
        .collect();
    let lines: Vec<u32> = mesh
        .cells()
        .iter()
        .filter(|b| matches!(b.cell_type(), CellType::Line | CellType::Line3))
        .flat_map(|b| {
            b.iter()
                .flat_map(|c| [c[0] as u32, c[1] as u32])
                .collect::<Vec<_>>()
        })
        .collect();
    let verts: Vec<u32> = mesh
        .cells()
        .iter()
        .filter(|b| b.cell_type() == CellType::Vertex)
        .flat_map(|b| {
            b.connectivity()
                .iter()
                .map(|&i| i as u32)
                .collect::<Vec<_>>()
        })
        .collect();
    for (indices, mode) in [(tris, 4), (lines, 1), (verts, 0)] {
        if indices.is_empty() {
            continue;
        }
        let offset = bin.len();
        for i in &indices {
            bin.extend_from_slice(&i.to_le_bytes());
        }
        views.push(serde_json::json!({"buffer": 0, "byteOffset": offset, "byteLength": indices.len() * 4, "target": 34963}));
        accessors.push(serde_json::json!({"bufferView": views.len() - 1, "componentType": 5125, "count": indices.len(), "type": "SCALAR"}));
        primitives.push(serde_json::json!({"attributes": {"POSITION": 0}, "indices": accessors.len() - 1, "mode": mode}));
    }
    let mut buffer = serde_json::json!({"byteLength": bin.len()});
    if !glb {
        buffer["uri"] = serde_json::Value::String(format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&bin)
        ));
    }
    let doc = serde_json::json!({
        "asset": {"version": "2.0", "generator": "meshmorph"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0}],
        "meshes": [{"name": "meshmorph", "primitives": primitives}],
        "buffers": [buffer],
        "bufferViews": views,
        "accessors": accessors,
    });
    let mut json = serde_json::to_vec(&doc).map_err(|e| FormatError::Unsupported(e.to_string()))?;
    if !glb {
        out.write_all(&json)?;
        return Ok(());
    }
    while json.len() % 4 != 0 {
        json.push(b' ');
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let total = 12 + 8 + json.len() + 8 + bin.len();
    let len32 = |n: usize| {
        u32::try_from(n).map_err(|_| FormatError::Unsupported("a .glb is limited to 4 GiB".into()))
    };
    out.write_all(b"glTF")?;
    out.write_all(&2u32.to_le_bytes())?;
    out.write_all(&len32(total)?.to_le_bytes())?;
    out.write_all(&len32(json.len())?.to_le_bytes())?;
    out.write_all(b"JSON")?;
    out.write_all(&json)?;
    out.write_all(&len32(bin.len())?.to_le_bytes())?;
    out.write_all(b"BIN\0")?;
    out.write_all(&bin)?;
    Ok(())
}

/// The registry entry for glTF (`.gltf` and `.glb`).
pub struct GltfFormat {
    glb: bool,
}

impl GltfFormat {
    pub const GLTF: GltfFormat = GltfFormat { glb: false };
    pub const GLB: GltfFormat = GltfFormat { glb: true };
}

static GLTF_INFO: FormatInfo = FormatInfo {
    name: "gltf",
    description:
        "glTF 2.0 (JSON, buffers as data URIs or files); volume meshes write their boundary",
    extensions: &["gltf"],
    can_read: true,
    can_write: true,
    write_options: &[],
    read_options: &[],
    surface_only: true,
};

static GLB_INFO: FormatInfo = FormatInfo {
    name: "glb",
    description: "glTF 2.0 binary (.glb); volume meshes write their boundary",
    extensions: &["glb"],
    can_read: true,
    can_write: true,
    write_options: &[],
    read_options: &[],
    surface_only: true,
};

impl MeshFormat for GltfFormat {
    fn info(&self) -> &FormatInfo {
        if self.glb {
            &GLB_INFO
        } else {
            &GLTF_INFO
        }
    }
    fn score(&self, head: &[u8]) -> u8 {
        match (self.glb, head.starts_with(b"glTF")) {
            (true, true) => 100,
            (false, false) if String::from_utf8_lossy(head).contains("\"asset\"") => 60,
            _ => 0,
        }
    }
    fn read(&self, input: Input<'_>) -> Result<Mesh, FormatError> {
        read_gltf(input.data, input.path.and_then(Path::parent))
    }
    fn write(
        &self,
        mesh: &Mesh,
        out: &mut dyn Write,
        options: &WriteOptions,
    ) -> Result<(), FormatError> {
        options.check_known(self.info())?;
        write_gltf(mesh, out, self.glb)
    }
}

#[cfg(test)]
mod tests {
    /// Found by cargo fuzz: POSITION pointing past the accessors made gltf-json's
    /// validation panic.
    #[test]
    fn regression_fuzz_position_beyond_accessors_is_an_error() {
        let text = br#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":5}}]}],"accessors":[]}"#;
        assert!(super::read_gltf(text, None).is_err());
    }
}
