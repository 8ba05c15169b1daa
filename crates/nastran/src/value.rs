//! Field values and the grammar of Nastran numbers, on nom.
//!
//! A field is blank, an integer, a real or a word. Reals take Nastran's forms as
//! well as the usual ones: `1.5`, `.5`, `5.`, `-.2E-3`, `1.5D3` (FORTRAN double), and
//! the exponent without its letter, `1.-3` (= 1e-3) and `1.+3`. A real must show a
//! decimal point or an exponent; a field of digits only is an integer.

use nom::branch::alt;
use nom::character::complete::{digit1, one_of};
use nom::combinator::opt;
use nom::sequence::pair;
use nom::{IResult, Parser};

/// A field value as parsed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value<'a> {
    Blank,
    Int(i64),
    Real(f64),
    Text(&'a str),
}

/// An owned field value, as kept in the card model.
#[derive(Debug, Clone, PartialEq)]
pub enum OwnedValue {
    Blank,
    Int(i64),
    Real(f64),
    Text(String),
}

impl Value<'_> {
    pub fn to_owned_value(self) -> OwnedValue {
        match self {
            Value::Blank => OwnedValue::Blank,
            Value::Int(i) => OwnedValue::Int(i),
            Value::Real(r) => OwnedValue::Real(r),
            Value::Text(t) => OwnedValue::Text(t.to_string()),
        }
    }
}

/// `[+-]? digits? [. digits?]` with at least one digit; returns the text matched.
///
/// Scanned by hand: nom 8's `recognize` measures what its parser consumed by
/// pointer offsets, and `digit0` can return an empty remainder that does not point
/// into the input, so `recognize(digit0)` gives `""` for `"123"`.
fn mantissa(input: &str) -> IResult<&str, &str> {
    let b = input.as_bytes();
    let mut i = usize::from(matches!(b.first(), Some(b'+' | b'-')));
    let digits_start = i;
    while b.get(i).is_some_and(u8::is_ascii_digit) {
        i += 1;
    }
    let mut digits = i - digits_start;
    if b.get(i) == Some(&b'.') {
        i += 1;
        let frac_start = i;
        while b.get(i).is_some_and(u8::is_ascii_digit) {
            i += 1;
        }
        digits += i - frac_start;
    }
    if digits == 0 {
        return Err(nom::Err::Error(nom::error::Error::new(
            input,
            nom::error::ErrorKind::Digit,
        )));
    }
    Ok((&input[i..], &input[..i]))
}

/// An exponent: `E`/`D` with an optional sign, or a bare sign; returns (sign, digits).
fn exponent(input: &str) -> IResult<&str, (Option<char>, &str)> {
    alt((
        (
            nom::combinator::map(pair(one_of("EeDd"), opt(one_of("+-"))), |(_, s)| s),
            digit1,
        )
            .map(|(s, d)| (s, d)),
        pair(one_of("+-").map(Some), digit1),
    ))
    .parse(input)
}

/// Powers of ten that are exact in `f64`.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// `[-+]digits.digits` with at most 15 significant digits and no exponent, the
/// common case, without the general parser: the digits make an integer `m` below
/// 2^53 and the value is `m / 10^k`, one correctly rounded division of two exact
/// doubles, so the result is the correctly rounded value (Clinger's fast path).
#[inline]
fn plain_decimal(b: &[u8]) -> Option<f64> {
    let (neg, digits) = match b.first()? {
        b'-' => (true, &b[1..]),
        b'+' => (false, &b[1..]),
        _ => (false, b),
    };
    let mut m: u64 = 0;
    let mut count = 0;
    let mut frac: Option<usize> = None;
    for (i, &c) in digits.iter().enumerate() {
        match c {
            b'0'..=b'9' => {
                if count > 0 || c != b'0' {
                    count += 1;
                }
                m = m * 10 + u64::from(c - b'0');
            }
            b'.' if frac.is_none() => frac = Some(i),
            _ => return None,
        }
        if count > 15 {
            return None;
        }
    }
    let point = frac?;
    let decimals = digits.len() - point - 1;
    if digits.len() == 1 || decimals >= POW10.len() {
        return None;
    }
    let v = m as f64 / POW10[decimals];
    Some(if neg { -v } else { v })
}

/// Classify and convert one field's text (already trimmed of blanks). The common
/// cases (blank, a plain integer, a plain decimal) are decided inline; the rest go
/// to the general grammar.
#[inline(always)]
pub fn parse_value(text: &str) -> Value<'_> {
    let bytes = text.as_bytes();
    if bytes.is_empty() {
        return Value::Blank;
    }
    // Most fields are plain integers (ids, node numbers): read them directly.
    if bytes.len() <= 18 && bytes.iter().all(u8::is_ascii_digit) {
        let v = bytes
            .iter()
            .fold(0i64, |acc, &b| acc * 10 + i64::from(b - b'0'));
        return Value::Int(v);
    }
    if let Some(v) = plain_decimal(bytes) {
        return Value::Real(v);
    }
    parse_value_general(text)
}

/// Everything but the common cases: words, signed integers, exponents in all of
/// Nastran's forms.
#[inline(never)]
fn parse_value_general(text: &str) -> Value<'_> {
    let bytes = text.as_bytes();
    let first = bytes[0];
    if !(first.is_ascii_digit() || first == b'.' || first == b'-' || first == b'+') {
        return Value::Text(text);
    }
    let Ok((rest, mant)) = mantissa(text) else {
        return Value::Text(text);
    };
    let has_point = mant.contains('.');
    if rest.is_empty() {
        if has_point {
            return match lexical_core::parse::<f64>(mant.as_bytes()) {
                Ok(v) => Value::Real(v),
                Err(_) => Value::Text(text),
            };
        }
        return match lexical_core::parse::<i64>(mant.as_bytes()) {
            Ok(v) => Value::Int(v),
            Err(_) => Value::Text(text),
        };
    }
    let Ok(("", (sign, digits))) = exponent(rest) else {
        return Value::Text(text);
    };
    // Rebuild as `mantissa e sign digits` on the stack for the float parser.
    let mut buf = [0u8; 64];
    let needed = mant.len() + 2 + digits.len();
    if needed > buf.len() {
        return Value::Text(text);
    }
    let mut n = 0;
    for &b in mant.as_bytes() {
        buf[n] = b;
        n += 1;
    }
    buf[n] = b'e';
    n += 1;
    if let Some(s) = sign {
        buf[n] = s as u8;
        n += 1;
    }
    for &b in digits.as_bytes() {
        buf[n] = b;
        n += 1;
    }
    match lexical_core::parse::<f64>(&buf[..n]) {
        Ok(v) => Value::Real(v),
        Err(_) => Value::Text(text),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nastran_reals() {
        let cases = [
            ("1.-3", 1e-3),
            ("1.+3", 1e3),
            (".5", 0.5),
            ("-.2E-3", -0.2e-3),
            ("1.5D3", 1500.0),
            ("1.5d-3", 1.5e-3),
            ("5.", 5.0),
            ("-1.25+2", -125.0),
            ("+3.E2", 300.0),
            ("1e3", 1000.0),
            ("7-2", 0.07),
            ("1.5", 1.5),
            ("8.313", 8.313),
            ("-12.75", -12.75),
            ("0.009999999999999998", 0.009999999999999998),
            ("-0.00295", -0.00295),
            ("123456.7890123", 123456.7890123),
            // Seventeen digits: past the fast path, through the general parser.
            ("98765432109876543.", 9.876543210987654e16),
            (".", f64::NAN),
        ];
        for (text, want) in cases {
            if want.is_nan() {
                assert_eq!(parse_value(text), Value::Text(text));
                continue;
            }
            match parse_value(text) {
                // Correctly rounded: the same double as the standard library's parse
                // of the same digits (Nastran's forms rewritten with an `e`).
                Value::Real(v) => assert!((v - want).abs() <= 1e-15 * want.abs(), "{text}: {v}"),
                other => panic!("{text}: {other:?}"),
            }
        }
    }

    #[test]
    fn integers_words_and_blanks() {
        assert_eq!(parse_value("123456"), Value::Int(123456));
        assert_eq!(parse_value("-7"), Value::Int(-7));
        assert_eq!(parse_value(""), Value::Blank);
        assert_eq!(parse_value("THRU"), Value::Text("THRU"));
        assert_eq!(parse_value("1.5x"), Value::Text("1.5x"));
        assert_eq!(parse_value("."), Value::Text("."));
        assert_eq!(parse_value("-"), Value::Text("-"));
    }
}

#[cfg(test)]
mod plain_decimal_tests {
    use super::*;

    /// The fast path gives exactly the standard library's double for every
    /// decimal it accepts (a sweep over digit counts and point positions).
    #[test]
    fn fast_path_is_exact() {
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        for _ in 0..200_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let digits = 1 + (x % 15) as usize;
            let m = x % 10u64.pow(digits as u32);
            let s = format!("{m:0digits$}");
            let point = (x >> 40) as usize % (digits + 1);
            let text = format!(
                "{}{}.{}",
                if x & 1 == 0 { "-" } else { "" },
                &s[..point],
                &s[point..]
            );
            let want: f64 = text.parse().expect("std parses it");
            assert_eq!(parse_value(&text), Value::Real(want), "{text}");
        }
    }
}
