//! Coordinate systems: CORD1R/C/S and CORD2R/C/S resolved to frames in the basic
//! system, and positions converted between a grid's CP system and basic.
//!
//! # Formula
//! ```text
//! CORD2x with points A (origin), B (on z), C (in the xz plane), given in RID:
//!   z = (B - A) / |B - A|,  y = z × (C - A) / |z × (C - A)|,  x = y × z
//! local to basic: p = A + u x + v y + w z, where (u, v, w) is
//!   rectangular (x1, x2, x3)
//!   cylindrical (r cos θ, r sin θ, z)          with (r, θ°, z)
//!   spherical   (r sin θ cos φ, r sin θ sin φ, r cos θ)  with (r, θ°, φ°)
//! ```
//! CORD1x takes A, B and C from three GRIDs, whose own positions may depend on
//! other systems; systems are resolved in rounds until nothing changes, and what is
//! left over is a missing reference or a cycle.
//!
//! # References
//! MSC Nastran Quick Reference Guide, CORD1R/C/S, CORD2R/C/S and GRID.

use std::collections::HashMap;

use meshmorph_core::vec3::{cross, dot, norm, sub};

use crate::model::{CoordDefinition, CoordKind};

/// A resolved coordinate system: origin and unit axes in the basic system.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub kind: CoordKind,
    pub origin: [f64; 3],
    /// Rows: the x, y and z axes in basic.
    pub axes: [[f64; 3]; 3],
}

impl Frame {
    pub const BASIC: Frame = Frame {
        kind: CoordKind::Rectangular,
        origin: [0.0; 3],
        axes: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
    };

    /// Build from A, B, C in basic; `None` when they do not span a frame.
    pub fn from_points(kind: CoordKind, a: [f64; 3], b: [f64; 3], c: [f64; 3]) -> Option<Frame> {
        let ab = sub(b, a);
        let ac = sub(c, a);
        let scale = norm(ab).max(norm(ac));
        let z = normalize(ab)?;
        let y_raw = cross(z, ac);
        if scale == 0.0 || norm(y_raw) <= 1e-12 * scale {
            return None;
        }
        let y = normalize(y_raw)?;
        let x = cross(y, z);
        Some(Frame {
            kind,
            origin: a,
            axes: [x, y, z],
        })
    }

    /// Local coordinates (in this system's own kind) to basic.
    pub fn to_basic(&self, local: [f64; 3]) -> [f64; 3] {
        let c = to_cartesian(self.kind, local);
        let mut p = self.origin;
        for (axis, &comp) in self.axes.iter().zip(c.iter()) {
            for k in 0..3 {
                p[k] += comp * axis[k];
            }
        }
        p
    }

    /// Basic to local coordinates of this system (angles in degrees).
    pub fn from_basic(&self, p: [f64; 3]) -> [f64; 3] {
        let d = sub(p, self.origin);
        let c = [
            dot(d, self.axes[0]),
            dot(d, self.axes[1]),
            dot(d, self.axes[2]),
        ];
        match self.kind {
            CoordKind::Rectangular => c,
            CoordKind::Cylindrical => {
                let r = (c[0] * c[0] + c[1] * c[1]).sqrt();
                [r, c[1].atan2(c[0]).to_degrees(), c[2]]
            }
            CoordKind::Spherical => {
                let r = norm(c);
                if r == 0.0 {
                    return [0.0; 3];
                }
                let theta = (c[2] / r).clamp(-1.0, 1.0).acos().to_degrees();
                [r, theta, c[1].atan2(c[0]).to_degrees()]
            }
        }
    }
}

fn to_cartesian(kind: CoordKind, p: [f64; 3]) -> [f64; 3] {
    match kind {
        CoordKind::Rectangular => p,
        CoordKind::Cylindrical => {
            let t = p[1].to_radians();
            [p[0] * t.cos(), p[0] * t.sin(), p[2]]
        }
        CoordKind::Spherical => {
            let (t, f) = (p[1].to_radians(), p[2].to_radians());
            [
                p[0] * t.sin() * f.cos(),
                p[0] * t.sin() * f.sin(),
                p[0] * t.cos(),
            ]
        }
    }
}

fn normalize(a: [f64; 3]) -> Option<[f64; 3]> {
    let n = norm(a);
    (n > 0.0 && n.is_finite()).then(|| [a[0] / n, a[1] / n, a[2] / n])
}

/// Why a set of systems could not be resolved.
#[derive(Debug, Clone, PartialEq)]
pub enum ResolveError {
    /// System `coord` (index into the input) refers to a missing system.
    MissingCoord { coord: usize, missing: u64 },
    /// System `coord` refers to a missing grid.
    MissingGrid { coord: usize, missing: u64 },
    /// System `coord` is degenerate.
    Degenerate { coord: usize },
    /// These systems depend on each other.
    Cycle { coords: Vec<usize> },
}

/// Resolve every system to a frame in basic. `grid_position(id)` gives a grid's
/// position and CP (`None` when there is no such grid).
pub fn resolve_frames(
    coords: &[(u64, CoordKind, &CoordDefinition)],
    grid_position: impl Fn(u64) -> Option<([f64; 3], u64)>,
) -> Result<HashMap<u64, Frame>, ResolveError> {
    let mut frames: HashMap<u64, Frame> = HashMap::new();
    frames.insert(0, Frame::BASIC);
    let known: std::collections::HashSet<u64> = coords.iter().map(|c| c.0).collect();
    let mut pending: Vec<usize> = (0..coords.len()).collect();
    loop {
        let before = pending.len();
        let mut still = Vec::new();
        for &i in &pending {
            let (id, kind, def) = coords[i];
            let frame = match def {
                CoordDefinition::Points { rid, a, b, c } => match frames.get(rid) {
                    Some(r) => Some(Frame::from_points(
                        kind,
                        r.to_basic(*a),
                        r.to_basic(*b),
                        r.to_basic(*c),
                    )),
                    None if !known.contains(rid) => {
                        return Err(ResolveError::MissingCoord {
                            coord: i,
                            missing: *rid,
                        })
                    }
                    None => None,
                },
                CoordDefinition::Grids { g1, g2, g3 } => {
                    let mut basic = Vec::with_capacity(3);
                    for g in [*g1, *g2, *g3] {
                        let Some((pos, cp)) = grid_position(g) else {
                            return Err(ResolveError::MissingGrid {
                                coord: i,
                                missing: g,
                            });
                        };
                        match frames.get(&cp) {
                            Some(f) => basic.push(f.to_basic(pos)),
                            None if !known.contains(&cp) => {
                                return Err(ResolveError::MissingCoord {
                                    coord: i,
                                    missing: cp,
                                })
                            }
                            None => break,
                        }
                    }
                    (basic.len() == 3)
                        .then(|| Frame::from_points(kind, basic[0], basic[1], basic[2]))
                }
            };
            match frame {
                Some(Some(f)) => {
                    frames.insert(id, f);
                }
                Some(None) => return Err(ResolveError::Degenerate { coord: i }),
                None => still.push(i),
            }
        }
        pending = still;
        if pending.is_empty() {
            return Ok(frames);
        }
        if pending.len() == before {
            return Err(ResolveError::Cycle { coords: pending });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cylindrical_and_spherical_to_basic_and_back() {
        let f = Frame::from_points(
            CoordKind::Cylindrical,
            [1.0, 2.0, 3.0],
            [1.0, 2.0, 4.0],
            [2.0, 2.0, 3.0],
        )
        .expect("frame");
        let p = f.to_basic([2.0, 90.0, 5.0]);
        assert!(
            (p[0] - 1.0).abs() < 1e-12 && (p[1] - 4.0).abs() < 1e-12 && (p[2] - 8.0).abs() < 1e-12
        );
        let back = f.from_basic(p);
        assert!((back[0] - 2.0).abs() < 1e-12 && (back[1] - 90.0).abs() < 1e-10);
        let s = Frame {
            kind: CoordKind::Spherical,
            ..Frame::BASIC
        };
        let q = s.to_basic([2.0, 90.0, 0.0]);
        assert!((q[0] - 2.0).abs() < 1e-12 && q[2].abs() < 1e-12);
    }
}
