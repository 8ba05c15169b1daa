//! glTF files that must not be read as they ask (buffers outside their folder,
//! views past their buffers, compressed geometry) and the quantized positions that
//! must be: each error names the index and what is out of range.

use base64::Engine;
use meshmorph_core::{MeshFormat, ReadOptions};
use meshmorph_gltf::{read_gltf, GltfFormat};

/// One triangle: the buffer `uri` (or a data URI of `bin`), positions of component
/// type `component` (normalized or not), u8 indices 0 1 2 after the positions.
fn triangle(
    uri: Option<&str>,
    bin: &[u8],
    component: u32,
    normalized: bool,
    extra: &str,
) -> String {
    let size = match component {
        5120 | 5121 => 1,
        5122 | 5123 => 2,
        _ => 4,
    };
    let positions = 9 * size;
    let stride = if size == 4 { 12 } else { 4 * size.max(1) }; // padded to 4 bytes
    let positions_len = if size == 4 { positions } else { 3 * stride };
    let uri = match uri {
        Some(u) => u.to_string(),
        None => format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(bin)
        ),
    };
    format!(
        r#"{{"asset":{{"version":"2.0"}}{extra},
  "buffers":[{{"uri":"{uri}","byteLength":{}}}],
  "bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{positions_len},"byteStride":{stride}}},
                 {{"buffer":0,"byteOffset":{positions_len},"byteLength":3}}],
  "accessors":[{{"bufferView":0,"componentType":{component},"normalized":{normalized},"count":3,"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},
               {{"bufferView":1,"componentType":5121,"count":3,"type":"SCALAR"}}],
  "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],
  "nodes":[{{"mesh":0,"scale":[0.5,0.5,0.5]}}],"scenes":[{{"nodes":[0]}}],"scene":0}}"#,
        bin.len()
    )
}

fn float_bin() -> Vec<u8> {
    let mut bin = Vec::new();
    for v in [0f32, 0., 0., 1., 0., 0., 0., 1., 0.] {
        bin.extend_from_slice(&v.to_le_bytes());
    }
    bin.extend_from_slice(&[0, 1, 2, 0]);
    bin
}

fn error(text: &str, dir: &std::path::Path) -> String {
    read_gltf(text.as_bytes(), Some(dir), false)
        .expect_err("refused")
        .to_string()
}

#[test]
fn buffers_outside_the_gltfs_folder_are_refused_unless_allowed() {
    let root = tempfile::tempdir().expect("tempdir");
    let inside = root.path().join("model");
    std::fs::create_dir(&inside).expect("dir");
    std::fs::write(root.path().join("secret.bin"), float_bin()).expect("outside");
    std::fs::write(inside.join("mine bin.bin"), float_bin()).expect("inside");
    for (uri, why) in [
        ("../secret.bin", "climbs out"),
        ("/etc/passwd", "is absolute"),
        ("file:///etc/passwd", "has a scheme"),
        ("sub/..%2F..%2Fsecret.bin", "climbs out"),
    ] {
        let text = triangle(Some(uri), &float_bin(), 5126, false, "");
        let e = error(&text, &inside);
        assert!(e.contains("buffer 0") && e.contains(why), "{uri}: {e}");
    }
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(root.path().join("secret.bin"), inside.join("link.bin"))
            .expect("symlink");
        let text = triangle(Some("link.bin"), &float_bin(), 5126, false, "");
        assert!(error(&text, &inside).contains("through a symlink"));
    }
    // Inside the folder (percent-encoded space): read.
    let text = triangle(Some("mine%20bin.bin"), &float_bin(), 5126, false, "");
    let mesh = read_gltf(text.as_bytes(), Some(&inside), false).expect("inside is read");
    assert_eq!(mesh.points()[1], [0.5, 0.0, 0.0]);
    // With external=yes, outside too.
    let path = inside.join("escape.gltf");
    std::fs::write(
        &path,
        triangle(Some("../secret.bin"), &float_bin(), 5126, false, ""),
    )
    .expect("gltf");
    let options = ReadOptions::new().with("external", "yes");
    let mesh = GltfFormat::GLTF
        .read_path_with(&path, &options)
        .expect("allowed");
    assert_eq!(mesh.points().len(), 3);
}

#[test]
fn views_and_accessors_out_of_range_are_named() {
    let dir = tempfile::tempdir().expect("tempdir");
    // The buffer declares fewer bytes than the views need.
    let text = triangle(None, &float_bin(), 5126, false, "")
        .replace(r#""byteLength":40}]"#, r#""byteLength":20}]"#);
    let e = error(&text, dir.path());
    assert!(
        e.contains("bufferView 0: bytes 0..36 run past the 20 bytes of buffer 0"),
        "{e}"
    );
    // An accessor whose count runs past its view.
    let text =
        triangle(None, &float_bin(), 5126, false, "").replacen(r#""count":3"#, r#""count":4"#, 1);
    let e = error(&text, dir.path());
    assert!(e.contains("accessor 0: 4 elements of 12 bytes"), "{e}");
    // POSITION naming an accessor that does not exist.
    let text =
        triangle(None, &float_bin(), 5126, false, "").replace(r#""POSITION":0"#, r#""POSITION":7"#);
    let e = error(&text, dir.path());
    assert!(
        e.contains("mesh 0 primitive 0: POSITION names accessor 7, but the file has 2"),
        "{e}"
    );
}

#[test]
fn compressed_geometry_is_refused_by_name() {
    let dir = tempfile::tempdir().expect("tempdir");
    for ext in ["KHR_draco_mesh_compression", "EXT_meshopt_compression"] {
        let text = triangle(
            None,
            &float_bin(),
            5126,
            false,
            &format!(r#","extensionsUsed":["{ext}"],"extensionsRequired":["{ext}"]"#),
        );
        let e = error(&text, dir.path());
        assert!(e.contains(ext) && e.contains("does not decode"), "{e}");
    }
}

#[test]
fn quantized_positions_are_decoded() {
    let dir = tempfile::tempdir().expect("tempdir");
    let quantized = r#","extensionsUsed":["KHR_mesh_quantization"],"extensionsRequired":["KHR_mesh_quantization"]"#;
    // Normalized u16 (65535 is 1), each vertex padded to 8 bytes.
    let mut bin = Vec::new();
    for v in [[0u16, 0, 0], [65535, 0, 0], [0, 65535, 0]] {
        for c in v {
            bin.extend_from_slice(&c.to_le_bytes());
        }
        bin.extend_from_slice(&[0, 0]);
    }
    bin.extend_from_slice(&[0, 1, 2, 0]);
    let text = triangle(None, &bin, 5123, true, quantized);
    let mesh = read_gltf(text.as_bytes(), Some(dir.path()), false).expect("quantized u16");
    // The node scales by 0.5.
    assert_eq!(
        mesh.points(),
        &[[0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [0.0, 0.5, 0.0]]
    );
    // Signed bytes, not normalized: -4 is -4 (then scaled).
    let mut bin = Vec::new();
    for v in [[0i8, 0, 0], [-4, 0, 0], [0, 6, 2]] {
        bin.extend(v.iter().map(|c| *c as u8));
        bin.push(0);
    }
    bin.extend_from_slice(&[0, 1, 2, 0]);
    let text = triangle(None, &bin, 5120, false, quantized);
    let mesh = read_gltf(text.as_bytes(), Some(dir.path()), false).expect("quantized i8");
    assert_eq!(
        mesh.points(),
        &[[0.0, 0.0, 0.0], [-2.0, 0.0, 0.0], [0.0, 3.0, 1.0]]
    );
    // Without the extension, integer positions are refused.
    let text = triangle(None, &bin, 5120, false, "");
    let e = error(&text, dir.path());
    assert!(
        e.contains("POSITION accessor 0") && e.contains("floats"),
        "{e}"
    );
}
