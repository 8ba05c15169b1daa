//! # meshmorph-vtk
//!
//! VTK's file formats: legacy `.vtk` (4.2 and 5.1, ASCII and binary,
//! UNSTRUCTURED_GRID and POLYDATA) and XML `.vtu` / `.vtp` / `.vts` (ascii, inline
//! base64, appended raw or base64, zlib), read and write; the lattice datasets
//! (legacy STRUCTURED_GRID, RECTILINEAR_GRID, STRUCTURED_POINTS; XML `.vtr`,
//! `.vti`) read as structured grids, an image's points computed from its origin,
//! spacing, direction and extent (`vtkImageData`'s index-to-physical rule).
//!
//! Why by hand and not vtkio: vtkio 0.7 is a release candidate whose XML path fails
//! on raw appended data (invalid UTF-8 through quick-xml) and has open bugs with VTU
//! polyhedra, and its serde-based XML model copies every array through text
//! buffers, far from the throughput a binary VTU should read at. Both flavours here
//! share one typed-array layer ([`array`]) and one cell layer ([`grid`]); quick-xml
//! parses the XML structure.
//!
//! VTK cells the model has no type for are read as the model's cells, alike in
//! both flavours, and the read says so: poly-vertices, poly-lines and triangle
//! strips split into vertices, segments and triangles (cell data repeated per
//! piece), pentagonal and hexagonal prisms as polyhedra.
//!
//! Named point and cell sets travel as index arrays with their names in FieldData
//! ([`sets`], `docs/names-in-vtk.md`).
//!
//! Ids travel as the point array `node_id` and the cell array `element_id` (Int64),
//! so Nastran -> VTU -> Nastran keeps every id; Nastran PIDs are the cell array
//! `property_id`. Points keep the input's order.
//!
//! # References
//! "The VTK User's Guide", chapter 19 (VTK file formats); VTK's
//! `vtkXMLDataParser`, `vtkZLibDataCompressor` and `vtkDataReader` for the details
//! the guide leaves out (compressed-block headers, 5.1 OFFSETS/CONNECTIVITY).

pub mod array;
pub mod grid;
pub mod legacy;
pub mod parallel;
pub mod polydata;
pub mod sets;
pub mod vtu_writer;
pub mod xml;

use std::io::Write;

use meshmorph_core::{FormatError, FormatInfo, Input, Mesh, MeshFormat, WriteOptions};

pub use grid::VtkGrid;
pub use legacy::{read_legacy, write_legacy};
pub use xml::{read_xml, read_xml_file, write_xml, write_xml_as, XmlEncoding, XmlKind};

/// The mesh of a grid, with the reader's notes.
fn noted(mut grid: VtkGrid) -> Result<(Mesh, meshmorph_core::ReadNotes), FormatError> {
    let notes = meshmorph_core::ReadNotes {
        notes: std::mem::take(&mut grid.notes),
        ..Default::default()
    };
    Ok((to_mesh(grid)?, notes))
}

fn to_mesh(grid: VtkGrid) -> Result<Mesh, FormatError> {
    grid.into_mesh().map_err(|m| FormatError::Parse {
        location: Default::default(),
        message: m,
    })
}

/// A VTK XML file of the dataset type `type_attr` (`type="PolyData"`) is sure.
fn xml_score(head: &[u8], type_attr: &str) -> u8 {
    let text = String::from_utf8_lossy(&head[..head.len().min(512)]);
    if text.contains("<VTKFile") && text.contains(type_attr) {
        100
    } else {
        0
    }
}

/// Legacy `.vtk`.
pub struct LegacyVtkFormat;

static LEGACY: FormatInfo = FormatInfo {
    name: "vtk",
    description: "VTK legacy (4.2 and 5.1, ASCII and binary)",
    extensions: &["vtk"],
    can_read: true,
    can_write: true,
    write_options: &[
        ("format", "binary (default) or ascii"),
        ("version", "5.1 (default) or 4.2"),
    ],
    read_options: &[],
    surface_only: false,
};

impl MeshFormat for LegacyVtkFormat {
    fn info(&self) -> &FormatInfo {
        &LEGACY
    }
    fn score(&self, head: &[u8]) -> u8 {
        if head.len() >= 22 && head[..22].eq_ignore_ascii_case(b"# vtk DataFile Version") {
            100
        } else {
            0
        }
    }
    fn read(&self, input: Input<'_>) -> Result<Mesh, FormatError> {
        to_mesh(read_legacy(input.data)?)
    }
    fn read_path_noted(
        &self,
        path: &std::path::Path,
        options: &meshmorph_core::ReadOptions,
    ) -> Result<(Mesh, meshmorph_core::ReadNotes), FormatError> {
        options.check_known_read(&LEGACY)?;
        let data = meshmorph_core::files::read_format_input(path)?;
        noted(read_legacy(&data)?)
    }
    fn write(
        &self,
        mesh: &Mesh,
        out: &mut dyn Write,
        options: &WriteOptions,
    ) -> Result<(), FormatError> {
        options.check_known(&LEGACY)?;
        let binary = options.choice("format", &["binary", "ascii"], "binary")? == "binary";
        let v51 = options.choice("version", &["5.1", "4.2"], "5.1")? == "5.1";
        write_legacy(&VtkGrid::from_mesh(mesh), out, binary, v51)
    }
}

/// XML `.vtu`, `.vtp` and `.vts`.
pub struct XmlVtkFormat {
    kind: XmlKind,
}

impl XmlVtkFormat {
    pub const UNSTRUCTURED: XmlVtkFormat = XmlVtkFormat {
        kind: XmlKind::UnstructuredGrid,
    };
    pub const POLYDATA: XmlVtkFormat = XmlVtkFormat {
        kind: XmlKind::PolyData,
    };
    pub const STRUCTURED: XmlVtkFormat = XmlVtkFormat {
        kind: XmlKind::StructuredGrid,
    };
}

const XML_OPTIONS: &[(&str, &str)] = &[
    (
        "encoding",
        "base64 (default, inline binary), raw (appended), appended-base64 or ascii",
    ),
    ("compress", "none (default) or zlib"),
];

static VTU: FormatInfo = FormatInfo {
    name: "vtu",
    description: "VTK XML UnstructuredGrid",
    extensions: &["vtu"],
    can_read: true,
    can_write: true,
    write_options: XML_OPTIONS,
    read_options: &[],
    surface_only: false,
};

static VTS: FormatInfo = FormatInfo {
    name: "vts",
    description: "VTK XML StructuredGrid (one piece; written for meshes read as structured)",
    extensions: &["vts"],
    can_read: true,
    can_write: true,
    write_options: XML_OPTIONS,
    read_options: &[],
    surface_only: false,
};

static VTP: FormatInfo = FormatInfo {
    name: "vtp",
    description: "VTK XML PolyData (vertices, lines, polygons)",
    extensions: &["vtp"],
    can_read: true,
    can_write: true,
    write_options: XML_OPTIONS,
    read_options: &[],
    surface_only: false,
};

impl MeshFormat for XmlVtkFormat {
    fn info(&self) -> &FormatInfo {
        match self.kind {
            XmlKind::PolyData => &VTP,
            XmlKind::UnstructuredGrid => &VTU,
            XmlKind::StructuredGrid => &VTS,
        }
    }
    fn score(&self, head: &[u8]) -> u8 {
        xml_score(
            head,
            match self.kind {
                XmlKind::PolyData => "type=\"PolyData\"",
                XmlKind::UnstructuredGrid => "type=\"UnstructuredGrid\"",
                XmlKind::StructuredGrid => "type=\"StructuredGrid\"",
            },
        )
    }
    fn read(&self, input: Input<'_>) -> Result<Mesh, FormatError> {
        to_mesh(read_xml(input.data)?)
    }
    fn read_path(&self, path: &std::path::Path) -> Result<Mesh, FormatError> {
        to_mesh(read_xml_file(path)?)
    }
    fn read_path_noted(
        &self,
        path: &std::path::Path,
        options: &meshmorph_core::ReadOptions,
    ) -> Result<(Mesh, meshmorph_core::ReadNotes), FormatError> {
        options.check_known_read(self.info())?;
        noted(read_xml_file(path)?)
    }
    fn write(
        &self,
        mesh: &Mesh,
        out: &mut dyn Write,
        options: &WriteOptions,
    ) -> Result<(), FormatError> {
        options.check_known(self.info())?;
        let (enc, zlib) = xml_encoding(options)?;
        match self.kind {
            XmlKind::UnstructuredGrid => vtu_writer::write_vtu(mesh, out, enc, zlib),
            kind => write_xml_as(&VtkGrid::from_mesh(mesh), out, enc, zlib, kind),
        }
    }
}

/// The encoding and compression `options` ask an XML file for.
fn xml_encoding(options: &WriteOptions) -> Result<(XmlEncoding, bool), FormatError> {
    let enc = match options.choice(
        "encoding",
        &["base64", "raw", "appended-base64", "ascii"],
        "base64",
    )? {
        "raw" => XmlEncoding::Raw,
        "appended-base64" => XmlEncoding::AppendedBase64,
        "ascii" => XmlEncoding::Ascii,
        _ => XmlEncoding::Base64,
    };
    let zlib = options.choice("compress", &["none", "zlib"], "none")? == "zlib";
    Ok((enc, zlib))
}

/// Parallel XML `.pvtu` and `.pvtp`: an index and its pieces ([`parallel`]).
pub struct ParallelVtkFormat {
    kind: XmlKind,
}

impl ParallelVtkFormat {
    pub const UNSTRUCTURED: ParallelVtkFormat = ParallelVtkFormat {
        kind: XmlKind::UnstructuredGrid,
    };
    pub const POLYDATA: ParallelVtkFormat = ParallelVtkFormat {
        kind: XmlKind::PolyData,
    };
}

/// The most pieces a write cuts a mesh into.
const MAX_PIECES: usize = 1 << 16;

const PARALLEL_OPTIONS: &[(&str, &str)] = &[
    (
        "pieces",
        "how many pieces (default 1), cut along a Hilbert curve with about equal point counts",
    ),
    (
        "encoding",
        "the pieces' encoding: base64 (default), raw, appended-base64 or ascii",
    ),
    (
        "compress",
        "the pieces' compression: none (default) or zlib",
    ),
    (
        "piece",
        "write only piece K (from 0) and, for K = 0, the index: each rank of a run over several processes writes its own",
    ),
    (
        meshmorph_core::PART_OPTION,
        "K/N: the mesh is the K-th part (from 0) of one that N processes write, each its own part as piece K (piece 0's also the index)",
    ),
    (
        "set_layers",
        "with part: each point set's and cell set's layer, in name order, as P;C with each list dot-separated (the N processes must agree them: the whole mesh's layout)",
    ),
];

const PARALLEL_READ_OPTIONS: &[(&str, &str)] = &[(
    meshmorph_core::PART_OPTION,
    "K/N: read only the K-th (from 0) of N runs of the pieces, for one of N processes that each read their own (every piece must carry GlobalPointIds)",
)];

/// `K/N` with K < N, from an option's value.
fn part_option(
    options: &meshmorph_core::FormatOptions,
) -> Result<Option<(usize, usize)>, FormatError> {
    let Some(value) = options.get(meshmorph_core::PART_OPTION) else {
        return Ok(None);
    };
    value
        .split_once('/')
        .and_then(|(k, n)| {
            Some((
                k.trim().parse::<usize>().ok()?,
                n.trim().parse::<usize>().ok()?,
            ))
        })
        .filter(|(k, n)| k < n && *n <= MAX_PIECES)
        .map(Some)
        .ok_or_else(|| {
            FormatError::Unsupported(format!(
                "option part={value}: expected K/N, K from 0 to N - 1 (N at most {MAX_PIECES})"
            ))
        })
}

/// Each point set's, then each cell set's layer.
type SetLayerLists = (Vec<usize>, Vec<usize>);

/// `P;C` of dot-separated layer numbers (see the `set_layers` option).
fn set_layers_option(
    options: &meshmorph_core::FormatOptions,
) -> Result<Option<SetLayerLists>, FormatError> {
    let Some(value) = options.get("set_layers") else {
        return Ok(None);
    };
    let list = |text: &str| -> Option<Vec<usize>> {
        if text.trim().is_empty() {
            return Some(Vec::new());
        }
        text.split('.')
            .map(|v| v.trim().parse::<usize>().ok().filter(|&l| l < 1 << 16))
            .collect()
    };
    value
        .split_once(';')
        .and_then(|(p, c)| Some((list(p)?, list(c)?)))
        .map(Some)
        .ok_or_else(|| {
            FormatError::Unsupported(format!(
                "option set_layers={value}: expected P;C, each a dot-separated list of layers"
            ))
        })
}

static PVTU: FormatInfo = FormatInfo {
    name: "pvtu",
    description: "VTK parallel XML UnstructuredGrid (an index and its .vtu pieces)",
    extensions: &["pvtu"],
    can_read: true,
    can_write: true,
    write_options: PARALLEL_OPTIONS,
    read_options: PARALLEL_READ_OPTIONS,
    surface_only: false,
};

static PVTP: FormatInfo = FormatInfo {
    name: "pvtp",
    description: "VTK parallel XML PolyData (an index and its .vtp pieces)",
    extensions: &["pvtp"],
    can_read: true,
    can_write: true,
    write_options: PARALLEL_OPTIONS,
    read_options: PARALLEL_READ_OPTIONS,
    surface_only: false,
};

impl MeshFormat for ParallelVtkFormat {
    fn info(&self) -> &FormatInfo {
        match self.kind {
            XmlKind::PolyData => &PVTP,
            _ => &PVTU,
        }
    }
    fn score(&self, head: &[u8]) -> u8 {
        xml_score(
            head,
            match self.kind {
                XmlKind::PolyData => "type=\"PPolyData\"",
                _ => "type=\"PUnstructuredGrid\"",
            },
        )
    }
    fn read(&self, _input: Input<'_>) -> Result<Mesh, FormatError> {
        Err(FormatError::Unsupported(format!(
            "a .{} names its pieces relative to its own folder: read it from a file",
            self.info().name
        )))
    }
    fn read_path(&self, path: &std::path::Path) -> Result<Mesh, FormatError> {
        Ok(parallel::read_parallel(path, self.kind, None)?.0)
    }
    fn read_path_noted(
        &self,
        path: &std::path::Path,
        options: &meshmorph_core::ReadOptions,
    ) -> Result<(Mesh, meshmorph_core::ReadNotes), FormatError> {
        options.check_known_read(self.info())?;
        parallel::read_parallel(path, self.kind, part_option(options)?)
    }
    fn write_files(
        &self,
        mesh: &Mesh,
        output: &std::path::Path,
        options: &WriteOptions,
    ) -> Option<Result<meshmorph_core::Rewritten, FormatError>> {
        Some((|| {
            options.check_known(self.info())?;
            let (enc, zlib) = xml_encoding(options)?;
            if let Some(part) = part_option(options)? {
                if options.get("pieces").is_some() || options.get("piece").is_some() {
                    return Err(FormatError::Unsupported(
                        "option part names the pieces itself: not with pieces or piece".into(),
                    ));
                }
                let layers = set_layers_option(options)?;
                let layer_of = layers.as_ref().map(|(p, c)| (p.as_slice(), c.as_slice()));
                return parallel::write_part(mesh, output, self.kind, part, enc, zlib, layer_of);
            }
            let pieces = options.count("pieces", 1, MAX_PIECES)?;
            let only = match options.get("piece") {
                None => None,
                Some(k) => Some(k.parse::<usize>().ok().filter(|k| *k < pieces).ok_or_else(
                    || {
                        FormatError::Unsupported(format!(
                            "option piece={k}: expected a piece from 0 to {}",
                            pieces - 1
                        ))
                    },
                )?),
            };
            parallel::write_parallel(mesh, output, self.kind, pieces, enc, zlib, only)
        })())
    }
    fn write(
        &self,
        _mesh: &Mesh,
        _out: &mut dyn Write,
        _options: &WriteOptions,
    ) -> Result<(), FormatError> {
        Err(FormatError::Unsupported(format!(
            "a .{} is an index and its pieces: it cannot go to one stream",
            self.info().name
        )))
    }
}

/// XML `.vtr` (RectilinearGrid) and `.vti` (ImageData), read as structured grids:
/// their points computed from the coordinate lists or from the image's origin,
/// spacing and direction, their cells from the lattice. Written as `.vts`.
pub struct XmlLatticeFormat {
    info: &'static FormatInfo,
    type_attr: &'static str,
}

static VTR: FormatInfo = FormatInfo {
    name: "vtr",
    description: "VTK XML RectilinearGrid (read as a structured grid; write .vts)",
    extensions: &["vtr"],
    can_read: true,
    can_write: false,
    write_options: &[],
    read_options: &[],
    surface_only: false,
};

static VTI: FormatInfo = FormatInfo {
    name: "vti",
    description: "VTK XML ImageData (read as a structured grid; write .vts)",
    extensions: &["vti"],
    can_read: true,
    can_write: false,
    write_options: &[],
    read_options: &[],
    surface_only: false,
};

impl XmlLatticeFormat {
    pub const RECTILINEAR: XmlLatticeFormat = XmlLatticeFormat {
        info: &VTR,
        type_attr: "type=\"RectilinearGrid\"",
    };
    pub const IMAGE: XmlLatticeFormat = XmlLatticeFormat {
        info: &VTI,
        type_attr: "type=\"ImageData\"",
    };
}

impl MeshFormat for XmlLatticeFormat {
    fn info(&self) -> &FormatInfo {
        self.info
    }
    fn score(&self, head: &[u8]) -> u8 {
        xml_score(head, self.type_attr)
    }
    fn read(&self, input: Input<'_>) -> Result<Mesh, FormatError> {
        to_mesh(read_xml(input.data)?)
    }
    fn read_path(&self, path: &std::path::Path) -> Result<Mesh, FormatError> {
        to_mesh(read_xml_file(path)?)
    }
}
