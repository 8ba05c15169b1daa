//! The benchmarks' inputs come from the test crate's generators, so that tests and
//! benchmarks run on the same meshes.

pub use meshmorph_tests::hex_block;

/// `count` of the boundary nodes of [`hex_block`]`(n)` (every k-th, so that they
/// spread over the six faces) and a smooth displacement at each: issue 5's sources.
#[allow(clippy::type_complexity)]
pub fn boundary_sources(
    n: usize,
    points: &[[f64; 3]],
    count: usize,
) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
    let m = n + 1;
    let boundary: Vec<usize> = (0..points.len())
        .filter(|&i| {
            let (a, b, c) = (i % m, (i / m) % m, i / (m * m));
            [a, b, c].iter().any(|&x| x == 0 || x == n)
        })
        .collect();
    let step = (boundary.len() / count.max(1)).max(1);
    let centres: Vec<[f64; 3]> = boundary
        .iter()
        .step_by(step)
        .take(count)
        .map(|&i| points[i])
        .collect();
    let displacements = centres
        .iter()
        .map(|p| {
            [
                0.05 * (3.0 * p[1]).sin(),
                0.04 * (2.0 * p[0]).cos() * p[2],
                0.03 * p[0] * p[1],
            ]
        })
        .collect();
    (centres, displacements)
}
