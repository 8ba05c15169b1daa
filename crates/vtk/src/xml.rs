//! VTK XML `.vtu` (UnstructuredGrid), `.vtp` (PolyData) and `.vts` (StructuredGrid,
//! one piece, its cells built from the Extent and the lattice kept): `ascii`, inline
//! `binary` (base64) and appended data (raw or base64), uncompressed or zlib, UInt32
//! or UInt64 headers, either byte order, several pieces.
//!
//! quick-xml parses the XML part. Raw appended data is not XML (it is binary after
//! an `_` marker), so the file is cut at `<AppendedData` and only the head goes to
//! the XML parser; arrays are then sliced from the tail by their offsets. This is
//! where vtkio fails today (its quick-xml path rejects the raw bytes as invalid
//! UTF-8), and slicing bytes directly is what makes binary reads fast.

use std::io::Write;
use std::path::Path;

use base64::Engine;
use meshmorph_core::{Field, FieldValues, FormatError};
use quick_xml::events::{BytesStart, Event};
use rayon::prelude::*;
use std::borrow::Cow;

use crate::array::{
    decode_base64, decode_indices, decode_points, decode_raw, f64_bytes, i64_bytes, pack_binary,
    parse_ascii, unpack_binary, Scalar, Values,
};
use crate::grid::{VtkCells, VtkGrid};
use crate::polydata::{PolySection, PolySections};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Section {
    Points,
    Cells,
    PointData,
    CellData,
    Verts,
    Lines,
    Polys,
    Strips,
    /// A RectilinearGrid piece's three coordinate lists.
    Coordinates,
    /// The dataset's FieldData (its string arrays are kept).
    FieldData,
    Other,
}

#[derive(Debug)]
struct ArrayDesc {
    section: Section,
    name: String,
    scalar: Scalar,
    components: usize,
    format: String,
    offset: Option<usize>,
    /// Where the element's text is in the file (no copy is made of it).
    text: std::ops::Range<usize>,
    byte_pos: usize,
}

impl ArrayDesc {
    /// The array a `<DataArray>` (or FieldData `<Array>`) element at `pos` declares.
    fn of(e: &BytesStart, section: Section, scalar: Scalar, components: usize, pos: usize) -> Self {
        ArrayDesc {
            section,
            name: attr(e, "Name").unwrap_or_default(),
            scalar,
            components,
            format: attr(e, "format").unwrap_or_else(|| "ascii".into()),
            offset: attr(e, "offset").and_then(|v| v.trim().parse().ok()),
            text: 0..0,
            byte_pos: pos,
        }
    }
}

#[derive(Debug, Default)]
struct PieceDesc {
    points: usize,
    cells: usize,
    arrays: Vec<ArrayDesc>,
    /// A StructuredGrid, RectilinearGrid or ImageData piece's point lattice, from
    /// its Extent.
    structure: Option<[usize; 3]>,
    /// The Extent's first index on each axis (an image's points count from it).
    start: [i64; 3],
}

/// An ImageData's geometry: its points are computed from it.
#[derive(Debug, Clone, Copy)]
struct Image {
    origin: [f64; 3],
    spacing: [f64; 3],
    direction: [f64; 9],
}

/// The dataset types that hold a point lattice rather than cells.
const LATTICE_TYPES: [&str; 3] = ["StructuredGrid", "RectilinearGrid", "ImageData"];

/// `n` finite numbers of an attribute (`Origin="0 0 0"`).
fn numbers<const N: usize>(text: &str) -> Option<[f64; N]> {
    let v: Vec<f64> = text
        .split_whitespace()
        .map(|w| w.parse().ok().filter(|x: &f64| x.is_finite()))
        .collect::<Option<_>>()?;
    v.try_into().ok()
}

/// The first index of each axis of an Extent.
fn extent_start(text: &str) -> [i64; 3] {
    let v: Vec<i64> = text
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    std::array::from_fn(|a| v.get(2 * a).copied().unwrap_or(0))
}

/// The point lattice of an `Extent="x0 x1 y0 y1 z0 z1"`.
fn extent_dims(text: &str) -> Option<[usize; 3]> {
    let v: Vec<i64> = text
        .split_whitespace()
        .map(|w| w.parse().ok())
        .collect::<Option<_>>()?;
    if v.len() != 6 {
        return None;
    }
    let mut dims = [0; 3];
    for a in 0..3 {
        dims[a] = usize::try_from(v[2 * a + 1].checked_sub(v[2 * a])?.checked_add(1)?).ok()?;
    }
    Some(dims)
}

pub(crate) fn attr(e: &BytesStart, key: &str) -> Option<String> {
    e.attributes()
        .flatten()
        .find(|a| a.key.as_ref() == key)
        .map(|a| a.value.to_string())
}

pub(crate) fn err_at(
    data: &[u8],
    pos: usize,
    context: &str,
    message: impl Into<String>,
) -> FormatError {
    let line = 1 + data[..pos.min(data.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count() as u64;
    let mut e = FormatError::at_line(line, Some(context.to_string()), message);
    if let FormatError::Parse { location, .. } = &mut e {
        location.byte_offset = Some(pos as u64);
    }
    e
}

/// Read a `.vtu` or `.vtp` file.
pub fn read_xml(data: &[u8]) -> Result<VtkGrid, FormatError> {
    let trimmed = data.trim_ascii_end();
    if !trimmed.ends_with(b"</VTKFile>") {
        return Err(err_at(
            data,
            data.len(),
            "VTKFile",
            "the file ends before </VTKFile>: was it cut short?",
        ));
    }
    read_xml_from(data, None)
}

/// Read a `.vtu` or `.vtp` file. Raw appended data is read array by array from the
/// file straight into the arrays (the file is never held whole); other files are
/// read into memory first.
pub fn read_xml_file(path: &Path) -> Result<VtkGrid, FormatError> {
    use std::io::{Read, Seek, SeekFrom};
    let io = |e: std::io::Error| FormatError::Io {
        path: Some(path.to_path_buf()),
        source: e,
    };
    let mut file = meshmorph_core::files::open_input(path).map_err(io)?;
    let size = file.metadata().map_err(io)?.len();
    let mut last = Vec::new();
    file.seek(SeekFrom::Start(size.saturating_sub(256)))
        .map_err(io)?;
    file.read_to_end(&mut last).map_err(io)?;
    if !last.trim_ascii_end().ends_with(b"</VTKFile>") {
        return Err(FormatError::at_byte(
            size,
            Some("VTKFile".into()),
            "the file ends before </VTKFile>: was it cut short?",
        ));
    }
    file.seek(SeekFrom::Start(0)).map_err(io)?;
    // Room for the whole file up front (address space only until read), so a file
    // read whole is read once into place, not grown and copied.
    let mut head = meshmorph_core::buffer::try_with_capacity(usize::try_from(size).unwrap_or(0))
        .unwrap_or_default();
    // Appended data is the last element of a VTKFile: without it at the end, the
    // file is read whole and not searched for it (a scan of every byte). One a
    // writer put elsewhere is found by the parse.
    let tail = last.trim_ascii_end();
    let tail = tail[..tail.len() - b"</VTKFile>".len()].trim_ascii_end();
    if !tail.ends_with(b"</AppendedData>") {
        file.read_to_end(&mut head).map_err(io)?;
        if !head.trim_ascii_end().ends_with(b"</VTKFile>") {
            return read_xml(&head);
        }
        return read_xml_part(&head, None, None, false);
    }
    // Read the XML part, up to the '_' that opens raw appended data.
    // Where `<AppendedData` is, once seen (its '_' may be in a later read).
    let mut tag_at = None;
    let marker = loop {
        let from = head.len().saturating_sub(64);
        let n = (&mut file)
            .take(1 << 20)
            .read_to_end(&mut head)
            .map_err(io)?;
        if tag_at.is_none() {
            tag_at = find(&head[from..], b"<AppendedData").map(|i| from + i);
        }
        if let Some(at) = tag_at {
            if let Some(gt) = head[at..].iter().position(|&b| b == b'>').map(|i| at + i) {
                if let Some(us) = head[gt..]
                    .iter()
                    .position(|&b| b == b'_')
                    .map(|i| gt + i + 1)
                {
                    let tag = String::from_utf8_lossy(&head[at..gt]).into_owned();
                    break Some((at, us, tag.contains("base64")));
                }
            }
        }
        if n == 0 {
            break None;
        }
    };
    match marker {
        Some((at, underscore, false)) => {
            head.truncate(underscore);
            head.shrink_to_fit();
            read_xml_part(
                &head,
                Some(at),
                Some(AppendedFile {
                    path,
                    start: underscore as u64,
                    end: size,
                }),
                false,
            )
        }
        _ => {
            file.read_to_end(&mut head).map_err(io)?;
            if !head.trim_ascii_end().ends_with(b"</VTKFile>") {
                return read_xml(&head);
            }
            // Whether and where the file has appended data is known from the search
            // above: the whole file is not scanned for it again.
            read_xml_part(&head, tag_at, None, false)
        }
    }
}

/// Raw appended data left in the file: bytes `start..end` after the '_' marker.
#[derive(Clone, Copy)]
struct AppendedFile<'a> {
    path: &'a Path,
    start: u64,
    end: u64,
}

/// Parse the XML part of `data`; appended data is in `data` itself, or, when `file`
/// is given, raw in the file after `data`.
fn read_xml_from(data: &[u8], file: Option<AppendedFile<'_>>) -> Result<VtkGrid, FormatError> {
    read_xml_part(data, None, file, false)
}

/// The string tables (set names) in a parallel index's FieldData, where VTK's
/// writers put the dataset's FieldData rather than in the pieces.
pub(crate) fn index_tables(data: &[u8]) -> Result<Vec<(String, Vec<String>)>, FormatError> {
    Ok(read_xml_part(data, None, None, true)?.string_tables)
}

/// [`read_xml_from`], given where `<AppendedData` is in `data` when that is known
/// (when not, the parse finds it); of a parallel index (`index`), only its
/// FieldData.
fn read_xml_part(
    data: &[u8],
    appended_at: Option<usize>,
    file: Option<AppendedFile<'_>>,
    index: bool,
) -> Result<VtkGrid, FormatError> {
    let head = &data[..appended_at.unwrap_or(data.len())];
    let mut reader = quick_xml::Reader::from_reader(head);
    let mut file_type = String::new();
    let mut big_endian = false;
    let mut header = Scalar::U32;
    let mut zlib = false;
    let mut pieces: Vec<PieceDesc> = Vec::new();
    let mut image: Option<Image> = None;
    let mut string_arrays: Vec<ArrayDesc> = Vec::new();
    let mut section = Section::Other;
    let mut current: Option<ArrayDesc> = None;
    // VTK writes elements inside a DataArray after its data (`<InformationKey>` for
    // the points' L2 norm range): the data is the text before the first of them.
    let mut array_child = false;
    // Bytes of array data stepped over past the reader (see `skip_data`): its
    // positions are this much short of the file's.
    let mut skipped = 0;
    loop {
        let pos = reader.buffer_position() as usize + skipped;
        // The borrowing reader: events point into the file, text is never copied.
        let event = reader
            .read_event()
            .map_err(|e| err_at(data, pos, "XML", e.to_string()))?;
        match event {
            Event::Start(_) | Event::Empty(_) => {
                let (e, is_empty) = match &event {
                    Event::Start(e) => (e, false),
                    Event::Empty(e) => (e, true),
                    _ => continue,
                };
                if current.is_some() {
                    array_child = true;
                    continue;
                }
                match e.name().as_ref() {
                    "VTKFile" => {
                        file_type = attr(e, "type").unwrap_or_default();
                        big_endian = attr(e, "byte_order").as_deref() == Some("BigEndian");
                        if let Some(h) = attr(e, "header_type") {
                            header = Scalar::parse(&h).ok_or_else(|| {
                                err_at(data, pos, "VTKFile", format!("header_type {h:?}"))
                            })?;
                        }
                        if let Some(c) = attr(e, "compressor") {
                            match c.as_str() {
                                "vtkZLibDataCompressor" => zlib = true,
                                "" => {}
                                other => {
                                    return Err(err_at(
                                        data,
                                        pos,
                                        "VTKFile",
                                        format!("compressor {other} is not supported (zlib is)"),
                                    ))
                                }
                            }
                        }
                    }
                    "ImageData" => {
                        let get = |key: &str, default: &str| {
                            let text = attr(e, key).unwrap_or_else(|| default.to_string());
                            (text.clone(), key.to_string())
                        };
                        let bad = |(text, key): (String, String)| {
                            err_at(data, pos, "ImageData", format!("{key} {text:?}"))
                        };
                        let origin = get("Origin", "0 0 0");
                        let spacing = get("Spacing", "1 1 1");
                        let direction = get("Direction", "1 0 0 0 1 0 0 0 1");
                        image = Some(Image {
                            origin: numbers(&origin.0).ok_or_else(|| bad(origin))?,
                            spacing: numbers(&spacing.0).ok_or_else(|| bad(spacing))?,
                            direction: numbers(&direction.0).ok_or_else(|| bad(direction))?,
                        });
                    }
                    "Piece" if index => {}
                    "Piece" => {
                        let n = |k: &str| {
                            attr(e, k)
                                .and_then(|v| v.trim().parse::<usize>().ok())
                                .unwrap_or(0)
                        };
                        let start = attr(e, "Extent").map_or([0; 3], |x| extent_start(&x));
                        let structure = match attr(e, "Extent") {
                            Some(x) if LATTICE_TYPES.contains(&file_type.as_str()) => {
                                Some(extent_dims(&x).ok_or_else(|| {
                                    err_at(data, pos, "Piece", format!("Extent {x:?}"))
                                })?)
                            }
                            _ => None,
                        };
                        let lattice = |d: [usize; 3]| -> Option<(usize, usize)> {
                            let points = d.iter().try_fold(1usize, |p, &x| p.checked_mul(x))?;
                            let cells = d
                                .iter()
                                .filter(|&&x| x > 1)
                                .try_fold(1usize, |p, &x| p.checked_mul(x - 1))?;
                            Some((points, if points > 0 { cells } else { 0 }))
                        };
                        let (points, cells) = match structure {
                            Some(d) => lattice(d).ok_or_else(|| {
                                err_at(data, pos, "Piece", "the Extent is too large")
                            })?,
                            None => (
                                n("NumberOfPoints"),
                                n("NumberOfCells")
                                    + n("NumberOfVerts")
                                    + n("NumberOfLines")
                                    + n("NumberOfPolys")
                                    + n("NumberOfStrips"),
                            ),
                        };
                        pieces.push(PieceDesc {
                            points,
                            cells,
                            arrays: Vec::new(),
                            structure,
                            start,
                        });
                    }
                    // Where it is was not known: parse again, up to it.
                    "AppendedData" if appended_at.is_none() => {
                        return read_xml_part(data, Some(pos), file, index);
                    }
                    "Points" => section = Section::Points,
                    "Cells" => section = Section::Cells,
                    "PointData" => section = Section::PointData,
                    "CellData" => section = Section::CellData,
                    "Verts" => section = Section::Verts,
                    "Lines" => section = Section::Lines,
                    "Polys" => section = Section::Polys,
                    "Strips" => section = Section::Strips,
                    "Coordinates" => section = Section::Coordinates,
                    "FieldData" => section = Section::FieldData,
                    // Only string tables (set names): VTK's String arrays, or bytes
                    // (UInt8, Int8, Char), a 0 after each string.
                    "Array" | "DataArray"
                        if section == Section::FieldData
                            && !is_empty
                            && matches!(
                                attr(e, "type").as_deref(),
                                Some("String" | "UInt8" | "Int8" | "Char")
                            ) =>
                    {
                        current = Some(ArrayDesc::of(e, section, Scalar::U8, 1, pos));
                        array_child = false;
                    }
                    "DataArray" => {
                        let t = attr(e, "type").unwrap_or_default();
                        let scalar = Scalar::parse(&t)
                            .ok_or_else(|| err_at(data, pos, "DataArray", format!("type {t:?}")))?;
                        let components = attr(e, "NumberOfComponents")
                            .and_then(|v| v.parse().ok())
                            .unwrap_or(1);
                        let desc = ArrayDesc::of(e, section, scalar, components, pos);
                        if let Some(p) = pieces.last_mut() {
                            if is_empty {
                                p.arrays.push(desc);
                            } else {
                                let mut desc = desc;
                                let from = reader.buffer_position() as usize + skipped;
                                let n = skip_data(&mut reader);
                                desc.text = from..from + n;
                                skipped += n;
                                current = Some(desc);
                                array_child = false;
                            }
                        }
                    }
                    _ => {}
                }
            }
            Event::Text(_) | Event::CData(_) if !array_child => {
                if let Some(c) = current.as_mut() {
                    let end = reader.buffer_position() as usize + skipped;
                    // CDATA's markers are not data.
                    let (from, to) = if matches!(event, Event::CData(_)) {
                        (pos + 9, end.saturating_sub(3))
                    } else {
                        (pos, end)
                    };
                    if c.text.is_empty() {
                        c.text = from..to;
                    } else {
                        c.text.end = to;
                    }
                }
            }
            Event::End(e) => match e.name().as_ref() {
                "Array" | "DataArray" if section == Section::FieldData => {
                    string_arrays.extend(current.take());
                }
                "DataArray" => {
                    if let (Some(c), Some(p)) = (current.take(), pieces.last_mut()) {
                        p.arrays.push(c);
                    }
                }
                "Points" | "Cells" | "PointData" | "CellData" | "Verts" | "Lines" | "Polys"
                | "Strips" | "Coordinates" | "FieldData" => section = Section::Other,
                _ => {}
            },
            Event::Eof => break,
            _ => {}
        }
    }
    let lattice = LATTICE_TYPES.contains(&file_type.as_str());
    let parallel = matches!(file_type.as_str(), "PUnstructuredGrid" | "PPolyData");
    if index != parallel
        || (file_type != "UnstructuredGrid" && file_type != "PolyData" && !lattice && !parallel)
    {
        return Err(err_at(
            data,
            0,
            "VTKFile",
            format!(
                "type {file_type:?} is not supported (UnstructuredGrid, PolyData, {} are)",
                LATTICE_TYPES.join(", ")
            ),
        ));
    }
    if lattice && (pieces.len() != 1 || pieces[0].structure.is_none()) {
        return Err(err_at(
            data,
            0,
            &file_type,
            format!(
                "{} pieces: one piece with an Extent is supported",
                pieces.len()
            ),
        ));
    }
    if lattice {
        let limit =
            crate::grid::lattice_limit(file.as_ref().map_or(data.len(), |f| f.end as usize));
        crate::grid::lattice_size(pieces[0].structure.unwrap_or_default(), limit)
            .map_err(|m| err_at(data, 0, &file_type, m))?;
    }
    // The appended block: raw or base64 bytes after the '_' marker.
    let (appended, appended_base64) = match appended_at {
        Some(at) => {
            let tag_end = data[at..]
                .iter()
                .position(|&b| b == b'>')
                .map(|i| at + i)
                .ok_or_else(|| err_at(data, at, "AppendedData", "unterminated tag"))?;
            let tag = String::from_utf8_lossy(&data[at..tag_end]);
            let base64 = tag.contains("base64");
            let underscore = data[tag_end..]
                .iter()
                .position(|&b| b == b'_')
                .map(|i| tag_end + i + 1)
                .ok_or_else(|| err_at(data, tag_end, "AppendedData", "no '_' marker"))?;
            (Some((underscore, &data[underscore..])), base64)
        }
        None => (None, false),
    };
    let ctx = Ctx {
        data,
        big_endian,
        header,
        zlib,
        appended,
        appended_base64,
        file,
    };
    let mut grid = VtkGrid::default();
    for piece in pieces {
        let part = ctx.piece(piece, file_type == "PolyData", image)?;
        merge(&mut grid, part);
    }
    for a in &string_arrays {
        let bytes: Vec<u8> = match ctx.values(a, None)? {
            Values::I64(v) => v.into_iter().map(|b| b as u8).collect(),
            Values::F64(v) => v.into_iter().map(|b| b as u8).collect(),
        };
        grid.string_tables
            .push((a.name.clone(), crate::sets::table_strings(&bytes)));
    }
    Ok(grid)
}

/// Step the reader over an array's data, up to the next markup, and say how many
/// bytes that was. quick-xml would scan the same bytes and check they are UTF-8 on
/// the way (a tenth of reading an inline million-cell VTU, `perf`); the data is
/// base64 or numbers, read from the file's bytes later, so only where it ends is
/// wanted here. The reader, left at a '<', reads on as if it had read the text.
fn skip_data(reader: &mut quick_xml::Reader<&[u8]>) -> usize {
    let rest: &[u8] = reader.get_ref();
    let n = memchr::memchr(b'<', rest).unwrap_or(rest.len());
    *reader.get_mut() = &rest[n..];
    n
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    memchr::memmem::find(hay, needle)
}

struct Ctx<'a> {
    data: &'a [u8],
    big_endian: bool,
    header: Scalar,
    zlib: bool,
    appended: Option<(usize, &'a [u8])>,
    appended_base64: bool,
    file: Option<AppendedFile<'a>>,
}

impl Ctx<'_> {
    /// The binary data of an array (`None` for ASCII arrays), borrowed from the
    /// file when it is raw and uncompressed.
    fn binary(&self, a: &ArrayDesc) -> Result<Option<Payload<'_>>, FormatError> {
        let ctx = format!("DataArray {:?}", a.name);
        let fail = |m: String| err_at(self.data, a.byte_pos, &ctx, m);
        match a.format.as_str() {
            "ascii" => Ok(None),
            "binary" => {
                let raw = decode_base64(&self.data[a.text.clone()]).map_err(fail)?;
                let data =
                    into_payload(raw, self.header, self.big_endian, self.zlib).map_err(fail)?;
                Ok(Some(data))
            }
            "appended" if self.file.is_some() => {
                self.file_array(a).map(|v| Some(Payload::whole(v)))
            }
            "appended" => {
                let (start, tail) = self.appended.ok_or_else(|| {
                    fail("format=\"appended\" but the file has no AppendedData".into())
                })?;
                let off = a
                    .offset
                    .ok_or_else(|| fail("appended array without offset".into()))?;
                let from = tail.get(off..).ok_or_else(|| {
                    err_at(
                        self.data,
                        start + tail.len(),
                        &ctx,
                        format!("offset {off} is past the end of the appended data"),
                    )
                })?;
                if self.appended_base64 {
                    let end = from.iter().position(|&b| b == b'<').unwrap_or(from.len());
                    let raw = decode_appended_base64(&from[..end], self.header, self.zlib)
                        .map_err(fail)?;
                    let data =
                        into_payload(raw, self.header, self.big_endian, self.zlib).map_err(fail)?;
                    Ok(Some(data))
                } else {
                    let (data, _) = unpack_binary(from, self.header, self.big_endian, self.zlib)
                        .map_err(|m| err_at(self.data, start + off, &ctx, m))?;
                    Ok(Some(match data {
                        Cow::Borrowed(b) => Payload::Borrowed(b),
                        Cow::Owned(v) => Payload::whole(v),
                    }))
                }
            }
            other => Err(fail(format!("format {other:?}"))),
        }
    }

    /// Where an appended array's bytes (header included) start in the file, and the
    /// byte count its header gives, for raw uncompressed data.
    fn file_payload(&self, a: &ArrayDesc) -> Result<(std::fs::File, u64, usize), FormatError> {
        use std::io::{Read, Seek, SeekFrom};
        let f = self.file.ok_or_else(|| self.fail(a, "no appended data"))?;
        let off = a
            .offset
            .ok_or_else(|| self.fail(a, "appended array without offset"))? as u64;
        let at = f.start + off;
        let io = |e: std::io::Error| FormatError::Io {
            path: Some(f.path.to_path_buf()),
            source: e,
        };
        let mut file = meshmorph_core::files::open_input(f.path).map_err(io)?;
        file.seek(SeekFrom::Start(at)).map_err(io)?;
        let h = self.header.size();
        let mut head = [0u8; 8];
        file.read_exact(&mut head[..h]).map_err(|_| {
            FormatError::at_byte(
                at,
                Some(format!("DataArray {:?}", a.name)),
                "the appended data ends inside this array's header",
            )
        })?;
        let n = decode_raw(&head[..h], self.header, self.big_endian, 1)
            .and_then(|v| v.into_i64())
            .and_then(|v| v.first().copied())
            .and_then(|n| usize::try_from(n).ok())
            .ok_or_else(|| self.fail(a, "bad array header"))?;
        if at + (h + n) as u64 > f.end {
            return Err(FormatError::at_byte(
                at,
                Some(format!("DataArray {:?}", a.name)),
                format!("the array's {n} bytes run past the end of the file"),
            ));
        }
        Ok((file, at + h as u64, n))
    }

    /// An appended array read from the file: its data bytes (decompressed).
    fn file_array(&self, a: &ArrayDesc) -> Result<Vec<u8>, FormatError> {
        use std::io::{Read, Seek, SeekFrom};
        let f = self.file.ok_or_else(|| self.fail(a, "no appended data"))?;
        let io = |e: std::io::Error| FormatError::Io {
            path: Some(f.path.to_path_buf()),
            source: e,
        };
        if !self.zlib {
            let (mut file, _, n) = self.file_payload(a)?;
            let mut data = vec![0u8; n];
            file.read_exact(&mut data).map_err(io)?;
            return Ok(data);
        }
        // Compressed: the block header says how many bytes follow.
        let off = a
            .offset
            .ok_or_else(|| self.fail(a, "appended array without offset"))? as u64;
        let mut file = meshmorph_core::files::open_input(f.path).map_err(io)?;
        file.seek(SeekFrom::Start(f.start + off)).map_err(io)?;
        let h = self.header.size();
        let mut first = vec![0u8; 3 * h];
        file.read_exact(&mut first)
            .map_err(|_| self.fail(a, "the appended data ends inside a compression header"))?;
        let blocks = decode_raw(&first, self.header, self.big_endian, 1)
            .and_then(|v| v.into_i64())
            .and_then(|v| v.first().copied())
            .and_then(|n| usize::try_from(n).ok())
            .filter(|&b| ((3 + b) * h) as u64 <= f.end.saturating_sub(f.start + off))
            .ok_or_else(|| self.fail(a, "bad compression header"))?;
        let mut sizes = vec![0u8; blocks * h];
        file.read_exact(&mut sizes)
            .map_err(|_| self.fail(a, "the appended data ends inside a compression header"))?;
        let total: u64 = decode_raw(&sizes, self.header, self.big_endian, blocks)
            .and_then(|v| v.into_i64())
            .ok_or_else(|| self.fail(a, "bad compression header"))?
            .iter()
            .try_fold(0u64, |sum, &x| sum.checked_add(x.max(0) as u64))
            .ok_or_else(|| self.fail(a, "bad compression header"))?;
        if (f.start + off).checked_add(total).is_none_or(|e| e > f.end) {
            return Err(self.fail(a, "the compressed blocks run past the end of the file"));
        }
        let mut all = first;
        all.extend_from_slice(&sizes);
        let mut rest = vec![0u8; total as usize];
        file.read_exact(&mut rest).map_err(io)?;
        all.extend_from_slice(&rest);
        let (data, _) =
            unpack_binary(&all, self.header, self.big_endian, true).map_err(|m| self.fail(a, m))?;
        Ok(data.into_owned())
    }

    /// Raw uncompressed little-endian 64-bit data read from the file straight into
    /// its array, when that is what the array is.
    fn file_direct<T: bytemuck::Pod>(
        &self,
        a: &ArrayDesc,
        scalar: Scalar,
    ) -> Result<Option<Vec<T>>, FormatError> {
        use std::io::Read;
        if self.file.is_none()
            || a.format != "appended"
            || self.zlib
            || self.big_endian
            || a.scalar != scalar
        {
            return Ok(None);
        }
        let (mut file, _, n) = self.file_payload(a)?;
        if n % std::mem::size_of::<T>() != 0 {
            return Err(self.fail(a, format!("{n} bytes is not a whole number of values")));
        }
        let mut v: Vec<T> = vec![T::zeroed(); n / std::mem::size_of::<T>()];
        file.read_exact(bytemuck::cast_slice_mut(&mut v))
            .map_err(|e| FormatError::Io {
                path: self.file.map(|f| f.path.to_path_buf()),
                source: e,
            })?;
        Ok(Some(v))
    }

    fn fail(&self, a: &ArrayDesc, m: impl Into<String>) -> FormatError {
        err_at(self.data, a.byte_pos, &format!("DataArray {:?}", a.name), m)
    }

    fn check_count(
        &self,
        a: &ArrayDesc,
        bytes: &[u8],
        count: Option<usize>,
    ) -> Result<(), FormatError> {
        let n = bytes.len() / a.scalar.size();
        match count {
            Some(c) if c != n => Err(self.fail(a, format!("{c} values expected, {n} found"))),
            _ => Ok(()),
        }
    }

    fn values(&self, a: &ArrayDesc, count: Option<usize>) -> Result<Values, FormatError> {
        let Some(bytes) = self.binary(a)? else {
            return parse_ascii_all(
                &self.data[a.text.clone()],
                a.scalar,
                count.unwrap_or(usize::MAX),
            )
            .map_err(|m| self.fail(a, m));
        };
        self.check_count(a, &bytes, count)?;
        decode_raw(
            &bytes,
            a.scalar,
            self.big_endian,
            bytes.len() / a.scalar.size(),
        )
        .ok_or_else(|| self.fail(a, "bad binary data"))
    }

    /// An inline compressed array inflated straight into native values, when the
    /// file's byte order is this host's (`None` otherwise: the general path).
    fn native<T: bytemuck::Pod>(&self, a: &ArrayDesc) -> Result<Option<Vec<T>>, FormatError> {
        if a.format != "binary" || !self.zlib || self.big_endian || cfg!(target_endian = "big") {
            return Ok(None);
        }
        let fail = |m: String| err_at(self.data, a.byte_pos, &format!("DataArray {:?}", a.name), m);
        let raw = decode_base64(&self.data[a.text.clone()]).map_err(fail)?;
        crate::array::unpack_zlib_as::<T>(&raw, self.header, false)
            .map(Some)
            .map_err(fail)
    }

    /// An uncompressed inline array decoded straight into native values, when the
    /// file's byte order is this host's and the text is the plain case (`None`
    /// otherwise: the general path, which also reports what is wrong).
    fn inline<T: bytemuck::Pod>(&self, a: &ArrayDesc) -> Option<Vec<T>> {
        if a.format != "binary" || self.zlib || self.big_endian || cfg!(target_endian = "big") {
            return None;
        }
        crate::array::decode_base64_as::<T>(&self.data[a.text.clone()], self.header)
    }

    /// An inline array straight into native values, compressed ([`Self::native`]) or
    /// not ([`Self::inline`]); `None` for the general path.
    fn direct<T: bytemuck::Pod>(&self, a: &ArrayDesc) -> Result<Option<Vec<T>>, FormatError> {
        if self.zlib {
            self.native::<T>(a)
        } else {
            Ok(self.inline::<T>(a))
        }
    }

    fn indices(&self, a: &ArrayDesc, count: Option<usize>) -> Result<Vec<usize>, FormatError> {
        let bad = || self.fail(a, "indices must be non-negative integers");
        let wrong = |n: usize| {
            self.fail(
                a,
                format!("{} values expected, {n} found", count.unwrap_or(0)),
            )
        };
        // Compressed Int64 and Int32 (what VTK, meshio and meshmorph write): no byte
        // buffer between zlib and the indices.
        let native = match a.scalar {
            // Same size: cast in place, no second buffer.
            Scalar::I64 => self
                .direct::<i64>(a)?
                .map(|v| v.into_iter().map(|x| x as usize).collect::<Vec<_>>()),
            Scalar::I32 => self
                .direct::<i32>(a)?
                .map(|v| v.into_par_iter().map(|x| x as i64 as usize).collect()),
            _ => None,
        };
        let native = match native {
            Some(v) => Some(v),
            None => self
                .file_direct::<i64>(a, Scalar::I64)?
                .map(|v| v.into_iter().map(|x| x as usize).collect()),
        };
        if let Some(v) = native {
            if count.is_some_and(|c| c != v.len()) {
                return Err(wrong(v.len()));
            }
            return crate::array::no_negative(v).ok_or_else(bad);
        }
        let Some(bytes) = self.binary(a)? else {
            return self
                .values(a, count)?
                .into_i64()
                .ok_or_else(bad)?
                .into_iter()
                .map(|x| usize::try_from(x).map_err(|_| bad()))
                .collect();
        };
        self.check_count(a, &bytes, count)?;
        decode_indices(&bytes, a.scalar, self.big_endian).ok_or_else(bad)
    }

    fn points(&self, a: &ArrayDesc, count: usize) -> Result<Vec<[f64; 3]>, FormatError> {
        if let Some(v) = self.file_direct::<[f64; 3]>(a, Scalar::F64)? {
            if v.len() != count || a.components != 3 {
                return Err(self.fail(a, format!("{count} points expected, {} found", v.len())));
            }
            return Ok(v);
        }
        if a.scalar == Scalar::F64 && a.components == 3 {
            if let Some(v) = self.direct::<[f64; 3]>(a)? {
                if v.len() != count {
                    return Err(self.fail(a, format!("{count} points expected, {} found", v.len())));
                }
                return Ok(v);
            }
        }
        let Some(bytes) = self.binary(a)? else {
            let v = self.values(a, Some(count * 3))?.into_f64();
            return Ok(v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect());
        };
        self.check_count(a, &bytes, Some(count * 3))?;
        decode_points(&bytes, a.scalar, self.big_endian)
            .ok_or_else(|| self.fail(a, "bad binary data"))
    }

    /// The cells of a piece, and for polydata the polydata cell each came from.
    #[allow(clippy::type_complexity)]
    fn cells(
        &self,
        p: &PieceDesc,
        polydata: bool,
    ) -> Result<(VtkCells, Option<Vec<usize>>, Option<String>), FormatError> {
        let find_array =
            |s: Section, name: &str| p.arrays.iter().find(|a| a.section == s && a.name == name);
        if polydata {
            let mut sections = PolySections::default();
            for (s, slot) in [
                (Section::Verts, &mut sections.verts),
                (Section::Lines, &mut sections.lines),
                (Section::Polys, &mut sections.polys),
                (Section::Strips, &mut sections.strips),
            ] {
                if let (Some(c), Some(o)) =
                    (find_array(s, "connectivity"), find_array(s, "offsets"))
                {
                    let conn = self.indices(c, None)?;
                    let mut offsets = vec![0];
                    offsets.extend(self.indices(o, None)?);
                    *slot = Some(PolySection::from_offsets(offsets, conn));
                }
            }
            let (cells, src, note) = sections
                .into_cells_with_source()
                .map_err(|m| err_at(self.data, 0, "PolyData", m))?;
            return Ok((cells, Some(src), note));
        }
        if p.cells == 0 {
            return Ok((
                VtkCells {
                    offsets: vec![0],
                    ..VtkCells::default()
                },
                None,
                None,
            ));
        }
        let get = |name: &str| {
            find_array(Section::Cells, name)
                .ok_or_else(|| err_at(self.data, 0, "Cells", format!("no {name:?} array")))
        };
        let conn = self.indices(get("connectivity")?, None)?;
        let mut offsets = Vec::with_capacity(p.cells.min(conn.len()) + 1);
        offsets.push(0);
        offsets.extend(self.indices(get("offsets")?, Some(p.cells))?);
        let types: Vec<u8> = self
            .indices(get("types")?, Some(p.cells))?
            .into_iter()
            .map(|t| u8::try_from(t).unwrap_or(0))
            .collect();
        let mut faces = Vec::new();
        if let (Some(f), Some(fo)) = (
            find_array(Section::Cells, "faces"),
            find_array(Section::Cells, "faceoffsets"),
        ) {
            let stream = self.indices(f, None)?;
            let ends = self
                .values(fo, Some(p.cells))?
                .into_i64()
                .unwrap_or_default();
            let mut start = 0usize;
            for &end in &ends {
                if end < 0 {
                    faces.push(None);
                    continue;
                }
                let cell = stream.get(start..end as usize).ok_or_else(|| {
                    err_at(self.data, f.byte_pos, "faces", "faceoffsets run past faces")
                })?;
                faces.push(Some(split_faces(cell).ok_or_else(|| {
                    err_at(self.data, f.byte_pos, "faces", "bad polyhedron face stream")
                })?));
                start = end as usize;
            }
        }
        if offsets.last().copied() != Some(conn.len()) || offsets.windows(2).any(|w| w[0] > w[1]) {
            return Err(err_at(
                self.data,
                get("offsets")?.byte_pos,
                "Cells",
                "offsets do not match connectivity",
            ));
        }
        let mut cells = VtkCells {
            types,
            offsets,
            connectivity: conn,
            faces,
        };
        Ok(match cells.split_composite() {
            Some((source, note)) => (cells, Some(source), Some(note)),
            None => (cells, None, None),
        })
    }

    fn piece(
        &self,
        p: PieceDesc,
        polydata: bool,
        image: Option<Image>,
    ) -> Result<VtkGrid, FormatError> {
        let mut grid = VtkGrid::default();
        let points = p.arrays.iter().find(|a| a.section == Section::Points);
        let axes: Vec<&ArrayDesc> = p
            .arrays
            .iter()
            .filter(|a| a.section == Section::Coordinates)
            .collect();
        if let (Some(dims), true) = (p.structure, points.is_none()) {
            if let Some(im) = image {
                grid.points =
                    crate::grid::image_points(dims, p.start, im.origin, im.spacing, im.direction);
            } else if axes.len() == 3 {
                let mut lists = Vec::with_capacity(3);
                for (a, &n) in axes.iter().zip(&dims) {
                    lists.push(self.values(a, Some(n))?.into_f64());
                }
                grid.points = crate::grid::rectilinear_points(&lists[0], &lists[1], &lists[2]);
            }
        }
        if points.is_none() && p.points > 0 && grid.points.is_empty() {
            return Err(err_at(
                self.data,
                0,
                "Points",
                "a piece with points has no Points array",
            ));
        }
        // The points decode on a second thread while this one decodes the cells.
        let (decoded, cells) = std::thread::scope(|scope| {
            let job = points.map(|a| scope.spawn(|| self.points(a, p.points)));
            let cells = match p.structure {
                Some(d) => Ok((crate::grid::structured_cells(d), None, None)),
                None => self.cells(&p, polydata),
            };
            let decoded = job.map(|h| {
                h.join().unwrap_or_else(|_| {
                    Err(err_at(
                        self.data,
                        0,
                        "Points",
                        "the decoder thread panicked",
                    ))
                })
            });
            (decoded, cells)
        });
        if let Some(points) = decoded {
            grid.points = points?;
        }
        let (cells, source, note) = cells?;
        grid.cells = cells;
        grid.notes.extend(note);
        let at = p
            .arrays
            .iter()
            .find(|a| a.section == Section::Cells)
            .map_or(0, |a| a.byte_pos);
        grid.cells.check(grid.points.len()).map_err(|m| {
            err_at(
                self.data,
                at,
                if polydata { "PolyData" } else { "Cells" },
                m,
            )
        })?;
        grid.checked = true;
        grid.structure = p.structure;
        for a in &p.arrays {
            let (is_point, n) = match a.section {
                Section::PointData => (true, p.points),
                Section::CellData => (false, p.cells),
                _ => continue,
            };
            let values = match self.values(a, Some(n * a.components))? {
                Values::F64(x) => FieldValues::F64(x),
                Values::I64(x) => FieldValues::I64(x),
            };
            let mut f = Field {
                name: a.name.clone(),
                components: a.components,
                values,
            };
            if is_point {
                grid.point_data.push(f);
            } else {
                if let Some(src) = &source {
                    f = expand(&f, src).map_err(|m| self.fail(a, m))?;
                }
                grid.cell_data.push(f);
            }
        }
        Ok(grid)
    }
}

/// An array's data bytes: borrowed from the file's, or a decoded buffer with its
/// header left in place (cutting the header off would move every byte after it).
enum Payload<'a> {
    Borrowed(&'a [u8]),
    Owned(Vec<u8>, std::ops::Range<usize>),
}

impl Payload<'_> {
    fn whole(v: Vec<u8>) -> Self {
        let all = 0..v.len();
        Payload::Owned(v, all)
    }
}

impl std::ops::Deref for Payload<'_> {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        match self {
            Payload::Borrowed(b) => b,
            Payload::Owned(v, range) => &v[range.clone()],
        }
    }
}

/// The data of a decoded binary array, reusing its buffer when it is not
/// compressed.
fn into_payload(
    raw: Vec<u8>,
    header: Scalar,
    big_endian: bool,
    zlib: bool,
) -> Result<Payload<'static>, String> {
    if zlib {
        return Ok(Payload::whole(
            unpack_binary(&raw, header, big_endian, true)?
                .0
                .into_owned(),
        ));
    }
    let n = unpack_binary(&raw, header, big_endian, false)?.0.len();
    let h = header.size();
    Ok(Payload::Owned(raw, h..h + n))
}

fn parse_ascii_all(text: &[u8], scalar: Scalar, count: usize) -> Result<Values, String> {
    if count != usize::MAX {
        return parse_ascii(text, scalar, count);
    }
    let n = text
        .split(|b| b.is_ascii_whitespace())
        .filter(|t| !t.is_empty())
        .count();
    parse_ascii(text, scalar, n)
}

/// Appended base64 arrays: decode just enough of the stream for the header, then
/// the whole array.
fn decode_appended_base64(text: &[u8], header: Scalar, zlib: bool) -> Result<Vec<u8>, String> {
    let engine = base64::engine::general_purpose::STANDARD;
    let h = header.size();
    let clean: Vec<u8> = text
        .iter()
        .copied()
        .filter(|b| !b.is_ascii_whitespace())
        .collect();
    let head_chars = if zlib {
        (3 * h).div_ceil(3) * 4
    } else {
        h.div_ceil(3) * 4
    };
    let head = engine
        .decode(clean.get(..head_chars.min(clean.len())).unwrap_or(&[]))
        .or_else(|_| decode_base64(&clean[..head_chars.min(clean.len())]))
        .map_err(|e| format!("bad base64: {e}"))?;
    let read = |at: usize| -> Option<usize> {
        let v = decode_raw(head.get(at..)?, header, false, 1)?.into_i64()?;
        usize::try_from(*v.first()?).ok()
    };
    let total_raw = if zlib {
        let blocks = read(0).ok_or("short header")?;
        // Each block needs a size in the header: more blocks than the text could hold
        // is a bad header (and must not drive the loops below).
        if blocks > clean.len() / 4 * 3 / h {
            return Err(format!("the compression header claims {blocks} blocks"));
        }
        // Header then the compressed sizes; encoded together or separately, so
        // decode the header with its block sizes first.
        let hchars = ((3 + blocks) * h).div_ceil(3) * 4;
        let full_head = decode_base64(clean.get(..hchars.min(clean.len())).unwrap_or(&[]))?;
        let sum: usize = (0..blocks)
            .map(|b| {
                decode_raw(
                    full_head.get((3 + b) * h..).unwrap_or(&[]),
                    header,
                    false,
                    1,
                )
                .and_then(|v| v.into_i64())
                .and_then(|v| v.first().copied())
                .and_then(|v| usize::try_from(v).ok())
                .unwrap_or(0)
            })
            .fold(0usize, usize::saturating_add);
        // Separate encodings: header chars then data chars. The sizes are data
        // (found by cargo fuzz: a claimed size near 2^63 overflowed): saturate, and
        // the slice below is cut to the text there is.
        let sep = hchars.saturating_add(sum.div_ceil(3).saturating_mul(4));
        let joint = ((3 + blocks) * h)
            .saturating_add(sum)
            .div_ceil(3)
            .saturating_mul(4);
        let take = if clean.get(hchars - 1) == Some(&b'=') {
            sep
        } else {
            joint
        };
        return decode_base64(clean.get(..take.min(clean.len())).unwrap_or(&[]));
    } else {
        read(0).ok_or("short header")? + h
    };
    let joint = total_raw.div_ceil(3) * 4;
    let sep = head_chars + (total_raw - h).div_ceil(3) * 4;
    let take = if clean.get(head_chars - 1) == Some(&b'=') {
        sep
    } else {
        joint
    };
    decode_base64(clean.get(..take.min(clean.len())).unwrap_or(&[]))
}

fn split_faces(cell: &[usize]) -> Option<Vec<Vec<usize>>> {
    let n = *cell.first()?;
    let mut at = 1;
    let mut faces = Vec::with_capacity(n.min(cell.len()));
    for _ in 0..n {
        let k = *cell.get(at)?;
        faces.push(cell.get(at + 1..at + 1 + k)?.to_vec());
        at += 1 + k;
    }
    Some(faces)
}

/// `f`'s values for each entity in `source` (an index into `f` each): a split cell's
/// data repeated for every piece, or cells reordered. A file's field may hold fewer
/// values than its cells need: that is an error naming the field.
pub(crate) fn expand(f: &Field, source: &[usize]) -> Result<Field, String> {
    let c = f.components;
    let held = f.values.len().checked_div(c).unwrap_or(0);
    if let Some(&past) = source.iter().find(|&&s| s >= held) {
        return Err(format!(
            "cell data {:?} holds {held} cells' values, but cell {past}'s are asked for",
            f.name
        ));
    }
    let values = match &f.values {
        FieldValues::F64(v) => FieldValues::F64(
            source
                .iter()
                .flat_map(|&s| v[s * c..(s + 1) * c].iter().copied())
                .collect(),
        ),
        FieldValues::I64(v) => FieldValues::I64(
            source
                .iter()
                .flat_map(|&s| v[s * c..(s + 1) * c].iter().copied())
                .collect(),
        ),
    };
    Ok(Field {
        name: f.name.clone(),
        components: c,
        values,
    })
}

/// Append piece `b` to `a`, shifting point indices.
fn merge(a: &mut VtkGrid, b: VtkGrid) {
    if a.points.is_empty() && a.cells.types.is_empty() {
        *a = b;
        return;
    }
    let shift = a.points.len();
    a.points.extend(b.points);
    let base = a.cells.connectivity.len();
    a.cells
        .connectivity
        .extend(b.cells.connectivity.iter().map(|&p| p + shift));
    a.cells
        .offsets
        .extend(b.cells.offsets.iter().skip(1).map(|&o| o + base));
    a.cells.types.extend(b.cells.types);
    if !a.cells.faces.is_empty() || !b.cells.faces.is_empty() {
        let na = a.cells.types.len() - b.cells.offsets.len() + 1;
        a.cells.faces.resize(na, None);
        let nb = b.cells.offsets.len() - 1;
        let mut bf = b.cells.faces;
        bf.resize(nb, None);
        a.cells.faces.extend(bf.into_iter().map(|f| {
            f.map(|fs| {
                fs.into_iter()
                    .map(|x| x.into_iter().map(|p| p + shift).collect())
                    .collect()
            })
        }));
    }
    for (mine, theirs) in [
        (&mut a.point_data, b.point_data),
        (&mut a.cell_data, b.cell_data),
    ] {
        for f in theirs {
            if let Some(m) = mine
                .iter_mut()
                .find(|m| m.name == f.name && m.components == f.components)
            {
                match (&mut m.values, f.values) {
                    (FieldValues::F64(x), FieldValues::F64(y)) => x.extend(y),
                    (FieldValues::I64(x), FieldValues::I64(y)) => x.extend(y),
                    (FieldValues::F64(x), FieldValues::I64(y)) => {
                        x.extend(y.into_iter().map(|v| v as f64))
                    }
                    (FieldValues::I64(_), FieldValues::F64(_)) => {}
                }
            }
        }
    }
}

/// How array data is stored in a written file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum XmlEncoding {
    Ascii,
    /// Inline base64 (`format="binary"`).
    Base64,
    /// Appended raw binary.
    Raw,
    /// Appended base64.
    AppendedBase64,
}

struct OutArray {
    name: String,
    scalar: Scalar,
    components: usize,
    bytes: Vec<u8>,
    ascii: String,
}

fn out_f64(name: &str, components: usize, v: &[f64], enc: XmlEncoding) -> OutArray {
    let (bytes, ascii) = if enc == XmlEncoding::Ascii {
        (
            Vec::new(),
            v.iter()
                .map(|x| format!("{x:?}"))
                .collect::<Vec<_>>()
                .join(" "),
        )
    } else {
        (f64_bytes(v), String::new())
    };
    OutArray {
        name: name.into(),
        scalar: Scalar::F64,
        components,
        bytes,
        ascii,
    }
}

fn out_i64(name: &str, components: usize, v: &[i64], enc: XmlEncoding) -> OutArray {
    let (bytes, ascii) = if enc == XmlEncoding::Ascii {
        (
            Vec::new(),
            v.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(" "),
        )
    } else {
        (i64_bytes(v), String::new())
    };
    OutArray {
        name: name.into(),
        scalar: Scalar::I64,
        components,
        bytes,
        ascii,
    }
}

fn out_u8(name: &str, v: &[u8], enc: XmlEncoding) -> OutArray {
    let (bytes, ascii) = if enc == XmlEncoding::Ascii {
        (
            Vec::new(),
            v.iter()
                .map(|x| x.to_string())
                .collect::<Vec<_>>()
                .join(" "),
        )
    } else {
        (v.to_vec(), String::new())
    };
    OutArray {
        name: name.into(),
        scalar: Scalar::U8,
        components: 1,
        bytes,
        ascii,
    }
}

fn field_arrays(fields: &[Field], enc: XmlEncoding) -> Vec<OutArray> {
    fields
        .iter()
        .map(|f| match &f.values {
            FieldValues::F64(v) => out_f64(&f.name, f.components, v, enc),
            FieldValues::I64(v) => out_i64(&f.name, f.components, v, enc),
        })
        .collect()
}

pub(crate) use meshmorph_core::markup::xml_escape as escape;

struct XmlWriter<'a> {
    out: &'a mut dyn Write,
    enc: XmlEncoding,
    zlib: bool,
    appended: Vec<u8>,
}

impl XmlWriter<'_> {
    fn array(&mut self, a: &OutArray, indent: &str) -> std::io::Result<()> {
        let comps = if a.components > 1 {
            format!(" NumberOfComponents=\"{}\"", a.components)
        } else {
            String::new()
        };
        let head = format!(
            "{indent}<DataArray type=\"{}\" Name=\"{}\"{comps}",
            a.scalar.xml_name(),
            escape(&a.name)
        );
        match self.enc {
            XmlEncoding::Ascii => writeln!(
                self.out,
                "{head} format=\"ascii\">\n{indent}  {}\n{indent}</DataArray>",
                a.ascii
            ),
            XmlEncoding::Base64 => {
                let text = encode_base64(&a.bytes, self.zlib);
                writeln!(
                    self.out,
                    "{head} format=\"binary\">\n{indent}  {text}\n{indent}</DataArray>"
                )
            }
            XmlEncoding::Raw | XmlEncoding::AppendedBase64 => {
                let offset = self.appended.len();
                if self.enc == XmlEncoding::Raw {
                    self.appended
                        .extend_from_slice(&pack_binary(&a.bytes, self.zlib));
                } else {
                    self.appended
                        .extend_from_slice(encode_base64(&a.bytes, self.zlib).as_bytes());
                }
                writeln!(self.out, "{head} format=\"appended\" offset=\"{offset}\"/>")
            }
        }
    }
}

/// Base64 of one array as VTK writes it: header and data in one stream when
/// uncompressed; a compressed array's block header encoded on its own, then its data.
fn encode_base64(data: &[u8], zlib: bool) -> String {
    let packed = pack_binary(data, zlib);
    let e = base64::engine::general_purpose::STANDARD;
    if zlib {
        let hlen = (3 + u64_at(&packed, 0)) * 8;
        format!("{}{}", e.encode(&packed[..hlen]), e.encode(&packed[hlen..]))
    } else {
        e.encode(&packed)
    }
}

fn u64_at(b: &[u8], at: usize) -> usize {
    b.get(at..at + 8)
        .and_then(|s| s.try_into().ok())
        .map_or(0, u64::from_le_bytes) as usize
}

/// Write a `.vtu` (or, with `polydata`, a `.vtp` of vertices, lines and polygons).
pub fn write_xml(
    grid: &VtkGrid,
    out: &mut dyn Write,
    enc: XmlEncoding,
    zlib: bool,
    polydata: bool,
) -> Result<(), FormatError> {
    write_xml_as(
        grid,
        out,
        enc,
        zlib,
        if polydata {
            XmlKind::PolyData
        } else {
            XmlKind::UnstructuredGrid
        },
    )
}

/// The dataset's string tables in FieldData, as UInt8 arrays of the strings'
/// bytes with a 0 after each: VTK's own `type="String"` arrays stop meshio's
/// reader (it knows numeric arrays only), and every reader takes bytes.
pub(crate) fn write_string_tables(
    out: &mut dyn Write,
    tables: &[(String, Vec<String>)],
) -> std::io::Result<()> {
    if tables.is_empty() {
        return Ok(());
    }
    writeln!(out, "    <FieldData>")?;
    for (name, strings) in tables {
        let bytes = crate::sets::table_bytes(strings);
        writeln!(
            out,
            "      <DataArray type=\"UInt8\" Name=\"{}\" NumberOfTuples=\"{}\" format=\"ascii\">",
            escape(name),
            bytes.len()
        )?;
        let text: Vec<String> = bytes.iter().map(u8::to_string).collect();
        writeln!(out, "        {}", text.join(" "))?;
        writeln!(out, "      </DataArray>")?;
    }
    writeln!(out, "    </FieldData>")
}

/// The XML dataset types written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum XmlKind {
    UnstructuredGrid,
    PolyData,
    /// `.vts`: the grid's points on its lattice (`grid.structure`), no cells.
    StructuredGrid,
}

/// Write `grid` as a VTK XML file of `kind`.
pub fn write_xml_as(
    grid: &VtkGrid,
    out: &mut dyn Write,
    enc: XmlEncoding,
    zlib: bool,
    kind: XmlKind,
) -> Result<(), FormatError> {
    let polydata = kind == XmlKind::PolyData;
    let structure = match (kind, grid.structure) {
        (XmlKind::StructuredGrid, Some(d)) => Some(d),
        (XmlKind::StructuredGrid, None) => {
            return Err(FormatError::Unsupported(
                ".vts holds structured grids; this mesh has no point lattice (write .vtu)".into(),
            ))
        }
        _ => None,
    };
    let mut w = XmlWriter {
        out,
        enc,
        zlib,
        appended: Vec::new(),
    };
    let kind = match kind {
        XmlKind::PolyData => "PolyData",
        XmlKind::UnstructuredGrid => "UnstructuredGrid",
        XmlKind::StructuredGrid => "StructuredGrid",
    };
    let compressor = if zlib && enc != XmlEncoding::Ascii {
        " compressor=\"vtkZLibDataCompressor\""
    } else {
        ""
    };
    writeln!(w.out, "<?xml version=\"1.0\"?>")?;
    writeln!(w.out, "<VTKFile type=\"{kind}\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\"{compressor}>")?;
    match structure {
        Some(d) => writeln!(
            w.out,
            "  <{kind} WholeExtent=\"0 {} 0 {} 0 {}\">",
            d[0].saturating_sub(1),
            d[1].saturating_sub(1),
            d[2].saturating_sub(1)
        )?,
        None => writeln!(w.out, "  <{kind}>")?,
    }
    write_string_tables(w.out, &grid.string_tables)?;
    let n = grid.cells.types.len();
    let mut order: Vec<usize> = (0..n).collect();
    if polydata {
        let rank = |t: u8| match t {
            1 => Ok(0),
            3 => Ok(1),
            5 | 9 | 7 => Ok(2),
            other => Err(FormatError::Unsupported(format!(
                ".vtp holds vertices, lines and polygons, not VTK cell type {other}; write .vtu"
            ))),
        };
        let ranks: Vec<u8> = grid
            .cells
            .types
            .iter()
            .map(|&t| rank(t))
            .collect::<Result<_, _>>()?;
        order.sort_by_key(|&i| ranks[i]);
        let count = |r: u8| ranks.iter().filter(|&&x| x == r).count();
        writeln!(w.out, "    <Piece NumberOfPoints=\"{}\" NumberOfVerts=\"{}\" NumberOfLines=\"{}\" NumberOfStrips=\"0\" NumberOfPolys=\"{}\">", grid.points.len(), count(0), count(1), count(2))?;
    } else if let Some(d) = structure {
        writeln!(
            w.out,
            "    <Piece Extent=\"0 {} 0 {} 0 {}\">",
            d[0].saturating_sub(1),
            d[1].saturating_sub(1),
            d[2].saturating_sub(1)
        )?;
    } else {
        writeln!(
            w.out,
            "    <Piece NumberOfPoints=\"{}\" NumberOfCells=\"{n}\">",
            grid.points.len()
        )?;
    }
    let reorder = |f: &Field| -> std::io::Result<Field> {
        if !polydata {
            return Ok(f.clone());
        }
        expand(f, &order).map_err(std::io::Error::other)
    };
    writeln!(w.out, "      <PointData>")?;
    for a in field_arrays(&grid.point_data, enc) {
        w.array(&a, "        ")?;
    }
    writeln!(w.out, "      </PointData>")?;
    writeln!(w.out, "      <CellData>")?;
    let cell_fields: Vec<Field> = grid
        .cell_data
        .iter()
        .map(reorder)
        .collect::<std::io::Result<_>>()?;
    for a in field_arrays(&cell_fields, enc) {
        w.array(&a, "        ")?;
    }
    writeln!(w.out, "      </CellData>")?;
    writeln!(w.out, "      <Points>")?;
    let flat: Vec<f64> = grid.points.iter().flatten().copied().collect();
    w.array(&out_f64("Points", 3, &flat, enc), "        ")?;
    writeln!(w.out, "      </Points>")?;
    let cell =
        |i: usize| &grid.cells.connectivity[grid.cells.offsets[i]..grid.cells.offsets[i + 1]];
    if polydata {
        for (r, tag) in [(0u8, "Verts"), (1, "Lines"), (2, "Polys")] {
            let members: Vec<usize> = order
                .iter()
                .copied()
                .filter(|&i| match grid.cells.types[i] {
                    1 => r == 0,
                    3 => r == 1,
                    _ => r == 2,
                })
                .collect();
            let mut conn = Vec::new();
            let mut offs = Vec::new();
            for &i in &members {
                conn.extend(cell(i).iter().map(|&p| p as i64));
                offs.push(conn.len() as i64);
            }
            writeln!(w.out, "      <{tag}>")?;
            w.array(&out_i64("connectivity", 1, &conn, enc), "        ")?;
            w.array(&out_i64("offsets", 1, &offs, enc), "        ")?;
            writeln!(w.out, "      </{tag}>")?;
        }
    } else if structure.is_none() {
        writeln!(w.out, "      <Cells>")?;
        let conn: Vec<i64> = grid.cells.connectivity.iter().map(|&p| p as i64).collect();
        let offs: Vec<i64> = grid.cells.offsets[1..].iter().map(|&p| p as i64).collect();
        w.array(&out_i64("connectivity", 1, &conn, enc), "        ")?;
        w.array(&out_i64("offsets", 1, &offs, enc), "        ")?;
        w.array(&out_u8("types", &grid.cells.types, enc), "        ")?;
        if grid.cells.faces.iter().any(Option::is_some) {
            let mut stream = Vec::new();
            let mut ends = Vec::new();
            for f in &grid.cells.faces {
                match f {
                    Some(faces) => {
                        stream.push(faces.len() as i64);
                        for face in faces {
                            stream.push(face.len() as i64);
                            stream.extend(face.iter().map(|&p| p as i64));
                        }
                        ends.push(stream.len() as i64);
                    }
                    None => ends.push(-1),
                }
            }
            w.array(&out_i64("faces", 1, &stream, enc), "        ")?;
            w.array(&out_i64("faceoffsets", 1, &ends, enc), "        ")?;
        }
        writeln!(w.out, "      </Cells>")?;
    }
    writeln!(w.out, "    </Piece>")?;
    writeln!(w.out, "  </{kind}>")?;
    if matches!(enc, XmlEncoding::Raw | XmlEncoding::AppendedBase64) {
        let e = if enc == XmlEncoding::Raw {
            "raw"
        } else {
            "base64"
        };
        write!(w.out, "  <AppendedData encoding=\"{e}\">\n   _")?;
        let appended = std::mem::take(&mut w.appended);
        w.out.write_all(&appended)?;
        writeln!(w.out, "\n  </AppendedData>")?;
    }
    writeln!(w.out, "</VTKFile>")?;
    Ok(())
}

#[cfg(test)]
#[path = "xml_tests.rs"]
mod tests;
