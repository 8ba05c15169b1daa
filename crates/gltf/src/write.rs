//! A mesh to glTF: one mesh of up to three primitives (triangles, lines, points),
//! float positions with their bounds, u32 indices, one buffer.

use std::io::Write;

use base64::Engine;
use meshmorph_core::surface::{as_surface, triangles};
use meshmorph_core::{CellType, FormatError, Mesh};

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
