//! The motion spec (TOML): groups of nodes, each with a motion or a sliding surface.
//!
//! ```toml
//! steps = 1
//! [[group]]
//! select = { box = [xmin, ymin, zmin, xmax, ymax, zmax] }
//! boundary_only = true
//! motion = "fixed"
//! [[group]]
//! select = { sphere = { center = [0.5, 0.5, 0.5], radius = 0.2, tolerance = 1e-6 } }
//! motion = { rotate = { axis = [0, 0, 1], origin = [0.5, 0.5, 0.5], degrees = 20 }, translate = [0.05, 0, 0] }
//! [[group]]
//! select = { cylinder = { origin = [0, 0, 0], axis = [0, 0, 1], radius = 1.0, tolerance = 1e-6 } }
//! slide = { cylinder = { origin = [0, 0, 0], axis = [0, 0, 1], radius = 1.0 } }
//! ```
//! Groups apply in order; a node takes the motion of the last group that selects
//! it; unselected nodes are free. Unknown keys are errors that name their line.
//! Every selector, motion and slide is described, with worked examples, in
//! `docs/motion-spec.md`.
//! Files the spec names (`displacement_file`, `slide.surface`) are read by the
//! caller and handed over in [`Resources`]; this crate reads no files.

use std::collections::{BTreeMap, HashMap};

use serde::Deserialize;

use meshmorph_core::vec3::{dot, norm, sub, unit};
use meshmorph_core::Mesh;

use crate::motion::{checked_steps, BoundaryMotion, GroupCount, Motion, SlideSurface};
use crate::surface::TriangleSurface;
use crate::MorphError;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionSpec {
    #[serde(default)]
    pub steps: Option<usize>,
    #[serde(default, rename = "group")]
    pub groups: Vec<Group>,
    /// Free-form deformation boxes ([`crate::ffd`]): the boundary nodes inside one
    /// move by its lattice (after every group, so they take the box's motion), and
    /// `--method ffd` moves every node by them.
    #[serde(default, rename = "ffd")]
    pub ffd: Vec<FfdSpec>,
    /// With `--method ffd`: the method that moves the rest once the boxes have
    /// moved the boundary nodes in them (`then = "rbf"` is `--method ffd+rbf`, the
    /// way SU2 moves the wall by FFD and the volume by elasticity).
    #[serde(default)]
    pub then: Option<String>,
}

/// One `[[ffd]]` table: the box (`box`, or `origin`, `axes` and `lengths`), its
/// lattice's degrees, the blending and the control points' moves.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FfdSpec {
    #[serde(rename = "box")]
    pub bbox: Option<[f64; 6]>,
    pub origin: Option<[f64; 3]>,
    pub axes: Option<[[f64; 3]; 3]>,
    pub lengths: Option<[f64; 3]>,
    pub lattice: [usize; 3],
    #[serde(default)]
    pub blending: Option<String>,
    /// Refuse moves of the control points on the box's faces, so that the box's
    /// faces stay where they are and the deformation is continuous across them.
    #[serde(default)]
    pub fix_faces: bool,
    #[serde(default)]
    pub moves: Vec<FfdMove>,
}

/// A control point's move: `at = [i, j, k]`, `by = [dx, dy, dz]`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FfdMove {
    pub at: [usize; 3],
    pub by: [f64; 3],
}

impl FfdSpec {
    /// The box with its moves; errors name the box (1-based) and what is wrong.
    pub fn to_box(&self, index: usize) -> Result<crate::ffd::FfdBox, MorphError> {
        use crate::ffd::{Blending, FfdBox};
        let named =
            |e: MorphError| MorphError::spec(format!("ffd box {}: {}", index + 1, e.message));
        let blending: Blending = match &self.blending {
            Some(b) => b
                .parse()
                .map_err(|e: crate::names::UnknownName| named(MorphError::input(e.to_string())))?,
            None => Blending::Bernstein,
        };
        let mut b = match (self.bbox, self.origin, self.axes, self.lengths) {
            (Some(bounds), None, None, None) => FfdBox::aligned(bounds, self.lattice, blending),
            (None, Some(origin), axes, Some(lengths)) => FfdBox::new(
                origin,
                axes.unwrap_or([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
                lengths,
                self.lattice,
                blending,
            ),
            _ => Err(MorphError::input(
                "give either box = [xmin, ymin, zmin, xmax, ymax, zmax] or origin and \
                 lengths (and axes)"
                    .into(),
            )),
        }
        .map_err(named)?;
        for m in &self.moves {
            if self.fix_faces && b.on_face(m.at) && m.by != [0.0; 3] {
                return Err(named(MorphError::input(format!(
                    "control point {:?} is on the box's face, which fix_faces keeps",
                    m.at
                ))));
            }
            b.move_point(m.at, m.by).map_err(named)?;
        }
        Ok(b)
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Group {
    pub select: Select,
    #[serde(default)]
    pub boundary_only: bool,
    #[serde(default)]
    pub motion: Option<MotionValue>,
    #[serde(default)]
    pub slide: Option<Slide>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Select {
    #[serde(rename = "box")]
    pub bbox: Option<[f64; 6]>,
    pub sphere: Option<SphereSelect>,
    /// The solid ball: nodes within `radius` of `center` (a `sphere` selects its
    /// surface only).
    pub ball: Option<BallSelect>,
    pub cylinder: Option<CylinderSelect>,
    pub plane: Option<PlaneSelect>,
    pub ids: Option<Vec<IdItem>>,
    pub set: Option<String>,
    pub all_boundary: Option<bool>,
}

fn default_tolerance() -> f64 {
    1e-6
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereSelect {
    pub center: [f64; 3],
    pub radius: f64,
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BallSelect {
    pub center: [f64; 3],
    pub radius: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderSelect {
    pub origin: [f64; 3],
    pub axis: [f64; 3],
    pub radius: f64,
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneSelect {
    pub point: [f64; 3],
    pub normal: [f64; 3],
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
}

/// A node id, or a range `"first-last"`.
#[derive(Debug)]
pub enum IdItem {
    One(u64),
    Range(String),
}

/// `"fixed"` or a table of `translate`, `rotate`, `displacement_file`.
#[derive(Debug)]
pub enum MotionValue {
    /// `"fixed"`.
    Word(String),
    Table(MotionTable),
}

// By hand rather than `#[serde(untagged)]`: an untagged enum's only error is "data
// did not match any variant", where a user needs the table's own ("unknown field
// `tranlsate`", "missing field `origin`", "invalid length 2"), at its line.
impl<'de> Deserialize<'de> for MotionValue {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Motion;
        impl<'de> serde::de::Visitor<'de> for Motion {
            type Value = MotionValue;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(
                    "\"fixed\" or a table of translate, rotate (axis, origin, degrees) or \
                     displacement_file",
                )
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<MotionValue, E> {
                Ok(MotionValue::Word(v.to_string()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                map: A,
            ) -> Result<MotionValue, A::Error> {
                MotionTable::deserialize(serde::de::value::MapAccessDeserializer::new(map))
                    .map(MotionValue::Table)
            }
        }
        d.deserialize_any(Motion)
    }
}

impl<'de> Deserialize<'de> for IdItem {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Id;
        impl serde::de::Visitor<'_> for Id {
            type Value = IdItem;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a node id (a whole number from 0) or a range like \"10-20\"")
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<IdItem, E> {
                Ok(IdItem::One(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<IdItem, E> {
                u64::try_from(v)
                    .map(IdItem::One)
                    .map_err(|_| E::custom(format!("{v} is no node id")))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<IdItem, E> {
                Ok(IdItem::Range(v.to_string()))
            }
        }
        d.deserialize_any(Id)
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionTable {
    pub rotate: Option<Rotate>,
    pub translate: Option<[f64; 3]>,
    pub displacement_file: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Rotate {
    pub axis: [f64; 3],
    pub origin: [f64; 3],
    pub degrees: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Slide {
    pub plane: Option<PlaneSurface>,
    pub cylinder: Option<CylinderSurface>,
    pub sphere: Option<SphereSurface>,
    pub surface: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlaneSurface {
    pub point: [f64; 3],
    pub normal: [f64; 3],
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CylinderSurface {
    pub origin: [f64; 3],
    pub axis: [f64; 3],
    pub radius: f64,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SphereSurface {
    pub center: [f64; 3],
    pub radius: f64,
}

/// The data behind the files a spec names, loaded by the caller.
#[derive(Debug, Default)]
pub struct Resources {
    /// `displacement_file` -> rows of (node id, displacement).
    pub displacements: HashMap<String, Vec<(u64, [f64; 3])>>,
    /// `slide.surface` -> the triangulated surface.
    pub surfaces: HashMap<String, TriangleSurface>,
}

/// A file the spec needs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SpecFile {
    Displacements(String),
    Surface(String),
}

/// A spec error in group `g` (0-based).
fn group_error(g: usize, message: String) -> MorphError {
    MorphError::spec(message).in_group(g + 1)
}

/// The spec `text` with the number at `path` set to `value`: a design variable of
/// a study (`ffd[0].moves[1].by[2]`). A path's parts are keys, each with any number
/// of `[i]` indices; a key naming an array of tables without one means its first
/// (`ffd.moves[0].by[2]` is the first box's). The spec's comments are not kept.
pub fn with_value(text: &str, path: &str, value: f64) -> Result<String, MorphError> {
    let bad = |m: String| MorphError::spec(format!("{path}: {m}"));
    let mut root: toml::Table = toml::from_str(text).map_err(|e| bad(e.to_string()))?;
    let mut steps: Vec<(String, Vec<usize>)> = Vec::new();
    for part in path.split('.') {
        let (key, rest) = part.split_at(part.find('[').unwrap_or(part.len()));
        let mut indices = Vec::new();
        let mut rest = rest;
        while let Some(inner) = rest.strip_prefix('[') {
            let Some((i, after)) = inner.split_once(']') else {
                return Err(bad(format!("{part:?} has an unclosed [")));
            };
            indices.push(
                i.trim()
                    .parse()
                    .map_err(|_| bad(format!("{i:?} is not an index")))?,
            );
            rest = after;
        }
        if key.is_empty() || !rest.is_empty() {
            return Err(bad(format!("{part:?} is not a key with [index]es")));
        }
        steps.push((key.to_string(), indices));
    }
    let last = steps.len() - 1;
    let mut here: &mut toml::Value = root
        .get_mut(&steps[0].0)
        .ok_or_else(|| bad(format!("the spec has no {:?}", steps[0].0)))?;
    for (n, (key, indices)) in steps.iter().enumerate() {
        if n > 0 {
            let table = here
                .as_table_mut()
                .ok_or_else(|| bad(format!("{key:?} is not in a table")))?;
            here = table
                .get_mut(key)
                .ok_or_else(|| bad(format!("there is no {key:?}")))?;
        }
        let mut indices = indices.clone();
        // An array of tables without an index: its first (not at the path's end,
        // where an index picks the number).
        if indices.is_empty()
            && n < last
            && here
                .as_array()
                .is_some_and(|a| a.iter().all(|v| v.is_table()))
        {
            indices.push(0);
        }
        for i in indices {
            let array = here
                .as_array_mut()
                .ok_or_else(|| bad(format!("{key:?} is not an array")))?;
            let len = array.len();
            here = array
                .get_mut(i)
                .ok_or_else(|| bad(format!("{key:?} has {len} entries, no [{i}]")))?;
        }
    }
    if !(here.is_float() || here.is_integer()) {
        return Err(bad(format!("is {}, not a number", here.type_str())));
    }
    *here = toml::Value::Float(value);
    toml::to_string(&root).map_err(|e| bad(e.to_string()))
}

/// The method a run asked for as `method` does with a spec whose `then` is
/// `then`: `ffd` is `ffd+then` when the spec names one, else `method` itself.
pub fn method_after_ffd(then: Option<&str>, method: &str) -> String {
    match (then, method) {
        (Some(then), "ffd") => format!("ffd+{then}"),
        _ => method.to_string(),
    }
}

impl MotionSpec {
    /// Parse a spec; errors name the line (TOML's own messages).
    pub fn from_toml(text: &str) -> Result<MotionSpec, MorphError> {
        if let Some((line, word)) = non_finite_literal(text) {
            return Err(MorphError::spec(format!(
                "line {line}: {word} is not a number a motion can use"
            )));
        }
        let spec: MotionSpec = toml::from_str(text).map_err(|e| {
            // The group the error is in: the `[[group]]` headers before it.
            let group = e.span().map(|at| {
                text[..at.start.min(text.len())]
                    .lines()
                    .filter(|l| l.trim_start().starts_with("[[group]]"))
                    .count()
            });
            let message = e.to_string().trim_end().to_string();
            let error = MorphError::spec(message);
            match group {
                Some(g) if g > 0 => error.in_group(g),
                _ => error,
            }
        })?;
        if spec.then.is_some() && spec.ffd.is_empty() {
            return Err(MorphError::spec(
                "then names the method after the [[ffd]] boxes, and the spec has none".into(),
            ));
        }
        for (g, group) in spec.groups.iter().enumerate() {
            let s = &group.select;
            let chosen = [
                s.bbox.is_some(),
                s.sphere.is_some(),
                s.ball.is_some(),
                s.cylinder.is_some(),
                s.plane.is_some(),
                s.ids.is_some(),
                s.set.is_some(),
                s.all_boundary == Some(true),
            ]
            .iter()
            .filter(|b| **b)
            .count();
            if chosen != 1 {
                return Err(group_error(g, "select takes exactly one of box, sphere, ball, cylinder, plane, ids, set, all_boundary".to_string()));
            }
            match (&group.motion, &group.slide) {
                (None, None) => {
                    return Err(group_error(g, "give it a motion or a slide".to_string()))
                }
                (Some(_), Some(_)) => {
                    return Err(group_error(
                        g,
                        "a group either moves (motion) or slides (slide), not both".to_string(),
                    ))
                }
                _ => {}
            }
            if let Some(MotionValue::Word(w)) = &group.motion {
                if w != "fixed" {
                    return Err(group_error(
                        g,
                        format!("motion {w:?}: a word motion can only be \"fixed\""),
                    ));
                }
            }
            if let Some(MotionValue::Table(t)) = &group.motion {
                if t.displacement_file.is_some() && (t.rotate.is_some() || t.translate.is_some()) {
                    return Err(group_error(
                        g,
                        "displacement_file cannot be combined with rotate or translate".to_string(),
                    ));
                }
                if t.displacement_file.is_none() && t.rotate.is_none() && t.translate.is_none() {
                    return Err(group_error(
                        g,
                        "motion needs rotate, translate or displacement_file".to_string(),
                    ));
                }
            }
            if let Some(sl) = &group.slide {
                let n = [
                    sl.plane.is_some(),
                    sl.cylinder.is_some(),
                    sl.sphere.is_some(),
                    sl.surface.is_some(),
                ]
                .iter()
                .filter(|b| **b)
                .count();
                if n != 1 {
                    return Err(group_error(
                        g,
                        "slide takes exactly one of plane, cylinder, sphere, surface".to_string(),
                    ));
                }
            }
        }
        Ok(spec)
    }

    /// The files the caller must load into [`Resources`].
    pub fn files(&self) -> Vec<SpecFile> {
        let mut out = Vec::new();
        for g in &self.groups {
            if let Some(MotionValue::Table(MotionTable {
                displacement_file: Some(f),
                ..
            })) = &g.motion
            {
                out.push(SpecFile::Displacements(f.clone()));
            }
            if let Some(Slide {
                surface: Some(f), ..
            }) = &g.slide
            {
                out.push(SpecFile::Surface(f.clone()));
            }
        }
        out
    }

    /// The boundary motion on `mesh`. `steps` overrides the spec's when given.
    pub fn resolve(
        &self,
        mesh: &Mesh,
        resources: &Resources,
        steps: Option<usize>,
    ) -> Result<BoundaryMotion, MorphError> {
        // The boundary only when a group asks for it (a sort of every face).
        let boundary = if self.wants_boundary() {
            crate::boundary_nodes(mesh)
        } else {
            Vec::new()
        };
        let ids: Vec<u64> = match mesh.point_ids() {
            Some(ids) => ids.to_vec(),
            None => (1..=mesh.points().len() as u64).collect(),
        };
        let (resolved, _) = self.resolve_on(mesh, resources, steps, &boundary, &ids, true)?;
        Ok(resolved.motion)
    }

    /// Whether a group or box needs to know which nodes are on the boundary.
    fn wants_boundary(&self) -> bool {
        !self.ffd.is_empty()
            || self
                .groups
                .iter()
                .any(|g| g.boundary_only || g.select.all_boundary == Some(true))
    }

    /// How many `ids` items the groups list, all together.
    fn id_items(&self) -> usize {
        self.groups
            .iter()
            .map(|g| g.select.ids.as_ref().map_or(0, Vec::len))
            .sum()
    }

    /// The motion on this process's piece of a mesh ([`crate::pieces`]): resolved
    /// on the piece's points, then every piece's sources gathered, so that every
    /// process holds the whole mesh's motion over its points and the sources other
    /// pieces hold (appended). Every process sharing the morph must call this
    /// together; an error on one is every one's.
    pub fn resolve_piece(
        &self,
        mesh: &Mesh,
        resources: &Resources,
        steps: Option<usize>,
        piece: &crate::pieces::Piece,
    ) -> Result<crate::pieces::PieceMotion, MorphError> {
        let points = mesh.points();
        let boundary = if self.wants_boundary() {
            let facets = crate::pieces::boundary_facets(mesh, piece);
            crate::pieces::boundary_flags(points.len(), &facets, piece)
        } else {
            Vec::new()
        };
        // Without node ids, a node's id is its place in the whole mesh, from 1.
        let ids: Vec<u64> = match mesh.point_ids() {
            Some(ids) => ids.to_vec(),
            None => piece.global[..points.len()].iter().map(|g| g + 1).collect(),
        };
        let local = self.resolve_on(mesh, resources, steps, &boundary, &ids, false);
        // Which id items some piece has a node for, and whether any piece failed.
        let mut flags = vec![false; 1 + self.id_items()];
        match &local {
            Ok((_, found)) => flags[1..].copy_from_slice(found),
            Err(_) => flags[0] = true,
        }
        piece.collective.any(&mut flags);
        let local = crate::pieces::agree(
            piece.collective,
            match (local, flags[0]) {
                (Ok(_), true) => Err(MorphError::input(
                    "another process sharing the morph could not resolve the motion (its own \
                     message says why)"
                        .into(),
                )),
                (local, _) => local,
            },
        )?;
        let (resolved, _) = local;
        let gathered = crate::pieces::gather_sources(points, piece, resolved, self.groups.len());
        // What the whole mesh's resolution checks as it selects, checked on the whole.
        let mut item = 1;
        for (g, group) in self.groups.iter().enumerate() {
            for id in group.select.ids.iter().flatten() {
                if !flags[item] {
                    let (lo, hi) = id_range(id, g)?;
                    return Err(group_error(g, format!("no node has an id in {lo}..={hi}")));
                }
                item += 1;
            }
            if gathered.motion.groups[g].selected == 0 {
                return Err(empty_group(mesh, group, g));
            }
        }
        Ok(gathered)
    }

    /// [`Self::resolve`] on `mesh` with its `boundary` flags and node `ids` given;
    /// `strict`, a group that selects nothing (or an `ids` item that finds no node)
    /// is an error, else it is for the caller to judge (on a piece, nothing is
    /// normal). Also: per `ids` item, whether a node has one.
    fn resolve_on(
        &self,
        mesh: &Mesh,
        resources: &Resources,
        steps: Option<usize>,
        boundary: &[bool],
        ids: &[u64],
        strict: bool,
    ) -> Result<(crate::pieces::Resolved, Vec<bool>), MorphError> {
        let points = mesh.points();
        let index_of = NodeIndex::new(ids);
        // Per node: the group that selected it last.
        let mut owner: Vec<Option<usize>> = vec![None; points.len()];
        let mut counts = Vec::with_capacity(self.groups.len());
        let mut found = Vec::with_capacity(self.id_items());
        let mut selections = Vec::with_capacity(self.groups.len() + self.ffd.len());
        for (g, group) in self.groups.iter().enumerate() {
            let before = found.len();
            let mut selected = select(mesh, &group.select, boundary, &index_of, g, &mut found)?;
            if strict {
                let items = group.select.ids.iter().flatten();
                if let Some((id, _)) = items.zip(&found[before..]).find(|(_, f)| !**f) {
                    let (lo, hi) = id_range(id, g)?;
                    return Err(group_error(g, format!("no node has an id in {lo}..={hi}")));
                }
            }
            if group.boundary_only {
                selected.retain(|&n| boundary[n]);
            }
            if selected.is_empty() && strict {
                return Err(empty_group(mesh, group, g));
            }
            for &n in &selected {
                owner[n] = Some(g);
            }
            counts.push(GroupCount {
                group: g + 1,
                selector: group.select.kind(),
                selected: selected.len(),
                owned: 0,
            });
            selections.push(selected);
        }
        // The boundary nodes in an FFD box take the boxes' motion, whatever group
        // selected them.
        let boxes: Vec<crate::ffd::FfdBox> = self
            .ffd
            .iter()
            .enumerate()
            .map(|(i, f)| f.to_box(i))
            .collect::<Result<_, _>>()?;
        let in_a_box: Vec<usize> = if boxes.is_empty() {
            Vec::new()
        } else {
            (0..points.len())
                .filter(|&n| boundary[n] && boxes.iter().any(|b| b.contains(points[n])))
                .collect()
        };
        for &n in &in_a_box {
            owner[n] = None;
        }
        for g in owner.iter().flatten() {
            counts[*g].owned += 1;
        }
        // The boxes are numbered after the groups (in the counts and a dry run's
        // `group` array): a box's node is its first box's, and every box moves all
        // the boundary nodes in it (overlapping boxes add).
        let mut node_groups: Vec<u32> = owner
            .iter()
            .map(|g| g.map_or(0, |g| g as u32 + 1))
            .collect();
        for (b, ffd_box) in boxes.iter().enumerate() {
            let number = self.groups.len() + b + 1;
            let mine: Vec<usize> = in_a_box
                .iter()
                .copied()
                .filter(|&n| ffd_box.contains(points[n]))
                .collect();
            for &n in &mine {
                if node_groups[n] == 0 {
                    node_groups[n] = number as u32;
                }
            }
            counts.push(GroupCount {
                group: number,
                selector: crate::motion::FFD_SELECTOR,
                selected: mine.len(),
                owned: mine.len(),
            });
            selections.push(mine);
        }
        let mut motion = BoundaryMotion {
            steps: checked_steps(steps.or(self.steps).unwrap_or(1))?,
            groups: counts,
            node_groups,
            ..BoundaryMotion::default()
        };
        // One surface per sliding group.
        let mut surface_of: BTreeMap<usize, usize> = BTreeMap::new();
        for (g, group) in self.groups.iter().enumerate() {
            if let Some(sl) = &group.slide {
                surface_of.insert(g, motion.surfaces.len());
                motion.surfaces.push(slide_surface(sl, resources, g)?);
            }
        }
        let mut file_rows: HashMap<&str, HashMap<u64, [f64; 3]>> = HashMap::new();
        for (n, g) in owner.iter().enumerate() {
            let Some(g) = *g else { continue };
            let group = &self.groups[g];
            match (&group.motion, &group.slide) {
                (_, Some(_)) => motion.sliding.push((n, surface_of[&g])),
                (Some(MotionValue::Word(_)), _) => motion.prescribed.push((n, Motion::Fixed)),
                (Some(MotionValue::Table(t)), _) => {
                    if let Some(f) = &t.displacement_file {
                        let rows = file_rows.entry(f.as_str()).or_insert_with(|| {
                            resources
                                .displacements
                                .get(f)
                                .map(|r| r.iter().copied().collect())
                                .unwrap_or_default()
                        });
                        let d = rows.get(&ids[n]).copied().ok_or_else(|| {
                            group_error(g, format!("{f} has no row for node {}", ids[n]))
                        })?;
                        motion.prescribed.push((n, Motion::Displacement(d)));
                    } else {
                        let translate = t.translate.unwrap_or([0.0; 3]);
                        let m = match &t.rotate {
                            Some(r) => {
                                if norm(r.axis) == 0.0 {
                                    return Err(group_error(g, "rotate.axis is zero".to_string()));
                                }
                                Motion::Rigid {
                                    axis: r.axis,
                                    origin: r.origin,
                                    degrees: r.degrees,
                                    translate,
                                }
                            }
                            None => Motion::Displacement(translate),
                        };
                        motion.prescribed.push((n, m));
                    }
                }
                (None, None) => {}
            }
        }
        if !boxes.is_empty() {
            let at: Vec<[f64; 3]> = in_a_box.iter().map(|&n| points[n]).collect();
            let moved = crate::ffd::deform(&boxes, &at);
            motion.prescribed.extend(
                in_a_box
                    .iter()
                    .zip(moved)
                    .map(|(&n, d)| (n, Motion::Displacement(d))),
            );
            motion.ffd = boxes;
        }
        Ok((
            crate::pieces::Resolved {
                motion,
                selections,
                owner,
            },
            found,
        ))
    }
}

/// An `ids` item's first and last id.
fn id_range(item: &IdItem, g: usize) -> Result<(u64, u64), MorphError> {
    match item {
        IdItem::One(i) => Ok((*i, *i)),
        IdItem::Range(r) => {
            let parsed = r
                .split_once('-')
                .and_then(|(a, b)| Some((a.trim().parse().ok()?, b.trim().parse().ok()?)));
            parsed
                .filter(|(a, b)| a <= b)
                .ok_or_else(|| group_error(g, format!("ids: {r:?} is not a range like \"10-20\"")))
        }
    }
}

/// Node id -> node index: arithmetic when the ids are consecutive (always so for
/// meshes without ids, numbered 1..=n), a hash map otherwise; building the map for
/// 100 k nodes was 3 ms of a 0.18 s morph.
enum NodeIndex {
    Consecutive { first: u64, count: usize },
    Map(HashMap<u64, usize>),
}

impl NodeIndex {
    fn new(ids: &[u64]) -> Self {
        let first = ids.first().copied().unwrap_or(1);
        // checked: ids are data, and one near u64::MAX must not overflow.
        if ids
            .iter()
            .enumerate()
            .all(|(i, &id)| first.checked_add(i as u64) == Some(id))
        {
            return NodeIndex::Consecutive {
                first,
                count: ids.len(),
            };
        }
        NodeIndex::Map(ids.iter().enumerate().map(|(i, &id)| (id, i)).collect())
    }

    /// The nodes with ids in lo..=hi, in id order.
    fn extend_range(&self, lo: u64, hi: u64, out: &mut Vec<usize>) {
        match self {
            NodeIndex::Consecutive { first, count } => {
                let last = first + (*count as u64).max(1) - 1;
                if *count > 0 && hi >= *first && lo <= last {
                    let (a, b) = (lo.max(*first) - first, hi.min(last) - first);
                    out.extend(a as usize..=b as usize);
                }
            }
            NodeIndex::Map(map) => {
                // A short range is walked id by id; a long one (1-400000000) by a
                // scan of every node, sorted by id: either way every node in the
                // range is selected, whatever the ids' size.
                if hi - lo < map.len() as u64 {
                    for id in lo..=hi {
                        if let Some(&n) = map.get(&id) {
                            out.push(n);
                        }
                    }
                } else {
                    let mut hits: Vec<(u64, usize)> = map
                        .iter()
                        .filter(|(id, _)| (lo..=hi).contains(*id))
                        .map(|(&id, &n)| (id, n))
                        .collect();
                    hits.sort_unstable();
                    out.extend(hits.into_iter().map(|(_, n)| n));
                }
            }
        }
    }
}

impl Select {
    /// The selector's kind, as the spec names it.
    pub fn kind(&self) -> &'static str {
        if self.bbox.is_some() {
            "box"
        } else if self.sphere.is_some() {
            "sphere"
        } else if self.ball.is_some() {
            "ball"
        } else if self.cylinder.is_some() {
            "cylinder"
        } else if self.plane.is_some() {
            "plane"
        } else if self.ids.is_some() {
            "ids"
        } else if self.set.is_some() {
            "set"
        } else {
            "all_boundary"
        }
    }
}

/// Why a group selected nothing, with what to check.
fn empty_group(mesh: &Mesh, group: &Group, g: usize) -> MorphError {
    let kind = group.select.kind();
    let only = if group.boundary_only {
        " on the boundary (boundary_only)"
    } else {
        ""
    };
    let hint = match kind {
        "box" | "sphere" | "ball" | "cylinder" | "plane" => match mesh.bounds() {
            Some([lo, hi]) => format!(
                "; the mesh spans [{}, {}, {}] .. [{}, {}, {}]: check the coordinates, their \
                 units and the tolerance (sphere, cylinder and plane select nodes on their \
                 surface, within it)",
                lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]
            ),
            None => "; the mesh has no points".to_string(),
        },
        "all_boundary" => "; the mesh has no boundary nodes".to_string(),
        _ => String::new(),
    };
    group_error(g, format!("its {kind} selects no node{only}{hint}"))
}

/// The first `nan` or `inf` value in TOML text, with its line: TOML reads them as
/// floats, and a motion made of them would morph every node to NaN.
fn non_finite_literal(text: &str) -> Option<(usize, String)> {
    for (i, line) in text.lines().enumerate() {
        // Strings and comments out: a file name may say "nan".
        let mut code = String::with_capacity(line.len());
        let mut quote: Option<char> = None;
        for c in line.chars() {
            match quote {
                Some(q) if c == q => quote = None,
                Some(_) => {}
                None if c == '"' || c == '\'' => {
                    quote = Some(c);
                    code.push(' ');
                }
                None if c == '#' => break,
                None => code.push(c),
            }
        }
        for word in
            code.split(|c: char| !(c.is_ascii_alphanumeric() || c == '+' || c == '-' || c == '_'))
        {
            let bare = word.trim_start_matches(['+', '-']);
            if bare == "nan" || bare == "inf" {
                // A key named `nan` is followed by `=`; a value is not.
                let after = code.split(word).nth(1).unwrap_or("").trim_start();
                if !after.starts_with('=') {
                    return Some((i + 1, word.to_string()));
                }
            }
        }
    }
    None
}

/// The nodes `s` selects; per `ids` item, whether it found a node, pushed to `found`.
fn select(
    mesh: &Mesh,
    s: &Select,
    boundary: &[bool],
    index_of: &NodeIndex,
    g: usize,
    found: &mut Vec<bool>,
) -> Result<Vec<usize>, MorphError> {
    let points = mesh.points();
    let pick = |f: &dyn Fn(&[f64; 3]) -> bool| -> Vec<usize> {
        points
            .iter()
            .enumerate()
            .filter(|(_, p)| f(p))
            .map(|(i, _)| i)
            .collect()
    };
    if let Some(b) = s.bbox {
        return Ok(pick(&|p| (0..3).all(|k| p[k] >= b[k] && p[k] <= b[k + 3])));
    }
    if let Some(sp) = &s.sphere {
        return Ok(pick(&|p| {
            (norm(sub(*p, sp.center)) - sp.radius).abs() <= sp.tolerance
        }));
    }
    if let Some(b) = &s.ball {
        return Ok(pick(&|p| norm(sub(*p, b.center)) <= b.radius));
    }
    if let Some(c) = &s.cylinder {
        let a = unit(c.axis);
        return Ok(pick(&|p| {
            let v = sub(*p, c.origin);
            let h = dot(v, a);
            let radial = norm([v[0] - h * a[0], v[1] - h * a[1], v[2] - h * a[2]]);
            (radial - c.radius).abs() <= c.tolerance
        }));
    }
    if let Some(pl) = &s.plane {
        let n = unit(pl.normal);
        return Ok(pick(&|p| dot(sub(*p, pl.point), n).abs() <= pl.tolerance));
    }
    if let Some(items) = &s.ids {
        let mut out = Vec::new();
        for item in items {
            let (lo, hi) = id_range(item, g)?;
            let before = out.len();
            index_of.extend_range(lo, hi, &mut out);
            found.push(out.len() > before);
        }
        return Ok(out);
    }
    if let Some(name) = &s.set {
        if let Some(nodes) = mesh.point_sets().get(name) {
            return Ok(nodes.clone());
        }
        if let Some(cells) = mesh.cell_sets().get(name) {
            let mut flat: Vec<&[usize]> = Vec::new();
            for b in mesh.cells() {
                flat.extend(b.iter());
            }
            let mut out: Vec<usize> = cells
                .iter()
                .flat_map(|&c| flat[c].iter().copied())
                .collect();
            out.sort_unstable();
            out.dedup();
            return Ok(out);
        }
        let mut known: Vec<&String> = mesh
            .point_sets()
            .keys()
            .chain(mesh.cell_sets().keys())
            .collect();
        known.truncate(20);
        return Err(group_error(
            g,
            format!(
                "no point or cell set named {name:?} (the mesh has: {})",
                known
                    .iter()
                    .map(|s| s.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ));
    }
    Ok(boundary
        .iter()
        .enumerate()
        .filter(|(_, on)| **on)
        .map(|(n, _)| n)
        .collect())
}

fn slide_surface(sl: &Slide, resources: &Resources, g: usize) -> Result<SlideSurface, MorphError> {
    if let Some(p) = &sl.plane {
        if norm(p.normal) == 0.0 {
            return Err(group_error(g, "slide.plane.normal is zero".to_string()));
        }
        return Ok(SlideSurface::Plane {
            point: p.point,
            normal: p.normal,
        });
    }
    if let Some(c) = &sl.cylinder {
        if norm(c.axis) == 0.0 || c.radius <= 0.0 {
            return Err(group_error(
                g,
                "slide.cylinder needs a non-zero axis and radius > 0".to_string(),
            ));
        }
        return Ok(SlideSurface::Cylinder {
            origin: c.origin,
            axis: c.axis,
            radius: c.radius,
        });
    }
    if let Some(s) = &sl.sphere {
        if s.radius <= 0.0 {
            return Err(group_error(g, "slide.sphere needs radius > 0".to_string()));
        }
        return Ok(SlideSurface::Sphere {
            center: s.center,
            radius: s.radius,
        });
    }
    let path = sl.surface.as_deref().unwrap_or_default();
    resources
        .surfaces
        .get(path)
        .cloned()
        .map(SlideSurface::Triangles)
        .ok_or_else(|| group_error(g, format!("surface {path:?} was not loaded")))
}

#[cfg(test)]
mod tests {
    use super::NodeIndex;

    #[test]
    fn a_design_variable_is_set_by_its_path() {
        let text = "[[ffd]]\nbox = [0, 0, 0, 1, 1, 1]\nlattice = [1, 1, 1]\n\
                    moves = [{ at = [1, 1, 1], by = [0.0, 0.0, 0.5] }, { at = [0, 0, 0], by = [1, 2, 3] }]\n";
        for path in ["ffd[0].moves[1].by[2]", "ffd.moves[1].by[2]"] {
            let out = super::with_value(text, path, 0.25).expect("set");
            let spec = super::MotionSpec::from_toml(&out).expect("parse");
            assert_eq!(spec.ffd[0].moves[1].by, [1.0, 2.0, 0.25], "{path}");
            assert_eq!(spec.ffd[0].moves[0].by, [0.0, 0.0, 0.5], "{path}");
        }
        for (path, says) in [
            ("ffd[1].moves[0].by[0]", "1 entries, no [1]"),
            ("ffd.moves[0].at", "not a number"),
            ("ffd.lattice[7]", "no [7]"),
            ("group.select", "no \"group\""),
            ("ffd.moves[0.by", "unclosed"),
        ] {
            let e = super::with_value(text, path, 1.0).expect_err(path);
            assert!(e.message.contains(says), "{path}: {}", e.message);
        }
    }

    fn range(index: &NodeIndex, lo: u64, hi: u64) -> Vec<usize> {
        let mut out = Vec::new();
        index.extend_range(lo, hi, &mut out);
        out
    }

    #[test]
    fn node_ranges_resolve_alike_with_and_without_a_map() {
        let consecutive = NodeIndex::new(&[101, 102, 103, 104, 105]);
        assert!(matches!(consecutive, NodeIndex::Consecutive { .. }));
        let mapped = NodeIndex::Map((101..=105).zip(0..).collect());
        for index in [&consecutive, &mapped] {
            assert_eq!(range(index, 103, 103), vec![2]);
            assert_eq!(range(index, 90, 102), vec![0, 1]);
            assert_eq!(range(index, 104, 100_000), vec![3, 4]);
            assert_eq!(range(index, 1, 100), Vec::<usize>::new());
            assert_eq!(range(index, 106, 200), Vec::<usize>::new());
        }
        assert_eq!(range(&consecutive, 104, u64::MAX), vec![3, 4]);
        let gappy = NodeIndex::new(&[7, 3, 11]);
        assert!(matches!(gappy, NodeIndex::Map(_)));
        assert_eq!(range(&gappy, 3, 8), vec![1, 0]);
        assert_eq!(range(&NodeIndex::new(&[]), 1, 10), Vec::<usize>::new());
        let top = NodeIndex::new(&[u64::MAX, 1]);
        assert!(matches!(top, NodeIndex::Map(_)));
        assert_eq!(range(&top, u64::MAX - 1, u64::MAX), vec![0]);
        // A range far longer than 10^8 ids still reaches its last node.
        let wide = NodeIndex::new(&[1, 400_000_000, 7]);
        assert_eq!(range(&wide, 1, 400_000_000), vec![0, 2, 1]);
        assert_eq!(range(&wide, 2, u64::MAX), vec![2, 1]);
    }

    /// Four nodes on a unit square's corners and one in its middle, one triangle fan.
    fn square() -> meshmorph_core::Mesh {
        use meshmorph_core::{CellBlock, CellType, Mesh, MeshParts};
        Mesh::try_new(MeshParts {
            points: vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.5, 0.5, 0.0],
            ],
            cells: vec![CellBlock::new(
                CellType::Triangle,
                vec![0, 1, 4, 1, 2, 4, 2, 3, 4, 3, 0, 4],
            )
            .expect("triangles")],
            ..MeshParts::default()
        })
        .expect("mesh")
    }

    fn resolve(text: &str) -> Result<crate::BoundaryMotion, crate::MorphError> {
        let spec = super::MotionSpec::from_toml(text)?;
        spec.resolve(&square(), &super::Resources::default(), None)
    }

    #[test]
    fn a_group_that_selects_nothing_is_an_error_naming_it() {
        let e = resolve(
            "[[group]]\nselect = { all_boundary = true }\nmotion = \"fixed\"\n\
             [[group]]\nselect = { sphere = { center = [5, 5, 0], radius = 0.1 } }\n\
             motion = { translate = [0.1, 0, 0] }\n",
        )
        .expect_err("the sphere is far from the mesh");
        let text = e.to_string();
        assert!(
            text.contains("group 2: its sphere selects no node"),
            "{text}"
        );
        assert!(
            text.contains("[0, 0, 0] .. [1, 1, 0]"),
            "the mesh's bounds: {text}"
        );
    }

    #[test]
    fn every_group_is_counted_and_overridden_ones_show() {
        let m = resolve(
            "[[group]]\nselect = { ids = [1, 2] }\nmotion = \"fixed\"\n\
             [[group]]\nselect = { all_boundary = true }\nmotion = { translate = [0.1, 0, 0] }\n",
        )
        .expect("resolves");
        let counts: Vec<(usize, &str, usize, usize)> = m
            .groups
            .iter()
            .map(|c| (c.group, c.selector, c.selected, c.owned))
            .collect();
        // The boundary (4 corners) takes both of group 1's nodes.
        assert_eq!(counts, vec![(1, "ids", 2, 0), (2, "all_boundary", 4, 4)]);
    }

    #[test]
    fn nan_and_inf_are_refused_with_their_line() {
        for (text, line, word) in [
            ("[[group]]\nselect = { all_boundary = true }\nmotion = { translate = [nan, 0, 0] }\n", 3, "nan"),
            ("steps = 1\n[[group]]\nselect = { box = [0, 0, 0, 1, 1, -inf] }\nmotion = \"fixed\"\n", 3, "-inf"),
        ] {
            let e = super::MotionSpec::from_toml(text).expect_err("non-finite");
            let msg = e.to_string();
            assert!(msg.contains(&format!("line {line}: {word}")), "{msg}");
        }
        // A file name or comment may say nan.
        assert_eq!(
            super::non_finite_literal("motion = { displacement_file = \"nan.csv\" } # inf\n"),
            None
        );
    }

    #[test]
    fn spec_errors_name_the_field_and_the_line() {
        for (text, said) in [
            (
                "[[group]]\nselect = { all_boundary = true }\nmotion = { tranlsate = [0.1, 0, 0] }\n",
                ["line 3", "unknown field `tranlsate`"],
            ),
            (
                "[[group]]\nselect = { all_boundary = true }\nmotion = { rotate = { axis = [0, 0, 1], degrees = 10 } }\n",
                ["line 3", "missing field `origin`"],
            ),
            (
                "[[group]]\nselect = { all_boundary = true }\nmotion = \"fixed\"\n[[group]]\nselect = { all_boundary = true }\nmotion = { rotate = { axis = [0, 0, 1], origin = [0, 0, 0], angle = 10 } }\n",
                ["group 2: TOML parse error at line 6", "unknown field `angle`"],
            ),
            (
                "[[group]]\nselect = { all_boundary = true }\nmotion = { translate = [0.1, 0] }\n",
                ["line 3", "invalid length 2"],
            ),
            (
                "[[group]]\nselect = { ids = [1, -4] }\nmotion = \"fixed\"\n",
                ["line 2", "-4 is no node id"],
            ),
        ] {
            let e = super::MotionSpec::from_toml(text).expect_err("a bad spec");
            let msg = e.to_string();
            for s in said {
                assert!(msg.contains(s), "{s:?} not in {msg}");
            }
            assert!(!msg.contains("did not match any variant"), "{msg}");
        }
    }

    #[test]
    fn steps_are_bounded() {
        let e = resolve(
            "steps = 18446744073709551615\n[[group]]\nselect = { all_boundary = true }\nmotion = \"fixed\"\n",
        )
        .expect_err("too many steps");
        assert!(e.to_string().contains("at most 10000 increments"), "{e}");
    }
}

/// A row of a displacement file that cannot be read, and its line.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("line {line}: {message}")]
pub struct RowError {
    pub line: u64,
    pub message: String,
}

/// The rows of a `displacement_file`: `id, dx, dy, dz` per line, `#` comments, a
/// header line allowed; read with the csv crate. Errors name the line.
pub fn parse_displacements(text: &str) -> Result<Vec<(u64, [f64; 3])>, RowError> {
    let bad = |line: u64, message: String| RowError { line, message };
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .flexible(true)
        .from_reader(text.as_bytes());
    let mut rows = Vec::new();
    for (i, record) in reader.records().enumerate() {
        let record = record.map_err(|e| {
            let line = e.position().map_or(i as u64 + 1, |p| p.line());
            bad(line, e.to_string())
        })?;
        let line = record.position().map_or(i as u64 + 1, |p| p.line());
        let fields: Vec<&str> = record.iter().collect();
        if i == 0 && fields.first().is_some_and(|f| f.parse::<u64>().is_err()) {
            continue; // a header
        }
        if fields.len() != 4 {
            return Err(bad(
                line,
                format!("expected id, dx, dy, dz; found {} fields", fields.len()),
            ));
        }
        let id = fields[0]
            .parse::<u64>()
            .map_err(|_| bad(line, format!("{:?} is not a node id", fields[0])))?;
        let mut d = [0.0; 3];
        for (k, value) in d.iter_mut().enumerate() {
            *value = fields[k + 1]
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| bad(line, format!("{:?} is not a number", fields[k + 1])))?;
        }
        rows.push((id, d));
    }
    Ok(rows)
}

#[cfg(test)]
mod displacement_rows {
    use super::parse_displacements;

    #[test]
    fn rows_header_and_comments() {
        let rows = parse_displacements("id,dx,dy,dz\n# moved\n7, 0.1, 0, -2e-3\n").expect("rows");
        assert_eq!(rows, vec![(7, [0.1, 0.0, -2e-3])]);
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse_displacements("1,0,0,0\n2,0,nan,0\n").expect_err("nan");
        assert!(
            e.to_string().contains("line 2: \"nan\" is not a number"),
            "{e}"
        );
        let e = parse_displacements("1,0,0\n").expect_err("short");
        assert!(
            e.to_string()
                .contains("line 1: expected id, dx, dy, dz; found 3"),
            "{e}"
        );
    }
}
