//! Reading a case's `constant/polyMesh` into a [`PolyMesh`].

use std::io::Read;
use std::path::{Path, PathBuf};

use meshmorph_core::FormatError;

use crate::foamfile::{header, Encoding, Header, Lexer, Token};
use crate::model::{Patch, PointsFile, PolyMesh, Zone};
use crate::stream;

/// The polyMesh folder `path` names: a case folder (its `constant/polyMesh`), the
/// polyMesh folder itself, a case's `constant` folder, or a `.foam` file in a case
/// folder (ParaView's convention for opening a case).
pub fn polymesh_folder(path: &Path) -> Result<PathBuf, FormatError> {
    let case = if path.is_file() {
        path.parent()
            .map(|p| {
                if p.as_os_str().is_empty() {
                    Path::new(".")
                } else {
                    p
                }
            })
            .unwrap_or(Path::new("."))
            .to_path_buf()
    } else {
        path.to_path_buf()
    };
    for candidate in [
        case.join("constant/polyMesh"),
        case.join("polyMesh"),
        case.clone(),
    ] {
        if find(&candidate, "faces").is_some() {
            return Ok(candidate);
        }
    }
    Err(FormatError::Unsupported(format!(
        "{}: no OpenFOAM mesh there (no constant/polyMesh/faces)",
        path.display()
    )))
}

/// Whether `path` is a folder holding an OpenFOAM mesh (see [`polymesh_folder`]).
pub fn is_case_folder(path: &Path) -> bool {
    path.is_dir() && polymesh_folder(path).is_ok()
}

/// `folder/name`, or `folder/name.gz`, whichever exists.
fn find(folder: &Path, name: &str) -> Option<PathBuf> {
    let plain = folder.join(name);
    if plain.is_file() {
        return Some(plain);
    }
    let gz = folder.join(format!("{name}.gz"));
    gz.is_file().then_some(gz)
}

fn is_gzip(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "gz")
}

/// A file's bytes, decompressed when it is `.gz`.
pub fn read_bytes(path: &Path) -> Result<Vec<u8>, FormatError> {
    let raw = meshmorph_core::files::read_format_input(path)?;
    if !is_gzip(path) {
        return Ok(raw);
    }
    let mut out = Vec::new();
    flate2::read::MultiGzDecoder::new(&raw[..])
        .read_to_end(&mut out)
        .map_err(|e| FormatError::Io {
            path: Some(path.to_path_buf()),
            source: e,
        })?;
    Ok(out)
}

/// Read the polyMesh folder `path` names (see [`polymesh_folder`]).
pub fn read_polymesh(path: &Path) -> Result<PolyMesh, FormatError> {
    let folder = polymesh_folder(path)?;
    let mut files = Folder {
        folder: &folder,
        block: stream::BLOCK,
    };
    parse_files(&mut files).map_err(|e| match e {
        FormatError::Unsupported(m) => {
            FormatError::Unsupported(format!("{}: {m}", folder.display()))
        }
        e => e,
    })
}

/// Where a parse finds the polyMesh's files.
trait Files {
    /// File `name`'s path (for errors) and bytes (decompressed), or `None` when
    /// the polyMesh lacks it.
    fn bytes(&mut self, name: &'static str) -> Result<Option<(PathBuf, Vec<u8>)>, FormatError>;

    /// File `name`'s path when it is a plain file on disk, which
    /// [`stream`] reads in blocks.
    fn plain(&mut self, _name: &'static str) -> Option<PathBuf> {
        None
    }

    /// The size of the blocks [`stream`] reads.
    fn block(&self) -> usize {
        stream::BLOCK
    }
}

/// A polyMesh folder on disk.
struct Folder<'a> {
    folder: &'a Path,
    block: usize,
}

impl Files for Folder<'_> {
    fn bytes(&mut self, name: &'static str) -> Result<Option<(PathBuf, Vec<u8>)>, FormatError> {
        match find(self.folder, name) {
            Some(p) => read_bytes(&p).map(|bytes| Some((p, bytes))),
            None => Ok(None),
        }
    }

    fn plain(&mut self, name: &'static str) -> Option<PathBuf> {
        find(self.folder, name).filter(|p| !is_gzip(p))
    }

    fn block(&self) -> usize {
        self.block
    }
}

/// Files asked of a closure.
struct Asked<F>(F);

impl<F> Files for Asked<F>
where
    F: FnMut(&'static str) -> Result<Option<(PathBuf, Vec<u8>)>, FormatError>,
{
    fn bytes(&mut self, name: &'static str) -> Result<Option<(PathBuf, Vec<u8>)>, FormatError> {
        (self.0)(name)
    }
}

/// Parse a polyMesh from its files, each asked of `file` by name (`points`,
/// `faces`, ...): its path (for errors) and bytes (decompressed), or `None` when
/// the folder lacks it. The fuzz target's entry point.
pub fn parse_polymesh(
    file: impl FnMut(&'static str) -> Result<Option<(PathBuf, Vec<u8>)>, FormatError>,
) -> Result<PolyMesh, FormatError> {
    parse_files(&mut Asked(file))
}

fn parse_files(source: &mut dyn Files) -> Result<PolyMesh, FormatError> {
    let required = |source: &mut dyn Files, name: &'static str| {
        source
            .bytes(name)?
            .ok_or_else(|| FormatError::Unsupported(format!("the polyMesh has no {name} file")))
    };
    let mut files = Vec::new();
    let block = source.block();
    let streamed = source
        .plain("points")
        .and_then(|p| stream::points(&p, block).map(|read| (p, read)));
    let (points_path, (points, points_header, prefix, suffix)) = match streamed {
        Some(read) => read,
        None => {
            let (points_path, data) = required(source, "points")?;
            let read = within(&points_path, &data, |data| {
                let mut lx = Lexer::new(data, "points");
                let h = header(&mut lx)?;
                lx.skip_space();
                let prefix = data[..lx.position()].to_vec();
                let n = lx.expect_count("the point count")?;
                let points = lx.vector_list(&h, n)?;
                Ok((points, h, prefix, data[lx.position()..].to_vec()))
            })?;
            (points_path, read)
        }
    };
    files.push(points_path.clone());

    let npoints = points.len();
    let streamed = source
        .plain("faces")
        .and_then(|p| stream::faces(&p, npoints, block).map(|read| (p, read)));
    let (faces_path, (face_offsets, face_nodes)) = match streamed {
        Some(read) => read,
        None => {
            let (faces_path, data) = required(source, "faces")?;
            let read = within(&faces_path, &data, |d| read_faces(d, npoints))?;
            (faces_path, read)
        }
    };
    files.push(faces_path);
    let nfaces = face_offsets.len() - 1;
    let label_file =
        |source: &mut dyn Files, name: &'static str, expected: std::ops::Range<usize>| {
            let streamed = source.plain(name).and_then(|p| {
                stream::labels(&p, block)
                    .filter(|(list, _)| (expected.start..=expected.end).contains(&list.len()))
                    .map(|read| (p, read))
            });
            match streamed {
                Some(read) => Ok(read),
                None => {
                    let (path, data) = required(source, name)?;
                    let read = within(&path, &data, |d| labels(d, name, Some(expected)))?;
                    Ok::<_, FormatError>((path, read))
                }
            }
        };
    let (owner_path, (owner, owner_line)) = label_file(source, "owner", nfaces..nfaces)?;
    files.push(owner_path.clone());
    let (neighbour_path, (neighbour, _)) = label_file(source, "neighbour", 0..nfaces)?;
    files.push(neighbour_path);
    let (boundary_path, data) = required(source, "boundary")?;
    let patches = within(&boundary_path, &data, |d| {
        read_boundary(d, neighbour.len(), nfaces)
    })?;
    files.push(boundary_path);

    let mut zones = [Vec::new(), Vec::new(), Vec::new()];
    for (k, (name, key)) in [
        ("cellZones", "cellLabels"),
        ("faceZones", "faceLabels"),
        ("pointZones", "pointLabels"),
    ]
    .into_iter()
    .enumerate()
    {
        if let Some((p, data)) = source.bytes(name)? {
            zones[k] = within(&p, &data, |d| read_zones(d, name, key, &p))?;
            files.push(p);
        }
    }
    let [cell_zones, face_zones, point_zones] = zones;

    let mesh = PolyMesh {
        points,
        face_offsets,
        face_nodes,
        owner,
        neighbour,
        patches,
        cell_zones,
        face_zones,
        point_zones,
        points_file: PointsFile {
            gzip: is_gzip(&points_path),
            path: points_path,
            encoding: points_header.encoding,
            scalar_bytes: points_header.scalar_bytes,
            prefix,
            suffix,
        },
        files,
        owner_at: (owner_path, owner_line),
    };
    Ok(mesh)
}

/// Parse a file's bytes with `body`, its errors naming the file.
fn within<T>(
    path: &Path,
    data: &[u8],
    body: impl FnOnce(&[u8]) -> Result<T, FormatError>,
) -> Result<T, FormatError> {
    body(data).map_err(|e| e.in_file(path))
}

/// A label list, and the line its count is on; with `expected`, its length must
/// lie in that range (inclusive: one label per face, or per internal face).
fn labels(
    data: &[u8],
    what: &'static str,
    expected: Option<std::ops::Range<usize>>,
) -> Result<(Vec<u32>, u64), FormatError> {
    let mut lx = Lexer::new(data, what);
    let h = header(&mut lx)?;
    lx.skip_space();
    let at = lx.position();
    let n = lx.expect_count("the label count")?;
    if let Some(r) = &expected {
        if n < r.start || n > r.end {
            let want = match r.start == r.end {
                true => format!("{}", r.end),
                false => format!("at most {}", r.end),
            };
            return Err(lx.error_at(at, format!("{n} labels, for {want} faces")));
        }
    }
    let mut list = Vec::new();
    lx.label_list_u32(&h, n, "label", &mut list)?;
    Ok((list, lx.line_at(at)))
}

/// Whether face offsets start at 0, never decrease and end at `nodes`, the
/// labels' count.
pub(crate) fn offsets_fit(offsets: &[usize], nodes: usize) -> bool {
    offsets.first() == Some(&0)
        && offsets.last() == Some(&nodes)
        && offsets.windows(2).all(|w| w[0] <= w[1])
}

/// `faces`: a `faceList` (`N ( k(a b c) ... )`, ASCII) or a `faceCompactList` (two
/// lists: the `N + 1` offsets, then every face's labels; binary or ASCII).
fn read_faces(data: &[u8], npoints: usize) -> Result<(Vec<usize>, Vec<u32>), FormatError> {
    let in_range = |lx: &Lexer<'_>, at: usize, nodes: &[u32]| match nodes
        .iter()
        .find(|&&p| p as usize >= npoints)
    {
        Some(p) => Err(lx.error_at(
            at,
            format!("a face refers to point {p}, but there are {npoints} points"),
        )),
        None => Ok(()),
    };
    let mut lx = Lexer::new(data, "faces");
    let h: Header = header(&mut lx)?;
    if h.class == "faceCompactList" {
        let n = lx.expect_count("the offset count")?;
        let offsets = lx.label_list(&h, n)?;
        let m = lx.expect_count("the label count")?;
        lx.skip_space();
        let at = lx.position();
        let mut nodes = Vec::new();
        lx.label_list_u32(&h, m, "point label", &mut nodes)?;
        in_range(&lx, at, &nodes)?;
        let offsets: Vec<usize> = offsets
            .into_iter()
            .map(|o| usize::try_from(o).unwrap_or(usize::MAX))
            .collect();
        if !offsets_fit(&offsets, nodes.len()) {
            return Err(lx.error(format!(
                "the face offsets must start at 0, never decrease and end at {}",
                nodes.len()
            )));
        }
        return Ok((offsets, nodes));
    }
    if h.encoding == Encoding::Binary {
        return Err(lx.error(format!(
            "a binary faces file of class {:?}: only faceCompactList is read in binary",
            h.class
        )));
    }
    let n = lx.expect_count("the face count")?;
    lx.expect_punct(b'(')?;
    let left = data.len() - lx.position();
    if n.saturating_mul(8) > left {
        return Err(lx.error(format!("{n} faces, more than the file can hold")));
    }
    let mut offsets = Vec::with_capacity(n + 1);
    offsets.push(0);
    let mut nodes = Vec::with_capacity(n * 4);
    for _ in 0..n {
        lx.skip_space();
        let at = lx.position();
        let k = lx.expect_count("a face's point count")?;
        if k < 3 {
            return Err(lx.error_at(at, format!("a face of {k} points (a face has 3 at least)")));
        }
        let from = nodes.len();
        lx.label_list_u32(&h, k, "point label", &mut nodes)?;
        in_range(&lx, at, &nodes[from..])?;
        offsets.push(nodes.len());
    }
    lx.expect_punct(b')')?;
    Ok((offsets, nodes))
}

/// A name, then `{`: the start of one dictionary in a list of them.
fn entry_name(lx: &mut Lexer<'_>) -> Result<String, FormatError> {
    match lx.expect_token("a name")? {
        Token::Word(w) | Token::Str(w) => {
            let name = String::from_utf8_lossy(w).into_owned();
            lx.expect_punct(b'{')?;
            Ok(name)
        }
        t => Err(lx.error(format!("expected a name, found {}", t.describe()))),
    }
}

/// `boundary`: `N ( name { type T; nFaces n; startFace s; ... } ... )`.
fn read_boundary(data: &[u8], ninternal: usize, nfaces: usize) -> Result<Vec<Patch>, FormatError> {
    let mut lx = Lexer::new(data, "boundary");
    header(&mut lx)?;
    let n = lx.expect_count("the patch count")?;
    lx.expect_punct(b'(')?;
    let mut patches = Vec::with_capacity(n.min(data.len() / 16));
    let mut next = ninternal;
    for _ in 0..n {
        lx.skip_space();
        let at = lx.position();
        let name = entry_name(&mut lx)?;
        let (mut kind, mut start, mut count) = (None, None, None);
        loop {
            let key = match lx.expect_token("an entry or '}'")? {
                Token::Punct(b'}') => break,
                Token::Word(w) => w,
                t => return Err(lx.error(format!("expected an entry, found {}", t.describe()))),
            };
            match key {
                b"type" => {
                    kind = Some(match lx.expect_token("a patch type")? {
                        Token::Word(w) | Token::Str(w) => String::from_utf8_lossy(w).into_owned(),
                        t => {
                            return Err(lx.error(format!("expected a type, found {}", t.describe())))
                        }
                    });
                    lx.expect_punct(b';')?;
                }
                b"nFaces" => {
                    count = Some(lx.expect_count("nFaces")?);
                    lx.expect_punct(b';')?;
                }
                b"startFace" => {
                    start = Some(lx.expect_count("startFace")?);
                    lx.expect_punct(b';')?;
                }
                _ => lx.skip_entry()?,
            }
        }
        let missing = |what: &str| lx.error_at(at, format!("patch {name:?} has no {what}"));
        let patch = Patch {
            kind: kind.ok_or_else(|| missing("type"))?,
            start: start.ok_or_else(|| missing("startFace"))?,
            count: count.ok_or_else(|| missing("nFaces"))?,
            line: lx.line_at(at),
            name,
        };
        if patch.start != next || patch.start.saturating_add(patch.count) > nfaces {
            return Err(lx.error_at(
                at,
                format!(
                    "patch {:?} starts at face {} with {} faces: the patches must tile the \
                     boundary faces {ninternal} to {nfaces} in order",
                    patch.name, patch.start, patch.count
                ),
            ));
        }
        next = patch.start + patch.count;
        patches.push(patch);
    }
    lx.expect_punct(b')')?;
    if next != nfaces && !patches.is_empty() {
        return Err(lx.error(format!(
            "the patches end at face {next}, but there are {nfaces} faces"
        )));
    }
    Ok(patches)
}

/// `cellZones`, `faceZones`, `pointZones`: `N ( name { type ...; key List<label> M
/// (...); ... } ... )`, lists binary in a binary file.
fn read_zones(
    data: &[u8],
    what: &'static str,
    key: &str,
    path: &Path,
) -> Result<Vec<Zone>, FormatError> {
    let mut lx = Lexer::new(data, what);
    let h = header(&mut lx)?;
    let n = lx.expect_count("the zone count")?;
    lx.expect_punct(b'(')?;
    let mut zones = Vec::with_capacity(n.min(data.len() / 16));
    for _ in 0..n {
        lx.skip_space();
        let line = lx.line_at(lx.position());
        let name = entry_name(&mut lx)?;
        let mut labels = Vec::new();
        loop {
            let k = match lx.expect_token("an entry or '}'")? {
                Token::Punct(b'}') => break,
                Token::Word(w) => w,
                t => return Err(lx.error(format!("expected an entry, found {}", t.describe()))),
            };
            if k == key.as_bytes() || k == b"flipMap" {
                // `List<label>` (or `List<bool>`) before the count, in every file
                // OpenFOAM writes; tolerated without.
                let at = lx.position();
                let count = match lx.expect_token("a list")? {
                    Token::Word(w) if w.starts_with(b"List<") => {
                        lx.expect_count("the list's count")?
                    }
                    Token::Word(w) => lexical_core::parse::<usize>(w)
                        .map_err(|_| lx.error_at(at, "expected the list's count"))?,
                    t => {
                        return Err(
                            lx.error_at(at, format!("expected a list, found {}", t.describe()))
                        )
                    }
                };
                if k == b"flipMap" {
                    // Booleans: one byte each in binary, 0 / 1 in ASCII; not kept.
                    let bool_header = Header {
                        label_bytes: 1,
                        ..h.clone()
                    };
                    if h.encoding == Encoding::Binary {
                        skip_binary_bools(&mut lx, count)?;
                    } else {
                        lx.label_list(&bool_header, count)?;
                    }
                } else {
                    labels.clear();
                    lx.label_list_u32(&h, count, "label", &mut labels)?;
                }
                lx.expect_punct(b';')?;
            } else {
                lx.skip_entry()?;
            }
        }
        zones.push(Zone {
            name,
            labels,
            file: path.to_path_buf(),
            line,
        });
    }
    lx.expect_punct(b')')?;
    Ok(zones)
}

fn skip_binary_bools(lx: &mut Lexer<'_>, count: usize) -> Result<(), FormatError> {
    // A binary List<bool> holds one byte per entry between its parentheses.
    lx.skip_raw_list(count, 1)
}

/// A file's bytes as they are on disk (compressed or not), for a copy.
pub fn read_raw(path: &Path) -> Result<Vec<u8>, FormatError> {
    meshmorph_core::files::read_format_input(path)
}

#[cfg(test)]
#[path = "read_tests.rs"]
mod tests;
