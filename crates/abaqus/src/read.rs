//! A [`Deck`]'s keywords to a mesh: nodes, elements and sets, by part and instance.
//!
//! A flat deck (no `*PART`) is one mesh. A deck of parts is the union of its
//! instances (`*INSTANCE, NAME=i, PART=p` in the `*ASSEMBLY`), each part's nodes
//! translated by the instance's first data line and then rotated about the axis
//! through the two points of its second line by its angle in degrees (right hand),
//! as Abaqus places them; a part no instance names is taken as it is. Sets of a
//! part are named `instance.set`; sets of the assembly (with `INSTANCE=` or
//! `instance.label` members) keep their own names.

use std::collections::BTreeMap;

use meshmorph_core::faces::{CellGroups, ShellCell};
use meshmorph_core::{FormatError, Mesh, MeshParts};
use rustc_hash::FxHashMap;

use crate::deck::{Deck, Keyword, LineAt};
use crate::elements::cell_type;

/// One node as the deck defines it.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    pub id: u64,
    /// In its part's (or the model's) frame.
    pub position: [f64; 3],
    pub at: LineAt,
}

/// A part's (or a flat deck's) own definitions.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Part {
    pub name: String,
    pub nodes: Vec<Node>,
    /// `(id, cell type, node ids, where its first line is)`.
    pub elements: Vec<(u64, meshmorph_core::CellType, Vec<u64>, LineAt)>,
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

fn number(deck: &Deck, at: LineAt, keyword: &str, field: &str) -> Result<f64, FormatError> {
    lexical_core::parse::<f64>(field.as_bytes())
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| deck.error(at, keyword, format!("expected a number, found {field:?}")))
}

fn label(deck: &Deck, at: LineAt, keyword: &str, field: &str) -> Result<u64, FormatError> {
    lexical_core::parse::<u64>(field.as_bytes())
        .ok()
        .ok_or_else(|| deck.error(at, keyword, format!("expected a label, found {field:?}")))
}

/// The members of a set's data lines: labels, `GENERATE` triples, or other sets'
/// names (their members).
fn set_members(
    deck: &Deck,
    k: &Keyword,
    known: &BTreeMap<String, Vec<u64>>,
) -> Result<Vec<u64>, FormatError> {
    let mut out = Vec::new();
    let generate = k.has("GENERATE");
    for &at in &k.data {
        let f: Vec<&str> = fields(deck.text(at)).collect();
        if generate {
            let (a, b) = match f.as_slice() {
                [a, b] | [a, b, _] => (label(deck, at, &k.name, a)?, label(deck, at, &k.name, b)?),
                _ => return Err(deck.error(at, &k.name, "GENERATE takes first, last[, step]")),
            };
            let step = match f.get(2) {
                Some(s) => label(deck, at, &k.name, s)?,
                None => 1,
            };
            if step == 0 || b < a || (b - a) / step > 100_000_000 {
                return Err(deck.error(
                    at,
                    &k.name,
                    format!("GENERATE {a}, {b}, {step}: not a range"),
                ));
            }
            out.extend((a..=b).step_by(step as usize));
            continue;
        }
        for field in f {
            match lexical_core::parse::<u64>(field.as_bytes()) {
                Ok(l) => out.push(l),
                Err(_) => match known.get(field) {
                    Some(members) => out.extend_from_slice(members),
                    None => {
                        return Err(deck.error(
                            at,
                            &k.name,
                            format!("{field:?} is neither a label nor a set"),
                        ))
                    }
                },
            }
        }
    }
    Ok(out)
}

/// Read the keywords into parts and instances.
pub fn read_model(deck: &Deck) -> Result<Model, FormatError> {
    let mut model = Model {
        parts: vec![Part::default()],
        ..Model::default()
    };
    // The part being defined (0: the flat model), and the instance being placed.
    let mut part = 0usize;
    let mut in_assembly = false;
    for k in &deck.keywords {
        match k.name.as_str() {
            "PART" => {
                let name = k.param("NAME").unwrap_or("part").to_string();
                model.parts.push(Part {
                    name,
                    ..Part::default()
                });
                part = model.parts.len() - 1;
            }
            "ENDPART" => part = 0,
            "ASSEMBLY" => in_assembly = true,
            "ENDASSEMBLY" => in_assembly = false,
            "INSTANCE" => {
                let name = k.param("NAME").unwrap_or("instance").to_string();
                let of = k
                    .param("PART")
                    .ok_or_else(|| deck.error(k.at, "INSTANCE", "no PART= named"))?;
                let p = model
                    .parts
                    .iter()
                    .position(|p| p.name.eq_ignore_ascii_case(of))
                    .ok_or_else(|| {
                        deck.error(k.at, "INSTANCE", format!("no *PART named {of:?} before it"))
                    })?;
                let mut transform = Transform::default();
                for (n, &at) in k.data.iter().enumerate() {
                    let v: Vec<f64> = fields(deck.text(at))
                        .map(|f| number(deck, at, "INSTANCE", f))
                        .collect::<Result<_, _>>()?;
                    match (n, v.as_slice()) {
                        (0, [x, y, z, ..]) => transform.translation = [*x, *y, *z],
                        (1, [ax, ay, az, bx, by, bz, angle, ..]) => {
                            let a = [*ax, *ay, *az];
                            let d = sub([*bx, *by, *bz], a);
                            let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                            if len == 0.0 {
                                return Err(deck.error(
                                    at,
                                    "INSTANCE",
                                    "the rotation axis's two points are one",
                                ));
                            }
                            transform.rotation = Some((a, d.map(|c| c / len), angle.to_radians()));
                        }
                        _ => {
                            return Err(deck.error(
                                at,
                                "INSTANCE",
                                "expected a translation (3 numbers), then a rotation (7)",
                            ))
                        }
                    }
                }
                model.instances.push(Instance {
                    name,
                    part: p,
                    transform,
                });
            }
            "ENDINSTANCE" => {}
            "NODE" => {
                if let Some(system) = k.param("SYSTEM").filter(|s| !s.eq_ignore_ascii_case("R")) {
                    return Err(deck.error(
                        k.at,
                        "NODE",
                        format!("SYSTEM={system}: only rectangular coordinates are read"),
                    ));
                }
                let set = k.param("NSET").map(str::to_string);
                let target = &mut model.parts[part];
                for &at in &k.data {
                    let f: Vec<&str> = fields(deck.text(at)).collect();
                    if f.len() < 2 || f.len() > 4 {
                        return Err(deck.error(
                            at,
                            "NODE",
                            "expected a label and 1 to 3 coordinates",
                        ));
                    }
                    let id = label(deck, at, "NODE", f[0])?;
                    let mut position = [0.0; 3];
                    for (c, field) in f[1..].iter().enumerate() {
                        position[c] = number(deck, at, "NODE", field)?;
                    }
                    target.nodes.push(Node { id, position, at });
                    if let Some(s) = &set {
                        target.node_sets.entry(s.clone()).or_default().push(id);
                    }
                }
            }
            "ELEMENT" => {
                let kind = k
                    .param("TYPE")
                    .ok_or_else(|| deck.error(k.at, "ELEMENT", "no TYPE= given"))?;
                let set = k.param("ELSET").map(str::to_string);
                let target = &mut model.parts[part];
                let Some(t) = cell_type(kind) else {
                    *target
                        .unmodelled
                        .entry(kind.to_ascii_uppercase())
                        .or_default() += k.data.len();
                    continue;
                };
                let per = t.node_count().unwrap_or(0);
                // An element's labels may run over several lines (a line ending in
                // a comma continues).
                let mut pending: Vec<u64> = Vec::new();
                let mut first = None;
                for &at in &k.data {
                    first.get_or_insert(at);
                    for field in fields(deck.text(at)) {
                        pending.push(label(deck, at, "ELEMENT", field)?);
                    }
                    if pending.len() > per + 1 {
                        return Err(deck.error(
                            at,
                            "ELEMENT",
                            format!("{} labels for a {kind} of {per} nodes", pending.len() - 1),
                        ));
                    }
                    if pending.len() == per + 1 {
                        let id = pending[0];
                        let at = first.unwrap_or(at);
                        target.elements.push((id, t, pending[1..].to_vec(), at));
                        if let Some(s) = &set {
                            target.element_sets.entry(s.clone()).or_default().push(id);
                        }
                        pending.clear();
                        first = None;
                    }
                }
                if let (false, Some(at)) = (pending.is_empty(), first) {
                    return Err(deck.error(
                        at,
                        "ELEMENT",
                        format!(
                            "an element of {} labels: a {kind} needs {}",
                            pending.len(),
                            per + 1
                        ),
                    ));
                }
            }
            "NSET" | "ELSET" => {
                let is_node = k.name == "NSET";
                let name = k
                    .param(&k.name)
                    .ok_or_else(|| deck.error(k.at, &k.name, format!("no {}= named", k.name)))?
                    .to_string();
                if in_assembly && part == 0 {
                    // An assembly set: members of an instance.
                    let inst = k.param("INSTANCE");
                    let mut members = Vec::new();
                    for &at in &k.data {
                        for field in fields(deck.text(at)) {
                            let (i, l) = match (inst, field.split_once('.')) {
                                (Some(i), _) => (i, field),
                                (None, Some((i, l))) => (i, l),
                                (None, None) => return Err(deck.error(at, &k.name, format!("{field:?}: an assembly set names instance.label, or INSTANCE=",))),
                            };
                            let n = model
                                .instances
                                .iter()
                                .position(|x| x.name.eq_ignore_ascii_case(i))
                                .ok_or_else(|| {
                                    deck.error(at, &k.name, format!("no instance {i:?}"))
                                })?;
                            members.push((n, label(deck, at, &k.name, l)?));
                        }
                    }
                    let sets = if is_node {
                        &mut model.node_sets
                    } else {
                        &mut model.element_sets
                    };
                    sets.entry(name).or_default().extend(members);
                    continue;
                }
                let target = &mut model.parts[part];
                let known = if is_node {
                    &target.node_sets
                } else {
                    &target.element_sets
                };
                let members = set_members(deck, k, known)?;
                let sets = if is_node {
                    &mut target.node_sets
                } else {
                    &mut target.element_sets
                };
                sets.entry(name).or_default().extend(members);
            }
            "BOUNDARY" => {
                *model.kept.entry("BOUNDARY".into()).or_default() += 1;
                for &at in &k.data {
                    let f: Vec<&str> = fields(deck.text(at)).collect();
                    let Some(target) = f.first() else { continue };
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
                        Some(v) => Some(number(deck, at, "BOUNDARY", v)?),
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
            "INCLUDE" | "HEADING" => {}
            other => *model.kept.entry(other.to_string()).or_default() += 1,
        }
    }
    Ok(model)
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

/// The model as a mesh, and each point's origin (for an in-place rewrite).
pub fn model_to_mesh(
    deck: &Deck,
    model: &Model,
) -> Result<(Mesh, Vec<PointOrigin>, Vec<String>), FormatError> {
    let mut notes = Vec::new();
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
    let mut points = Vec::new();
    let mut point_ids = Vec::new();
    let mut origins = Vec::new();
    let mut point_sets: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    let mut cell_sets: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    let mut blocks = Vec::new();
    let mut cell_ids = Vec::new();
    let mut total = 0usize;
    // Per placed entry: node id -> point index, element id -> cell index.
    let mut point_of: Vec<FxHashMap<u64, usize>> = Vec::new();
    let mut cell_of: Vec<FxHashMap<u64, usize>> = Vec::new();
    for (instance, p, transform, name) in &placed {
        let part = &model.parts[*p];
        let mut index: FxHashMap<u64, usize> = FxHashMap::default();
        for (n, node) in part.nodes.iter().enumerate() {
            if index.insert(node.id, points.len()).is_some() {
                return Err(deck.error(
                    node.at,
                    "NODE",
                    format!("node {} is defined twice", node.id),
                ));
            }
            points.push(transform.apply(node.position));
            point_ids.push(node.id);
            origins.push(PointOrigin {
                part: *p,
                node: n,
                instance: *instance,
            });
        }
        // Blocks in the deck's order: a new one where the element type changes
        // (each *ELEMENT keyword holds one type), as meshio reads them.
        let mut runs: Vec<CellGroups> = Vec::new();
        let mut last_type = None;
        for (id, t, nodes, at) in &part.elements {
            let mut cell = Vec::with_capacity(nodes.len());
            for n in nodes {
                cell.push(*index.get(n).ok_or_else(|| {
                    let of = match name.is_empty() {
                        true => String::new(),
                        false => format!(" of {name}"),
                    };
                    deck.error(
                        *at,
                        "ELEMENT",
                        format!("element {id}{of} refers to node {n}, which is not defined"),
                    )
                })?);
            }
            if last_type != Some(*t) {
                runs.push(CellGroups::new());
                last_type = Some(*t);
            }
            if let Some(run) = runs.last_mut() {
                run.push(ShellCell::Fixed(*t, cell), *id);
            }
        }
        let mut by_id: FxHashMap<u64, usize> = FxHashMap::default();
        let mut blocks_here = Vec::new();
        for run in runs {
            blocks_here.extend(run.into_blocks()?);
        }
        for block in blocks_here {
            for (k, &id) in block.ids().unwrap_or(&[]).iter().enumerate() {
                by_id.insert(id, total + k);
                cell_ids.push(id);
            }
            if several && !name.is_empty() {
                cell_sets
                    .entry(name.clone())
                    .or_default()
                    .extend(total..total + block.len());
            }
            total += block.len();
            blocks.push(block);
        }
        let prefix = |set: &str| match name.is_empty() || !several && instance.is_none() {
            true => set.to_string(),
            false => format!("{name}.{set}"),
        };
        for (set, ids) in &part.node_sets {
            let list = point_sets.entry(prefix(set)).or_default();
            list.extend(ids.iter().filter_map(|id| index.get(id).copied()));
        }
        for (set, ids) in &part.element_sets {
            let list = cell_sets.entry(prefix(set)).or_default();
            list.extend(ids.iter().filter_map(|id| by_id.get(id).copied()));
        }
        for (t, n) in &part.unmodelled {
            notes.push(format!(
                "{n} elements of type {t} (not a cell meshmorph models) left out"
            ));
        }
        point_of.push(index);
        cell_of.push(by_id);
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
                let map = if is_node { &point_of[k] } else { &cell_of[k] };
                list.extend(map.get(l).copied());
            }
        }
    }
    for list in point_sets.values_mut().chain(cell_sets.values_mut()) {
        list.sort_unstable();
        list.dedup();
    }
    // Ids: the deck's own when each is used once.
    let unique = |ids: &[u64]| {
        let mut s = ids.to_vec();
        s.sort_unstable();
        s.windows(2).all(|w| w[0] != w[1])
    };
    let keep_point_ids = unique(&point_ids);
    if !keep_point_ids {
        notes
            .push("node labels repeat across instances: the mesh numbers its points afresh".into());
    }
    if !unique(&cell_ids) {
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
