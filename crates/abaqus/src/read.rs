//! A deck's keywords to a mesh: nodes, elements and sets, by part and instance.
//!
//! [`ModelReader`] is a [`DeckSink`]: it reads the model from the keywords and data
//! lines as the scanner meets them, so that a streamed deck is never held as text.
//! Nodes and elements are flat arrays (a million-element deck's model is then about
//! its mesh's size); their lines are kept only for a rewrite in place, and a read
//! without them that meets an error it cannot place reads again with them.
//! [`model_to_mesh`] places the parts: labels resolve through a dense table when
//! they are dense (most decks number 1..n), else a hash map, and a part placed once
//! gives its arrays to the mesh.
//!
//! A flat deck (no `*PART`) is one mesh. A deck of parts is the union of its
//! instances (`*INSTANCE, NAME=i, PART=p` in the `*ASSEMBLY`), each part's nodes
//! translated by the instance's first data line and then rotated about the axis
//! through the two points of its second line by its angle in degrees (right hand),
//! as Abaqus places them; a part no instance names is taken as it is. Sets of a
//! part are named `instance.set`; sets of the assembly (with `INSTANCE=` or
//! `instance.label` members) keep their own names.

use std::collections::BTreeMap;

use std::path::Path;

use meshmorph_core::{CellBlock, FormatError, Mesh, MeshParts};
use rustc_hash::FxHashMap;

use crate::deck::{Deck, DeckSink, Files, Keyword, LineAt};
use crate::elements::cell_type;

/// A part's nodes as the deck defines them, in its order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Nodes {
    pub ids: Vec<u64>,
    /// In its part's (or the model's) frame.
    pub positions: Vec<[f64; 3]>,
    /// Each node's line, when the read keeps lines (for a rewrite in place).
    pub lines: Vec<LineAt>,
}

impl Nodes {
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }
}

/// A part's elements in the deck's order: runs of one type, their node labels flat.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Elements {
    pub ids: Vec<u64>,
    /// `(type, count)` for each run of elements of one type.
    pub runs: Vec<(meshmorph_core::CellType, usize)>,
    pub labels: Vec<u64>,
    /// Each element's first line, when the read keeps lines.
    pub lines: Vec<LineAt>,
}

/// A part's (or a flat deck's) own definitions.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Part {
    pub name: String,
    pub nodes: Nodes,
    pub elements: Elements,
    pub node_sets: BTreeMap<String, Vec<u64>>,
    pub element_sets: BTreeMap<String, Vec<u64>>,
    /// Elements of types meshmorph does not model, by type.
    pub unmodelled: BTreeMap<String, usize>,
}

/// An instance of a part, placed.
#[derive(Debug, Clone, PartialEq)]
pub struct Instance {
    pub name: String,
    pub part: usize,
    pub transform: Transform,
}

/// A translation, then a rotation about an axis.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Transform {
    pub translation: [f64; 3],
    /// `(point on the axis, unit direction, angle in radians)`.
    pub rotation: Option<([f64; 3], [f64; 3], f64)>,
}

impl Transform {
    pub fn is_identity(&self) -> bool {
        self.translation == [0.0; 3] && self.rotation.is_none()
    }

    pub fn apply(&self, p: [f64; 3]) -> [f64; 3] {
        let t = self.translation;
        let q = [p[0] + t[0], p[1] + t[1], p[2] + t[2]];
        match self.rotation {
            None => q,
            Some((a, u, angle)) => add(a, rotate(sub(q, a), u, angle)),
        }
    }

    pub fn invert(&self, p: [f64; 3]) -> [f64; 3] {
        let q = match self.rotation {
            None => p,
            Some((a, u, angle)) => add(a, rotate(sub(p, a), u, -angle)),
        };
        let t = self.translation;
        [q[0] - t[0], q[1] - t[1], q[2] - t[2]]
    }
}

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// Rodrigues' rotation of `v` about the unit axis `u` by `angle`.
fn rotate(v: [f64; 3], u: [f64; 3], angle: f64) -> [f64; 3] {
    let (s, c) = angle.sin_cos();
    let cross = [
        u[1] * v[2] - u[2] * v[1],
        u[2] * v[0] - u[0] * v[2],
        u[0] * v[1] - u[1] * v[0],
    ];
    let dot = u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
    [0, 1, 2].map(|k| v[k] * c + cross[k] * s + u[k] * dot * (1.0 - c))
}

/// A deck read: its parts (a flat deck's one part named ``), instances, the
/// assembly's own sets, and what it holds besides (keywords by name and count).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Model {
    pub parts: Vec<Part>,
    pub instances: Vec<Instance>,
    pub node_sets: BTreeMap<String, Vec<(usize, u64)>>,
    pub element_sets: BTreeMap<String, Vec<(usize, u64)>>,
    pub kept: BTreeMap<String, usize>,
    /// `*BOUNDARY` data lines, in the deck's order.
    pub boundary: Vec<Boundary>,
}

/// One `*BOUNDARY` data line: a node or node set, held in degrees of freedom
/// `first..=last` (all for a type such as `ENCASTRE`), moved by `magnitude` there.
#[derive(Debug, Clone, PartialEq)]
pub struct Boundary {
    pub target: String,
    pub first: usize,
    pub last: usize,
    pub magnitude: Option<f64>,
    pub at: LineAt,
}

/// The comma-separated fields of a data line.
fn fields(line: &str) -> impl Iterator<Item = &str> {
    line.split(',').map(str::trim).filter(|f| !f.is_empty())
}

fn number(files: &Files, at: LineAt, keyword: &str, field: &str) -> Result<f64, FormatError> {
    lexical_core::parse::<f64>(field.as_bytes())
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| files.error(at, keyword, format!("expected a number, found {field:?}")))
}

fn label(files: &Files, at: LineAt, keyword: &str, field: &str) -> Result<u64, FormatError> {
    lexical_core::parse::<u64>(field.as_bytes())
        .ok()
        .ok_or_else(|| files.error(at, keyword, format!("expected a label, found {field:?}")))
}

/// The members one data line of a set adds: labels, a `GENERATE` triple, or other
/// sets' names (their members).
fn set_line(
    files: &Files,
    at: LineAt,
    line: &str,
    keyword: &str,
    generate: bool,
    known: &BTreeMap<String, Vec<u64>>,
    out: &mut Vec<u64>,
) -> Result<(), FormatError> {
    let label = |field: &str| label(files, at, keyword, field);
    if generate {
        let f: Vec<&str> = fields(line).collect();
        let (a, b) = match f.as_slice() {
            [a, b] | [a, b, _] => (label(a)?, label(b)?),
            _ => return Err(files.error(at, keyword, "GENERATE takes first, last[, step]")),
        };
        let step = match f.get(2) {
            Some(s) => label(s)?,
            None => 1,
        };
        if step == 0 || b < a || (b - a) / step > 100_000_000 {
            return Err(files.error(
                at,
                keyword,
                format!("GENERATE {a}, {b}, {step}: not a range"),
            ));
        }
        out.extend((a..=b).step_by(step as usize));
        return Ok(());
    }
    for field in fields(line) {
        match lexical_core::parse::<u64>(field.as_bytes()) {
            Ok(l) => out.push(l),
            Err(_) => match known.get(field) {
                Some(members) => out.extend_from_slice(members),
                None => {
                    return Err(files.error(
                        at,
                        keyword,
                        format!("{field:?} is neither a label nor a set"),
                    ))
                }
            },
        }
    }
    Ok(())
}

/// What the last keyword (not an `*INCLUDE`) makes of its data lines.
enum Current {
    /// Data lines read as nothing (`*HEADING`, kept keywords).
    Nothing,
    Node {
        set: Option<String>,
    },
    Element {
        cell_type: meshmorph_core::CellType,
        kind: String,
        per: usize,
        set: Option<String>,
        /// The labels of an element whose lines continue, and its first line.
        pending: Vec<u64>,
        first: Option<LineAt>,
    },
    /// An element type meshmorph does not model: its lines counted.
    Unmodelled(String),
    Instance {
        line: usize,
    },
    /// A part's set: the members gathered, added to the set at the keyword's end
    /// (so that a set naming itself reads its earlier members).
    Set {
        is_node: bool,
        name: String,
        generate: bool,
        members: Vec<u64>,
    },
    /// An assembly's set: members of instances.
    AssemblySet {
        is_node: bool,
        name: String,
        instance: Option<String>,
    },
    Boundary,
}

/// The model, read from the scanner's keywords and data lines as they come.
pub struct ModelReader {
    pub model: Model,
    /// Whether each node's and element's line is kept.
    keep_lines: bool,
    /// The part being defined (0: the flat model).
    part: usize,
    in_assembly: bool,
    current: Current,
    name: String,
}

impl DeckSink for ModelReader {
    fn file(
        &mut self,
        _: Option<&Path>,
        _: Option<&str>,
        _: Option<usize>,
    ) -> Result<(), FormatError> {
        Ok(())
    }

    fn keyword(&mut self, files: &Files, k: &Keyword) -> Result<(), FormatError> {
        if k.name == "INCLUDE" {
            return Ok(());
        }
        self.finish(files)?;
        self.name = k.name.clone();
        self.current = Current::Nothing;
        let model = &mut self.model;
        match k.name.as_str() {
            "PART" => {
                let name = k.param("NAME").unwrap_or("part").to_string();
                model.parts.push(Part {
                    name,
                    ..Part::default()
                });
                self.part = model.parts.len() - 1;
            }
            "ENDPART" => self.part = 0,
            "ASSEMBLY" => self.in_assembly = true,
            "ENDASSEMBLY" => self.in_assembly = false,
            "INSTANCE" => {
                let name = k.param("NAME").unwrap_or("instance").to_string();
                let of = k
                    .param("PART")
                    .ok_or_else(|| files.error(k.at, "INSTANCE", "no PART= named"))?;
                let p = model
                    .parts
                    .iter()
                    .position(|p| p.name.eq_ignore_ascii_case(of))
                    .ok_or_else(|| {
                        files.error(k.at, "INSTANCE", format!("no *PART named {of:?} before it"))
                    })?;
                model.instances.push(Instance {
                    name,
                    part: p,
                    transform: Transform::default(),
                });
                self.current = Current::Instance { line: 0 };
            }
            "NODE" => {
                if let Some(system) = k.param("SYSTEM").filter(|s| !s.eq_ignore_ascii_case("R")) {
                    return Err(files.error(
                        k.at,
                        "NODE",
                        format!("SYSTEM={system}: only rectangular coordinates are read"),
                    ));
                }
                self.current = Current::Node {
                    set: k.param("NSET").map(str::to_string),
                };
            }
            "ELEMENT" => {
                let kind = k
                    .param("TYPE")
                    .ok_or_else(|| files.error(k.at, "ELEMENT", "no TYPE= given"))?;
                self.current = match cell_type(kind) {
                    None => {
                        let kind = kind.to_ascii_uppercase();
                        model.parts[self.part]
                            .unmodelled
                            .entry(kind.clone())
                            .or_default();
                        Current::Unmodelled(kind)
                    }
                    Some(t) => Current::Element {
                        cell_type: t,
                        kind: kind.to_string(),
                        per: t.node_count().unwrap_or(0),
                        set: k.param("ELSET").map(str::to_string),
                        pending: Vec::new(),
                        first: None,
                    },
                };
            }
            "NSET" | "ELSET" => {
                let is_node = k.name == "NSET";
                let name = k
                    .param(&k.name)
                    .ok_or_else(|| files.error(k.at, &k.name, format!("no {}= named", k.name)))?
                    .to_string();
                self.current = if self.in_assembly && self.part == 0 {
                    let sets = match is_node {
                        true => &mut model.node_sets,
                        false => &mut model.element_sets,
                    };
                    sets.entry(name.clone()).or_default();
                    Current::AssemblySet {
                        is_node,
                        name,
                        instance: k.param("INSTANCE").map(str::to_string),
                    }
                } else {
                    Current::Set {
                        is_node,
                        name,
                        generate: k.has("GENERATE"),
                        members: Vec::new(),
                    }
                };
            }
            "BOUNDARY" => {
                *model.kept.entry("BOUNDARY".into()).or_default() += 1;
                self.current = Current::Boundary;
            }
            "ENDINSTANCE" | "HEADING" => {}
            other => *model.kept.entry(other.to_string()).or_default() += 1,
        }
        Ok(())
    }

    fn data(&mut self, files: &Files, at: LineAt, line: &str) -> Result<(), FormatError> {
        let model = &mut self.model;
        let target = &mut model.parts[self.part];
        match &mut self.current {
            Current::Nothing => {}
            Current::Node { set } => {
                let mut f = [""; 4];
                let mut count = 0;
                for field in fields(line) {
                    if count < 4 {
                        f[count] = field;
                    }
                    count += 1;
                }
                if !(2..=4).contains(&count) {
                    return Err(files.error(at, "NODE", "expected a label and 1 to 3 coordinates"));
                }
                let id = label(files, at, "NODE", f[0])?;
                let mut position = [0.0; 3];
                for (c, field) in f[1..count].iter().enumerate() {
                    position[c] = number(files, at, "NODE", field)?;
                }
                target.nodes.ids.push(id);
                target.nodes.positions.push(position);
                if self.keep_lines {
                    target.nodes.lines.push(at);
                }
                if let Some(s) = set {
                    target.node_sets.entry(s.clone()).or_default().push(id);
                }
            }
            Current::Element {
                cell_type,
                kind,
                per,
                set,
                pending,
                first,
            } => {
                // An element's labels may run over several lines (a line ending in
                // a comma continues).
                first.get_or_insert(at);
                for field in fields(line) {
                    pending.push(label(files, at, "ELEMENT", field)?);
                }
                if pending.len() > *per + 1 {
                    return Err(files.error(
                        at,
                        "ELEMENT",
                        format!("{} labels for a {kind} of {per} nodes", pending.len() - 1),
                    ));
                }
                if pending.len() == *per + 1 {
                    let id = pending[0];
                    let e = &mut target.elements;
                    e.ids.push(id);
                    e.labels.extend_from_slice(&pending[1..]);
                    match e.runs.last_mut() {
                        Some((t, n)) if t == cell_type => *n += 1,
                        _ => e.runs.push((*cell_type, 1)),
                    }
                    if self.keep_lines {
                        e.lines.push(first.unwrap_or(at));
                    }
                    if let Some(s) = set {
                        target.element_sets.entry(s.clone()).or_default().push(id);
                    }
                    pending.clear();
                    *first = None;
                }
            }
            Current::Unmodelled(kind) => {
                *target.unmodelled.entry(kind.clone()).or_default() += 1;
            }
            Current::Instance { line: n } => {
                let v: Vec<f64> = fields(line)
                    .map(|f| number(files, at, "INSTANCE", f))
                    .collect::<Result<_, _>>()?;
                let Some(instance) = model.instances.last_mut() else {
                    return Ok(());
                };
                let transform = &mut instance.transform;
                match (*n, v.as_slice()) {
                    (0, [x, y, z, ..]) => transform.translation = [*x, *y, *z],
                    (1, [ax, ay, az, bx, by, bz, angle, ..]) => {
                        let a = [*ax, *ay, *az];
                        let d = sub([*bx, *by, *bz], a);
                        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                        if len == 0.0 {
                            return Err(files.error(
                                at,
                                "INSTANCE",
                                "the rotation axis's two points are one",
                            ));
                        }
                        transform.rotation = Some((a, d.map(|c| c / len), angle.to_radians()));
                    }
                    _ => {
                        return Err(files.error(
                            at,
                            "INSTANCE",
                            "expected a translation (3 numbers), then a rotation (7)",
                        ))
                    }
                }
                *n += 1;
            }
            Current::Set {
                is_node,
                generate,
                members,
                ..
            } => {
                let known = match is_node {
                    true => &target.node_sets,
                    false => &target.element_sets,
                };
                set_line(files, at, line, &self.name, *generate, known, members)?;
            }
            Current::AssemblySet {
                is_node,
                name,
                instance,
            } => {
                let mut members = Vec::new();
                for field in fields(line) {
                    let (i, l) = match (instance.as_deref(), field.split_once('.')) {
                        (Some(i), _) => (i, field),
                        (None, Some((i, l))) => (i, l),
                        (None, None) => {
                            return Err(files.error(
                                at,
                                &self.name,
                                format!(
                                    "{field:?}: an assembly set names instance.label, or INSTANCE=",
                                ),
                            ))
                        }
                    };
                    let n = model
                        .instances
                        .iter()
                        .position(|x| x.name.eq_ignore_ascii_case(i))
                        .ok_or_else(|| files.error(at, &self.name, format!("no instance {i:?}")))?;
                    members.push((n, label(files, at, &self.name, l)?));
                }
                let sets = match is_node {
                    true => &mut model.node_sets,
                    false => &mut model.element_sets,
                };
                sets.entry(name.clone()).or_default().extend(members);
            }
            Current::Boundary => {
                let f: Vec<&str> = fields(line).collect();
                let Some(target) = f.first() else {
                    return Ok(());
                };
                let dof = |i: usize| {
                    f.get(i)
                        .and_then(|v| lexical_core::parse::<usize>(v.as_bytes()).ok())
                };
                let (first, last) = match (dof(1), dof(2)) {
                    (Some(a), Some(b)) => (a, b),
                    (Some(a), None) => (a, a),
                    // A type (ENCASTRE, PINNED, XSYMM, ...): held.
                    _ => (1, 6),
                };
                let magnitude = match f.get(3) {
                    Some(v) => Some(number(files, at, "BOUNDARY", v)?),
                    None => None,
                };
                model.boundary.push(Boundary {
                    target: target.to_string(),
                    first,
                    last,
                    magnitude,
                    at,
                });
            }
        }
        Ok(())
    }
}

impl ModelReader {
    /// A reader of a model; `keep_lines` keeps each node's and element's line (for
    /// a rewrite in place, and errors that name them).
    pub fn new(keep_lines: bool) -> ModelReader {
        ModelReader {
            model: Model {
                parts: vec![Part::default()],
                ..Model::default()
            },
            keep_lines,
            part: 0,
            in_assembly: false,
            current: Current::Nothing,
            name: String::new(),
        }
    }

    /// The last keyword's end: an element cut short is an error; a set's members
    /// join it.
    fn finish(&mut self, files: &Files) -> Result<(), FormatError> {
        match std::mem::replace(&mut self.current, Current::Nothing) {
            Current::Element {
                kind,
                per,
                pending,
                first: Some(at),
                ..
            } if !pending.is_empty() => Err(files.error(
                at,
                "ELEMENT",
                format!(
                    "an element of {} labels: a {kind} needs {}",
                    pending.len(),
                    per + 1
                ),
            )),
            Current::Set {
                is_node,
                name,
                members,
                ..
            } => {
                let target = &mut self.model.parts[self.part];
                let sets = match is_node {
                    true => &mut target.node_sets,
                    false => &mut target.element_sets,
                };
                sets.entry(name).or_default().extend(members);
                Ok(())
            }
            _ => Ok(()),
        }
    }

    /// The model, once the scan has ended.
    pub fn into_model(mut self, files: &Files) -> Result<Model, FormatError> {
        self.finish(files)?;
        Ok(self.model)
    }
}

/// Read a deck's keywords into parts and instances.
pub fn read_model(deck: &Deck) -> Result<Model, FormatError> {
    let files = Files(deck.files.iter().map(|f| f.path.clone()).collect());
    let mut reader = ModelReader::new(true);
    for k in &deck.keywords {
        reader.keyword(&files, k)?;
        for &at in &k.data {
            reader.data(&files, at, deck.text(at))?;
        }
    }
    reader.into_model(&files)
}

/// The motion the deck's `*BOUNDARY` lines state, as one set (1): every node they
/// name held, moved by their magnitudes in degrees of freedom 1 to 3 (0 where
/// none; rotations move no node). Node sets are the flat deck's (or its one
/// part's).
pub fn boundary_motion(
    model: &Model,
) -> Result<meshmorph_core::stated::StatedMotion, meshmorph_core::stated::StatedMotionError> {
    use meshmorph_core::stated::{StatedMotion, StatedMotionError};
    if model.boundary.is_empty() {
        return Err(StatedMotionError::NoConstraints {
            records: "*BOUNDARY lines",
        });
    }
    let sets = |name: &str| -> Option<&Vec<u64>> {
        model
            .parts
            .iter()
            .filter(|p| !p.nodes.is_empty() || !p.node_sets.is_empty())
            .find_map(|p| {
                p.node_sets
                    .iter()
                    .find(|(n, _)| n.eq_ignore_ascii_case(name))
                    .map(|(_, v)| v)
            })
    };
    let mut moved: BTreeMap<u64, Option<[f64; 3]>> = BTreeMap::new();
    for b in &model.boundary {
        let nodes: Vec<u64> = match lexical_core::parse::<u64>(b.target.as_bytes()) {
            Ok(id) => vec![id],
            Err(_) => sets(&b.target).cloned().unwrap_or_default(),
        };
        for id in nodes {
            let entry = moved.entry(id).or_insert(None);
            if let Some(m) = b.magnitude.filter(|m| *m != 0.0) {
                let d = entry.get_or_insert([0.0; 3]);
                for dof in b.first.max(1)..=b.last.min(3) {
                    d[dof - 1] = m;
                }
            }
        }
    }
    Ok(StatedMotion {
        set: 1,
        nodes: moved.into_iter().collect(),
    })
}

/// Where each point of the mesh came from: its part, node, and placement.
#[derive(Debug, Clone, PartialEq)]
pub struct PointOrigin {
    pub part: usize,
    pub node: usize,
    pub instance: Option<usize>,
}

/// Labels to their places: a table when the labels are dense (as most decks number
/// them), else a hash map.
enum LabelIndex {
    Dense(Vec<usize>),
    Sparse(FxHashMap<u64, usize>),
}

impl LabelIndex {
    /// The index of `labels` (place `k` at `base + k`; a repeated label takes its
    /// last place), and the place of the first label met twice.
    fn new(labels: &[u64], base: usize) -> (LabelIndex, Option<usize>) {
        let mut repeated = None;
        let max = labels.iter().copied().max().unwrap_or(0);
        // Dense: at most twice as many slots as labels (and a few).
        if max <= 2 * labels.len() as u64 + 1024 {
            let mut table = vec![usize::MAX; max as usize + 1];
            for (k, &l) in labels.iter().enumerate() {
                let slot = &mut table[l as usize];
                if *slot != usize::MAX && repeated.is_none() {
                    repeated = Some(k);
                }
                *slot = base + k;
            }
            (LabelIndex::Dense(table), repeated)
        } else {
            let mut map = FxHashMap::default();
            map.reserve(labels.len());
            for (k, &l) in labels.iter().enumerate() {
                if map.insert(l, base + k).is_some() && repeated.is_none() {
                    repeated = Some(k);
                }
            }
            (LabelIndex::Sparse(map), repeated)
        }
    }

    fn get(&self, label: u64) -> Option<usize> {
        match self {
            LabelIndex::Dense(t) => t
                .get(usize::try_from(label).ok()?)
                .copied()
                .filter(|&i| i != usize::MAX),
            LabelIndex::Sparse(m) => m.get(&label).copied(),
        }
    }
}

/// The located error for a line the read did not keep: the caller reads the deck
/// again keeping lines (see [`crate::read_mesh_file`]).
fn unlocated(message: String) -> FormatError {
    FormatError::Unsupported(message)
}

/// The model as a mesh, and each point's origin (for an in-place rewrite; empty
/// unless the model kept its lines). A part placed once gives its arrays to the
/// mesh unless the model kept its lines (a rewrite needs them after).
pub fn model_to_mesh(
    files: &Files,
    model: &mut Model,
) -> Result<(Mesh, Vec<PointOrigin>, Vec<String>), FormatError> {
    let mut notes = Vec::new();
    let keep = model
        .parts
        .iter()
        .any(|p| !p.nodes.lines.is_empty() || !p.elements.lines.is_empty());
    // What is placed: each instance, else every part with nodes as it is.
    let placed: Vec<(Option<usize>, usize, Transform, String)> = if model.instances.is_empty() {
        model
            .parts
            .iter()
            .enumerate()
            .filter(|(_, p)| !p.nodes.is_empty())
            .map(|(k, p)| (None, k, Transform::default(), p.name.clone()))
            .collect()
    } else {
        let mut v: Vec<_> = model
            .instances
            .iter()
            .enumerate()
            .map(|(i, x)| (Some(i), x.part, x.transform, x.name.clone()))
            .collect();
        // The flat model's own nodes (outside any part) are placed as they are.
        if !model.parts[0].nodes.is_empty() {
            v.insert(0, (None, 0, Transform::default(), String::new()));
        }
        v
    };
    let several = placed.len() > 1;
    let mut points: Vec<[f64; 3]> = Vec::new();
    let mut point_ids: Vec<u64> = Vec::new();
    let mut origins = Vec::new();
    let mut point_sets: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    let mut cell_sets: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    let mut blocks = Vec::new();
    let mut cell_ids: Vec<u64> = Vec::new();
    let mut cells_repeat = false;
    let mut total = 0usize;
    let wants_cells = !model.element_sets.is_empty();
    // Per placed entry: node label -> point index, element label -> cell index.
    let mut point_of: Vec<LabelIndex> = Vec::new();
    let mut cell_of: Vec<Option<LabelIndex>> = Vec::new();
    for (k, (instance, p, transform, name)) in placed.iter().enumerate() {
        let last_use = !keep && !placed[k + 1..].iter().any(|(_, q, ..)| q == p);
        let part = &mut model.parts[*p];
        let base = points.len();
        let (index, repeated) = LabelIndex::new(&part.nodes.ids, base);
        if let Some(n) = repeated {
            let message = format!("node {} is defined twice", part.nodes.ids[n]);
            return Err(match part.nodes.lines.get(n) {
                Some(&at) => files.error(at, "NODE", message),
                None => unlocated(message),
            });
        }
        if last_use && points.is_empty() {
            points = std::mem::take(&mut part.nodes.positions);
            points.iter_mut().for_each(|q| *q = transform.apply(*q));
        } else {
            points.extend(part.nodes.positions.iter().map(|&q| transform.apply(q)));
        }
        point_ids.extend_from_slice(&part.nodes.ids);
        if keep {
            origins.extend((0..part.nodes.len()).map(|n| PointOrigin {
                part: *p,
                node: n,
                instance: *instance,
            }));
        }
        // Blocks in the deck's order: a new one where the element type changes
        // (each *ELEMENT keyword holds one type), as meshio reads them.
        // A part placed once in one run gives its labels, which become its indices
        // in place; any other run is copied out of the part.
        let mut owned = match last_use && part.elements.runs.len() == 1 {
            true => Some(std::mem::take(&mut part.elements.labels)),
            false => None,
        };
        let elements = &part.elements;
        let missing = |e: usize, label: u64| {
            let of = match name.is_empty() {
                true => String::new(),
                false => format!(" of {name}"),
            };
            let message = format!(
                "element {}{of} refers to node {label}, which is not defined",
                elements.ids[e]
            );
            match elements.lines.get(e) {
                Some(&at) => files.error(at, "ELEMENT", message),
                None => unlocated(message),
            }
        };
        let (element_index, repeated) = LabelIndex::new(&elements.ids, total);
        cells_repeat |= repeated.is_some();
        let mut e = 0usize;
        let mut start = 0usize;
        for &(t, n) in &elements.runs {
            let per = t.node_count().unwrap_or(0);
            let labels = owned
                .take()
                .unwrap_or_else(|| elements.labels[start..start + n * per].to_vec());
            start += n * per;
            // u64 to usize of the same size: the allocation is reused.
            let mut conn: Vec<usize> = labels.into_iter().map(|l| l as usize).collect();
            for c in 0..n {
                for slot in &mut conn[c * per..(c + 1) * per] {
                    let label = *slot as u64;
                    *slot = index.get(label).ok_or_else(|| missing(e + c, label))?;
                }
            }
            let ids = elements.ids[e..e + n].to_vec();
            e += n;
            let block = CellBlock::new(t, conn)?.with_ids(ids)?;
            if several && !name.is_empty() {
                cell_sets
                    .entry(name.clone())
                    .or_default()
                    .extend(total..total + block.len());
            }
            total += block.len();
            blocks.push(block);
        }
        // Repeats across placements are found by a sort of them all, so only then.
        if several {
            cell_ids.extend_from_slice(&elements.ids);
        }
        let prefix = |set: &str| match name.is_empty() || !several && instance.is_none() {
            true => set.to_string(),
            false => format!("{name}.{set}"),
        };
        for (set, ids) in &part.node_sets {
            let list = point_sets.entry(prefix(set)).or_default();
            list.extend(ids.iter().filter_map(|&id| index.get(id)));
        }
        for (set, ids) in &part.element_sets {
            let list = cell_sets.entry(prefix(set)).or_default();
            list.extend(ids.iter().filter_map(|&id| element_index.get(id)));
        }
        for (t, n) in &part.unmodelled {
            notes.push(format!(
                "{n} elements of type {t} (not a cell meshmorph models) left out"
            ));
        }
        point_of.push(index);
        cell_of.push(wants_cells.then_some(element_index));
    }
    for (sets, out, is_node) in [
        (&model.node_sets, &mut point_sets, true),
        (&model.element_sets, &mut cell_sets, false),
    ] {
        for (name, members) in sets {
            let list = out.entry(name.clone()).or_default();
            for (instance, l) in members {
                let Some(k) = placed.iter().position(|(i, ..)| *i == Some(*instance)) else {
                    continue;
                };
                let found = match is_node {
                    true => point_of[k].get(*l),
                    false => cell_of[k].as_ref().and_then(|m| m.get(*l)),
                };
                list.extend(found);
            }
        }
    }
    for list in point_sets.values_mut().chain(cell_sets.values_mut()) {
        list.sort_unstable();
        list.dedup();
    }
    // Ids: the deck's own when each is used once (within one placement the index
    // has found any repeat; across several, a sort does).
    let unique = |ids: &[u64]| {
        let mut s = ids.to_vec();
        s.sort_unstable();
        s.windows(2).all(|w| w[0] != w[1])
    };
    let keep_point_ids = !several || unique(&point_ids);
    if !keep_point_ids {
        notes
            .push("node labels repeat across instances: the mesh numbers its points afresh".into());
    }
    if cells_repeat || several && !unique(&cell_ids) {
        for b in &mut blocks {
            b.clear_ids();
        }
        notes.push(
            "element labels repeat across instances: the mesh numbers its cells afresh".into(),
        );
    }
    let mesh = Mesh::try_new(MeshParts {
        points,
        point_ids: keep_point_ids.then_some(point_ids),
        cells: blocks,
        point_sets,
        cell_sets,
        ..MeshParts::default()
    })?;
    Ok((mesh, origins, notes))
}
