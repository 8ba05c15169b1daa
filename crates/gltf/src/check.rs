//! The checks the gltf crate does not make: index references, accessors that fit
//! their views, views that fit their buffers, and required extensions, each error
//! naming the index and what is out of range. gltf-json 1.4's own validation
//! indexes arrays without bounds checks and panics on hostile files (found by cargo
//! fuzz), and its readers debug-assert what is checked here; with these checks made
//! the crate's validation can be skipped for files that need `KHR_mesh_quantization`,
//! which it does not know.

use meshmorph_core::FormatError;
use serde_json::Value;

pub(crate) fn bad(message: impl Into<String>) -> FormatError {
    FormatError::at_byte(0, Some("glTF".into()), message)
}

/// The extension for integer positions, decoded here.
pub(crate) const QUANTIZATION: &str = "KHR_mesh_quantization";

/// Extensions that compress the geometry itself: a file that requires one cannot
/// be read without its decoder, which no maintained Rust crate provides.
const COMPRESSION: &[&str] = &["KHR_draco_mesh_compression", "EXT_meshopt_compression"];

/// What the checks learnt of a file.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Checked {
    /// The file requires [`QUANTIZATION`] (its positions may be integers).
    pub(crate) quantized: bool,
}

/// The JSON of a `.gltf`, or of a `.glb`'s JSON chunk.
fn json_of(data: &[u8]) -> Result<&[u8], FormatError> {
    if !data.starts_with(b"glTF") {
        return Ok(data);
    }
    // The header's total length must cover the header and the JSON chunk's header
    // (gltf 1.4 subtracts 12 from it unchecked).
    let word = |at: usize| {
        data.get(at..at + 4)
            .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
    };
    if !word(8).is_some_and(|t| (20..=data.len()).contains(&t)) {
        return Err(FormatError::at_byte(
            8,
            Some("GLB header".into()),
            "the GLB length does not match the file",
        ));
    }
    match word(12).and_then(|n| data.get(20..20usize.saturating_add(n))) {
        Some(j) => Ok(j),
        None => Err(bad("the GLB JSON chunk runs past the end of the file")),
    }
}

fn array<'a>(v: &'a Value, key: &str) -> &'a [Value] {
    v.get(key)
        .and_then(Value::as_array)
        .map_or(&[], Vec::as_slice)
}

fn number(v: &Value, key: &str) -> Option<u64> {
    v.get(key).and_then(Value::as_u64)
}

/// Bytes per component of a glTF component type.
pub(crate) fn component_size(component_type: u64) -> Option<u64> {
    match component_type {
        5120 | 5121 => Some(1),
        5122 | 5123 => Some(2),
        5125 | 5126 => Some(4),
        _ => None,
    }
}

fn components_of(kind: &str) -> Option<u64> {
    match kind {
        "SCALAR" => Some(1),
        "VEC2" => Some(2),
        "VEC3" => Some(3),
        "VEC4" => Some(4),
        "MAT2" => Some(4),
        "MAT3" => Some(9),
        "MAT4" => Some(16),
        _ => None,
    }
}

/// Check every reference and range the reader relies on.
pub(crate) fn check_references(data: &[u8]) -> Result<Checked, FormatError> {
    let json = json_of(data)?;
    // glTF JSON is UTF-8 JSON; what serde_json rejects is not glTF (the gltf crate
    // is more lenient, and its validation then meets unchecked references).
    let v: Value = serde_json::from_slice(json).map_err(|e| {
        FormatError::at_line(
            e.line() as u64,
            Some("glTF JSON".into()),
            format!("not valid JSON: {e}"),
        )
    })?;
    let required: Vec<&str> = array(&v, "extensionsRequired")
        .iter()
        .filter_map(Value::as_str)
        .collect();
    if let Some(ext) = required.iter().find(|e| COMPRESSION.contains(e)) {
        return Err(FormatError::Unsupported(format!(
            "the file needs the extension {ext} (compressed geometry), which meshmorph does \
             not decode: export it without compression"
        )));
    }
    let checked = Checked {
        quantized: required.contains(&QUANTIZATION),
    };
    let (buffers, views, accessors) = (
        array(&v, "buffers"),
        array(&v, "bufferViews"),
        array(&v, "accessors"),
    );
    let (meshes, nodes) = (array(&v, "meshes").len(), array(&v, "nodes").len());
    for (i, view) in views.iter().enumerate() {
        let buffer = number(view, "buffer");
        let Some(b) = buffer.and_then(|b| buffers.get(b as usize)) else {
            return Err(bad(format!(
                "bufferView {i}: buffer {} does not exist (the file has {})",
                buffer.map_or("(none)".to_string(), |b| b.to_string()),
                buffers.len()
            )));
        };
        let offset = number(view, "byteOffset").unwrap_or(0);
        let length = number(view, "byteLength").unwrap_or(0);
        let size = number(b, "byteLength").unwrap_or(0);
        if offset.checked_add(length).is_none_or(|end| end > size) {
            return Err(bad(format!(
                "bufferView {i}: bytes {offset}..{} run past the {size} bytes of buffer {}",
                offset.saturating_add(length),
                buffer.unwrap_or(0)
            )));
        }
    }
    for (i, a) in accessors.iter().enumerate() {
        check_accessor(i, a, views)?;
    }
    let position_types: &[u64] = if checked.quantized {
        &[5120, 5121, 5122, 5123, 5126]
    } else {
        &[5126]
    };
    for (m, mesh) in array(&v, "meshes").iter().enumerate() {
        for (k, p) in array(mesh, "primitives").iter().enumerate() {
            let at = format!("mesh {m} primitive {k}");
            let mut uses: Vec<(String, &Value)> = Vec::new();
            if let Some(attrs) = p.get("attributes").and_then(Value::as_object) {
                uses.extend(attrs.iter().map(|(name, x)| (name.clone(), x)));
            }
            if let Some(x) = p.get("indices") {
                uses.push(("indices".into(), x));
            }
            for (name, x) in &uses {
                if x.as_u64().is_some_and(|i| i as usize >= accessors.len()) {
                    return Err(bad(format!(
                        "{at}: {name} names accessor {x}, but the file has {}",
                        accessors.len()
                    )));
                }
            }
            let accessor = |name: &str| {
                p.get("attributes")
                    .and_then(|a| a.get(name))
                    .or(if name == "indices" {
                        p.get("indices")
                    } else {
                        None
                    })
                    .and_then(Value::as_u64)
                    .and_then(|i| accessors.get(i as usize).map(|a| (i, a)))
            };
            if let Some((i, a)) = accessor("POSITION") {
                let kind = a.get("type").and_then(Value::as_str).unwrap_or("");
                let c = number(a, "componentType").unwrap_or(0);
                if kind != "VEC3" || !position_types.contains(&c) {
                    return Err(bad(format!(
                        "{at}: POSITION accessor {i} is {kind} of component type {c}; it \
                         must be a VEC3 of floats (5126){}",
                        if checked.quantized {
                            " or, with KHR_mesh_quantization, of 8- or 16-bit integers"
                        } else {
                            ""
                        }
                    )));
                }
            }
            if let Some((i, a)) = accessor("indices") {
                let kind = a.get("type").and_then(Value::as_str).unwrap_or("");
                let c = number(a, "componentType").unwrap_or(0);
                if kind != "SCALAR" || ![5121, 5123, 5125].contains(&c) {
                    return Err(bad(format!(
                        "{at}: indices accessor {i} is {kind} of component type {c}; it must \
                         be an unsigned SCALAR (5121, 5123 or 5125)"
                    )));
                }
            }
        }
    }
    for (i, n) in array(&v, "nodes").iter().enumerate() {
        if n.get("mesh")
            .and_then(Value::as_u64)
            .is_some_and(|m| m as usize >= meshes)
        {
            return Err(bad(format!(
                "node {i}: mesh {} does not exist (the file has {meshes})",
                n["mesh"]
            )));
        }
        if let Some(c) = array(n, "children")
            .iter()
            .find(|c| c.as_u64().is_none_or(|c| c as usize >= nodes))
        {
            return Err(bad(format!(
                "node {i}: child {c} does not exist (the file has {nodes} nodes)"
            )));
        }
    }
    for (i, s) in array(&v, "scenes").iter().enumerate() {
        if let Some(c) = array(s, "nodes")
            .iter()
            .find(|c| c.as_u64().is_none_or(|c| c as usize >= nodes))
        {
            return Err(bad(format!(
                "scene {i}: node {c} does not exist (the file has {nodes} nodes)"
            )));
        }
    }
    Ok(checked)
}

/// An accessor's type, component type and count, and that its last element ends
/// inside its view (checked arithmetic: the crate's own overflows on hostile counts
/// and strides).
fn check_accessor(i: usize, a: &Value, views: &[Value]) -> Result<(), FormatError> {
    let fail = |what: String| Err(bad(format!("accessor {i}: {what}")));
    let kind = a.get("type").and_then(Value::as_str).unwrap_or("");
    let Some(components) = components_of(kind) else {
        return fail(format!("type {kind:?} is not a glTF accessor type"));
    };
    let c = number(a, "componentType").unwrap_or(0);
    let Some(size) = component_size(c) else {
        return fail(format!("component type {c} is not a glTF component type"));
    };
    let element = components * size;
    let count = number(a, "count").unwrap_or(0);
    if count == 0 {
        return fail("count is 0".into());
    }
    let Some(view) = number(a, "bufferView") else {
        return Ok(());
    };
    let Some(v) = views.get(view as usize) else {
        return fail(format!(
            "bufferView {view} does not exist (the file has {})",
            views.len()
        ));
    };
    let stride = number(v, "byteStride").unwrap_or(element);
    if stride < element {
        return fail(format!(
            "bufferView {view}'s stride {stride} is less than one element ({element} bytes)"
        ));
    }
    let offset = number(a, "byteOffset").unwrap_or(0);
    let length = number(v, "byteLength").unwrap_or(0);
    let end = stride
        .checked_mul(count - 1)
        .and_then(|x| x.checked_add(offset))
        .and_then(|x| x.checked_add(element));
    if end.is_none_or(|e| e > length) {
        return fail(format!(
            "{count} elements of {element} bytes (stride {stride}, offset {offset}) run past \
             the {length} bytes of bufferView {view}"
        ));
    }
    Ok(())
}
