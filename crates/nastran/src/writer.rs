//! Writing the card model as small, large or free field bulk data.
//!
//! Reals are written at the best precision the field width allows: the shortest
//! text that reads back to the same `f64` when it fits, else whichever of the fixed
//! and exponent forms (`1.2345-5`, Nastran's exponent without `E`) is closest.
//! A card with a value too wide for small field is written in large field.

use std::io::{self, Write};

use crate::model::*;
use crate::value::{parse_value, OwnedValue, Value};

/// The three bulk data field formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldFormat {
    /// 8-column fields, 8 per line.
    Small,
    /// 16-column fields, 4 per line, `*` continuations.
    Large,
    /// Comma separated.
    Free,
}

/// The largest id small and free field take (8 digits, Nastran's own limit).
pub const MAX_SMALL_ID: u64 = 99_999_999;
/// The largest id large field takes (a 32-bit integer, as Nastran reads it).
pub const MAX_LARGE_ID: u64 = i32::MAX as u64;

/// Every GRID and element id fits the field format: an id that does not would be
/// written into its neighbour's columns.
fn check_ids(model: &BulkData, format: FieldFormat) -> io::Result<()> {
    let max = match format {
        FieldFormat::Large => MAX_LARGE_ID,
        _ => MAX_SMALL_ID,
    };
    let too_big = |what: &str, id: u64| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!(
                "{what} {id}: its id is above {max}, which {} field cannot hold{}",
                match format {
                    FieldFormat::Large => "large",
                    FieldFormat::Small => "small",
                    FieldFormat::Free => "free",
                },
                if format == FieldFormat::Large {
                    ""
                } else {
                    " (large field holds ids up to 2147483647)"
                }
            ),
        )
    };
    if let Some(g) = model.grids.iter().find(|g| g.id > max) {
        return Err(too_big("GRID", g.id));
    }
    if let Some(e) = model.elements.iter().find(|e| e.id > max) {
        return Err(too_big("element", e.id));
    }
    Ok(())
}

/// Write the whole deck: header, `BEGIN BULK`, cards, `ENDDATA`. An id the field
/// format cannot hold is an error of kind `InvalidInput`.
pub fn write_bulk_data(
    model: &BulkData,
    out: &mut dyn Write,
    format: FieldFormat,
) -> io::Result<()> {
    check_ids(model, format)?;
    let mut w = CardWriter {
        out,
        format,
        fields: Vec::with_capacity(32),
        line: String::with_capacity(96),
    };
    for line in &model.header {
        writeln!(w.out, "{line}")?;
    }
    if model.begin_bulk || !model.header.is_empty() {
        writeln!(w.out, "BEGIN BULK")?;
    }
    if model.order.0.len() == model.card_count() {
        // A deck read from a file: its cards in its order.
        let mut i = 0;
        while i < model.order.0.len() {
            let (list, k) = model.order.0[i];
            // A CORD1 card that defined two systems is written as one again.
            if let (CardList::Coord, Some(&(CardList::Coord, next))) =
                (list, model.order.0.get(i + 1))
            {
                let (a, b) = (&model.coords[k as usize], &model.coords[next as usize]);
                if w.coord1_pair(a, b)? {
                    i += 2;
                    continue;
                }
            }
            w.card(model, list, k as usize)?;
            i += 1;
        }
    } else {
        for (list, len) in [
            (CardList::Coord, model.coords.len()),
            (CardList::Grid, model.grids.len()),
            (CardList::Element, model.elements.len()),
            (CardList::Pshell, model.pshells.len()),
            (CardList::Psolid, model.psolids.len()),
            (CardList::Mat1, model.mat1s.len()),
            (CardList::Spc, model.spcs.len()),
            (CardList::Spcd, model.spcds.len()),
            (CardList::Spc1, model.spc1s.len()),
            (CardList::Unsupported, model.unsupported.len()),
        ] {
            for k in 0..len {
                w.card(model, list, k)?;
            }
        }
    }
    writeln!(w.out, "ENDDATA")
}

struct CardWriter<'a> {
    out: &'a mut dyn Write,
    format: FieldFormat,
    fields: Vec<OwnedValue>,
    line: String,
}

impl CardWriter<'_> {
    /// Card `k` of a list of the model.
    fn card(&mut self, model: &BulkData, list: CardList, k: usize) -> io::Result<()> {
        let w = self;
        match list {
            CardList::Coord => w.coord(&model.coords[k])?,
            CardList::Grid => {
                let g = &model.grids[k];
                w.start();
                w.id(g.id);
                w.zero_blank(g.cp);
                for &x in &g.position {
                    w.real(x);
                }
                w.zero_blank(g.cd);
                w.opt_int(g.ps);
                w.opt_int(g.seid);
                w.flush("GRID")?;
            }
            CardList::Element => {
                let e = &model.elements[k];
                w.start();
                w.id(e.id);
                if let Some(p) = e.pid {
                    w.id(p);
                }
                for &n in &e.nodes {
                    w.zero_blank(n);
                }
                w.fields.extend(e.extra.iter().cloned());
                w.flush(e.kind.name())?;
            }
            CardList::Pshell => {
                let p = &model.pshells[k];
                w.start();
                w.id(p.pid);
                w.opt_id(p.mid1);
                w.opt_real(p.thickness);
                w.fields.extend(p.extra.iter().cloned());
                w.flush("PSHELL")?;
            }
            CardList::Psolid => {
                let p = &model.psolids[k];
                w.start();
                w.id(p.pid);
                w.id(p.mid);
                w.fields.extend(p.extra.iter().cloned());
                w.flush("PSOLID")?;
            }
            CardList::Mat1 => {
                let m = &model.mat1s[k];
                w.start();
                w.id(m.mid);
                w.opt_real(m.e);
                w.opt_real(m.g);
                w.opt_real(m.nu);
                w.fields.extend(m.extra.iter().cloned());
                w.flush("MAT1")?;
            }
            CardList::Spc => {
                let s = &model.spcs[k];
                w.constraints("SPC", s.sid, &s.constraints)?;
            }
            CardList::Spcd => {
                let s = &model.spcds[k];
                w.constraints("SPCD", s.sid, &s.constraints)?;
            }
            CardList::Spc1 => {
                let s = &model.spc1s[k];
                w.start();
                w.id(s.sid);
                w.fields.push(OwnedValue::Int(s.components));
                for &g in &s.grids {
                    w.id(g);
                }
                w.flush("SPC1")?;
            }
            CardList::Unsupported => writeln!(w.out, "{}", model.unsupported[k].text)?,
        }
        Ok(())
    }

    fn start(&mut self) {
        self.fields.clear();
    }
    fn id(&mut self, v: u64) {
        self.fields.push(OwnedValue::Int(v as i64));
    }
    fn zero_blank(&mut self, v: u64) {
        self.fields.push(if v == 0 {
            OwnedValue::Blank
        } else {
            OwnedValue::Int(v as i64)
        });
    }
    fn opt_id(&mut self, v: Option<u64>) {
        self.fields
            .push(v.map_or(OwnedValue::Blank, |v| OwnedValue::Int(v as i64)));
    }
    fn opt_int(&mut self, v: Option<i64>) {
        self.fields
            .push(v.map_or(OwnedValue::Blank, OwnedValue::Int));
    }
    fn real(&mut self, v: f64) {
        self.fields.push(OwnedValue::Real(v));
    }
    fn opt_real(&mut self, v: Option<f64>) {
        self.fields
            .push(v.map_or(OwnedValue::Blank, OwnedValue::Real));
    }

    fn constraints(&mut self, name: &str, sid: u64, cs: &[Constraint]) -> io::Result<()> {
        for pair in cs.chunks(2) {
            self.start();
            self.id(sid);
            for c in pair {
                self.id(c.grid);
                self.fields.push(OwnedValue::Int(c.components));
                self.real(c.value);
            }
            self.flush(name)?;
        }
        Ok(())
    }

    fn coord(&mut self, c: &Coord) -> io::Result<()> {
        self.start();
        self.id(c.id);
        let name = match &c.definition {
            CoordDefinition::Points { rid, a, b, c: pc } => {
                self.zero_blank(*rid);
                for p in [a, b, pc] {
                    for &x in p {
                        self.real(x);
                    }
                }
                format!("CORD2{}", c.kind.letter())
            }
            CoordDefinition::Grids { g1, g2, g3 } => {
                self.id(*g1);
                self.id(*g2);
                self.id(*g3);
                format!("CORD1{}", c.kind.letter())
            }
        };
        self.flush(&name)
    }

    /// Two CORD1 systems of one card, as that card; `false` (nothing written) when
    /// they are not from one card.
    fn coord1_pair(&mut self, a: &Coord, b: &Coord) -> io::Result<bool> {
        let same_card = a.origin.file == b.origin.file && a.origin.line == b.origin.line;
        let (
            CoordDefinition::Grids { g1, g2, g3 },
            CoordDefinition::Grids {
                g1: h1,
                g2: h2,
                g3: h3,
            },
        ) = (&a.definition, &b.definition)
        else {
            return Ok(false);
        };
        if !same_card || a.kind != b.kind || a.origin.line == 0 {
            return Ok(false);
        }
        self.start();
        for id in [a.id, *g1, *g2, *g3, b.id, *h1, *h2, *h3] {
            self.id(id);
        }
        self.flush(&format!("CORD1{}", a.kind.letter()))?;
        Ok(true)
    }

    /// Write the card in `fields` (trailing blanks dropped).
    fn flush(&mut self, name: &str) -> io::Result<()> {
        while matches!(self.fields.last(), Some(OwnedValue::Blank)) {
            self.fields.pop();
        }
        match self.format {
            FieldFormat::Free => self.write_free(name),
            FieldFormat::Small => match self.write_fixed(name, 8) {
                Ok(()) => Ok(()),
                Err(TooWide) => match self.write_fixed(name, 16) {
                    Ok(()) => Ok(()),
                    Err(TooWide) => self.write_free(name),
                },
            },
            FieldFormat::Large => match self.write_fixed(name, 16) {
                Ok(()) => Ok(()),
                Err(TooWide) => self.write_free(name),
            },
        }
    }

    fn write_free(&mut self, name: &str) -> io::Result<()> {
        self.line.clear();
        self.line.push_str(name);
        for (i, f) in self.fields.iter().enumerate() {
            if i > 0 && i % 8 == 0 {
                self.line.push_str(",+\n+");
            }
            self.line.push(',');
            format_field(f, usize::MAX, &mut self.line);
        }
        self.line.push('\n');
        self.out.write_all(self.line.as_bytes())
    }

    /// Fixed-column lines, `width` 8 or 16; `Err` when a value does not fit.
    fn write_fixed(&mut self, name: &str, width: usize) -> Result<(), TooWide> {
        let per_line = if width == 8 { 8 } else { 4 };
        self.line.clear();
        let mut head = name.to_string();
        if width == 16 {
            head.push('*');
        }
        if head.len() > 8 {
            return Err(TooWide);
        }
        self.line.push_str(&format!("{head:<8}"));
        let mut text = String::with_capacity(24);
        // Explicit continuation markers (`+` in column 73 and column 1, `*` for
        // large field): every reader accepts them, while some (meshio) ignore the
        // implicit blank-field kind.
        let marker = if width == 16 { '*' } else { '+' };
        let mut line_start = 0;
        for (i, f) in self.fields.iter().enumerate() {
            if i > 0 && i % per_line == 0 {
                while self.line.len() < line_start + 72 {
                    self.line.push(' ');
                }
                self.line.push(marker);
                self.line.push('\n');
                line_start = self.line.len();
                self.line.push(marker);
                self.line.push_str("       ");
            }
            text.clear();
            format_field(f, width, &mut text);
            if text.len() > width {
                return Err(TooWide);
            }
            let pad = width - text.len();
            match f {
                OwnedValue::Text(_) => {
                    self.line.push_str(&text);
                    self.line.extend(std::iter::repeat_n(' ', pad));
                }
                _ => {
                    self.line.extend(std::iter::repeat_n(' ', pad));
                    self.line.push_str(&text);
                }
            }
        }
        trim_end(&mut self.line);
        self.line.push('\n');
        self.out
            .write_all(self.line.as_bytes())
            .map_err(|_| TooWide)?;
        Ok(())
    }
}

#[derive(Debug)]
struct TooWide;

fn trim_end(s: &mut String) {
    let n = s.trim_end_matches(' ').len();
    s.truncate(n);
}

fn format_field(f: &OwnedValue, width: usize, out: &mut String) {
    match f {
        OwnedValue::Blank => {}
        OwnedValue::Int(i) => out.push_str(&i.to_string()),
        OwnedValue::Real(r) => out.push_str(&format_real(*r, width)),
        OwnedValue::Text(t) => out.push_str(t),
    }
}

/// `v` as a Nastran real in at most `width` characters (always with a decimal
/// point), as close to `v` as that width allows.
///
/// The shortest text that reads back exactly (Rust's `{:e}`, which is the shortest
/// round-trip form) is used when it fits; otherwise the one fixed form and the one
/// exponent form that fill the width are computed from the value's decimal
/// exponent, and the closer of the two is kept. A rounding that carries into one
/// more digit (9.9996 -> 10.000) is retried with one digit less.
pub fn format_real(v: f64, width: usize) -> String {
    format_real_with(v, width, true)
}

/// [`format_real`], with or without the shortcut of [`finer_filled`] (which a test
/// holds to the full weighing).
fn format_real_with(v: f64, width: usize, shortcut: bool) -> String {
    if v == 0.0 {
        return "0.".to_string();
    }
    let sci = text(format_args!("{v:e}"));
    let exponent: i32 = sci
        .split_once('e')
        .and_then(|(_, e)| e.parse().ok())
        .unwrap_or(0);
    let sign = usize::from(v < 0.0);
    // Either exact form holds every digit of the shortest and a point: when those
    // alone overflow the width (a morphed coordinate's 16 or 17 digits), neither is
    // made.
    let digits = sci
        .split('e')
        .next()
        .map_or(0, |m| m.bytes().filter(u8::is_ascii_digit).count());
    let exact = || exact_form(v, &sci, exponent);
    if sign + digits < width {
        let best_exact = exact();
        if best_exact.len() <= width {
            return best_exact;
        }
    }
    // Fixed: sign, integer digits (none below 1), the point, decimals.
    let int_digits = if exponent >= 0 {
        exponent as usize + 1
    } else {
        0
    };
    // Exponent: sign, one digit, the point, p digits, the exponent's sign and digits.
    let e_digits = |e: i32| {
        if e == 0 {
            0
        } else {
            1 + e.unsigned_abs().to_string().len()
        }
    };
    let decimals = width.checked_sub(sign + int_digits + 1);
    let mantissa = width.checked_sub(sign + 2 + e_digits(exponent));
    if shortcut {
        if let Some(text) = finer_filled(v, width, exponent, decimals, mantissa) {
            return text;
        }
    }
    let mut candidates: Vec<String> = Vec::with_capacity(2);
    if let Some(mut decimals) = decimals {
        loop {
            let s = compact(&text(format_args!("{v:.decimals$}")));
            if s.len() <= width {
                candidates.push(s);
                break;
            }
            if decimals == 0 {
                break;
            }
            decimals -= 1;
        }
    }
    if let Some(mut p) = mantissa {
        loop {
            let s = compact(&text(format_args!("{v:.p$e}")));
            if s.len() <= width {
                candidates.push(s);
                break;
            }
            if p == 0 {
                break;
            }
            p -= 1;
        }
    }
    candidates
        .into_iter()
        .filter_map(|s| match parse_value(&s) {
            Value::Real(r) => Some(((r - v).abs(), s)),
            _ => None,
        })
        .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.len().cmp(&b.1.len())))
        .map(|(_, s)| s)
        .unwrap_or_else(exact)
}

/// The shorter of the exact forms: the shortest round trip `sci` (`{:e}`) in
/// Nastran's exponent form, or the same digits fixed (`0.125` -> `.125`).
fn exact_form(v: f64, sci: &str, exponent: i32) -> String {
    let shortest = compact(sci);
    if !(-5..=15).contains(&exponent) {
        return shortest;
    }
    let plain = compact(&text(format_args!("{v}")));
    if plain.len() <= shortest.len() {
        plain
    } else {
        shortest
    }
}

/// The form of the two [`format_real`] weighs (fixed with `decimals`, exponent with
/// `mantissa` digits after the point) whose decimal grid is the finer, when its text
/// fills the width exactly: a finer grid holds every point of the coarser, so its
/// rounding is at least as close, and a text with no trailing zero to strip is not
/// the coarser one's point. Else `None`, and both are tried and read back (a
/// rounding that carries, a value that ends early). This saves one formatting and
/// two parses per value: a morphed deck's coordinates are nearly all this case.
fn finer_filled(
    v: f64,
    width: usize,
    exponent: i32,
    decimals: Option<usize>,
    mantissa: Option<usize>,
) -> Option<String> {
    let fixed_step = decimals.map(|d| -(d as i64));
    let exp_step = mantissa.map(|p| i64::from(exponent) - p as i64);
    let raw = match (fixed_step, exp_step) {
        (Some(f), Some(e)) if f == e => return None,
        (Some(f), e) if e.is_none_or(|e| f < e) => text(format_args!("{v:.*}", decimals?)),
        (_, Some(_)) => text(format_args!("{v:.*e}", mantissa?)),
        _ => return None,
    };
    // Its last digit (the finest place) not 0: `621000` at 8 columns is the
    // coarser form's `6.21+5` too, which weighing prefers, being shorter.
    let last = raw.split('e').next()?.bytes().last()?;
    let text = compact(&raw);
    (text.len() == width && last != b'0').then_some(text)
}

/// A number's text, in a buffer that holds it without growing: `format!` starts
/// from no room for a lone float and grows three times (a quarter of a morphed deck's
/// rewrite went to those reallocations, callgrind).
fn text(args: std::fmt::Arguments<'_>) -> String {
    use std::fmt::Write as _;
    let mut out = String::with_capacity(32);
    let _ = out.write_fmt(args);
    out
}

/// Rust's `1.5e-7` / `0.125` / `3` to Nastran's `1.5-7` / `.125` / `3.`, into one
/// buffer.
fn compact(s: &str) -> String {
    let (mantissa, exp) = match s.find('e') {
        Some(i) => (&s[..i], Some(&s[i + 1..])),
        None => (s, None),
    };
    let (neg, digits) = match mantissa.strip_prefix('-') {
        Some(d) => (true, d),
        None => (false, mantissa),
    };
    let mut out = String::with_capacity(s.len() + 4);
    if neg {
        out.push('-');
    }
    if digits.contains('.') {
        let m = digits.trim_end_matches('0');
        match m.strip_prefix("0.") {
            Some(rest) if !rest.is_empty() => {
                out.push('.');
                out.push_str(rest);
            }
            _ => out.push_str(m),
        }
    } else {
        out.push_str(digits);
        out.push('.');
    }
    if let Some(e) = exp {
        let e: i32 = e.parse().unwrap_or(0);
        if e != 0 {
            use std::fmt::Write as _;
            out.push(if e < 0 { '-' } else { '+' });
            let _ = write!(out, "{}", e.unsigned_abs());
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reals_fit_and_read_back_closely() {
        for (v, w) in [
            (0.125, 8),
            (-1.5e-7, 8),
            (123456.789, 8),
            (1.0 / 3.0, 8),
            (-2.0 / 3.0e-12, 8),
            (1.0 / 3.0, 16),
            (6.02214076e23, 8),
            (1e-300, 8),
        ] {
            let s = format_real(v, w);
            assert!(s.len() <= w, "{v} -> {s}");
            assert!(s.contains('.'), "{s}");
            let Value::Real(r) = parse_value(&s) else {
                panic!("{s} is not a real")
            };
            // 8 columns hold as little as 3 significant digits (`-6.67+11`).
            let digits = if w == 8 { 3.0 } else { 12.0 };
            assert!(
                ((r - v) / v).abs() < 10f64.powf(-digits),
                "{v} -> {s} -> {r}"
            );
        }
        assert_eq!(format_real(0.125, 8), ".125");
        assert_eq!(format_real(1.0, 8), "1.");
        assert_eq!(format_real(-1.5e-7, 8), "-1.5-7");
        assert_eq!(format_real(1.0 / 3.0, 8), ".3333333");
    }
}

#[cfg(test)]
mod shortcut_tests {
    use super::*;

    #[test]
    fn the_finer_forms_shortcut_gives_what_weighing_both_gives() {
        // Values over 40 decades, both signs, the digits of a morphed coordinate,
        // and the awkward ones: carries (9.9999...), round numbers, tiny and huge.
        let mut values = vec![
            9.99999999999999,
            0.1,
            1e-5,
            99999.99999,
            1e15,
            1e-300,
            6.02e23,
        ];
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..6000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let unit = (x >> 11) as f64 / (1u64 << 53) as f64;
            let decade = (x % 41) as i32 - 20;
            let sign = if x & 1 == 0 { 1.0 } else { -1.0 };
            values.push(sign * unit * 10f64.powi(decade));
        }
        for v in values {
            for width in [8, 16] {
                assert_eq!(
                    format_real_with(v, width, true),
                    format_real_with(v, width, false),
                    "{v:e} in {width} columns"
                );
            }
        }
    }
}

#[cfg(test)]
mod precision_tests {
    use super::*;

    /// Against a brute force over every decimal count and exponent precision: the
    /// writer's choice is as close to the value as the best text that fits.
    #[test]
    fn as_close_as_any_text_that_fits() {
        let mut x: u64 = 0x2545_F491_4F6C_DD1D;
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let mantissa = (x >> 11) as f64 / (1u64 << 53) as f64 + 0.1;
            let exp = ((x >> 3) % 40) as i32 - 20;
            let v = if x & 1 == 0 { mantissa } else { -mantissa } * 10f64.powi(exp);
            for width in [8usize, 16] {
                let ours = format_real(v, width);
                assert!(ours.len() <= width, "{v} -> {ours}");
                let err = |s: &str| match parse_value(s) {
                    Value::Real(r) => (r - v).abs(),
                    _ => f64::INFINITY,
                };
                let mut best = f64::INFINITY;
                for d in 0..=17 {
                    for s in [compact(&format!("{v:.d$}")), compact(&format!("{v:.d$e}"))] {
                        if s.len() <= width {
                            best = best.min(err(&s));
                        }
                    }
                }
                assert!(
                    err(&ours) <= best,
                    "{v} in {width}: {ours} (error {}) but {best} was possible",
                    err(&ours)
                );
            }
        }
    }
}
