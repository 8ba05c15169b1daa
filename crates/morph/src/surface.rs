//! Closest points on a triangulated surface, for nodes that slide on it.
//!
//! A kd-tree over the triangles' centroids gives candidates; the closest point of
//! each candidate triangle (Ericson, "Real-Time Collision Detection", 5.1.5) decides.
//! Past the surface's edge the node is projected onto the plane of its nearest
//! triangle instead of being clamped to the edge, so that a surface slightly too
//! small extrapolates rather than pinning the nodes.

use meshmorph_core::vec3::{cross, dot, norm, sub, unit};

#[derive(Debug, Clone)]
pub struct TriangleSurface {
    points: Vec<[f64; 3]>,
    triangles: Vec<[usize; 3]>,
    tree: std::sync::Arc<kiddo::ImmutableKdTree<f64, 3>>,
    /// The largest distance from a centroid to its corners.
    reach: f64,
    /// Edges used by one triangle only: the surface's border.
    open_edges: std::collections::HashSet<(usize, usize)>,
}

impl TriangleSurface {
    pub fn new(points: Vec<[f64; 3]>, triangles: Vec<[usize; 3]>) -> Result<Self, String> {
        if triangles.is_empty() {
            return Err("a sliding surface needs at least one triangle".into());
        }
        if triangles.iter().flatten().any(|&i| i >= points.len()) {
            return Err("a sliding surface's triangle refers past its points".into());
        }
        let centroids: Vec<[f64; 3]> = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| points[i]);
                [0, 1, 2].map(|k| (a[k] + b[k] + c[k]) / 3.0)
            })
            .collect();
        let reach = triangles
            .iter()
            .zip(&centroids)
            .map(|(t, c)| {
                t.iter()
                    .map(|&i| norm(sub(points[i], *c)))
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max);
        let mut uses: std::collections::HashMap<(usize, usize), usize> =
            std::collections::HashMap::new();
        for t in &triangles {
            for e in 0..3 {
                let (i, j) = (t[e], t[(e + 1) % 3]);
                *uses.entry((i.min(j), i.max(j))).or_default() += 1;
            }
        }
        let open_edges = uses
            .into_iter()
            .filter(|(_, n)| *n == 1)
            .map(|(e, _)| e)
            .collect();
        Ok(TriangleSurface {
            open_edges,
            tree: std::sync::Arc::new(kiddo::ImmutableKdTree::new_from_slice(&centroids)),
            points,
            triangles,
            reach,
        })
    }

    pub fn project(&self, p: [f64; 3]) -> [f64; 3] {
        // The nearest centroid bounds the distance; every triangle that could be
        // closer has its centroid within that bound plus the reach.
        let nearest = self.tree.nearest_one::<kiddo::SquaredEuclidean>(&p);
        let bound = nearest.distance.sqrt() + 2.0 * self.reach;
        let candidates = self
            .tree
            .within_unsorted::<kiddo::SquaredEuclidean>(&p, bound * bound);
        let mut best = (f64::INFINITY, p, 0usize, false);
        for nb in candidates {
            let t = nb.item as usize;
            let (q, inside) = closest_on_triangle(p, self.triangles[t].map(|i| self.points[i]));
            let d = norm(sub(p, q));
            if d < best.0 {
                best = (d, q, t, inside);
            }
        }
        if best.3 {
            return best.1;
        }
        // Outside every triangle: is this past the surface's boundary? Project on the
        // nearest triangle's plane, which extrapolates the surface.
        let [a, b, c] = self.triangles[best.2].map(|i| self.points[i]);
        let n = unit(cross(sub(b, a), sub(c, a)));
        let d = dot(sub(p, a), n);
        let on_plane = [p[0] - d * n[0], p[1] - d * n[1], p[2] - d * n[2]];
        if self.is_open_edge_side(best.2, on_plane) {
            on_plane
        } else {
            best.1
        }
    }

    /// Whether the nearest point lies beyond an edge of `t` that no other triangle
    /// shares (the surface's border).
    fn is_open_edge_side(&self, t: usize, q: [f64; 3]) -> bool {
        let tri = self.triangles[t];
        let [a, b, c] = tri.map(|i| self.points[i]);
        let n = cross(sub(b, a), sub(c, a));
        for e in 0..3 {
            let (i, j) = (tri[e], tri[(e + 1) % 3]);
            let (p0, p1) = (self.points[i], self.points[j]);
            // q beyond this edge?
            if dot(cross(sub(p1, p0), sub(q, p0)), n) < 0.0
                && self.open_edges.contains(&(i.min(j), i.max(j)))
            {
                return true;
            }
        }
        false
    }
}

/// The closest point of triangle `abc` to `p`, and whether it is inside the face.
fn closest_on_triangle(p: [f64; 3], [a, b, c]: [[f64; 3]; 3]) -> ([f64; 3], bool) {
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, false);
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, false);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (
            [a[0] + v * ab[0], a[1] + v * ab[1], a[2] + v * ab[2]],
            false,
        );
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, false);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (
            [a[0] + w * ac[0], a[1] + w * ac[1], a[2] + w * ac[2]],
            false,
        );
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        let bc = sub(c, b);
        return (
            [b[0] + w * bc[0], b[1] + w * bc[1], b[2] + w * bc[2]],
            false,
        );
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (
        [
            a[0] + ab[0] * v + ac[0] * w,
            a[1] + ab[1] * v + ac[1] * w,
            a[2] + ab[2] * v + ac[2] * w,
        ],
        true,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projects_inside_and_extrapolates_past_the_border() {
        // Two triangles making the unit square in z = 0.
        let s = TriangleSurface::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [1.0, 1.0, 0.0],
                [0.0, 1.0, 0.0],
            ],
            vec![[0, 1, 2], [0, 2, 3]],
        )
        .expect("surface");
        assert_eq!(s.project([0.25, 0.5, 0.3]), [0.25, 0.5, 0.0]);
        // Past the border x = 1: the plane's point, not the edge's.
        let q = s.project([1.5, 0.5, 0.2]);
        assert!((q[0] - 1.5).abs() < 1e-12 && q[2].abs() < 1e-12, "{q:?}");
    }
}
