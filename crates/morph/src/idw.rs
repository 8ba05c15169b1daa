//! Inverse distance weighting: each node moves by the weighted mean of the sources'
//! displacements.
//!
//! # Formula
//! ```text
//! u(x) = sum_i w_i(x) (d_i + S_i (x - x_i)) / sum_i w_i(x),   S_i = R_i - I (0 without
//!                                                              a rotation)
//! Shepard:             w(r) = r^-p
//! Witteveen (IDWarp):  w(r) = (L_def / r)^a + (alpha L_def / r)^b
//! ```
//! with IDWarp's defaults a = 3, b = 5, alpha = 0.25 and L_def the diagonal of the
//! sources' bounding box times `ldef_factor` (1). A node on a source takes its
//! displacement exactly.
//!
//! Evaluation is direct (every source for every node) by default, in parallel over
//! nodes. With a tolerance theta > 0 it is a tree code in the manner of Luke, Collins
//! and Blades: an octree over the sources, each cell holding its sources' count,
//! mean position and summed displacement; a cell whose size is below theta times its
//! distance to the node counts as one weighted source at its mean, so a node costs
//! O(log n) cells instead of n sources. Cells that hold the node itself are always
//! opened, so a node on a source still takes its displacement exactly.
//!
//! Rotations (IDWarp's `useRotations`): a source may carry its rotation R_i, and then
//! contributes d_i + (R_i - I)(x - x_i) instead of d_i, so that nodes near a turning
//! boundary turn with it; a rigidly turning boundary is reproduced exactly. The morph
//! driver passes the rotation of `rotate` motions (per increment) and, with
//! `Rotations::Normals` (the default, as IDWarp's), the smallest rotation that turns
//! each other boundary source's area-weighted normal from where it is to where the
//! increment puts it, so a deforming surface turns the nodes near it too.
//!
//! # References
//! D. Shepard, "A two-dimensional interpolation function for irregularly-spaced data",
//! Proc. 23rd ACM National Conference (1968).
//! J. Witteveen, H. Bijl, "Explicit mesh deformation using inverse distance
//! weighting interpolation", AIAA 2009-3996; IDWarp (mdolab/idwarp).

use rayon::prelude::*;

use crate::MorphError;

/// The weight function.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IdwWeights {
    Shepard {
        power: f64,
    },
    Witteveen {
        a: f64,
        b: f64,
        alpha: f64,
        ldef_factor: f64,
    },
}

impl IdwWeights {
    /// IDWarp's defaults.
    pub const WITTEVEEN: IdwWeights = IdwWeights::Witteveen {
        a: 3.0,
        b: 5.0,
        alpha: 0.25,
        ldef_factor: 1.0,
    };
}

/// A fitted IDW field.
#[derive(Debug, Clone)]
pub struct IdwInterpolant {
    sources: Vec<[f64; 3]>,
    displacements: Vec<[f64; 3]>,
    weights: IdwWeights,
    ldef: f64,
    /// Below this distance a node sits on a source.
    coincident: f64,
    tree: Option<Octree>,
    theta: f64,
    /// Per source, R - I: its rotation less the identity (IDWarp's useRotations),
    /// so that a node near a turning source turns with it.
    spins: Option<Vec<Spin>>,
}

/// R - I for a source's rotation R.
pub type Spin = [[f64; 3]; 3];

fn apply(s: &Spin, v: [f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|r| s[r][0] * v[0] + s[r][1] * v[1] + s[r][2] * v[2])
}

/// An octree cell: its sources' count, mean position, summed displacement, size;
/// children (indices into `cells`) or, for a leaf, a range of `order`.
#[derive(Debug, Clone)]
struct Cell {
    count: f64,
    mean: [f64; 3],
    sum: [f64; 3],
    /// The sum of the members' spins S_i, and of S_i x_i.
    spin: Spin,
    spin_at: [f64; 3],
    size: f64,
    children: Vec<usize>,
    leaf: std::ops::Range<usize>,
}

#[derive(Debug, Clone)]
struct Octree {
    cells: Vec<Cell>,
    /// Source indices, grouped by leaf.
    order: Vec<usize>,
}

const LEAF: usize = 16;

fn build(
    tree: &mut Octree,
    sources: &[[f64; 3]],
    d: &[[f64; 3]],
    spins: Option<&[Spin]>,
    lo: usize,
    hi: usize,
    depth: usize,
) -> usize {
    let members = &tree.order[lo..hi];
    let n = members.len() as f64;
    let mut mean = [0.0; 3];
    let mut sum = [0.0; 3];
    let mut min = [f64::INFINITY; 3];
    let mut max = [f64::NEG_INFINITY; 3];
    for &i in members {
        for k in 0..3 {
            mean[k] += sources[i][k] / n;
            sum[k] += d[i][k];
            min[k] = min[k].min(sources[i][k]);
            max[k] = max[k].max(sources[i][k]);
        }
    }
    let mut spin = [[0.0; 3]; 3];
    let mut spin_at = [0.0; 3];
    if let Some(spins) = spins {
        for &i in members {
            let at = apply(&spins[i], sources[i]);
            for r in 0..3 {
                spin_at[r] += at[r];
                for c in 0..3 {
                    spin[r][c] += spins[i][r][c];
                }
            }
        }
    }
    let size = (0..3).map(|k| max[k] - min[k]).fold(0.0, f64::max);
    let id = tree.cells.len();
    tree.cells.push(Cell {
        count: n,
        mean,
        sum,
        spin,
        spin_at,
        size,
        children: Vec::new(),
        leaf: lo..hi,
    });
    if hi - lo <= LEAF || size == 0.0 || depth > 40 {
        return id;
    }
    // Split at the box's middle along each axis: eight octants.
    let mid = [0, 1, 2].map(|k| 0.5 * (min[k] + max[k]));
    let octant = |p: &[f64; 3]| (0..3).fold(0, |o, k| o | (((p[k] > mid[k]) as usize) << k));
    tree.order[lo..hi].sort_by_key(|&i| octant(&sources[i]));
    let mut children = Vec::new();
    let mut start = lo;
    while start < hi {
        let o = octant(&sources[tree.order[start]]);
        let mut end = start;
        while end < hi && octant(&sources[tree.order[end]]) == o {
            end += 1;
        }
        children.push(build(tree, sources, d, spins, start, end, depth + 1));
        start = end;
    }
    tree.cells[id].children = children;
    id
}

/// Fit with direct evaluation.
pub fn fit(
    weights: IdwWeights,
    sources: &[[f64; 3]],
    displacements: &[[f64; 3]],
) -> Result<IdwInterpolant, MorphError> {
    fit_with_tree(weights, sources, displacements, 0.0)
}

/// Fit; with `theta > 0` evaluation goes through the tree code.
pub fn fit_with_tree(
    weights: IdwWeights,
    sources: &[[f64; 3]],
    displacements: &[[f64; 3]],
    theta: f64,
) -> Result<IdwInterpolant, MorphError> {
    fit_with_rotations(weights, sources, displacements, None, theta)
}

/// Fit with a rotation per source (`spins[i]` = R_i - I): a node moves by
/// sum_i w_i (d_i + S_i (x - x_i)) / sum_i w_i.
pub fn fit_with_rotations(
    weights: IdwWeights,
    sources: &[[f64; 3]],
    displacements: &[[f64; 3]],
    spins: Option<&[Spin]>,
    theta: f64,
) -> Result<IdwInterpolant, MorphError> {
    if spins.is_some_and(|s| s.len() != sources.len()) {
        return Err(MorphError::input("one rotation per source".into()));
    }
    if !(theta.is_finite() && theta >= 0.0) {
        return Err(MorphError::input(format!(
            "the tree tolerance must be >= 0, not {theta}"
        )));
    }
    if sources.is_empty() {
        return Err(MorphError::input(
            "IDW needs at least one source node".into(),
        ));
    }
    if let IdwWeights::Shepard { power } = weights {
        if !(power.is_finite() && power > 0.0) {
            return Err(MorphError::input(format!(
                "Shepard's power must be > 0, not {power}"
            )));
        }
    }
    let mut lo = sources[0];
    let mut hi = sources[0];
    for p in sources {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let diagonal = ((0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>()).sqrt();
    let ldef = match weights {
        IdwWeights::Witteveen { ldef_factor, .. } => ldef_factor * diagonal.max(f64::MIN_POSITIVE),
        IdwWeights::Shepard { .. } => 1.0,
    };
    let tree = (theta > 0.0).then(|| {
        let mut t = Octree {
            cells: Vec::new(),
            order: (0..sources.len()).collect(),
        };
        build(&mut t, sources, displacements, spins, 0, sources.len(), 0);
        t
    });
    Ok(IdwInterpolant {
        sources: sources.to_vec(),
        displacements: displacements.to_vec(),
        weights,
        ldef,
        coincident: 1e-12 * diagonal.max(1e-300),
        tree,
        theta,
        spins: spins.map(<[Spin]>::to_vec),
    })
}

impl IdwInterpolant {
    pub fn eval(&self, points: &[[f64; 3]], out: &mut [[f64; 3]]) {
        out.par_iter_mut()
            .zip(points.par_iter())
            .for_each(|(o, p)| {
                *o = self.eval_one(p);
            });
    }

    pub fn eval_one(&self, p: &[f64; 3]) -> [f64; 3] {
        if let Some(tree) = &self.tree {
            return self.eval_tree(tree, p);
        }
        let mut num = [0.0; 3];
        let mut den = 0.0;
        for (i, (s, d)) in self.sources.iter().zip(&self.displacements).enumerate() {
            let (x, y, z) = (p[0] - s[0], p[1] - s[1], p[2] - s[2]);
            let r2 = x * x + y * y + z * z;
            if r2.sqrt() <= self.coincident {
                return *d;
            }
            let w = self.weight(r2);
            den += w;
            let turn = self
                .spins
                .as_ref()
                .map_or([0.0; 3], |sp| apply(&sp[i], [x, y, z]));
            for k in 0..3 {
                num[k] += w * (d[k] + turn[k]);
            }
        }
        [num[0] / den, num[1] / den, num[2] / den]
    }

    fn eval_tree(&self, tree: &Octree, p: &[f64; 3]) -> [f64; 3] {
        let mut num = [0.0; 3];
        let mut den = 0.0;
        let mut stack = vec![0usize];
        while let Some(c) = stack.pop() {
            let cell = &tree.cells[c];
            let (x, y, z) = (
                p[0] - cell.mean[0],
                p[1] - cell.mean[1],
                p[2] - cell.mean[2],
            );
            let r2 = x * x + y * y + z * z;
            let r = r2.sqrt();
            // Far enough (and not holding the node): one source at the cell's mean.
            if cell.size < self.theta * r && r > cell.size {
                let w = self.weight(r2);
                den += w * cell.count;
                let turn = apply(&cell.spin, *p);
                for k in 0..3 {
                    num[k] += w * (cell.sum[k] + turn[k] - cell.spin_at[k]);
                }
            } else if cell.children.is_empty() {
                for &i in &tree.order[cell.leaf.clone()] {
                    let s = self.sources[i];
                    let (x, y, z) = (p[0] - s[0], p[1] - s[1], p[2] - s[2]);
                    let r2 = x * x + y * y + z * z;
                    if r2.sqrt() <= self.coincident {
                        return self.displacements[i];
                    }
                    let w = self.weight(r2);
                    den += w;
                    let turn = self
                        .spins
                        .as_ref()
                        .map_or([0.0; 3], |sp| apply(&sp[i], [x, y, z]));
                    for k in 0..3 {
                        num[k] += w * (self.displacements[i][k] + turn[k]);
                    }
                }
            } else {
                stack.extend(cell.children.iter().copied());
            }
        }
        [num[0] / den, num[1] / den, num[2] / den]
    }

    /// The weight of a source at squared distance `r2`.
    #[inline(always)]
    fn weight(&self, r2: f64) -> f64 {
        match self.weights {
            IdwWeights::Shepard { power: p } => {
                if p == 2.0 {
                    1.0 / r2
                } else {
                    1.0 / power(r2.sqrt(), p)
                }
            }
            IdwWeights::Witteveen { a, b, alpha, .. } => {
                let q = self.ldef / r2.sqrt();
                power(q, a) + power(alpha * q, b)
            }
        }
    }
}

/// x^e, by repeated multiplication when e is a small whole number (IDWarp's 3 and 5),
/// else through `powf`.
#[inline(always)]
fn power(x: f64, e: f64) -> f64 {
    if e.fract() == 0.0 && (0.0..=16.0).contains(&e) {
        x.powi(e as i32)
    } else {
        x.powf(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lcg(s: &mut u64) -> f64 {
        *s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((*s >> 11) as f64) / ((1u64 << 53) as f64)
    }

    #[test]
    fn with_rotations_a_rigid_turn_is_reproduced_everywhere() {
        let motion = crate::Motion::Rigid {
            axis: [0.0, 0.0, 1.0],
            origin: [0.5, 0.5, 0.0],
            degrees: 30.0,
            translate: [0.1, 0.0, 0.0],
        };
        let spin = motion.step_spin(1).expect("turns");
        let mut s = 11;
        let sources: Vec<[f64; 3]> = (0..200)
            .map(|_| [lcg(&mut s), lcg(&mut s), lcg(&mut s)])
            .collect();
        let d: Vec<[f64; 3]> = sources
            .iter()
            .map(|p| meshmorph_core::vec3::sub(motion.at(*p, 1.0), *p))
            .collect();
        let spins = vec![spin; sources.len()];
        let targets: Vec<[f64; 3]> = (0..100)
            .map(|_| [lcg(&mut s), lcg(&mut s), lcg(&mut s)])
            .collect();
        for theta in [0.0, 0.5] {
            let turning =
                fit_with_rotations(IdwWeights::WITTEVEEN, &sources, &d, Some(&spins), theta)
                    .expect("fit");
            let plain =
                fit_with_rotations(IdwWeights::WITTEVEEN, &sources, &d, None, theta).expect("fit");
            let (mut a, mut b) = (vec![[0.0; 3]; 100], vec![[0.0; 3]; 100]);
            turning.eval(&targets, &mut a);
            plain.eval(&targets, &mut b);
            let mut worst_turning: f64 = 0.0;
            let mut worst_plain: f64 = 0.0;
            for ((t, u), v) in targets.iter().zip(&a).zip(&b) {
                let want = meshmorph_core::vec3::sub(motion.at(*t, 1.0), *t);
                for k in 0..3 {
                    worst_turning = worst_turning.max((u[k] - want[k]).abs());
                    worst_plain = worst_plain.max((v[k] - want[k]).abs());
                }
            }
            assert!(
                worst_turning < 1e-12,
                "theta {theta}: off by {worst_turning}"
            );
            assert!(
                worst_plain > 1e-3,
                "theta {theta}: without rotations IDW cannot turn"
            );
        }
    }

    #[test]
    fn the_tree_code_is_close_to_direct_and_exact_at_sources() {
        let mut s = 3;
        let sources: Vec<[f64; 3]> = (0..3000).map(|_| [lcg(&mut s), lcg(&mut s), 0.0]).collect();
        let d: Vec<[f64; 3]> = sources
            .iter()
            .map(|p| [0.1 * p[0], 0.05 * p[1] * p[1], 0.0])
            .collect();
        let targets: Vec<[f64; 3]> = (0..500)
            .map(|_| [lcg(&mut s), lcg(&mut s), 0.3 * lcg(&mut s)])
            .collect();
        for weights in [IdwWeights::WITTEVEEN, IdwWeights::Shepard { power: 3.0 }] {
            let direct = fit(weights, &sources, &d).expect("direct");
            let tree = fit_with_tree(weights, &sources, &d, 0.3).expect("tree");
            let (mut a, mut b) = (vec![[0.0; 3]; 500], vec![[0.0; 3]; 500]);
            direct.eval(&targets, &mut a);
            tree.eval(&targets, &mut b);
            let worst = a
                .iter()
                .flatten()
                .zip(b.iter().flatten())
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            // Displacements are up to 0.1; the monopole error is a small part of that.
            assert!(worst < 2e-3, "{weights:?}: tree code off by {worst}");
            assert!(worst > 0.0, "the tree code must actually approximate");
            let mut at = vec![[0.0; 3]; 10];
            tree.eval(&sources[..10], &mut at);
            assert_eq!(&at[..], &d[..10], "{weights:?}: exact at the sources");
        }
    }
}
