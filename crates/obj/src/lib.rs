//! # meshmorph-obj
//!
//! Wavefront OBJ: faces keep their arity (triangles, quads, polygons), `l` polylines
//! come as line cells (one per segment) and `p` points as vertex cells, and each
//! object or group (`o`, `g`) is a cell set. Every `v` record is a point of its own,
//! in file order, so that point `k` is the file's vertex `k + 1` (coincident
//! vertices, as on a seam, stay apart unless the read option `merge=yes` asks
//! for them to be merged).
//!
//! The reader is by hand: tobj, the maintained OBJ crate, hands each object its own
//! renumbered copy of the positions it uses, so coincident vertices cannot be told
//! apart again and the file's own numbering is lost; its errors carry no line. OBJ's
//! grammar is a few keywords per line. The writer is by hand too (tobj only reads).
//!
//! # References
//! Wavefront Technologies, "Object Files (.obj)", Appendix B1 of the Advanced
//! Visualizer manual.

use std::io::Write;

use meshmorph_core::{FormatError, FormatInfo, Input, Mesh, MeshFormat, ReadOptions, WriteOptions};

mod read;
mod write;

pub use read::{read_obj, read_obj_with, ObjReadOptions};
pub use write::write_obj;

/// The registry entry for OBJ.
pub struct ObjFormat;

static INFO: FormatInfo = FormatInfo {
    name: "obj",
    description: "Wavefront OBJ (faces, lines, points); volume meshes write their boundary",
    extensions: &["obj"],
    can_read: true,
    can_write: true,
    write_options: &[],
    read_options: &[
        ("triangulate", "no (default: polygons kept) or yes"),
        (
            "merge",
            "no (default: every v record its own point) or yes (coincident vertices merged)",
        ),
    ],
    surface_only: true,
};

impl MeshFormat for ObjFormat {
    fn info(&self) -> &FormatInfo {
        &INFO
    }
    fn score(&self, head: &[u8]) -> u8 {
        let text = String::from_utf8_lossy(head);
        if text.lines().any(|l| l.starts_with("v ")) && text.lines().any(|l| l.starts_with("f ")) {
            40
        } else {
            0
        }
    }
    fn read(&self, input: Input<'_>) -> Result<Mesh, FormatError> {
        read_obj(input.data)
    }
    fn read_with(&self, input: Input<'_>, options: &ReadOptions) -> Result<Mesh, FormatError> {
        options.check_known_read(&INFO)?;
        let yes = |key| Ok::<_, FormatError>(options.choice(key, &["no", "yes"], "no")? == "yes");
        read_obj_with(
            input.data,
            ObjReadOptions {
                triangulate: yes("triangulate")?,
                merge: yes("merge")?,
            },
        )
    }
    fn write(
        &self,
        mesh: &Mesh,
        out: &mut dyn Write,
        options: &WriteOptions,
    ) -> Result<(), FormatError> {
        options.check_known(&INFO)?;
        write_obj(mesh, out)
    }
}
