//! Parallel VTK XML files: `.pvtu` (PUnstructuredGrid) and `.pvtp` (PPolyData), an
//! index that names its pieces, each a `.vtu` / `.vtp` file of its own.
//!
//! Reading: every `<Piece Source="...">` (relative to the index's folder) is read
//! as a file of its own, and the pieces are joined into one mesh by
//! [`meshmorph_partition::join`]: shared points once, matched by `GlobalPointIds`
//! or `node_id`, ghost cells (`vtkGhostType`) left out. The index's `GhostLevel`
//! is not needed for that (a level without flags is noted). The sets' name
//! tables are taken from the index's FieldData where a piece has none (VTK's
//! writers put the dataset's FieldData there). The pieces are declared as files of
//! the read, so that no run writes over them.
//!
//! Writing: the mesh cut into `pieces` pieces along a Hilbert curve
//! ([`meshmorph_partition::split`]), each written as `NAME/NAME_K.vtu` beside
//! `NAME.pvtu` (the layout ParaView writes), with the same arrays in every piece
//! (the sets laid out as the whole mesh's are) and the index declaring them: VTK's
//! readers read only the arrays an index declares.
//!
//! Reference: "VTK File Formats", the parallel (`P`) XML file types; VTK's
//! `vtkXMLPUnstructuredDataReader` for how sources resolve.

use std::path::{Path, PathBuf};

use meshmorph_core::{names, FieldValues, FormatError, Mesh, ReadNotes, Rewritten, RewrittenFile};
use quick_xml::events::Event;

use crate::grid::VtkGrid;
use crate::sets::{self, Layers};
use crate::xml::{attr, err_at, escape, read_xml_file, XmlEncoding, XmlKind};

/// The index's dataset element and a piece's file extension, by kind.
fn names_of(kind: XmlKind) -> (&'static str, &'static str) {
    match kind {
        XmlKind::PolyData => ("PPolyData", "vtp"),
        _ => ("PUnstructuredGrid", "vtu"),
    }
}

/// What an index file says: its pieces' sources, where each is named, and its
/// ghost level.
struct Index {
    pieces: Vec<(String, usize)>,
    ghost_level: u32,
}

fn parse_index(data: &[u8], kind: XmlKind) -> Result<Index, FormatError> {
    let (dataset, _) = names_of(kind);
    let mut reader = quick_xml::Reader::from_reader(data);
    let mut pieces = Vec::new();
    let mut ghost_level = 0;
    let mut typed = false;
    let mut buf = Vec::new();
    loop {
        let pos = reader.buffer_position() as usize;
        let event = reader
            .read_event_into(&mut buf)
            .map_err(|e| err_at(data, pos, "VTKFile", format!("bad XML: {e}")))?;
        match event {
            Event::Start(e) | Event::Empty(e) => match e.name().as_ref() {
                "VTKFile" => {
                    let t = attr(&e, "type").unwrap_or_default();
                    if t != dataset {
                        return Err(err_at(
                            data,
                            pos,
                            "VTKFile",
                            format!("type {t:?}: expected {dataset:?}"),
                        ));
                    }
                    typed = true;
                }
                name if name == dataset => {
                    ghost_level = attr(&e, "GhostLevel")
                        .and_then(|g| g.trim().parse().ok())
                        .unwrap_or(0);
                }
                "Piece" => match attr(&e, "Source") {
                    Some(s) if !s.trim().is_empty() => pieces.push((s, pos)),
                    _ => return Err(err_at(data, pos, "Piece", "a Piece without a Source")),
                },
                _ => {}
            },
            Event::Eof => break,
            _ => {}
        }
        buf.clear();
    }
    if !typed {
        return Err(err_at(
            data,
            0,
            "VTKFile",
            format!("no VTKFile of type {dataset}"),
        ));
    }
    if pieces.is_empty() {
        return Err(err_at(
            data,
            data.len(),
            dataset,
            "the index names no Piece",
        ));
    }
    Ok(Index {
        pieces,
        ghost_level,
    })
}

/// Read the index at `path` and every piece it names, joined into one mesh; with
/// `part = (k, n)`, only the `k`-th of `n` runs of its pieces (as even as the
/// piece count allows), joined with their global ids kept (every piece must carry
/// `GlobalPointIds`), for one of `n` processes that each read their own. Every
/// piece is declared a file of the read either way.
pub fn read_parallel(
    path: &Path,
    kind: XmlKind,
    part: Option<(usize, usize)>,
) -> Result<(Mesh, ReadNotes), FormatError> {
    let data = meshmorph_core::files::read_format_input(path)?;
    let index = parse_index(&data, kind)?;
    let folder = path.parent().unwrap_or(Path::new(""));
    let mut notes = ReadNotes::default();
    let wanted = match part {
        None => 0..index.pieces.len(),
        Some((k, n)) => {
            let p = index.pieces.len();
            if p < n {
                return Err(FormatError::Unsupported(format!(
                    "{}: {p} piece(s), fewer than the {n} parts asked for",
                    path.display()
                )));
            }
            (k * p / n)..((k + 1) * p / n)
        }
    };
    // VTK's writers put the dataset's FieldData (the sets' names) in the index.
    let tables = crate::xml::index_tables(&data)?;
    let mut meshes = Vec::with_capacity(wanted.len());
    for (at, (source, pos)) in index.pieces.iter().enumerate() {
        let piece: PathBuf = folder.join(source);
        if !wanted.contains(&at) {
            notes.files.push(piece);
            continue;
        }
        if !piece.is_file() {
            return Err(err_at(
                &data,
                *pos,
                "Piece",
                format!("piece {source:?} is not a file ({})", piece.display()),
            ));
        }
        let mut grid = read_xml_file(&piece).map_err(|e| e.in_file(&piece))?;
        for table in &tables {
            if !grid.string_tables.iter().any(|(name, _)| *name == table.0) {
                grid.string_tables.push(table.clone());
            }
        }
        for note in std::mem::take(&mut grid.notes) {
            if !notes.notes.contains(&note) {
                notes.notes.push(note);
            }
        }
        let mesh = grid.into_mesh().map_err(|m| {
            FormatError::Parse {
                location: Default::default(),
                message: m,
            }
            .in_file(&piece)
        })?;
        meshes.push(mesh);
        notes.files.push(piece);
    }
    if part.is_some() {
        if let Some(at) = meshes
            .iter()
            .position(|m| m.point_field(names::GLOBAL_POINT_IDS).is_none())
        {
            return Err(FormatError::Unsupported(format!(
                "{}: a part of the pieces is read only when each carries {} ({} does not)",
                path.display(),
                names::GLOBAL_POINT_IDS,
                index.pieces[wanted.start + at].0
            )));
        }
    }
    let joined = match part {
        None => meshmorph_partition::join(meshes),
        Some(_) => meshmorph_partition::join_part(meshes),
    }
    .map_err(|e| FormatError::Unsupported(format!("the pieces do not join: {e}")))?;
    let flagged = joined
        .notes
        .iter()
        .any(|n| n.contains(names::VTK_GHOST_TYPE));
    if index.ghost_level > 0 && !flagged {
        notes.notes.push(format!(
            "GhostLevel {} but no cell flagged in {}: cells the pieces share may appear more than once",
            index.ghost_level,
            names::VTK_GHOST_TYPE
        ));
    }
    notes.notes.extend(joined.notes);
    Ok((joined.mesh, notes))
}

/// A piece's global point and cell positions, from the arrays the split gave it.
fn positions(piece: &Mesh) -> (Vec<usize>, Vec<usize>) {
    let of = |fields: &[meshmorph_core::Field], name: &str| -> Vec<usize> {
        match fields.iter().find(|f| f.name == name).map(|f| &f.values) {
            Some(FieldValues::I64(v)) => v.iter().map(|&g| g as usize).collect(),
            _ => Vec::new(),
        }
    };
    (
        of(piece.point_data(), names::GLOBAL_POINT_IDS),
        of(piece.cell_data(), names::GLOBAL_CELL_IDS),
    )
}

/// The point and cell arrays a written piece declares (type, name, components),
/// read back from its XML head so that the index says exactly what the pieces hold.
type Declared = Vec<(String, String, usize)>;

fn declared(piece: &[u8]) -> (Declared, Declared) {
    let head = match memchr::memmem::find(piece, b"<AppendedData") {
        Some(at) => &piece[..at],
        None => piece,
    };
    let mut reader = quick_xml::Reader::from_reader(head);
    let mut buf = Vec::new();
    let (mut point, mut cell) = (Vec::new(), Vec::new());
    let mut section = 0u8;
    while let Ok(event) = reader.read_event_into(&mut buf) {
        match event {
            Event::Start(e) | Event::Empty(e) => match e.name().as_ref() {
                "PointData" => section = 1,
                "CellData" => section = 2,
                "Points" | "Cells" | "Verts" | "Lines" | "Polys" | "Strips" => section = 0,
                "DataArray" if section > 0 => {
                    let entry = (
                        attr(&e, "type").unwrap_or_default(),
                        attr(&e, "Name").unwrap_or_default(),
                        attr(&e, "NumberOfComponents")
                            .and_then(|c| c.parse().ok())
                            .unwrap_or(1),
                    );
                    if section == 1 {
                        point.push(entry);
                    } else {
                        cell.push(entry);
                    }
                }
                _ => {}
            },
            Event::End(e) if matches!(e.name().as_ref(), "PointData" | "CellData") => section = 0,
            Event::Eof => break,
            _ => {}
        }
        buf.clear();
    }
    (point, cell)
}

/// The index file of `sources` whose pieces declare `arrays`.
fn index_bytes(kind: XmlKind, arrays: &(Declared, Declared), sources: &[String]) -> Vec<u8> {
    let (dataset, _) = names_of(kind);
    let mut s = String::new();
    s.push_str("<?xml version=\"1.0\"?>\n");
    s.push_str(&format!(
        "<VTKFile type=\"{dataset}\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
    ));
    s.push_str(&format!("  <{dataset} GhostLevel=\"0\">\n"));
    for (tag, list) in [("PPointData", &arrays.0), ("PCellData", &arrays.1)] {
        s.push_str(&format!("    <{tag}>\n"));
        for (t, name, comps) in list {
            let c = if *comps > 1 {
                format!(" NumberOfComponents=\"{comps}\"")
            } else {
                String::new()
            };
            s.push_str(&format!(
                "      <PDataArray type=\"{t}\" Name=\"{}\"{c}/>\n",
                escape(name)
            ));
        }
        s.push_str(&format!("    </{tag}>\n"));
    }
    s.push_str("    <PPoints>\n");
    s.push_str("      <PDataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"/>\n");
    s.push_str("    </PPoints>\n");
    for src in sources {
        s.push_str(&format!("    <Piece Source=\"{}\"/>\n", escape(src)));
    }
    s.push_str(&format!("  </{dataset}>\n</VTKFile>\n"));
    s.into_bytes()
}

/// The index `output` and its `pieces` pieces (see the module doc); with `only`,
/// that piece alone, and the index with piece 0.
pub fn write_parallel(
    mesh: &Mesh,
    output: &Path,
    kind: XmlKind,
    pieces: usize,
    enc: XmlEncoding,
    zlib: bool,
    only: Option<usize>,
) -> Result<Rewritten, FormatError> {
    let (_, ext) = names_of(kind);
    let stem = stem_of(output)?;
    let folder = output.parent().unwrap_or(Path::new(""));
    let shares = meshmorph_partition::assign(mesh, pieces)
        .map_err(|e| FormatError::Unsupported(e.to_string()))?;
    let layers: Layers = sets::mesh_layers(mesh);
    let mut files = Vec::with_capacity(shares.len() + 1);
    let mut sources = Vec::with_capacity(shares.len());
    let mut arrays = None;
    for (k, share) in shares.iter().enumerate() {
        let name = format!("{stem}_{k}.{ext}");
        sources.push(format!("{stem}/{name}"));
        // Asked for one piece: only it (piece 0 also gives the index its arrays).
        if only.is_some_and(|o| o != k) {
            continue;
        }
        let piece = &meshmorph_partition::extract(mesh, share)
            .map_err(|e| FormatError::Unsupported(e.to_string()))?;
        let (points, cells) = positions(piece);
        let bytes = piece_bytes(piece, layers.restricted(&points, &cells), kind, enc, zlib)?;
        if arrays.is_none() {
            arrays = Some(declared(&bytes));
        }
        files.push(RewrittenFile {
            source: PathBuf::new(),
            output: folder.join(stem).join(name),
            bytes,
        });
    }
    if only.is_none_or(|o| o == 0) {
        let index = index_bytes(kind, &arrays.unwrap_or_default(), &sources);
        files.insert(
            0,
            RewrittenFile {
                source: PathBuf::new(),
                output: output.to_path_buf(),
                bytes: index,
            },
        );
    }
    let notes = match only {
        Some(_) => Vec::new(),
        None => stale_pieces(&folder.join(stem), stem, ext, shares.len()),
    };
    Ok(Rewritten { files, notes })
}

/// A piece's file: `piece` with its sets laid out as `layers`.
fn piece_bytes(
    piece: &Mesh,
    layers: Layers,
    kind: XmlKind,
    enc: XmlEncoding,
    zlib: bool,
) -> Result<Vec<u8>, FormatError> {
    let mut bytes = Vec::new();
    match kind {
        XmlKind::PolyData => crate::xml::write_xml_as(
            &VtkGrid::from_mesh_with(piece, layers),
            &mut bytes,
            enc,
            zlib,
            XmlKind::PolyData,
        )?,
        _ => crate::vtu_writer::write_vtu_with(piece, &mut bytes, enc, zlib, layers)?,
    }
    Ok(bytes)
}

/// The index's name before its extension, after which the pieces are named.
fn stem_of(output: &Path) -> Result<&str, FormatError> {
    output
        .file_stem()
        .and_then(|s| s.to_str())
        .filter(|s| !s.is_empty())
        .ok_or_else(|| {
            FormatError::Unsupported(format!(
                "{}: the index's name must be UTF-8 (its pieces are named after it)",
                output.display()
            ))
        })
}

/// One part of a mesh that `part.1` processes write together, each its own:
/// `mesh` itself as piece `part.0` of the index `output` (and piece 0's process
/// writes the index too). `layer_of` gives each point set's and cell set's layer
/// (see [`sets::layering`]), so that every piece has the same arrays; without it
/// the part's own layout is used. The part should carry its global ids
/// ([`meshmorph_partition::join_part`] keeps them) for the pieces to join as the
/// whole.
pub fn write_part(
    mesh: &Mesh,
    output: &Path,
    kind: XmlKind,
    part: (usize, usize),
    enc: XmlEncoding,
    zlib: bool,
    layer_of: Option<(&[usize], &[usize])>,
) -> Result<Rewritten, FormatError> {
    let (index, count) = part;
    let (_, ext) = names_of(kind);
    let stem = stem_of(output)?;
    let folder = output.parent().unwrap_or(Path::new(""));
    let layers = match layer_of {
        Some((points, cells))
            if points.len() == mesh.point_sets().len() && cells.len() == mesh.cell_sets().len() =>
        {
            Layers {
                points: sets::encode_layered(
                    mesh.point_sets(),
                    mesh.points().len(),
                    sets::POINT_SET,
                    points,
                ),
                cells: sets::encode_layered(
                    mesh.cell_sets(),
                    mesh.cell_count(),
                    sets::CELL_SET,
                    cells,
                ),
            }
        }
        Some(_) => {
            return Err(FormatError::Unsupported(
                "the set layout given is not this mesh's sets'".into(),
            ))
        }
        None => sets::mesh_layers(mesh),
    };
    let bytes = piece_bytes(mesh, layers, kind, enc, zlib)?;
    let mut files = Vec::with_capacity(2);
    if index == 0 {
        let sources: Vec<String> = (0..count)
            .map(|k| format!("{stem}/{stem}_{k}.{ext}"))
            .collect();
        files.push(RewrittenFile {
            source: PathBuf::new(),
            output: output.to_path_buf(),
            bytes: index_bytes(kind, &declared(&bytes), &sources),
        });
    }
    files.push(RewrittenFile {
        source: PathBuf::new(),
        output: folder.join(stem).join(format!("{stem}_{index}.{ext}")),
        bytes,
    });
    Ok(Rewritten {
        files,
        notes: Vec::new(),
    })
}

/// A note naming the pieces `{stem}_{k}.{ext}` with `k >= count` that an earlier write
/// left in `folder`. They are left there, as VTK's writers leave them: the new index
/// does not name them, so no reader of it reads them, but a script that globs the
/// folder would.
fn stale_pieces(folder: &Path, stem: &str, ext: &str, count: usize) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(folder) else {
        return Vec::new();
    };
    let prefix = format!("{stem}_");
    let suffix = format!(".{ext}");
    let mut stale: Vec<(usize, String)> = entries
        .filter_map(|e| e.ok())
        .filter_map(|e| {
            let name = e.file_name().into_string().ok()?;
            let k: usize = name
                .strip_prefix(&prefix)?
                .strip_suffix(&suffix)?
                .parse()
                .ok()?;
            (k >= count).then_some((k, name))
        })
        .collect();
    if stale.is_empty() {
        return Vec::new();
    }
    stale.sort();
    let names: Vec<&str> = stale.iter().map(|(_, n)| n.as_str()).collect();
    vec![format!(
        "{}: {} (of an earlier write) left as they are; the new index names pieces 0 to {} only",
        folder.display(),
        names.join(", "),
        count.saturating_sub(1),
    )]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn index(body: &str) -> String {
        format!(
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\">\n<PUnstructuredGrid GhostLevel=\"2\">\n{body}</PUnstructuredGrid>\n</VTKFile>\n"
        )
    }

    #[test]
    fn an_index_names_its_pieces_and_ghost_level() {
        let text = index("<Piece Source=\"a/a_0.vtu\"/>\n<Piece Source=\"b.vtu\"></Piece>\n");
        let i = parse_index(text.as_bytes(), XmlKind::UnstructuredGrid).expect("index");
        let sources: Vec<&str> = i.pieces.iter().map(|(s, _)| s.as_str()).collect();
        assert_eq!(sources, ["a/a_0.vtu", "b.vtu"]);
        assert_eq!(i.ghost_level, 2);
    }

    #[test]
    fn a_broken_index_is_a_located_error() {
        let cases = [
            (index(""), "no Piece"),
            (index("<Piece/>\n"), "without a Source"),
            (
                index("<Piece Source=\"a.vtu\"/>\n")
                    .replace("PUnstructuredGrid\">", "PPolyData\">"),
                "expected \"PUnstructuredGrid\"",
            ),
            (
                "<VTKFile type=\"PUnstructuredGrid\"><Piece Source=\"a\"></VTKFile>".into(),
                "bad XML",
            ),
        ];
        for (text, want) in cases {
            let e = parse_index(text.as_bytes(), XmlKind::UnstructuredGrid)
                .err()
                .unwrap_or_else(|| panic!("{text}: read"))
                .to_string();
            assert!(e.contains(want), "{text}: {e}");
        }
        let e = parse_index(index("<Piece/>\n").as_bytes(), XmlKind::UnstructuredGrid)
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        assert!(e.starts_with("line 4:"), "the Piece's line: {e}");
    }
}
