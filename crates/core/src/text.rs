//! Numbers as text formats write them.

/// A coordinate as the shortest text that reads back to the same `f64` (Rust's
/// `Display`, which is shortest round-trip), in exponent form outside 1e-4..1e15 so
/// that tiny and huge values stay short. The writers of text formats (Fluent,
/// OpenFOAM, SU2, Abaqus) and their in-place rewrites share it.
pub fn round_trip_real(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 || (1e-4..1e15).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_form_reads_back() {
        for v in [
            0.0,
            -0.0,
            0.1,
            1.0 / 3.0,
            2.5e-7,
            -6.02e23,
            1e15,
            9.99e-5,
            f64::MIN_POSITIVE,
        ] {
            let t = round_trip_real(v);
            assert_eq!(t.parse::<f64>().ok(), Some(v), "{t}");
        }
        assert_eq!(round_trip_real(0.1), "0.1");
        assert_eq!(round_trip_real(2.5e-7), "2.5e-7");
    }
}
