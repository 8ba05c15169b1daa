//! One FoamFile: its header dictionary, then the body's tokens and lists, ASCII or
//! binary.
//!
//! Every polyMesh file opens with `FoamFile { version 2.0; format ascii|binary;
//! arch "LSB;label=32;scalar=64"; class ...; object ...; }`, with C and C++
//! comments anywhere in the text. A list is `N ( ... )`, or `N {value}` for N
//! equal values; in a binary file the parentheses of a list of labels or scalars
//! hold `N` raw little-endian values of the widths `arch` names (labels 32 bits and
//! scalars 64 by default, as OpenFOAM writes them). Dictionaries (`boundary`, the
//! zones) stay text in a binary file, but for their lists.
//!
//! A count read from the file is checked against the bytes left before anything
//! is allocated from it.

use meshmorph_core::FormatError;

/// How a file's lists are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    Ascii,
    Binary,
}

/// What a FoamFile's header says.
#[derive(Debug, Clone, PartialEq)]
pub struct Header {
    pub encoding: Encoding,
    pub class: String,
    pub object: String,
    /// Bytes per label and per scalar in binary lists (from `arch`).
    pub label_bytes: usize,
    pub scalar_bytes: usize,
}

/// A token of the text parts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Token<'a> {
    /// A word or number.
    Word(&'a [u8]),
    /// A quoted string, without its quotes.
    Str(&'a [u8]),
    /// One of `( ) { } ; [ ]`.
    Punct(u8),
}

impl Token<'_> {
    pub fn describe(&self) -> String {
        match self {
            Token::Word(w) | Token::Str(w) => format!("{:?}", String::from_utf8_lossy(w)),
            Token::Punct(c) => format!("'{}'", *c as char),
        }
    }
}

/// A cursor over a FoamFile's bytes.
pub struct Lexer<'a> {
    data: &'a [u8],
    pos: usize,
    /// What the file is, for errors (`faces`, `boundary`).
    what: &'static str,
}

/// One binary label of its width (1, 4 or 8 bytes, little-endian).
fn binary_label(c: &[u8]) -> i64 {
    match c.len() {
        1 => c[0] as i64,
        8 => i64::from_le_bytes(c.try_into().unwrap_or([0; 8])),
        _ => i32::from_le_bytes(c.try_into().unwrap_or([0; 4])) as i64,
    }
}

impl<'a> Lexer<'a> {
    pub fn new(data: &'a [u8], what: &'static str) -> Lexer<'a> {
        Lexer { data, pos: 0, what }
    }

    pub fn position(&self) -> usize {
        self.pos
    }

    /// A parse error at the current position, by line.
    pub fn error(&self, message: impl Into<String>) -> FormatError {
        self.error_at(self.pos, message)
    }

    pub fn error_at(&self, pos: usize, message: impl Into<String>) -> FormatError {
        FormatError::at_line(self.line_at(pos), Some(self.what.to_string()), message)
    }

    /// The 1-based line of byte `pos` (a count of the newlines before it: for
    /// errors and the few places a later check must point back to).
    pub fn line_at(&self, pos: usize) -> u64 {
        let end = pos.min(self.data.len());
        1 + self.data[..end].iter().filter(|&&b| b == b'\n').count() as u64
    }

    /// Skip white space and comments.
    pub fn skip_space(&mut self) {
        loop {
            while self.pos < self.data.len() && self.data[self.pos].is_ascii_whitespace() {
                self.pos += 1;
            }
            let rest = &self.data[self.pos..];
            if rest.starts_with(b"//") {
                self.pos += rest.iter().position(|&b| b == b'\n').unwrap_or(rest.len());
            } else if rest.starts_with(b"/*") {
                self.pos += rest
                    .windows(2)
                    .position(|w| w == b"*/")
                    .map_or(rest.len(), |p| p + 2);
            } else {
                return;
            }
        }
    }

    /// The next token, `None` at the end.
    pub fn next_token(&mut self) -> Result<Option<Token<'a>>, FormatError> {
        self.skip_space();
        let Some(&c) = self.data.get(self.pos) else {
            return Ok(None);
        };
        match c {
            b'(' | b')' | b'{' | b'}' | b';' | b'[' | b']' => {
                self.pos += 1;
                Ok(Some(Token::Punct(c)))
            }
            b'"' => {
                let start = self.pos + 1;
                let len = self.data[start..]
                    .iter()
                    .position(|&b| b == b'"')
                    .ok_or_else(|| self.error("a string without its closing quote"))?;
                self.pos = start + len + 1;
                Ok(Some(Token::Str(&self.data[start..start + len])))
            }
            _ => {
                let start = self.pos;
                while self.pos < self.data.len() {
                    let b = self.data[self.pos];
                    if b.is_ascii_whitespace() || b"(){};[]\"".contains(&b) {
                        break;
                    }
                    // `List<label>` is one word; `/` starts a comment only as `//`
                    // or `/*`.
                    if b == b'/' && matches!(self.data.get(self.pos + 1), Some(b'/' | b'*')) {
                        break;
                    }
                    self.pos += 1;
                }
                Ok(Some(Token::Word(&self.data[start..self.pos])))
            }
        }
    }

    /// The next token, which must be there.
    pub fn expect_token(&mut self, wanted: &str) -> Result<Token<'a>, FormatError> {
        self.next_token()?
            .ok_or_else(|| self.error(format!("the file ends where {wanted} should be")))
    }

    /// The punctuation `c` next (its description formatted only on an error: this
    /// runs twice per face and per point).
    pub fn expect_punct(&mut self, c: u8) -> Result<(), FormatError> {
        let at = self.pos;
        match self.next_token()? {
            Some(Token::Punct(p)) if p == c => Ok(()),
            Some(t) => Err(self.error_at(
                at,
                format!("expected '{}', found {}", c as char, t.describe()),
            )),
            None => Err(self.error(format!("the file ends where '{}' should be", c as char))),
        }
    }

    /// A non-negative integer (a count or a label).
    pub fn expect_count(&mut self, wanted: &str) -> Result<usize, FormatError> {
        let at = self.pos;
        match self.expect_token(wanted)? {
            Token::Word(w) => lexical_core::parse::<u64>(w)
                .ok()
                .and_then(|n| usize::try_from(n).ok())
                .ok_or_else(|| {
                    self.error_at(
                        at,
                        format!("expected {wanted}, found {:?}", String::from_utf8_lossy(w)),
                    )
                }),
            t => Err(self.error_at(at, format!("expected {wanted}, found {}", t.describe()))),
        }
    }

    /// Fail when `count` items of at least `min_bytes` each cannot fit in what is
    /// left of the file.
    fn check_fits(&self, count: usize, min_bytes: usize) -> Result<(), FormatError> {
        let left = self.data.len().saturating_sub(self.pos);
        if count.saturating_mul(min_bytes) > left {
            return Err(self.error(format!(
                "a list of {count} entries, more than the {left} bytes left can hold"
            )));
        }
        Ok(())
    }

    /// The raw bytes of a binary list body of `count` values of `width` bytes,
    /// between its parentheses.
    fn binary_body(&mut self, count: usize, width: usize) -> Result<&'a [u8], FormatError> {
        self.skip_space();
        self.expect_punct(b'(')?;
        self.check_fits(count, width)?;
        let start = self.pos;
        self.pos += count * width;
        let body = &self.data[start..self.pos];
        self.expect_punct(b')')?;
        Ok(body)
    }

    /// Skip a binary list body of `count` values of `width` bytes.
    pub fn skip_raw_list(&mut self, count: usize, width: usize) -> Result<(), FormatError> {
        self.binary_body(count, width).map(|_| ())
    }

    /// A list of labels after its count: `( ... )` or `{v}`, binary as `header` says.
    pub fn label_list(&mut self, header: &Header, count: usize) -> Result<Vec<i64>, FormatError> {
        let mut out = Vec::new();
        self.each_label(header, count, |_, v| {
            out.push(v);
            Ok(())
        })?;
        Ok(out)
    }

    /// Labels appended to `out` as `u32` (OpenFOAM's own are 32-bit by default; a
    /// 64-bit file's labels must still fit): [`Lexer::label_list`] without a list
    /// of its own, for the million lists of a `faces` file.
    pub fn label_list_u32(
        &mut self,
        header: &Header,
        count: usize,
        what: &str,
        out: &mut Vec<u32>,
    ) -> Result<(), FormatError> {
        out.reserve(count.min(self.data.len() - self.pos));
        self.each_label(header, count, |lx, v| {
            let v = u32::try_from(v)
                .map_err(|_| lx.error(format!("{what} {v} is not a label (0 to 2^32)")))?;
            out.push(v);
            Ok(())
        })
    }

    /// A label list's `count` labels, each handed to `each` as it is read: uniform
    /// (`{v}`), binary (the header's width), or ASCII in parentheses (plain digits
    /// without the tokeniser).
    fn each_label(
        &mut self,
        header: &Header,
        count: usize,
        mut each: impl FnMut(&Lexer<'a>, i64) -> Result<(), FormatError>,
    ) -> Result<(), FormatError> {
        self.skip_space();
        if self.data.get(self.pos) == Some(&b'{') {
            self.pos += 1;
            let v = self.label("a label")?;
            self.expect_punct(b'}')?;
            self.check_fits(count / 64, 1)?;
            for _ in 0..count {
                each(self, v)?;
            }
            return Ok(());
        }
        if header.encoding == Encoding::Binary {
            let w = header.label_bytes;
            let body = self.binary_body(count, w)?;
            for c in body.chunks_exact(w) {
                each(self, binary_label(c))?;
            }
            return Ok(());
        }
        self.expect_punct(b'(')?;
        self.check_fits(count, 2)?;
        for _ in 0..count {
            let v = match self.digits() {
                Some(v) => v,
                None => self.label("a label")?,
            };
            each(self, v)?;
        }
        self.expect_punct(b')')
    }

    /// A label of plain digits ending as a word ends, read without the tokeniser;
    /// `None` (nothing read) for anything else, which [`Lexer::label`] then reads.
    fn digits(&mut self) -> Option<i64> {
        self.skip_space();
        let start = self.pos;
        let mut v: i64 = 0;
        while let Some(&b) = self.data.get(self.pos) {
            if !b.is_ascii_digit() {
                break;
            }
            v = v.checked_mul(10)?.checked_add(i64::from(b - b'0'))?;
            self.pos += 1;
        }
        let ends = match self.data.get(self.pos) {
            None => true,
            Some(&b) => b.is_ascii_whitespace() || b"(){};[]\"".contains(&b),
        };
        if self.pos == start || !ends {
            self.pos = start;
            return None;
        }
        Some(v)
    }

    /// One integer.
    pub fn label(&mut self, wanted: &str) -> Result<i64, FormatError> {
        let at = self.pos;
        match self.expect_token(wanted)? {
            Token::Word(w) => lexical_core::parse::<i64>(w).map_err(|_| {
                self.error_at(
                    at,
                    format!("expected {wanted}, found {:?}", String::from_utf8_lossy(w)),
                )
            }),
            t => Err(self.error_at(at, format!("expected {wanted}, found {}", t.describe()))),
        }
    }

    fn scalar(&mut self) -> Result<f64, FormatError> {
        let at = self.pos;
        match self.expect_token("a coordinate")? {
            Token::Word(w) => lexical_core::parse::<f64>(w).map_err(|_| {
                self.error_at(
                    at,
                    format!(
                        "expected a coordinate, found {:?}",
                        String::from_utf8_lossy(w)
                    ),
                )
            }),
            t => Err(self.error_at(at, format!("expected a coordinate, found {}", t.describe()))),
        }
    }

    /// A list of 3-vectors after its count.
    pub fn vector_list(
        &mut self,
        header: &Header,
        count: usize,
    ) -> Result<Vec<[f64; 3]>, FormatError> {
        self.skip_space();
        if header.encoding == Encoding::Binary {
            let w = header.scalar_bytes;
            let body = self.binary_body(count, 3 * w)?;
            let scalar = |c: &[u8]| match w {
                4 => f32::from_le_bytes(c.try_into().unwrap_or([0; 4])) as f64,
                _ => f64::from_le_bytes(c.try_into().unwrap_or([0; 8])),
            };
            return Ok(body
                .chunks_exact(3 * w)
                .map(|v| [scalar(&v[..w]), scalar(&v[w..2 * w]), scalar(&v[2 * w..])])
                .collect());
        }
        self.expect_punct(b'(')?;
        self.check_fits(count, 7)?;
        let mut out = Vec::with_capacity(count);
        for _ in 0..count {
            self.expect_punct(b'(')?;
            let v = [self.scalar()?, self.scalar()?, self.scalar()?];
            self.expect_punct(b')')?;
            out.push(v);
        }
        self.expect_punct(b')')?;
        Ok(out)
    }

    /// Skip one value of a dictionary entry up to and including its `;`, nested
    /// brackets and all (an entry meshmorph does not read).
    pub fn skip_entry(&mut self) -> Result<(), FormatError> {
        let mut depth = 0usize;
        loop {
            match self.expect_token("';'")? {
                Token::Punct(b'(' | b'{' | b'[') => depth += 1,
                Token::Punct(b')' | b'}' | b']') if depth > 0 => depth -= 1,
                Token::Punct(b'}') => return Err(self.error("a '}' where an entry should end")),
                Token::Punct(b';') if depth == 0 => return Ok(()),
                _ => {}
            }
        }
    }
}

/// Read the `FoamFile` header and leave `lexer` just after it.
pub fn header(lexer: &mut Lexer<'_>) -> Result<Header, FormatError> {
    match lexer.next_token()? {
        Some(Token::Word(b"FoamFile")) => {}
        Some(t) => {
            return Err(lexer.error(format!(
                "expected the FoamFile header, found {}",
                t.describe()
            )))
        }
        None => return Err(lexer.error("an empty file: expected the FoamFile header")),
    }
    lexer.expect_punct(b'{')?;
    let mut header = Header {
        encoding: Encoding::Ascii,
        class: String::new(),
        object: String::new(),
        label_bytes: 4,
        scalar_bytes: 8,
    };
    loop {
        let key = match lexer.expect_token("a header entry or '}'")? {
            Token::Punct(b'}') => break,
            Token::Word(w) => w,
            t => {
                return Err(lexer.error(format!("expected a header entry, found {}", t.describe())))
            }
        };
        let at = lexer.position();
        let value = match lexer.expect_token("a header value")? {
            Token::Word(v) | Token::Str(v) => String::from_utf8_lossy(v).into_owned(),
            t => {
                return Err(lexer.error_at(at, format!("expected a value, found {}", t.describe())))
            }
        };
        lexer.expect_punct(b';')?;
        match key {
            b"format" => {
                header.encoding = match value.as_str() {
                    "ascii" => Encoding::Ascii,
                    "binary" => Encoding::Binary,
                    other => {
                        return Err(lexer
                            .error_at(at, format!("format {other:?}: expected ascii or binary")))
                    }
                }
            }
            b"class" => header.class = value,
            b"object" => header.object = value,
            b"arch" => {
                for part in value.split(';') {
                    let width = |v: &str| match v {
                        "32" => Some(4),
                        "64" => Some(8),
                        _ => None,
                    };
                    let bad = || lexer.error_at(at, format!("arch {value:?}: widths are 32 or 64"));
                    if let Some(v) = part.strip_prefix("label=") {
                        header.label_bytes = width(v).ok_or_else(bad)?;
                    } else if let Some(v) = part.strip_prefix("scalar=") {
                        header.scalar_bytes = width(v).ok_or_else(bad)?;
                    } else if part == "MSB" {
                        return Err(lexer.error_at(at, "a big-endian (MSB) file: not read"));
                    }
                }
            }
            _ => {}
        }
    }
    Ok(header)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ascii_lists_and_comments() {
        let text = b"/* banner */ FoamFile { format ascii; class labelList; object owner; }\n\
                     // a comment\n4 ( 0 1 /* mid */ 1 2 )\n3{7}";
        let mut lexer = Lexer::new(text, "owner");
        let h = header(&mut lexer).expect("a header");
        assert_eq!(
            (h.class.as_str(), h.encoding),
            ("labelList", Encoding::Ascii)
        );
        let n = lexer.expect_count("a count").expect("4");
        assert_eq!(lexer.label_list(&h, n).expect("labels"), vec![0, 1, 1, 2]);
        let n = lexer.expect_count("a count").expect("3");
        assert_eq!(lexer.label_list(&h, n).expect("uniform"), vec![7, 7, 7]);
    }

    #[test]
    fn binary_labels_and_a_count_too_large() {
        let mut data =
            b"FoamFile { format binary; arch \"LSB;label=32;scalar=64\"; class labelList; }\n2\n("
                .to_vec();
        data.extend(5i32.to_le_bytes());
        data.extend(9i32.to_le_bytes());
        data.extend(b")\n");
        let mut lexer = Lexer::new(&data, "owner");
        let h = header(&mut lexer).expect("a header");
        let n = lexer.expect_count("a count").expect("2");
        assert_eq!(lexer.label_list(&h, n).expect("labels"), vec![5, 9]);
        let huge = b"FoamFile { format binary; }\n999999999999\n(";
        let mut lexer = Lexer::new(huge, "owner");
        let h = header(&mut lexer).expect("a header");
        let n = lexer.expect_count("a count").expect("a count");
        let e = lexer.label_list(&h, n).expect_err("too large");
        assert!(e.to_string().contains("more than the"), "{e}");
    }
}
