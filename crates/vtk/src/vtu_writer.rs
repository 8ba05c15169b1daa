//! A `.vtu` writer that streams arrays from the mesh as it holds them.
//!
//! Uncompressed binary data needs no intermediate buffer: its sizes are known up
//! front (so are appended offsets), raw bytes are the mesh's own slices (on 64-bit
//! little-endian hosts `f64` coordinates are already VTK's Float64), and base64 goes
//! through a streaming encoder. Connectivity and offsets are written as Int32 when
//! every value fits, as VTK's readers and meshio take either: a third fewer bytes for
//! a hexahedral mesh, and writing is mostly the operating system copying bytes. Compressed
//! arrays are packed first, since their block sizes lead the data. Polydata goes
//! through the general writer in `xml`, which has to reorder cells.

use std::io::Write;

use base64::engine::general_purpose::STANDARD;
use base64::write::EncoderWriter;
use meshmorph_core::{names, CellType, FieldValues, FormatError, Mesh};

use crate::array::{pack_binary, Scalar};
use crate::xml::{escape, XmlEncoding};

/// Where an array's values come from.
enum Source<'a> {
    F64(&'a [f64]),
    Points(&'a [[f64; 3]]),
    I64(&'a [i64]),
    /// Non-negative indices or ids, written as Int64.
    Usize(Vec<&'a [usize]>),
    /// Non-negative indices below 2^31, written as Int32.
    UsizeAsI32(Vec<&'a [usize]>),
    OwnedI32(Vec<i32>),
    U64(Vec<&'a [u64]>),
    U8(Vec<u8>),
    OwnedI64(Vec<i64>),
}

struct Array<'a> {
    name: String,
    components: usize,
    source: Source<'a>,
}

impl Source<'_> {
    fn scalar(&self) -> Scalar {
        match self {
            Source::F64(_) | Source::Points(_) => Scalar::F64,
            Source::U8(_) => Scalar::U8,
            Source::UsizeAsI32(_) | Source::OwnedI32(_) => Scalar::I32,
            _ => Scalar::I64,
        }
    }

    fn values(&self) -> usize {
        match self {
            Source::F64(v) => v.len(),
            Source::Points(v) => v.len() * 3,
            Source::I64(v) => v.len(),
            Source::Usize(parts) | Source::UsizeAsI32(parts) => parts.iter().map(|p| p.len()).sum(),
            Source::OwnedI32(v) => v.len(),
            Source::U64(parts) => parts.iter().map(|p| p.len()).sum(),
            Source::U8(v) => v.len(),
            Source::OwnedI64(v) => v.len(),
        }
    }

    fn bytes(&self) -> usize {
        self.values() * self.scalar().size()
    }

    /// Write the little-endian bytes to `out`: the mesh's own memory on 64-bit
    /// little-endian hosts, converted in pieces elsewhere.
    #[cfg(all(target_endian = "little", target_pointer_width = "64"))]
    fn write_bytes(&self, out: &mut dyn Write) -> std::io::Result<()> {
        match self {
            Source::F64(v) => out.write_all(bytemuck::cast_slice(v)),
            Source::Points(v) => out.write_all(bytemuck::cast_slice(v)),
            Source::I64(v) => out.write_all(bytemuck::cast_slice(v)),
            Source::OwnedI64(v) => out.write_all(bytemuck::cast_slice(v)),
            Source::U64(parts) => parts
                .iter()
                .try_for_each(|p| out.write_all(bytemuck::cast_slice(p))),
            Source::Usize(parts) => parts
                .iter()
                .try_for_each(|p| out.write_all(bytemuck::cast_slice(p))),
            Source::UsizeAsI32(parts) => write_i32(parts, out),
            Source::OwnedI32(v) => out.write_all(bytemuck::cast_slice(v)),
            Source::U8(v) => out.write_all(v),
        }
    }

    #[cfg(not(all(target_endian = "little", target_pointer_width = "64")))]
    fn write_bytes(&self, out: &mut dyn Write) -> std::io::Result<()> {
        fn le<I: Iterator<Item = [u8; 8]>>(it: I, out: &mut dyn Write) -> std::io::Result<()> {
            let mut buf = Vec::with_capacity(1 << 16);
            for b in it {
                buf.extend_from_slice(&b);
                if buf.len() >= 1 << 16 {
                    out.write_all(&buf)?;
                    buf.clear();
                }
            }
            out.write_all(&buf)
        }
        match self {
            Source::F64(v) => le(v.iter().map(|x| x.to_le_bytes()), out),
            Source::Points(v) => le(v.iter().flatten().map(|x| x.to_le_bytes()), out),
            Source::I64(v) => le(v.iter().map(|x| x.to_le_bytes()), out),
            Source::OwnedI64(v) => le(v.iter().map(|x| x.to_le_bytes()), out),
            Source::U64(parts) => le(
                parts.iter().flat_map(|p| p.iter()).map(|x| x.to_le_bytes()),
                out,
            ),
            Source::Usize(parts) => le(
                parts
                    .iter()
                    .flat_map(|p| p.iter())
                    .map(|&x| (x as u64).to_le_bytes()),
                out,
            ),
            Source::UsizeAsI32(parts) => write_i32(parts, out),
            Source::OwnedI32(v) => {
                let le: Vec<i32> = v.iter().map(|x| x.to_le()).collect();
                out.write_all(bytemuck::cast_slice(&le))
            }
            Source::U8(v) => out.write_all(v),
        }
    }

    fn ascii(&self, out: &mut dyn Write) -> std::io::Result<()> {
        let mut line = String::with_capacity(1 << 16);
        let flush = |line: &mut String, out: &mut dyn Write| -> std::io::Result<()> {
            if line.len() > 60_000 {
                out.write_all(line.as_bytes())?;
                line.clear();
            }
            Ok(())
        };
        use std::fmt::Write as _;
        match self {
            Source::F64(v) => {
                for x in *v {
                    let _ = write!(line, "{x:?} ");
                    flush(&mut line, out)?;
                }
            }
            Source::Points(v) => {
                for x in v.iter().flatten() {
                    let _ = write!(line, "{x:?} ");
                    flush(&mut line, out)?;
                }
            }
            Source::I64(v) => {
                for x in *v {
                    let _ = write!(line, "{x} ");
                    flush(&mut line, out)?;
                }
            }
            Source::OwnedI64(v) => {
                for x in v {
                    let _ = write!(line, "{x} ");
                    flush(&mut line, out)?;
                }
            }
            Source::Usize(parts) | Source::UsizeAsI32(parts) => {
                for x in parts.iter().flat_map(|p| p.iter()) {
                    let _ = write!(line, "{x} ");
                    flush(&mut line, out)?;
                }
            }
            Source::U64(parts) => {
                for x in parts.iter().flat_map(|p| p.iter()) {
                    let _ = write!(line, "{x} ");
                    flush(&mut line, out)?;
                }
            }
            Source::OwnedI32(v) => {
                for x in v {
                    let _ = write!(line, "{x} ");
                    flush(&mut line, out)?;
                }
            }
            Source::U8(v) => {
                for x in v {
                    let _ = write!(line, "{x} ");
                    flush(&mut line, out)?;
                }
            }
        }
        out.write_all(line.trim_end().as_bytes())
    }

    /// Header and data, as one materialised buffer (for compression).
    fn packed(&self, zlib: bool) -> std::io::Result<Vec<u8>> {
        let mut data = Vec::with_capacity(self.bytes());
        self.write_bytes(&mut data)?;
        Ok(pack_binary(&data, zlib))
    }
}

/// Indices as little-endian Int32, converted in 64 KiB pieces (a loop the compiler
/// vectorises; a byte at a time was slower than writing Int64 straight from memory).
fn write_i32(parts: &[&[usize]], out: &mut dyn Write) -> std::io::Result<()> {
    let mut buf: Vec<i32> = Vec::with_capacity(1 << 14);
    for part in parts {
        for chunk in part.chunks(1 << 14) {
            buf.clear();
            buf.extend(chunk.iter().map(|&x| (x as i32).to_le()));
            out.write_all(bytemuck::cast_slice(&buf))?;
        }
    }
    Ok(())
}

/// The arrays of a mesh, as VTK lays them out.
/// The arrays of a mesh: point data, cell data, points, cells. The set layers
/// (see [`crate::sets`]) go with the point and cell data.
#[allow(clippy::type_complexity)]
fn arrays(
    mesh: &Mesh,
    point_layers: Vec<meshmorph_core::Field>,
    cell_layers: Vec<meshmorph_core::Field>,
) -> (Vec<Array<'_>>, Vec<Array<'_>>, Array<'_>, Vec<Array<'_>>) {
    let mut point_arrays = Vec::new();
    if let Some(ids) = mesh.point_ids() {
        point_arrays.push(Array {
            name: names::NODE_ID.into(),
            components: 1,
            source: Source::U64(vec![ids]),
        });
    }
    for f in mesh.point_data() {
        point_arrays.push(field(&f.name, f.components, &f.values));
    }
    for layer in point_layers {
        point_arrays.push(set_array(layer));
    }
    let mut cell_arrays = Vec::new();
    if mesh.cells().iter().all(|b| b.ids().is_some()) && !mesh.cells().is_empty() {
        let parts = mesh.cells().iter().filter_map(|b| b.ids()).collect();
        cell_arrays.push(Array {
            name: names::ELEMENT_ID.into(),
            components: 1,
            source: Source::U64(parts),
        });
    }
    for f in mesh.cell_data() {
        cell_arrays.push(field(&f.name, f.components, &f.values));
    }
    for layer in cell_layers {
        cell_arrays.push(set_array(layer));
    }
    let points = Array {
        name: "Points".into(),
        components: 3,
        source: Source::Points(mesh.points()),
    };
    let mut offsets = Vec::with_capacity(mesh.cell_count());
    let mut types = Vec::with_capacity(mesh.cell_count());
    let mut end = 0i64;
    let mut faces: Vec<i64> = Vec::new();
    let mut face_ends: Vec<i64> = Vec::new();
    let any_poly = mesh
        .cells()
        .iter()
        .any(|b| b.cell_type() == CellType::Polyhedron);
    for b in mesh.cells() {
        let t = b.cell_type().vtk_id();
        for i in 0..b.len() {
            end += b.cell(i).len() as i64;
            offsets.push(end);
            types.push(t);
            if any_poly {
                match b.faces() {
                    Some(f) => {
                        let cell_faces: Vec<&[usize]> = f.cell_faces(i).collect();
                        faces.push(cell_faces.len() as i64);
                        for face in cell_faces {
                            faces.push(face.len() as i64);
                            faces.extend(face.iter().map(|&p| p as i64));
                        }
                        face_ends.push(faces.len() as i64);
                    }
                    None => face_ends.push(-1),
                }
            }
        }
    }
    // Connectivity holds point indices, offsets run to its length.
    let narrow = mesh.points().len() <= i32::MAX as usize && end <= i32::MAX as i64;
    let connectivity: Vec<&[usize]> = mesh.cells().iter().map(|b| b.connectivity()).collect();
    let mut cells = vec![
        Array {
            name: "connectivity".into(),
            components: 1,
            source: if narrow {
                Source::UsizeAsI32(connectivity)
            } else {
                Source::Usize(connectivity)
            },
        },
        Array {
            name: "offsets".into(),
            components: 1,
            source: if narrow {
                Source::OwnedI32(offsets.iter().map(|&o| o as i32).collect())
            } else {
                Source::OwnedI64(offsets)
            },
        },
        Array {
            name: "types".into(),
            components: 1,
            source: Source::U8(types),
        },
    ];
    if any_poly {
        cells.push(Array {
            name: "faces".into(),
            components: 1,
            source: Source::OwnedI64(faces),
        });
        cells.push(Array {
            name: "faceoffsets".into(),
            components: 1,
            source: Source::OwnedI64(face_ends),
        });
    }
    (point_arrays, cell_arrays, points, cells)
}

/// A set layer's array, as Int32 (set positions are small).
fn set_array<'a>(f: meshmorph_core::Field) -> Array<'a> {
    let values = match f.values {
        FieldValues::I64(v) => v.into_iter().map(|x| x as i32).collect(),
        FieldValues::F64(v) => v.into_iter().map(|x| x as i32).collect(),
    };
    Array {
        name: f.name,
        components: 1,
        source: Source::OwnedI32(values),
    }
}

fn field<'a>(name: &str, components: usize, values: &'a FieldValues) -> Array<'a> {
    let source = match values {
        FieldValues::F64(v) => Source::F64(v),
        FieldValues::I64(v) => Source::I64(v),
    };
    Array {
        name: name.to_string(),
        components,
        source,
    }
}

/// Write a `.vtu` straight from the mesh.
pub fn write_vtu(
    mesh: &Mesh,
    out: &mut dyn Write,
    enc: XmlEncoding,
    zlib: bool,
) -> Result<(), FormatError> {
    let layers = crate::sets::mesh_layers(mesh);
    write_vtu_with(mesh, out, enc, zlib, layers)
}

/// [`write_vtu`] with the sets already laid out in `layers` (point layers, cell
/// layers): the mesh's own sets are not written. The pieces of a `.pvtu` take the
/// whole mesh's layout, so that every piece has the same arrays.
pub fn write_vtu_with(
    mesh: &Mesh,
    out: &mut dyn Write,
    enc: XmlEncoding,
    zlib: bool,
    layers: crate::sets::Layers,
) -> Result<(), FormatError> {
    let mut tables = Vec::new();
    let mut split = |layers: Vec<crate::sets::SetLayer>| -> Vec<meshmorph_core::Field> {
        layers
            .into_iter()
            .map(|l| {
                tables.push(l.table);
                l.array
            })
            .collect()
    };
    let point_layers = split(layers.points);
    let cell_layers = split(layers.cells);
    let (point_arrays, cell_arrays, points, cells) = arrays(mesh, point_layers, cell_layers);
    let zlib = zlib && enc != XmlEncoding::Ascii;
    let compressor = if zlib {
        " compressor=\"vtkZLibDataCompressor\""
    } else {
        ""
    };
    writeln!(out, "<?xml version=\"1.0\"?>")?;
    writeln!(out, "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\"{compressor}>")?;
    writeln!(out, "  <UnstructuredGrid>")?;
    crate::xml::write_string_tables(out, &tables)?;
    writeln!(
        out,
        "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
        mesh.points().len(),
        mesh.cell_count()
    )?;
    let sections: [(&str, Vec<&Array>); 4] = [
        ("PointData", point_arrays.iter().collect()),
        ("CellData", cell_arrays.iter().collect()),
        ("Points", vec![&points]),
        ("Cells", cells.iter().collect()),
    ];
    let appended = matches!(enc, XmlEncoding::Raw | XmlEncoding::AppendedBase64);
    // Compressed appended arrays are packed once, here, for their sizes.
    let mut packed: Vec<Option<Vec<u8>>> = Vec::new();
    let mut offset = 0usize;
    for (tag, list) in &sections {
        writeln!(out, "      <{tag}>")?;
        for a in list {
            let comps = if a.components > 1 {
                format!(" NumberOfComponents=\"{}\"", a.components)
            } else {
                String::new()
            };
            write!(
                out,
                "        <DataArray type=\"{}\" Name=\"{}\"{comps}",
                a.source.scalar().xml_name(),
                escape(&a.name)
            )?;
            match enc {
                XmlEncoding::Ascii => {
                    write!(out, " format=\"ascii\">\n          ")?;
                    a.source.ascii(out)?;
                    writeln!(out, "\n        </DataArray>")?;
                }
                XmlEncoding::Base64 => {
                    write!(out, " format=\"binary\">\n          ")?;
                    write_base64(&a.source, zlib, out)?;
                    writeln!(out, "\n        </DataArray>")?;
                }
                XmlEncoding::Raw | XmlEncoding::AppendedBase64 => {
                    writeln!(out, " format=\"appended\" offset=\"{offset}\"/>")?;
                    let raw_len = if zlib {
                        let p = a.source.packed(true)?;
                        let n = p.len();
                        packed.push(Some(p));
                        n
                    } else {
                        packed.push(None);
                        8 + a.source.bytes()
                    };
                    offset += if enc == XmlEncoding::Raw {
                        raw_len
                    } else if zlib {
                        // Header and data encoded apart, as VTK does.
                        let p = packed
                            .last()
                            .and_then(|p| p.as_ref())
                            .map_or(0, |p| p.len());
                        let h =
                            p.min(8 * (3 + blocks_of(packed.last().and_then(|p| p.as_deref()))));
                        h.div_ceil(3) * 4 + (p - h).div_ceil(3) * 4
                    } else {
                        raw_len.div_ceil(3) * 4
                    };
                }
            }
        }
        writeln!(out, "      </{tag}>")?;
    }
    writeln!(out, "    </Piece>")?;
    writeln!(out, "  </UnstructuredGrid>")?;
    if appended {
        let e = if enc == XmlEncoding::Raw {
            "raw"
        } else {
            "base64"
        };
        write!(out, "  <AppendedData encoding=\"{e}\">\n   _")?;
        let all: Vec<&Array> = sections
            .iter()
            .flat_map(|(_, l)| l.iter().copied())
            .collect();
        for (a, p) in all.iter().zip(&packed) {
            match (enc, p) {
                (XmlEncoding::Raw, Some(p)) => out.write_all(p)?,
                (XmlEncoding::Raw, None) => {
                    out.write_all(&(a.source.bytes() as u64).to_le_bytes())?;
                    a.source.write_bytes(out)?;
                }
                (_, Some(p)) => encode_packed(p, out)?,
                (_, None) => write_base64(&a.source, false, out)?,
            }
        }
        writeln!(out, "\n  </AppendedData>")?;
    }
    writeln!(out, "</VTKFile>")?;
    Ok(())
}

/// The block count of a packed compressed array (its first header word).
fn blocks_of(p: Option<&[u8]>) -> usize {
    p.and_then(|p| p.get(..8))
        .and_then(|b| b.try_into().ok())
        .map_or(0, u64::from_le_bytes) as usize
}

/// One array as base64: header and data in one stream; compressed, the block header
/// and the data as two streams (VTK's way).
fn write_base64(source: &Source, zlib: bool, out: &mut dyn Write) -> std::io::Result<()> {
    if zlib {
        return encode_packed(&source.packed(true)?, out);
    }
    let mut e = EncoderWriter::new(out, &STANDARD);
    e.write_all(&(source.bytes() as u64).to_le_bytes())?;
    source.write_bytes(&mut e)?;
    e.finish()?;
    Ok(())
}

/// A packed compressed array as base64: its block header, then its data, as two
/// streams.
fn encode_packed(p: &[u8], out: &mut dyn Write) -> std::io::Result<()> {
    let h = p.len().min(8 * (3 + blocks_of(Some(p))));
    for part in [&p[..h], &p[h..]] {
        let mut e = EncoderWriter::new(&mut *out, &STANDARD);
        e.write_all(part)?;
        e.finish()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use meshmorph_core::{CellBlock, MeshParts};

    /// Indices that fit are written as Int32 in every encoding, and read back as
    /// they were.
    #[test]
    fn connectivity_and_offsets_are_int32_and_read_back() {
        let points: Vec<[f64; 3]> = (0..12)
            .map(|i| [(i % 2) as f64, ((i / 2) % 2) as f64, (i / 4) as f64])
            .collect();
        let hexes = vec![0, 1, 3, 2, 4, 5, 7, 6, 4, 5, 7, 6, 8, 9, 11, 10];
        let mesh = Mesh::try_new(MeshParts {
            points,
            cells: vec![
                CellBlock::new(CellType::Hexahedron, hexes.clone()).expect("hexes"),
                CellBlock::new(CellType::Tetra, vec![8, 9, 10, 11]).expect("tet"),
            ],
            ..MeshParts::default()
        })
        .expect("mesh");
        for (enc, zlib) in [
            (XmlEncoding::Ascii, false),
            (XmlEncoding::Base64, false),
            (XmlEncoding::Base64, true),
            (XmlEncoding::Raw, false),
            (XmlEncoding::Raw, true),
            (XmlEncoding::AppendedBase64, false),
        ] {
            let mut out = Vec::new();
            write_vtu(&mesh, &mut out, enc, zlib).expect("write");
            let text = String::from_utf8_lossy(&out);
            for name in ["connectivity", "offsets"] {
                assert!(
                    text.contains(&format!("type=\"Int32\" Name=\"{name}\"")),
                    "{enc:?} {zlib}: {name}"
                );
            }
            let back = crate::read_xml(&out)
                .and_then(|g| g.into_mesh().map_err(|m| FormatError::at_byte(0, None, m)))
                .expect("read");
            assert_eq!(back.cells().len(), 2, "{enc:?} {zlib}");
            assert_eq!(back.cells()[0].connectivity(), &hexes[..]);
            assert_eq!(back.cells()[1].connectivity(), &[8, 9, 10, 11]);
            assert_eq!(back.points(), mesh.points());
        }
    }
}
