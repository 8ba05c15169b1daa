//! A [`Mesh`] as an Abaqus deck, and a deck's `*NODE` lines rewritten in place.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use meshmorph_core::text::round_trip_real as real;
use meshmorph_core::{FormatError, Mesh, RewrittenFile};

use crate::deck::Deck;
use crate::elements::abaqus_type;
use crate::read::{Model, PointOrigin};

fn io(e: std::io::Error) -> FormatError {
    FormatError::Io {
        path: None,
        source: e,
    }
}

/// Ids to write: the mesh's when they are unique and non-zero, else 1, 2, ...
fn labels(ids: Option<Vec<u64>>, n: usize) -> (Vec<u64>, bool) {
    if let Some(ids) = ids {
        let mut sorted = ids.clone();
        sorted.sort_unstable();
        if sorted.first() != Some(&0) && sorted.windows(2).all(|w| w[0] != w[1]) {
            return (ids, true);
        }
    }
    ((1..=n as u64).collect(), false)
}

/// Write `mesh` as a flat deck: `*NODE`, one `*ELEMENT` per cell type, an `*NSET`
/// per point set and an `*ELSET` per cell set (sixteen labels a line). What the
/// writer chose is returned.
pub fn write_deck(mesh: &Mesh, out: &mut dyn Write) -> Result<Vec<String>, FormatError> {
    let mut notes = Vec::new();
    let dim = mesh.dimension().max(2);
    let (node_labels, _) = labels(mesh.point_ids().map(<[u64]>::to_vec), mesh.points().len());
    let all_ids: Option<Vec<u64>> = mesh
        .cells()
        .iter()
        .map(|b| b.ids().map(<[u64]>::to_vec))
        .collect::<Option<Vec<_>>>()
        .map(|v| v.concat());
    let (cell_labels, _) = labels(all_ids, mesh.cell_count());
    let mut w = std::io::BufWriter::with_capacity(1 << 16, out);
    writeln!(w, "*HEADING\nwritten by meshmorph\n*NODE").map_err(io)?;
    for (p, &l) in mesh.points().iter().zip(&node_labels) {
        let c: Vec<String> = p[..dim as usize].iter().map(|&v| real(v)).collect();
        writeln!(w, "{l}, {}", c.join(", ")).map_err(io)?;
    }
    let mut skipped: BTreeMap<String, usize> = BTreeMap::new();
    let mut written = vec![false; mesh.cell_count()];
    let mut g = 0usize;
    for block in mesh.cells() {
        let t = block.cell_type();
        let Some(name) = abaqus_type(t, dim) else {
            *skipped.entry(t.to_string()).or_default() += block.len();
            g += block.len();
            continue;
        };
        writeln!(w, "*ELEMENT, TYPE={name}").map_err(io)?;
        for cell in block.iter() {
            let mut line = format!("{}", cell_labels[g]);
            // Sixteen entries a line at most; a trailing comma continues it.
            for (k, &p) in cell.iter().enumerate() {
                line.push_str(if (k + 1) % 16 == 15 { ",\n" } else { ", " });
                line.push_str(&node_labels[p].to_string());
            }
            writeln!(w, "{line}").map_err(io)?;
            written[g] = true;
            g += 1;
        }
    }
    for (t, n) in skipped {
        notes.push(format!(
            "{n} {t} cells not written (no Abaqus element type for them)"
        ));
    }
    let list = |w: &mut dyn Write, labels: &mut dyn Iterator<Item = u64>| -> std::io::Result<()> {
        let all: Vec<String> = labels.map(|l| l.to_string()).collect();
        for chunk in all.chunks(16) {
            writeln!(w, "{}", chunk.join(", "))?;
        }
        Ok(())
    };
    for (name, points) in mesh.point_sets() {
        writeln!(w, "*NSET, NSET={}", set_name(name)).map_err(io)?;
        list(&mut w, &mut points.iter().map(|&p| node_labels[p])).map_err(io)?;
    }
    for (name, cells) in mesh.cell_sets() {
        writeln!(w, "*ELSET, ELSET={}", set_name(name)).map_err(io)?;
        list(
            &mut w,
            &mut cells
                .iter()
                .filter(|&&c| written[c])
                .map(|&c| cell_labels[c]),
        )
        .map_err(io)?;
    }
    w.flush().map_err(io)?;
    Ok(notes)
}

/// A set name Abaqus reads: quoted when it holds a comma, space or `=`.
fn set_name(name: &str) -> String {
    if name.contains([',', ' ', '=']) {
        format!("\"{}\"", name.replace('"', ""))
    } else {
        name.to_string()
    }
}

/// The deck again with every `*NODE` line at the mesh's positions (each taken back
/// into its part's frame), in the deck's own files: the main file to `output`, a
/// changed included file to a copy beside it (its `*INCLUDE` line, in the copy of
/// the file that includes it, naming the copy), files without a change left alone.
pub fn rewrite_nodes(
    deck: &Deck,
    model: &Model,
    origins: &[PointOrigin],
    mesh: &Mesh,
    output: &Path,
    is_free: &dyn Fn(&Path) -> bool,
) -> Result<Vec<RewrittenFile>, FormatError> {
    if origins.len() != mesh.points().len() {
        return Err(FormatError::Unsupported(format!(
            "the deck has {} nodes and the mesh {} points: not the deck's mesh",
            origins.len(),
            mesh.points().len()
        )));
    }
    // New text per node line: part-frame positions, one per node even when its
    // part is placed several times (then every placement must agree).
    let mut by_line: BTreeMap<(usize, usize), (usize, [f64; 3])> = BTreeMap::new();
    for (p, o) in origins.iter().enumerate() {
        let nodes = &model.parts[o.part].nodes;
        let (id, at) = (nodes.ids[o.node], nodes.lines[o.node]);
        let local = match o.instance {
            Some(i) => model.instances[i].transform.invert(mesh.points()[p]),
            None => mesh.points()[p],
        };
        let key = (at.file, at.start);
        if let Some((_, earlier)) = by_line.get(&key) {
            let d = (0..3)
                .map(|k| (earlier[k] - local[k]).abs())
                .fold(0.0, f64::max);
            let size = local
                .iter()
                .chain(earlier)
                .map(|v| v.abs())
                .fold(1.0, f64::max);
            if d > 1e-9 * size {
                return Err(deck.error(
                    at,
                    "NODE",
                    format!(
                        "node {} of part {:?} moves differently in two instances: a part's one definition cannot hold both",
                        id, model.parts[o.part].name
                    ),
                ));
            }
        }
        by_line.insert(key, (p, local));
    }
    let mut changed = vec![false; deck.files.len()];
    // Edits per file as (start, end, text), applied bottom up at the end.
    let mut edits: Vec<Vec<(usize, usize, String)>> = vec![Vec::new(); deck.files.len()];
    for (&(file, _), &(p, local)) in &by_line {
        let o = &origins[p];
        let nodes = &model.parts[o.part].nodes;
        if local == nodes.positions[o.node] {
            continue;
        }
        let at = nodes.lines[o.node];
        let old = &deck.files[file].text[at.start..at.end];
        let id_field = old.split(',').next().unwrap_or("").trim_end();
        let count = old.split(',').filter(|f| !f.trim().is_empty()).count() - 1;
        let coords: Vec<String> = local[..count.clamp(1, 3)]
            .iter()
            .map(|&v| real(v))
            .collect();
        let line = format!("{id_field}, {}", coords.join(", "));
        edits[file].push((at.start, at.end, line));
        changed[file] = true;
    }
    // Copies: changed files and every file that includes one.
    let parent_of: Vec<Option<(usize, usize)>> = deck
        .files
        .iter()
        .map(|f| f.included_by.map(|k| (deck.keywords[k].at.file, k)))
        .collect();
    let mut copied = changed.clone();
    copied[0] = true;
    for f in (1..deck.files.len()).rev() {
        if copied[f] {
            let mut up = parent_of[f];
            while let Some((parent, _)) = up {
                copied[parent] = true;
                up = parent_of[parent];
            }
        }
    }
    let folder = match output.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let mut names: Vec<Option<PathBuf>> = vec![None; deck.files.len()];
    names[0] = Some(output.to_path_buf());
    let mut taken = vec![output.to_path_buf()];
    for f in 1..deck.files.len() {
        if copied[f] {
            let source = deck.files[f].path.clone().unwrap_or_default();
            let name = meshmorph_core::files::morphed_copy_name(&folder, &source, &taken, is_free);
            taken.push(name.clone());
            names[f] = Some(name);
        }
    }
    // Each copied include's INPUT= in its (copied) parent names the copy.
    for f in (1..deck.files.len()).rev() {
        let (Some(name), Some((parent, k))) = (&names[f], parent_of[f]) else {
            continue;
        };
        let at = deck.keywords[k].at;
        let line = &deck.files[parent].text[at.start..at.end];
        let file_name = name
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        edits[parent].push((at.start, at.end, replace_input(line, &file_name)));
    }
    let mut files = Vec::new();
    for (f, mut list) in edits.into_iter().enumerate() {
        let Some(name) = &names[f] else { continue };
        let mut text = deck.files[f].text.clone();
        list.sort_by_key(|e| std::cmp::Reverse(e.0));
        for (start, end, new) in list {
            text.replace_range(start..end, &new);
        }
        files.push(RewrittenFile {
            source: deck.files[f].path.clone().unwrap_or_default(),
            output: name.clone(),
            bytes: text.into_bytes(),
        });
    }
    Ok(files)
}

/// A keyword line with its INPUT= value replaced (the rest as it was).
fn replace_input(line: &str, file: &str) -> String {
    let upper = line.to_ascii_uppercase();
    let Some(at) = upper.find("INPUT") else {
        return line.to_string();
    };
    let Some(eq) = line[at..].find('=').map(|e| at + e + 1) else {
        return line.to_string();
    };
    let end = line[eq..].find(',').map_or(line.len(), |e| eq + e);
    format!("{}{file}{}", &line[..eq], &line[end..])
}
