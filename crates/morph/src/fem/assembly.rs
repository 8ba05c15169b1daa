//! What a solve assembles: elements or springs, each with its nodes and its matrix
//! over their degrees of freedom.

use super::*;

/// What a solve assembles: elements, or springs (edges, then corners or
/// vertex-to-face items), each with its nodes and its matrix over their dofs
/// (node-major, `bs` per node).
pub(super) struct Items<'a> {
    method: &'a Physical,
    elements: &'a Elements,
    /// Per element: E or gamma (the continuum methods).
    coefficient: Vec<f64>,
    /// Per edge: the semi-torsional angle sum (empty otherwise).
    facing: Vec<f64>,
    /// Vertex-to-face springs (ball-vertex, ortho-semi-torsional).
    balls: Vec<[usize; 4]>,
    /// Tetrahedra of the 3D torsional springs.
    tets: Vec<[usize; 4]>,
}

impl<'a> Items<'a> {
    pub(super) fn new(
        method: &'a Physical,
        points: &[V],
        elements: &'a Elements,
        sources: &[usize],
        coefficient: Option<Vec<f64>>,
    ) -> Self {
        let coefficient = match coefficient {
            Some(c) => c,
            None if method.is_spring() => Vec::new(),
            None => coefficients(method, points, elements, sources),
        };
        let facing = match method {
            Physical::SemiTorsionalSpring { .. } | Physical::OrthoSemiTorsionalSpring { .. } => {
                crate::springs::opposite_angle_terms(points, elements)
            }
            _ => Vec::new(),
        };
        let balls = match method {
            Physical::BallVertexSpring | Physical::OrthoSemiTorsionalSpring { .. } => {
                crate::springs::ball_items(elements)
            }
            _ => Vec::new(),
        };
        let tets = match method {
            Physical::TorsionalSpring if elements.dim == 3 => {
                crate::springs::torsion_tets(elements)
            }
            _ => Vec::new(),
        };
        Items {
            method,
            elements,
            coefficient,
            facing,
            balls,
            tets,
        }
    }

    pub(super) fn count(&self) -> usize {
        let edges = self.elements.edges.len();
        match self.method {
            Physical::Spring | Physical::SemiTorsionalSpring { .. } => edges,
            Physical::TorsionalSpring if self.elements.dim == 3 => edges + self.tets.len(),
            Physical::TorsionalSpring => edges + self.elements.corners.len(),
            Physical::BallVertexSpring | Physical::OrthoSemiTorsionalSpring { .. } => {
                edges + self.balls.len()
            }
            _ => self.elements.count(),
        }
    }

    pub(super) fn nodes(&self, i: usize) -> &[usize] {
        let edges = self.elements.edges.len();
        if !self.method.is_spring() {
            return self.elements.nodes(i);
        }
        if i < edges {
            return &self.elements.edges[i];
        }
        match self.method {
            Physical::TorsionalSpring if self.elements.dim == 3 => &self.tets[i - edges],
            Physical::TorsionalSpring => &self.elements.corners[i - edges],
            _ => &self.balls[i - edges][..=self.elements.dim],
        }
    }

    /// Item `i`'s nodes and matrix.
    pub(super) fn matrix(&self, points: &[V], i: usize) -> (Vec<usize>, Vec<f64>) {
        let dim = self.elements.dim;
        let edges = self.elements.edges.len();
        if !self.method.is_spring() {
            let k = element_matrix(self.method, points, self.elements, i, self.coefficient[i]);
            return (self.elements.nodes(i).to_vec(), k);
        }
        let nodes = self.nodes(i).to_vec();
        if i < edges {
            let [a, b] = self.elements.edges[i];
            let mut k = 1.0 / dist(points[a], points[b]).max(f64::MIN_POSITIVE);
            match self.method {
                Physical::SemiTorsionalSpring { coefficient } => {
                    k *= 1.0 + coefficient * self.facing[i]
                }
                Physical::OrthoSemiTorsionalSpring { torsional, .. } => {
                    k *= 1.0 + torsional * self.facing[i]
                }
                _ => {}
            }
            let m = if self.method.is_vector() {
                crate::springs::isotropic_edge(k, dim)
            } else {
                vec![k, -k, -k, k]
            };
            return (nodes, m);
        }
        let m = match self.method {
            Physical::TorsionalSpring if dim == 3 => {
                crate::springs::torsional_tet(points, self.tets[i - edges])
            }
            Physical::TorsionalSpring => {
                crate::springs::torsional_corner(points, self.elements.corners[i - edges])
            }
            Physical::OrthoSemiTorsionalSpring { orthogonal, .. } => {
                crate::springs::ball_matrix(points, &nodes, dim, *orthogonal)
            }
            _ => crate::springs::ball_matrix(points, &nodes, dim, 1.0),
        };
        (nodes, m)
    }
}
