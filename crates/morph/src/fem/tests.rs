//! The solves against their formulas and each other: springs, elasticity and the
//! Laplacian on small meshes (`solve`, whose fixtures the survey uses too), the
//! stiffening strategies, the 3D torsional springs, the two-level CG.

pub(crate) mod solve {
    use crate::fem::*;
    use crate::motion::{BoundaryMotion, Motion};
    use meshmorph_core::vec3::sub;
    use meshmorph_core::{CellBlock, MeshParts};
    use meshmorph_core::{CellType, Mesh};

    /// The survey's rotating block: a 4 x 1 block in a 20 x 20 box, meshed with
    /// 0.5-wide quads, the block's cells removed.
    fn block_in_box() -> (Mesh, Vec<usize>, Vec<usize>) {
        block_in_box_for(40)
    }

    pub(crate) fn block_in_box_for(n: usize) -> (Mesh, Vec<usize>, Vec<usize>) {
        let m = n + 1;
        let at = |i: usize, j: usize| j * m + i;
        let mut conn = Vec::new();
        for j in 0..n {
            for i in 0..n {
                if (16..24).contains(&i) && (19..21).contains(&j) {
                    continue;
                }
                conn.extend([at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        let mut id = vec![usize::MAX; m * m];
        let mut points = Vec::new();
        for c in conn.iter_mut() {
            if id[*c] == usize::MAX {
                id[*c] = points.len();
                let (i, j) = ((*c % m) as f64, (*c / m) as f64);
                points.push([-10.0 + 0.5 * i, -10.0 + 0.5 * j, 0.0]);
            }
            *c = id[*c];
        }
        let outer: Vec<usize> = (0..points.len())
            .filter(|&k| points[k][0].abs() > 9.99 || points[k][1].abs() > 9.99)
            .collect();
        let block: Vec<usize> = (0..points.len())
            .filter(|&k| points[k][0].abs() <= 2.0 + 1e-9 && points[k][1].abs() <= 0.5 + 1e-9)
            .collect();
        let mesh = Mesh::try_new(MeshParts {
            points,
            cells: vec![CellBlock::new(CellType::Quad, conn).expect("quads")],
            ..MeshParts::default()
        })
        .expect("mesh");
        (mesh, outer, block)
    }

    pub(crate) fn inverted_quads_for(mesh: &Mesh, points: &[V]) -> usize {
        inverted_quads(mesh, points)
    }

    /// The box's `outer` nodes fixed and the `block`'s turned `degrees` about z, in
    /// `steps` increments.
    pub(crate) fn turned_block(
        outer: &[usize],
        block: &[usize],
        degrees: f64,
        steps: usize,
    ) -> BoundaryMotion {
        let turn = Motion::Rigid {
            axis: [0.0, 0.0, 1.0],
            origin: [0.0; 3],
            degrees,
            translate: [0.0; 3],
        };
        let mut prescribed: Vec<(usize, Motion)> =
            outer.iter().map(|&n| (n, Motion::Fixed)).collect();
        prescribed.extend(block.iter().map(|&n| (n, turn.clone())));
        BoundaryMotion {
            prescribed,
            steps,
            ..BoundaryMotion::default()
        }
    }

    fn inverted_quads(mesh: &Mesh, points: &[V]) -> usize {
        mesh.cells()[0]
            .iter()
            .filter(|c| {
                (0..4).any(|i| {
                    let (o, a, b) = (points[c[i]], points[c[(i + 1) % 4]], points[c[(i + 3) % 4]]);
                    let (u, v) = (sub(a, o), sub(b, o));
                    u[0] * v[1] - u[1] * v[0] <= 0.0
                })
            })
            .count()
    }

    /// Linear springs fold cells around a block turned 60 degrees (8 cells, in 30
    /// increments or 60); torsional springs keep every cell valid (from 20 increments
    /// on; with 12, 4 cells fold at the block's corners).
    #[test]
    fn torsional_springs_keep_a_rotated_block_valid() {
        let (mesh, outer, block) = block_in_box();
        assert_eq!(block.len(), 20, "the block's boundary nodes");
        let motion = turned_block(&outer, &block, 60.0, 30);
        let elements = Elements::of(&mesh);
        let run = |m: Physical| {
            let (p, _, _) = crate::morph_connected(
                &elements,
                mesh.points(),
                &motion,
                &m,
                Solver::Direct,
                &|_| {},
            )
            .expect("morph");
            p
        };
        let linear = run(Physical::Spring);
        let torsional = run(Physical::TorsionalSpring);
        let semi = inverted_quads(
            &mesh,
            &run(Physical::SemiTorsionalSpring { coefficient: 1.0 }),
        );
        let ball = inverted_quads(&mesh, &run(Physical::BallVertexSpring));
        let ortho = inverted_quads(
            &mesh,
            &run(Physical::OrthoSemiTorsionalSpring {
                orthogonal: 1.0,
                torsional: 1.0,
            }),
        );
        // Measured: linear 8, semi-torsional 4, ortho-semi-torsional 4, ball-vertex 0
        // (the survey has semi-torsional springs failing past 50 degrees).
        assert_eq!(inverted_quads(&mesh, &linear), 8);
        assert_eq!((semi, ortho, ball), (4, 4, 0));
        assert!(
            inverted_quads(&mesh, &linear) > 0,
            "linear springs should fold some cells"
        );
        assert_eq!(
            inverted_quads(&mesh, &torsional),
            0,
            "torsional springs keep cells valid"
        );
        // The block's nodes end exactly turned.
        let (s, c) = 60f64.to_radians().sin_cos();
        for &n in &block {
            let p = mesh.points()[n];
            let want = [c * p[0] - s * p[1], s * p[0] + c * p[1]];
            assert!(
                (torsional[n][0] - want[0]).abs() < 1e-12
                    && (torsional[n][1] - want[1]).abs() < 1e-12
            );
        }
    }
}

mod stiffness {
    use crate::fem::*;

    /// Masud's coefficients on two triangles of areas 1/2 and 2:
    /// 1 + (1 - 1/4) 2 / V.
    #[test]
    fn masud_stiffens_the_small_cell() {
        let points = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [2.0, 0.0, 0.0],
            [0.0, 2.0, 0.0],
        ];
        let elements = Elements {
            dim: 2,
            simplices: vec![[0, 1, 2, 0], [0, 3, 4, 0]],
            boxes: vec![],
            edges: vec![],
            corners: vec![],
            structure: None,
            cells: vec![],
            materials: vec![],
        };
        let method = Physical::Elastic {
            poisson: 0.3,
            stiffness: Stiffness::Masud,
        };
        let c = coefficients(&method, &points, &elements, &[0]);
        assert!(
            (c[0] - 4.0).abs() < 1e-12 && (c[1] - 1.75).abs() < 1e-12,
            "{c:?}"
        );
    }

    /// The survey's block turned 90 degrees in 15 increments: uniform elasticity
    /// folds 6 cells at the block's corners (8 in 30 increments); Hsu's
    /// strain-energy stiffening, which stiffens exactly those cells, none.
    #[test]
    fn strain_energy_stiffening_keeps_a_block_turned_90_degrees_valid() {
        let (mesh, outer, block) = super::solve::block_in_box_for(40);
        let motion = super::solve::turned_block(&outer, &block, 90.0, 15);
        let elements = Elements::of(&mesh);
        let folded = |stiffness: Stiffness| {
            let method = Physical::Elastic {
                poisson: 0.3,
                stiffness,
            };
            let (p, _, _) = crate::morph_connected(
                &elements,
                mesh.points(),
                &motion,
                &method,
                Solver::Direct,
                &|_| {},
            )
            .expect("morph");
            super::solve::inverted_quads_for(&mesh, &p)
        };
        assert_eq!(folded(Stiffness::Uniform), 6);
        assert_eq!(folded(Stiffness::StrainEnergy { exponent: 1.0 }), 0);
    }
}

pub(crate) mod torsion_3d {
    use crate::fem::*;
    use meshmorph_core::vec3::sub;
    use meshmorph_core::{CellBlock, MeshParts};
    use meshmorph_core::{CellType, Mesh};

    /// The survey's block in a box, extruded one cell (0.5) in z: hexahedra.
    fn slab() -> (Mesh, Vec<usize>, Vec<usize>) {
        let (flat, outer, block) = super::solve::block_in_box_for(40);
        let n = flat.points().len();
        let mut points = flat.points().to_vec();
        points.extend(flat.points().iter().map(|p| [p[0], p[1], 0.5]));
        let mut conn = Vec::new();
        for q in flat.cells()[0].iter() {
            conn.extend_from_slice(q);
            conn.extend(q.iter().map(|&k| k + n));
        }
        let mesh = Mesh::try_new(MeshParts {
            points,
            cells: vec![CellBlock::new(CellType::Hexahedron, conn).expect("hexes")],
            ..MeshParts::default()
        })
        .expect("slab");
        let both = |v: Vec<usize>| v.iter().flat_map(|&k| [k, k + n]).collect::<Vec<_>>();
        (mesh, both(outer), both(block))
    }

    /// Hexahedra with a corner whose Jacobian is not positive.
    pub(crate) fn inverted_hexes(mesh: &Mesh, points: &[V]) -> usize {
        mesh.cells()[0]
            .iter()
            .filter(|c| {
                crate::springs::HEX_NEIGHBOURS
                    .iter()
                    .enumerate()
                    .any(|(k, nb)| {
                        let o = points[c[k]];
                        let e: Vec<V> = nb.iter().map(|&m| sub(points[c[m]], o)).collect();
                        let det = e[0][0] * (e[1][1] * e[2][2] - e[1][2] * e[2][1])
                            - e[0][1] * (e[1][0] * e[2][2] - e[1][2] * e[2][0])
                            + e[0][2] * (e[1][0] * e[2][1] - e[1][1] * e[2][0]);
                        det <= 0.0
                    })
            })
            .count()
    }

    /// The block turned 90 degrees in 10 increments, in 3D: linear springs fold
    /// hexahedra at its corners; Degand and Farhat's torsional springs fold none.
    #[test]
    fn torsional_springs_keep_a_block_turned_in_3d_valid() {
        let (mesh, outer, block) = slab();
        let elements = Elements::of(&mesh);
        let motion = super::solve::turned_block(&outer, &block, 90.0, 10);
        let folded = |m: Physical| {
            let (p, _, _) = crate::morph_connected(
                &elements,
                mesh.points(),
                &motion,
                &m,
                Solver::Auto,
                &|_| {},
            )
            .expect("morph");
            inverted_hexes(&mesh, &p)
        };
        let linear = folded(Physical::Spring);
        assert!(linear >= 8, "linear springs folded {linear}");
        assert_eq!(folded(Physical::TorsionalSpring), 0);
    }
}

mod coarse {
    use crate::fem::*;

    use meshmorph_core::{CellBlock, MeshParts};
    use meshmorph_core::{CellType, Mesh};

    /// CG with the two-level preconditioner gives Cholesky's field, in a fraction
    /// of block Jacobi's iterations: an 80 x 60 quad plate (4,941 nodes), the left
    /// edge fixed, the right edge moved, elasticity and the Laplacian.
    #[test]
    fn two_level_cg_matches_cholesky_in_few_iterations() {
        let (nx, ny) = (80, 60);
        let points: Vec<V> = (0..(nx + 1) * (ny + 1))
            .map(|k| {
                [
                    (k % (nx + 1)) as f64 * 0.1,
                    (k / (nx + 1)) as f64 * 0.1,
                    0.0,
                ]
            })
            .collect();
        let mut conn = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                let at = |i: usize, j: usize| j * (nx + 1) + i;
                conn.extend([at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)]);
            }
        }
        let mesh = Mesh::try_new(MeshParts {
            points,
            cells: vec![CellBlock::new(CellType::Quad, conn).expect("quads")],
            ..MeshParts::default()
        })
        .expect("plate");
        let known: Vec<Option<V>> = mesh
            .points()
            .iter()
            .map(|p| {
                if p[0] < 1e-9 {
                    Some([0.0; 3])
                } else if p[0] > 8.0 - 1e-9 {
                    Some([0.3, 0.5 * p[1] / 6.0, 0.0])
                } else {
                    None
                }
            })
            .collect();
        let elements = Elements::of(&mesh);
        for method in [
            Physical::Elastic {
                poisson: 0.3,
                stiffness: Stiffness::Uniform,
            },
            Physical::Laplacian {
                diffusivity: Diffusivity::Uniform,
            },
        ] {
            let (direct, _) =
                solve(&method, Solver::Direct, mesh.points(), &elements, &known).expect("direct");
            let cg = Solver::Cg {
                tolerance: 1e-12,
                max_iterations: 100_000,
            };
            let (iterated, info) =
                solve(&method, cg, mesh.points(), &elements, &known).expect("cg");
            let worst = direct
                .iter()
                .flatten()
                .zip(iterated.iter().flatten())
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(worst < 1e-9, "{method:?}: {worst:e}");
            // Measured: 203 and 193 iterations (both components for the Laplacian);
            // block Jacobi alone took 540 and 311.
            let limit = match method {
                Physical::Elastic { .. } => 270,
                _ => 230,
            };
            assert!(
                info.iterations < limit,
                "{method:?}: {} iterations",
                info.iterations
            );
        }
    }
}
