//! The Hilbert curve's index of a point: Skilling's transform (J. Skilling,
//! "Programming the Hilbert curve", AIP Conference Proceedings 707, 381, 2004),
//! 21 bits per axis so that three axes fit a `u64`.
//!
//! Written here rather than taken from a crate: it is twenty lines, and the crates
//! that have it (`hilbert_index`, `hilbert`) are unmaintained general n-dimensional
//! codes over `usize` vectors, slower for the one case needed here.

/// Bits per axis.
pub const BITS: u32 = 21;

/// The Hilbert index of the lattice point `x` (each coordinate below `2^BITS`).
pub fn index(mut x: [u32; 3]) -> u64 {
    // Axes to the transposed index (Skilling's AxestoTranspose).
    let top = 1u32 << (BITS - 1);
    let mut q = top;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            if x[i] & q != 0 {
                x[0] ^= p;
            } else {
                let t = (x[0] ^ x[i]) & p;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
        q >>= 1;
    }
    x[1] ^= x[0];
    x[2] ^= x[1];
    let mut t = 0;
    let mut q = top;
    while q > 1 {
        if x[2] & q != 0 {
            t ^= q - 1;
        }
        q >>= 1;
    }
    for v in &mut x {
        *v ^= t;
    }
    // The transposed index's bits interleaved, most significant first.
    let mut key = 0u64;
    for b in (0..BITS).rev() {
        for v in x {
            key = (key << 1) | u64::from((v >> b) & 1);
        }
    }
    key
}

/// Where points fall on the curve: their box is scaled to the lattice.
#[derive(Debug, Clone, Copy)]
pub struct Curve {
    low: [f64; 3],
    scale: [f64; 3],
}

impl Curve {
    /// The curve through the box `[low, high]`.
    pub fn over(low: [f64; 3], high: [f64; 3]) -> Curve {
        let cells = ((1u64 << BITS) - 1) as f64;
        let mut scale = [0.0; 3];
        for k in 0..3 {
            let extent = high[k] - low[k];
            scale[k] = if extent > 0.0 { cells / extent } else { 0.0 };
        }
        Curve { low, scale }
    }

    /// The curve's index of `p` (clamped into the box).
    pub fn key(&self, p: [f64; 3]) -> u64 {
        let max = ((1u64 << BITS) - 1) as f64;
        let mut x = [0u32; 3];
        for k in 0..3 {
            x[k] = ((p[k] - self.low[k]) * self.scale[k]).clamp(0.0, max) as u32;
        }
        index(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Walking the lattice in index order moves one step along one axis each time,
    /// and every index is met once: what makes it a Hilbert curve (at the coarsest
    /// levels of the 2^21 lattice, its 4^3 and 8^3 corner blocks).
    #[test]
    fn consecutive_indices_are_lattice_neighbours() {
        for side in [4u32, 8] {
            let mut points: Vec<(u64, [u32; 3])> = Vec::new();
            for i in 0..side {
                for j in 0..side {
                    for k in 0..side {
                        points.push((index([i, j, k]), [i, j, k]));
                    }
                }
            }
            points.sort();
            let n = (side * side * side) as u64;
            assert_eq!(points.first().map(|p| p.0), Some(0));
            assert_eq!(points.last().map(|p| p.0), Some(n - 1), "side {side}");
            for w in points.windows(2) {
                assert_eq!(w[1].0, w[0].0 + 1);
                let step: u32 = (0..3).map(|k| w[0].1[k].abs_diff(w[1].1[k])).sum();
                assert_eq!(step, 1, "{:?} -> {:?}", w[0].1, w[1].1);
            }
        }
    }

    #[test]
    fn a_flat_box_still_orders_its_points() {
        let c = Curve::over([0.0, 0.0, 0.0], [1.0, 1.0, 0.0]);
        assert_ne!(c.key([0.0, 0.0, 0.0]), c.key([1.0, 1.0, 0.0]));
        assert_eq!(c.key([0.5, 0.5, 0.0]), c.key([0.5, 0.5, 7.0]));
    }
}
