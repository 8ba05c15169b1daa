//! Colours: the maps a field is drawn in and the few fixed colours of a picture.
//!
//! The maps come from `colorous` (d3-scale-chromatic's tables): viridis and its
//! siblings are van der Walt and Smith's perceptually uniform maps (matplotlib's
//! defaults since 2.0); turbo is Mikhailov's rainbow replacement; red-blue is
//! ColorBrewer's diverging map, for signed fields.

use std::fmt;
use std::str::FromStr;

/// An sRGB colour, 8 bits a channel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    pub const WHITE: Rgb = Rgb(255, 255, 255);
    /// Cells with no colour field, and cells whose value is not finite.
    pub const PLAIN: Rgb = Rgb(190, 198, 210);
    pub const EDGE: Rgb = Rgb(40, 40, 48);
    /// Outline of an inverted (or otherwise marked) cell.
    pub const MARK: Rgb = Rgb(230, 0, 0);
    pub const TEXT: Rgb = Rgb(20, 20, 20);

    /// `#rrggbb`.
    pub fn hex(self) -> String {
        format!("#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }

    /// The colour dimmed by a shading factor in [0, 1].
    pub fn shaded(self, factor: f64) -> Rgb {
        let f = factor.clamp(0.0, 1.0);
        let c = |v: u8| (f64::from(v) * f).round() as u8;
        Rgb(c(self.0), c(self.1), c(self.2))
    }
}

/// The colour maps a picture can use, by the name a user types. One table: the
/// parser and the list of names both come from it.
const MAPS: &[(&str, colorous::Gradient)] = &[
    ("viridis", colorous::VIRIDIS),
    ("plasma", colorous::PLASMA),
    ("inferno", colorous::INFERNO),
    ("magma", colorous::MAGMA),
    ("cividis", colorous::CIVIDIS),
    ("turbo", colorous::TURBO),
    ("red-blue", colorous::RED_BLUE),
    ("spectral", colorous::SPECTRAL),
    ("greys", colorous::GREYS),
    ("blues", colorous::BLUES),
];

/// A colour map, by index into the table above; the default is the first,
/// viridis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ColourMap(usize);

impl ColourMap {
    /// Every map's name, in the order `--help` lists them.
    pub fn names() -> impl Iterator<Item = &'static str> {
        MAPS.iter().map(|(n, _)| *n)
    }

    pub fn name(self) -> &'static str {
        MAPS[self.0].0
    }

    /// The colour at `t` in [0, 1] (clamped).
    pub fn at(self, t: f64) -> Rgb {
        let t = if t.is_finite() {
            t.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let c = MAPS[self.0].1.eval_continuous(t);
        Rgb(c.r, c.g, c.b)
    }
}

impl FromStr for ColourMap {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let wanted = s.trim().to_ascii_lowercase();
        MAPS.iter()
            .position(|(n, _)| *n == wanted)
            .map(ColourMap)
            .ok_or_else(|| {
                format!(
                    "unknown colour map '{s}' (one of {})",
                    Self::names().collect::<Vec<_>>().join(", ")
                )
            })
    }
}

impl fmt::Display for ColourMap {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The value range a field is drawn over: a given range, else the finite values'
/// least and greatest. A constant field gets a range around its value so it draws
/// in the map's middle.
pub fn value_range(values: &[f64], given: Option<(f64, f64)>) -> Option<(f64, f64)> {
    if let Some((lo, hi)) = given {
        return Some((lo, hi));
    }
    let mut finite = values.iter().copied().filter(|v| v.is_finite());
    let first = finite.next()?;
    let (lo, hi) = finite.fold((first, first), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if hi > lo {
        Some((lo, hi))
    } else {
        let pad = if lo == 0.0 { 1.0 } else { lo.abs() * 0.5 };
        Some((lo - pad, hi + pad))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn viridis_ends_are_matplotlibs() {
        let v = ColourMap::default();
        assert_eq!(v.at(0.0).hex(), "#440154");
        assert_eq!(v.at(1.0).hex(), "#fde725");
        assert_eq!(v.at(f64::NAN), v.at(0.0));
    }

    #[test]
    fn names_parse_back() {
        for n in ColourMap::names() {
            assert_eq!(n.parse::<ColourMap>().map(|m| m.name()), Ok(n));
        }
        assert!("jet".parse::<ColourMap>().is_err());
    }

    #[test]
    fn constant_field_gets_a_range_around_it() {
        assert_eq!(value_range(&[2.0, 2.0], None), Some((1.0, 3.0)));
        assert_eq!(value_range(&[f64::NAN, 0.0, 4.0], None), Some((0.0, 4.0)));
        assert_eq!(value_range(&[f64::NAN], None), None);
    }
}
