//! A deck with new GRID positions, as text: every line that is not a moved GRID's
//! coordinate fields comes back byte for byte, so executive and case control,
//! comments, unmodelled cards, continuation layout and INCLUDE structure are kept.
//!
//! Each moved GRID gets its X1, X2, X3 rewritten in place, in the card's own field
//! format (small: 8 columns, large: 16, free: between the same commas) and in its
//! own CP system, at the best precision the field allows (`writer::format_real`),
//! keeping the field's left or right alignment. A GRID whose position cannot be
//! written closely enough in 8 columns (more than 1e-5 of the model's size off,
//! e.g. coordinates near 1e6 in a model a metre across) is widened to large field
//! and reported. GRIDs whose position did not change keep their text.
//!
//! A GRID in an INCLUDEd file is changed in that file's copy, written beside the
//! output as `NAME.morphed.EXT`; the INCLUDE line that reads it (in the output, or
//! in another copied file) then names the copy. INCLUDE lines of unchanged files
//! are kept as written when the output sits beside the input, and otherwise point
//! back at the original file.
//!
//! Written by hand: no crate patches fixed-column card decks; the field rules are
//! the reader's (`reader.rs`), kept deliberately simple here because only GRID
//! lines are touched.

use std::borrow::Cow;
use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use crate::convert::coordinate_frames;
use crate::error::NastranError;
use crate::model::{BulkData, Grid};
use crate::writer::format_real;
use rayon::prelude::*;

/// One file of the morphed deck.
#[derive(Debug, Clone)]
pub struct PatchedFile {
    /// The file it was read from.
    pub source: PathBuf,
    /// Where it goes.
    pub output: PathBuf,
    pub text: Vec<u8>,
}

/// The morphed deck: the output file first, then the copies of included files.
#[derive(Debug, Clone, Default)]
pub struct DeckPatch {
    pub files: Vec<PatchedFile>,
    /// GRIDs whose coordinates were rewritten.
    pub moved: usize,
    /// GRIDs widened from small to large field to hold their new position.
    pub widened: Vec<u64>,
}

/// A physical line without its ending, and the ending: borrowed from the file's
/// bytes until a patch changes it (a copy of every line was two allocations a
/// line, most of the rewrite's calls to malloc on a 100 k-element deck).
struct Line<'a> {
    body: Cow<'a, [u8]>,
    ending: &'a [u8],
}

fn split_lines(data: &[u8]) -> Vec<Line<'_>> {
    let mut out = Vec::with_capacity(memchr::memchr_iter(b'\n', data).count() + 1);
    let mut start = 0;
    while start < data.len() {
        let end = memchr::memchr(b'\n', &data[start..]).map_or(data.len(), |i| start + i + 1);
        let mut body_end = end;
        if body_end > start && data[body_end - 1] == b'\n' {
            body_end -= 1;
        }
        if body_end > start && data[body_end - 1] == b'\r' {
            body_end -= 1;
        }
        out.push(Line {
            body: Cow::Borrowed(&data[start..body_end]),
            ending: &data[body_end..end],
        });
        start = end;
    }
    out
}

fn join_lines(lines: &[Line]) -> Vec<u8> {
    let mut out = Vec::with_capacity(lines.iter().map(|l| l.body.len() + 2).sum());
    for l in lines {
        out.extend_from_slice(&l.body);
        out.extend_from_slice(l.ending);
    }
    out
}

/// The part of a line before its `$` comment.
fn content_len(body: &[u8]) -> usize {
    memchr::memchr(b'$', body).unwrap_or(body.len())
}

fn is_free(body: &[u8]) -> bool {
    body[..content_len(body)].contains(&b',')
}

fn first_field(body: &[u8]) -> String {
    let c = &body[..content_len(body)];
    let f = if is_free(body) {
        c.split(|b| *b == b',').next().unwrap_or(&[])
    } else {
        &c[..c.len().min(8)]
    };
    String::from_utf8_lossy(f).trim().to_string()
}

fn is_continuation(body: &[u8]) -> bool {
    let c = &body[..content_len(body)];
    if c.iter().all(|b| b.is_ascii_whitespace()) {
        return false;
    }
    let f = first_field(body);
    f.is_empty() || f.starts_with('+') || f.starts_with('*')
}

fn is_blank_or_comment(body: &[u8]) -> bool {
    body[..content_len(body)]
        .iter()
        .all(|b| b.is_ascii_whitespace())
}

/// Tabs to 8-column stops in the content (the comment is left as written).
fn expand_tabs(body: &mut Cow<'_, [u8]>) {
    let cut = content_len(body);
    if !body[..cut].contains(&b'\t') || body[..cut].contains(&b',') {
        return;
    }
    let mut out = Vec::with_capacity(body.len() + 16);
    for &b in &body[..cut] {
        if b == b'\t' {
            out.push(b' ');
            while out.len() % 8 != 0 {
                out.push(b' ');
            }
        } else {
            out.push(b);
        }
    }
    out.extend_from_slice(&body[cut..]);
    *body = Cow::Owned(out);
}

/// Writes `text` into columns `start..start + width`, aligned as the old text was.
fn set_fixed_field(body: &mut Vec<u8>, start: usize, width: usize, text: &str) {
    if body.len() < start + width {
        body.resize(start + width, b' ');
    }
    let old = &body[start..start + width];
    let left = old.first().is_some_and(|b| !b.is_ascii_whitespace());
    let new = if left {
        format!("{text:<width$}")
    } else {
        format!("{text:>width$}")
    };
    body[start..start + width].copy_from_slice(new.as_bytes());
}

/// Drops the spaces a field write added past the line's old end.
fn trim_padding(body: &mut Vec<u8>, old_len: usize) {
    while body.len() > old_len && body.last() == Some(&b' ') {
        body.pop();
    }
}

/// Replaces comma-separated field `k` (0 = the card name) of a free-field line.
fn set_free_field(body: &mut Vec<u8>, k: usize, text: &str) {
    let cut = content_len(body);
    let content = String::from_utf8_lossy(&body[..cut]).into_owned();
    let mut tokens: Vec<String> = content.split(',').map(str::to_string).collect();
    while tokens.len() <= k {
        tokens.push(String::new());
    }
    tokens[k] = text.to_string();
    let mut out = tokens.join(",").into_bytes();
    out.extend_from_slice(&body[cut..]);
    *body = out;
}

/// How far `text` reads from `v`.
fn text_error(text: &str, v: f64) -> f64 {
    match crate::value::parse_value(text) {
        crate::value::Value::Real(x) => (x - v).abs(),
        crate::value::Value::Int(i) => (i as f64 - v).abs(),
        _ => f64::INFINITY,
    }
}

/// The width of the fields GRID `lines[at]` holds its coordinates in: 16 for a
/// large-field card, else 8 (its tabs expanded first, as the fields are read).
fn grid_width(lines: &mut [Line], at: usize) -> usize {
    expand_tabs(&mut lines[at].body);
    if first_field(&lines[at].body).ends_with('*') {
        16
    } else {
        8
    }
}

/// Patches one GRID whose card starts at `lines[at]` (its tabs expanded by
/// [`grid_width`], which gave `width`), `texts` its new local position formatted
/// for that width. Returns whether it was widened.
fn patch_grid(
    lines: &mut Vec<Line>,
    at: usize,
    grid: &Grid,
    local: [f64; 3],
    tolerance: f64,
    (width, texts): (usize, [String; 3]),
) -> bool {
    let original_len = lines[at].body.len();
    // Components that did not move keep their text.
    let moved = [0, 1, 2].map(|k| local[k] != grid.position[k]);
    let free = is_free(&lines[at].body);
    let large = width == 16;
    // The continuation line, past comments and blank lines.
    let mut next = at + 1;
    while next < lines.len() && is_blank_or_comment(&lines[next].body) {
        next += 1;
    }
    let continuation = (next < lines.len() && is_continuation(&lines[next].body)).then_some(next);
    if !large {
        let fits = texts
            .iter()
            .zip(local)
            .all(|(t, v)| text_error(t, v) <= tolerance);
        if fits {
            for (k, t) in texts.iter().enumerate().filter(|(k, _)| moved[*k]) {
                if free {
                    set_free_field(lines[at].body.to_mut(), 3 + k, t);
                } else {
                    set_fixed_field(lines[at].body.to_mut(), 24 + 8 * k, 8, t);
                }
            }
            trim_padding(lines[at].body.to_mut(), original_len);
            return false;
        }
        widen(lines, at, grid, local, free);
        return true;
    }
    if free {
        for k in [0, 1].into_iter().filter(|k| moved[*k]) {
            set_free_field(lines[at].body.to_mut(), 3 + k, &texts[k]);
        }
        match continuation {
            _ if !moved[2] => {}
            Some(c) => set_free_field(lines[c].body.to_mut(), 1, &texts[2]),
            None => {
                let ending = lines[at].ending;
                lines.insert(
                    at + 1,
                    Line {
                        body: format!("*,{}", texts[2]).into_bytes().into(),
                        ending,
                    },
                );
            }
        }
    } else {
        for k in [0, 1].into_iter().filter(|k| moved[*k]) {
            set_fixed_field(lines[at].body.to_mut(), 40 + 16 * k, 16, &texts[k]);
        }
        trim_padding(lines[at].body.to_mut(), original_len);
        match continuation {
            _ if !moved[2] => {}
            Some(c) => {
                expand_tabs(&mut lines[c].body);
                let len = lines[c].body.len();
                set_fixed_field(lines[c].body.to_mut(), 8, 16, &texts[2]);
                trim_padding(lines[c].body.to_mut(), len);
            }
            None => {
                let ending = lines[at].ending;
                lines.insert(
                    at + 1,
                    Line {
                        body: format!("{:<8}{:>16}", "*", texts[2]).into_bytes().into(),
                        ending,
                    },
                );
            }
        }
    }
    false
}

/// Rewrites a small-field GRID as a large-field one (two lines).
fn widen(lines: &mut Vec<Line>, at: usize, g: &Grid, local: [f64; 3], free: bool) {
    let opt = |v: Option<i64>| v.map_or(String::new(), |x| x.to_string());
    let x = local.map(|v| format_real(v, 16));
    let cd = if g.cd == 0 {
        String::new()
    } else {
        g.cd.to_string()
    };
    let cp = if g.cp == 0 {
        String::new()
    } else {
        g.cp.to_string()
    };
    let (first, second) = if free {
        (
            format!("GRID*,{},{},{},{}", g.id, cp, x[0], x[1]),
            format!("*,{},{},{},{}", x[2], cd, opt(g.ps), opt(g.seid)),
        )
    } else {
        (
            format!(
                "{:<8}{:>16}{:>16}{:>16}{:>16}",
                "GRID*", g.id, cp, x[0], x[1]
            ),
            format!(
                "{:<8}{:>16}{:>16}{:>16}{:>16}",
                "*",
                x[2],
                cd,
                opt(g.ps),
                opt(g.seid)
            )
            .trim_end()
            .to_string(),
        )
    };
    let ending = lines[at].ending;
    // A small-field GRID may continue onto a line of its own; drop it with the card.
    let mut next = at + 1;
    while next < lines.len() && is_blank_or_comment(&lines[next].body) {
        next += 1;
    }
    if next < lines.len() && is_continuation(&lines[next].body) {
        lines.remove(next);
    }
    lines[at].body = Cow::Owned(first.into_bytes());
    lines.insert(
        at + 1,
        Line {
            body: second.into_bytes().into(),
            ending,
        },
    );
}

/// An INCLUDE statement of a file: its first line, how many lines it spans, and
/// the path it names.
struct Include {
    line: usize,
    span: usize,
    spec: String,
}

fn includes(lines: &[Line]) -> Vec<Include> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let body = &lines[i].body;
        // Most lines are cards: only one whose first word starts with I is read on.
        let lead = body.iter().find(|b| !b.is_ascii_whitespace());
        if !matches!(lead, Some(b'I' | b'i')) || body.len() < 8 {
            i += 1;
            continue;
        }
        let content = String::from_utf8_lossy(&body[..content_len(body)]).into_owned();
        let lead = content.trim_start();
        let is_include = lead.len() > 7
            && lead[..7].eq_ignore_ascii_case("INCLUDE")
            && lead[7..].starts_with([' ', '\t', '\'', '"']);
        if !is_include {
            i += 1;
            continue;
        }
        let mut spec = lead[7..].trim().to_string();
        let mut span = 1;
        if let Some(q) = spec.chars().next().filter(|c| *c == '\'' || *c == '"') {
            while spec[1..].find(q).is_none() && i + span < lines.len() {
                let b = &lines[i + span].body;
                spec.push_str(String::from_utf8_lossy(&b[..content_len(b)]).trim());
                span += 1;
            }
            let end = spec[1..].find(q).map_or(spec.len(), |k| k + 1);
            spec = spec[1..end].to_string();
        }
        out.push(Include {
            line: i,
            span,
            spec,
        });
        i += span;
    }
    out
}

fn same_file(a: &Path, b: &Path) -> bool {
    match (a.canonicalize(), b.canonicalize()) {
        (Ok(x), Ok(y)) => x == y,
        _ => a == b,
    }
}

fn folder(p: &Path) -> PathBuf {
    match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

/// The deck's files with the GRIDs that `position_of` gives (in the basic system,
/// by GRID id) moved, the output's text going to `output`. A copy of an included
/// file takes the first of `NAME.morphed.EXT`, `NAME.morphed1.EXT`, ... for which
/// `is_free` holds (the caller's say: not an input of the run, not a file it did
/// not create), so no copy ever replaces a file of the deck or of the user.
pub fn patch_grid_positions(
    model: &BulkData,
    output: &Path,
    position_of: impl Fn(u64) -> Option<[f64; 3]>,
    is_free: impl Fn(&Path) -> bool,
) -> Result<DeckPatch, NastranError> {
    let frames = coordinate_frames(model)?;
    let files = &model.files.0;
    // New local positions by file and first line.
    let mut changes: BTreeMap<u32, Vec<(u64, usize, [f64; 3])>> = BTreeMap::new();
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for (k, g) in model.grids.iter().enumerate() {
        let Some(p) = position_of(g.id) else { continue };
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
        let Some(frame) = frames.get(&g.cp) else {
            continue;
        };
        let local = if g.cp == 0 { p } else { frame.from_basic(p) };
        if local != g.position {
            changes
                .entry(g.origin.file)
                .or_default()
                .push((g.origin.line, k, local));
        }
    }
    let size = (0..3)
        .map(|a| (hi[a] - lo[a]).max(0.0).powi(2))
        .sum::<f64>()
        .sqrt();
    let tolerance = 1e-5 * size.max(f64::MIN_POSITIVE);
    // Every file's bytes, which the lines borrow (each is read below: the
    // INCLUDE graph needs them all).
    let read = |path: &PathBuf| -> Result<Vec<u8>, NastranError> {
        meshmorph_core::files::read_input(path).map_err(|e| NastranError {
            file: Some(path.clone()),
            line: 0,
            card: None,
            field: None,
            kind: crate::error::ErrorKind::Include {
                path: path.display().to_string(),
                message: e.to_string(),
            },
        })
    };
    let bytes: Vec<Vec<u8>> = files.iter().map(read).collect::<Result<_, _>>()?;
    let mut texts: HashMap<usize, Vec<Line>> = HashMap::new();
    let mut patch = DeckPatch::default();
    let changed: Vec<usize> = changes.keys().map(|f| *f as usize).collect();
    for (file, mut list) in changes {
        let f = file as usize;
        let mut lines = split_lines(&bytes[f]);
        // Bottom up, so that lines inserted by one GRID leave the others' numbers.
        list.sort_by_key(|c| std::cmp::Reverse(c.0));
        list.retain(|c| (c.0 as usize).saturating_sub(1) < lines.len());
        let widths: Vec<usize> = list
            .iter()
            .map(|c| grid_width(&mut lines, (c.0 as usize).saturating_sub(1)))
            .collect();
        // The new fields' text, the costly part, on every core.
        let fields: Vec<[String; 3]> = list
            .par_iter()
            .zip(&widths)
            .map(|(c, &w)| c.2.map(|v| format_real(v, w)))
            .collect();
        for (((line, k, local), fields), width) in list.into_iter().zip(fields).zip(widths) {
            let at = (line as usize).saturating_sub(1);
            let g = &model.grids[k];
            if patch_grid(&mut lines, at, g, local, tolerance, (width, fields)) {
                patch.widened.push(g.id);
            }
            patch.moved += 1;
        }
        texts.insert(f, lines);
    }
    // Which files include which, by INCLUDE statement.
    let mut graph: Vec<Vec<(usize, Option<usize>)>> = Vec::with_capacity(files.len());
    for f in 0..files.len() {
        let lines = match texts.get(&f) {
            Some(l) => l,
            None => {
                texts.insert(f, split_lines(&bytes[f]));
                &texts[&f]
            }
        };
        let base = folder(&files[f]);
        graph.push(
            includes(lines)
                .iter()
                .enumerate()
                .map(|(i, inc)| {
                    let target = base.join(&inc.spec);
                    (i, files.iter().position(|p| same_file(p, &target)))
                })
                .collect(),
        );
    }
    // Copies: changed files, the main file, and every file that includes a copy.
    let mut copied: Vec<bool> = (0..files.len())
        .map(|f| f == 0 || changed.contains(&f))
        .collect();
    loop {
        let mut grew = false;
        for f in 0..files.len() {
            if !copied[f] && graph[f].iter().any(|(_, t)| t.is_some_and(|t| copied[t])) {
                copied[f] = true;
                grew = true;
            }
        }
        if !grew {
            break;
        }
    }
    let out_dir = folder(output);
    let mut names: HashMap<usize, PathBuf> = HashMap::new();
    names.insert(0, output.to_path_buf());
    let mut taken: Vec<PathBuf> = vec![output.to_path_buf()];
    for (f, path) in files.iter().enumerate().skip(1) {
        if !copied[f] {
            continue;
        }
        let name = meshmorph_core::files::morphed_copy_name(&out_dir, path, &taken, &is_free);
        taken.push(name.clone());
        names.insert(f, name);
    }
    for f in 0..files.len() {
        if !copied[f] {
            continue;
        }
        let Some(mut lines) = texts.remove(&f) else {
            continue;
        };
        let stated = includes(&lines);
        let same_folder = same_file(&folder(&files[f]), &out_dir);
        // Bottom up: a rewritten INCLUDE takes one line where it may have had several.
        for (i, inc) in stated.iter().enumerate().rev() {
            let target = graph[f].get(i).and_then(|(_, t)| *t);
            let spec = match target {
                Some(t) if copied[t] => names[&t]
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned()),
                Some(t) if !same_folder => Some(
                    files[t]
                        .canonicalize()
                        .unwrap_or_else(|_| files[t].clone())
                        .display()
                        .to_string(),
                ),
                _ => None,
            };
            if let Some(spec) = spec {
                let ending = lines[inc.line].ending;
                lines.splice(
                    inc.line..inc.line + inc.span,
                    [Line {
                        body: format!("INCLUDE '{spec}'").into_bytes().into(),
                        ending,
                    }],
                );
            }
        }
        patch.files.push(PatchedFile {
            source: files[f].clone(),
            output: names[&f].clone(),
            text: join_lines(&lines),
        });
    }
    Ok(patch)
}
