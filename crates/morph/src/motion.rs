//! What the boundary does: prescribed motions of source nodes, sliding surfaces,
//! and increments.

use meshmorph_core::vec3::{cross, dot, norm, sub, unit};

/// How a prescribed node moves. `at(p, t)` is its position after the fraction `t`
/// of the motion (so that a rotation in `n` increments rotates by `angle / n` each).
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    Fixed,
    /// A displacement, applied proportionally.
    Displacement([f64; 3]),
    /// Rotation by `degrees` about `axis` through `origin`, then `translate`.
    Rigid {
        axis: [f64; 3],
        origin: [f64; 3],
        degrees: f64,
        translate: [f64; 3],
    },
}

impl Motion {
    /// The same motion `factor` times as large (angles too).
    pub fn scaled(&self, factor: f64) -> Motion {
        match self {
            Motion::Fixed => Motion::Fixed,
            Motion::Displacement(d) => Motion::Displacement(d.map(|v| v * factor)),
            Motion::Rigid {
                axis,
                origin,
                degrees,
                translate,
            } => Motion::Rigid {
                axis: *axis,
                origin: *origin,
                degrees: degrees * factor,
                translate: translate.map(|v| v * factor),
            },
        }
    }

    pub fn at(&self, p: [f64; 3], t: f64) -> [f64; 3] {
        match self {
            Motion::Fixed => p,
            Motion::Displacement(d) => [p[0] + t * d[0], p[1] + t * d[1], p[2] + t * d[2]],
            Motion::Rigid {
                axis,
                origin,
                degrees,
                translate,
            } => {
                let r = rotate(sub(p, *origin), *axis, degrees.to_radians() * t);
                [
                    origin[0] + r[0] + t * translate[0],
                    origin[1] + r[1] + t * translate[1],
                    origin[2] + r[2] + t * translate[2],
                ]
            }
        }
    }
}

impl Motion {
    /// The rotation of one of `steps` increments, less the identity (`None` when
    /// the motion does not turn).
    pub fn step_spin(&self, steps: usize) -> Option<[[f64; 3]; 3]> {
        let Motion::Rigid { axis, degrees, .. } = self else {
            return None;
        };
        let angle = degrees.to_radians() / steps.max(1) as f64;
        let columns =
            [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]].map(|e| rotate(e, *axis, angle));
        Some([0, 1, 2].map(|r| [0, 1, 2].map(|c| columns[c][r] - if r == c { 1.0 } else { 0.0 })))
    }
}

/// Rodrigues' rotation of `v` by `angle` radians about the unit of `axis`.
pub(crate) fn rotate(v: [f64; 3], axis: [f64; 3], angle: f64) -> [f64; 3] {
    let k = unit(axis);
    let (s, c) = angle.sin_cos();
    let kv = cross(k, v);
    let kd = dot(k, v) * (1.0 - c);
    [
        v[0] * c + kv[0] * s + k[0] * kd,
        v[1] * c + kv[1] * s + k[1] * kd,
        v[2] * c + kv[2] * s + k[2] * kd,
    ]
}

/// A surface nodes slide on: each step ends with them projected onto it.
#[derive(Debug, Clone)]
pub enum SlideSurface {
    Plane {
        point: [f64; 3],
        normal: [f64; 3],
    },
    Sphere {
        center: [f64; 3],
        radius: f64,
    },
    /// An infinite cylinder.
    Cylinder {
        origin: [f64; 3],
        axis: [f64; 3],
        radius: f64,
    },
    Triangles(crate::surface::TriangleSurface),
}

impl SlideSurface {
    /// The closest point of the surface to `p`.
    pub fn project(&self, p: [f64; 3]) -> [f64; 3] {
        match self {
            SlideSurface::Plane { point, normal } => {
                let n = unit(*normal);
                let d = dot(sub(p, *point), n);
                [p[0] - d * n[0], p[1] - d * n[1], p[2] - d * n[2]]
            }
            SlideSurface::Sphere { center, radius } => {
                let v = sub(p, *center);
                let u = if norm(v) > 0.0 {
                    unit(v)
                } else {
                    [1.0, 0.0, 0.0]
                };
                [
                    center[0] + radius * u[0],
                    center[1] + radius * u[1],
                    center[2] + radius * u[2],
                ]
            }
            SlideSurface::Cylinder {
                origin,
                axis,
                radius,
            } => {
                let a = unit(*axis);
                let v = sub(p, *origin);
                let h = dot(v, a);
                let foot = [
                    origin[0] + h * a[0],
                    origin[1] + h * a[1],
                    origin[2] + h * a[2],
                ];
                let radial = sub(p, foot);
                let u = if norm(radial) > 0.0 {
                    unit(radial)
                } else {
                    unit(cross(a, [1.0, 0.0, 0.0]))
                };
                [
                    foot[0] + radius * u[0],
                    foot[1] + radius * u[1],
                    foot[2] + radius * u[2],
                ]
            }
            SlideSurface::Triangles(t) => t.project(p),
        }
    }
}

/// The most increments a morph may be split into: each is a whole solve, and a
/// count beyond this is a typo (or `u64::MAX`), not a plan.
pub const MAX_STEPS: usize = 10_000;

/// The selector a [`GroupCount`] of an FFD box names (boxes are counted after the
/// groups).
pub const FFD_SELECTOR: &str = "ffd";

/// `steps` (0 read as 1) if at most [`MAX_STEPS`].
pub fn checked_steps(steps: usize) -> Result<usize, crate::MorphError> {
    if steps > MAX_STEPS {
        return Err(crate::MorphError::input(format!(
            "steps = {steps}: at most {MAX_STEPS} increments"
        )));
    }
    Ok(steps.max(1))
}

/// What one group of a motion spec selected.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct GroupCount {
    /// 1-based, as in messages.
    pub group: usize,
    /// The selector's kind (`box`, `sphere`, `ids`, ...).
    pub selector: &'static str,
    /// Nodes the selector matched (after `boundary_only`).
    pub selected: usize,
    /// Of those, the nodes whose motion this group decides (no later group took them).
    pub owned: usize,
}

/// The boundary's motion for one morph.
#[derive(Debug, Clone, Default)]
pub struct BoundaryMotion {
    /// Prescribed nodes (set A) and how each moves.
    pub prescribed: Vec<(usize, Motion)>,
    /// Sliding nodes (set B) and the index of their surface.
    pub sliding: Vec<(usize, usize)>,
    pub surfaces: Vec<SlideSurface>,
    /// Increments (at least 1).
    pub steps: usize,
    /// The mesh's boundary facets, oriented (faces in 3D, edges in 2D), for methods
    /// that turn sources with their surface's normal (IDW); empty when not needed.
    pub facets: Vec<Vec<usize>>,
    /// Per group of the motion spec, then per FFD box, what it selected (empty
    /// without a spec).
    pub groups: Vec<GroupCount>,
    /// Per mesh node, the 1-based group whose motion it takes (the boxes numbered
    /// after the groups; 0: free), when a spec gave the motion (empty otherwise).
    pub node_groups: Vec<u32>,
    /// The spec's FFD boxes (`--method ffd` moves every node by them).
    pub ffd: Vec<crate::ffd::FfdBox>,
}

/// Area-weighted normals (not normalised) at every point from oriented boundary
/// facets: Newell's normal for faces, the edge turned clockwise in the xy-plane for
/// 2D edges.
pub fn facet_normals(points: &[[f64; 3]], facets: &[Vec<usize>]) -> Vec<[f64; 3]> {
    let mut normals = vec![[0.0; 3]; points.len()];
    for f in facets {
        let n = match f.len() {
            0 | 1 => continue,
            2 => {
                let (a, b) = (points[f[0]], points[f[1]]);
                [b[1] - a[1], a[0] - b[0], 0.0]
            }
            _ => {
                let mut n = [0.0; 3];
                for (i, &p) in f.iter().enumerate() {
                    let (a, b) = (points[p], points[f[(i + 1) % f.len()]]);
                    n[0] += (a[1] - b[1]) * (a[2] + b[2]);
                    n[1] += (a[2] - b[2]) * (a[0] + b[0]);
                    n[2] += (a[0] - b[0]) * (a[1] + b[1]);
                }
                [0.5 * n[0], 0.5 * n[1], 0.5 * n[2]]
            }
        };
        for &p in f {
            for k in 0..3 {
                normals[p][k] += n[k];
            }
        }
    }
    normals
}

/// The smallest rotation that turns the direction of `from` into that of `to`, less
/// the identity: R - I = [v]x + [v]x^2 / (1 + c), v = a x b, c = a . b for the unit
/// vectors a, b. `None` when either is zero or they are (nearly) opposite, where the
/// smallest rotation is not defined.
pub fn turn_between(from: [f64; 3], to: [f64; 3]) -> Option<[[f64; 3]; 3]> {
    let (la, lb) = (norm(from), norm(to));
    if !(la > 0.0 && lb > 0.0 && la.is_finite() && lb.is_finite()) {
        return None;
    }
    let a = [from[0] / la, from[1] / la, from[2] / la];
    let b = [to[0] / lb, to[1] / lb, to[2] / lb];
    let c = dot(a, b);
    if c <= -0.99 {
        return None;
    }
    let v = cross(a, b);
    let skew = [[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]];
    let mut spin = skew;
    for i in 0..3 {
        for j in 0..3 {
            let sq: f64 = (0..3).map(|k| skew[i][k] * skew[k][j]).sum();
            spin[i][j] += sq / (1.0 + c);
        }
    }
    Some(spin)
}
