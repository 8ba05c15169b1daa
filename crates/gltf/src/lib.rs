//! # meshmorph-gltf
//!
//! glTF 2.0, read through the gltf crate and written by hand.
//!
//! Reading: `.gltf` with external or data-URI buffers, and `.glb`; every mesh
//! primitive of mode triangles, lines or points; u8/u16/u32 indices; float
//! positions, or integer ones with `KHR_mesh_quantization`; node transforms
//! composed down the scene tree and applied to the positions. Buffer files are read
//! only from inside the glTF's folder unless `-I external=yes`; files that need
//! Draco or meshopt compression are refused by name. Each mesh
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

mod check;
mod read;
mod write;

use std::io::Write;
use std::path::Path;

use meshmorph_core::{FormatError, FormatInfo, Input, Mesh, MeshFormat, ReadOptions, WriteOptions};

pub use read::read_gltf;
pub use write::write_gltf;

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
    read_options: &[(
        "external",
        "yes: buffer URIs may name files outside the glTF's folder (no, the default: refused)",
    )],
    surface_only: true,
};

static GLB_INFO: FormatInfo = FormatInfo {
    name: "glb",
    description: "glTF 2.0 binary (.glb); volume meshes write their boundary",
    extensions: &["glb"],
    can_read: true,
    can_write: true,
    write_options: &[],
    read_options: &[(
        "external",
        "yes: buffer URIs may name files outside the glTF's folder (no, the default: refused)",
    )],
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
        read_gltf(input.data, input.path.and_then(Path::parent), false)
    }

    fn read_with(&self, input: Input<'_>, options: &ReadOptions) -> Result<Mesh, FormatError> {
        options.check_known_read(self.info())?;
        let external = options.choice("external", &["yes", "no"], "no")? == "yes";
        read_gltf(input.data, input.path.and_then(Path::parent), external)
    }

    /// The buffer files are inputs of the run too: no output may replace them.
    fn read_path_noted(
        &self,
        path: &Path,
        options: &ReadOptions,
    ) -> Result<(Mesh, meshmorph_core::ReadNotes), FormatError> {
        options.check_known_read(self.info())?;
        let external = options.choice("external", &["yes", "no"], "no")? == "yes";
        let data = meshmorph_core::files::read_format_input(path)?;
        let (mesh, files) = read::read_gltf_listing(&data, path.parent(), external)?;
        Ok((
            mesh,
            meshmorph_core::ReadNotes {
                files,
                ..Default::default()
            },
        ))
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
        assert!(super::read_gltf(text, None, false).is_err());
    }
}
