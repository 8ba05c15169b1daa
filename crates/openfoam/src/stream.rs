//! The four large polyMesh files (`points`, `faces`, `owner`, `neighbour`) read
//! from the file in blocks, straight into their arrays.
//!
//! The header and the few tokens between lists are lexed from the block at hand
//! by [`Lexer`]; a binary list's body is read into its array's own memory; an
//! ASCII body is parsed from a block of [`BLOCK`] bytes refilled as it is used.
//! Nothing holds the file whole, so a read's peak is its arrays (the 60-90 MB
//! `faces` file of a million cells is not held beside the 60 MB of faces it
//! makes). This is the hot path only: anything it does not expect (a comment
//! inside a list, a uniform list, a count the file cannot hold, a label out of
//! range, an I/O error) gives `None`, and the caller reads the file whole through
//! [`Lexer`], whose errors name the line.

use std::fs::File;
use std::io::Read;
use std::path::Path;

use crate::foamfile::{header, Encoding, Header, Lexer};

/// Bytes read from the file at a time for the text between lists and ASCII bodies.
pub const BLOCK: usize = 4 << 20;

/// The window [`Lexer`] gets for a header or the tokens between lists: a header
/// longer than this is read the whole-file way.
const WINDOW: usize = 64 << 10;

/// A file read forwards in blocks.
struct Blocks {
    file: File,
    buf: Vec<u8>,
    start: usize,
    end: usize,
    eof: bool,
    /// Bytes of the file not yet in `buf`.
    unread: u64,
    block: usize,
}

impl Blocks {
    fn open(path: &Path, block: usize) -> Option<Blocks> {
        let file = meshmorph_core::files::open_format_input(path).ok()?;
        let unread = file.metadata().ok()?.len();
        Some(Blocks {
            file,
            buf: vec![0; block.max(64)],
            start: 0,
            end: 0,
            eof: false,
            unread,
            block,
        })
    }

    /// At least `n` bytes at hand (fewer only at the end of the file).
    #[inline]
    fn want(&mut self, n: usize) -> Option<&[u8]> {
        if self.end - self.start < n && !self.eof {
            self.buf.copy_within(self.start..self.end, 0);
            self.end -= self.start;
            self.start = 0;
            if self.buf.len() < n {
                self.buf.resize(n, 0);
            }
            while self.end < n.max(self.block.min(self.buf.len())) && !self.eof {
                let got = self.file.read(&mut self.buf[self.end..]).ok()?;
                self.eof = got == 0;
                self.end += got;
                self.unread = self.unread.saturating_sub(got as u64);
            }
        }
        Some(&self.buf[self.start..self.end])
    }

    /// Whether `count` items of at least `bytes` each fit in what is left of the
    /// file: a count read from it is checked so before anything is allocated.
    fn holds(&self, count: usize, bytes: usize) -> bool {
        let left = (self.end - self.start) as u64 + self.unread;
        (count as u64).saturating_mul(bytes as u64) <= left
    }

    /// The text from here to the end of the window (also handed over as bytes),
    /// lexed by `body`, and consumed as far as it read.
    fn lex<T>(&mut self, body: impl FnOnce(&mut Lexer<'_>, &[u8]) -> Option<T>) -> Option<T> {
        let eof = {
            self.want(WINDOW)?;
            self.eof
        };
        let window = &self.buf[self.start..self.end];
        let mut lx = Lexer::new(window, "");
        let out = body(&mut lx, window)?;
        // Tokens cut off at the window's end would lex wrong: the window is
        // either the rest of the file or well past what a list's lead-in needs.
        let used = lx.position();
        if used >= window.len() && !eof {
            return None;
        }
        self.start += used;
        Some(out)
    }

    /// Fill `dst` from the file: what is at hand, then straight from the file.
    fn read_into(&mut self, dst: &mut [u8]) -> Option<()> {
        let n = dst.len().min(self.end - self.start);
        dst[..n].copy_from_slice(&self.buf[self.start..self.start + n]);
        self.start += n;
        if n < dst.len() {
            self.file.read_exact(&mut dst[n..]).ok()?;
            self.unread = self.unread.checked_sub((dst.len() - n) as u64)?;
        }
        Some(())
    }

    fn punct(&mut self, c: u8) -> Option<()> {
        self.items(1, |cur| cur.punct(c))
    }

    /// `count` items, each parsed by `item` from the block at hand; an item cut off
    /// by the block's end is parsed again from its start once the block is
    /// refilled (`item` undoes what it pushed when it gives [`Short::More`]).
    fn items(
        &mut self,
        count: usize,
        mut item: impl FnMut(&mut Cursor<'_>) -> Parsed<()>,
    ) -> Option<()> {
        let mut left = count;
        let mut want = self.block.clamp(16, 4096);
        while left > 0 {
            self.want(want)?;
            let mut cur = Cursor {
                text: &self.buf[self.start..self.end],
                at: 0,
                eof: self.eof,
            };
            let mut done = 0;
            while left > 0 {
                match item(&mut cur) {
                    Ok(()) => {
                        left -= 1;
                        done = cur.at;
                    }
                    Err(Short::More) => break,
                    Err(Short::Bad) => return None,
                }
            }
            if left > 0 && done == 0 {
                // An item longer than the block: a larger one, up to the file.
                if self.eof {
                    return None;
                }
                want = want.saturating_mul(2);
            }
            self.start += done;
        }
        Some(())
    }
}

/// Why an item's parse stopped: the block ended inside it, or it is not what the
/// stream reads (the whole-file read takes over).
enum Short {
    More,
    Bad,
}

type Parsed<T> = Result<T, Short>;

/// The bytes that end a word: white space and `(){};[]"/`.
const ENDS_WORD: [bool; 256] = {
    let mut table = [false; 256];
    let ends = b" \t\n\r\x0c(){};[]\"/";
    let mut i = 0;
    while i < ends.len() {
        table[ends[i] as usize] = true;
        i += 1;
    }
    table
};

/// A position in the block at hand.
struct Cursor<'a> {
    text: &'a [u8],
    at: usize,
    /// Whether the block ends the file (else its end may cut a token).
    eof: bool,
}

impl Cursor<'_> {
    fn short(&self) -> Short {
        if self.eof {
            Short::Bad
        } else {
            Short::More
        }
    }

    #[inline]
    fn space(&mut self) -> Parsed<()> {
        while let Some(b) = self.text.get(self.at) {
            if !b.is_ascii_whitespace() {
                return Ok(());
            }
            self.at += 1;
        }
        Err(self.short())
    }

    #[inline]
    fn punct(&mut self, c: u8) -> Parsed<()> {
        self.space()?;
        if self.text[self.at] != c {
            return Err(Short::Bad);
        }
        self.at += 1;
        Ok(())
    }

    /// Where the token at `at` ends, or [`Short::More`] at the block's end.
    #[inline]
    fn token_end(&self) -> Parsed<usize> {
        let mut end = self.at;
        while let Some(&b) = self.text.get(end) {
            if ENDS_WORD[b as usize] {
                return Ok(end);
            }
            end += 1;
        }
        match self.eof {
            true => Ok(end),
            false => Err(Short::More),
        }
    }

    /// A label of plain digits (a sign, a comment or a word is the whole-file
    /// read's to judge).
    #[inline]
    fn label(&mut self) -> Parsed<u32> {
        self.space()?;
        let mut v: u64 = 0;
        let start = self.at;
        let mut end = start;
        while let Some(&d) = self.text.get(end) {
            if !d.is_ascii_digit() {
                break;
            }
            v = v * 10 + u64::from(d - b'0');
            end += 1;
            if end - start > 10 {
                return Err(Short::Bad);
            }
        }
        match self.text.get(end) {
            None if !self.eof => return Err(Short::More),
            Some(&b) if !ENDS_WORD[b as usize] || b == b'/' => return Err(Short::Bad),
            _ => {}
        }
        if end == start {
            return Err(Short::Bad);
        }
        self.at = end;
        u32::try_from(v).map_err(|_| Short::Bad)
    }

    #[inline]
    fn scalar(&mut self) -> Parsed<f64> {
        self.space()?;
        let end = self.token_end()?;
        let v = lexical_core::parse::<f64>(&self.text[self.at..end]).map_err(|_| Short::Bad)?;
        self.at = end;
        Ok(v)
    }
}

/// A list's lead-in: the file's header (first), then `N (`. The count is checked
/// against the bytes left (`min_bytes` each) before anything is allocated.
fn lead_in(
    blocks: &mut Blocks,
    with_header: bool,
    min_bytes: usize,
) -> Option<(Option<Header>, usize)> {
    let (h, count) = blocks.lex(|lx, _| {
        let h = if with_header {
            Some(header(lx).ok()?)
        } else {
            None
        };
        lx.skip_space();
        let count = lx.expect_count("").ok()?;
        lx.expect_punct(b'(').ok()?;
        Some((h, count))
    })?;
    blocks.holds(count, min_bytes).then_some((h, count))
}

/// The fewest bytes a label takes in the file: its width in binary, a digit and a
/// space in ASCII.
fn label_bytes(h: &Header) -> usize {
    match h.encoding {
        Encoding::Binary => h.label_bytes,
        Encoding::Ascii => 2,
    }
}

/// A label list's body after its `(`, and its `)`.
fn label_body(blocks: &mut Blocks, h: &Header, count: usize, out: &mut Vec<u32>) -> Option<()> {
    out.try_reserve_exact(count).ok()?;
    if h.encoding == Encoding::Binary {
        let from = out.len();
        if h.label_bytes == 4 {
            out.resize(from + count, 0);
            blocks.read_into(bytemuck::cast_slice_mut(&mut out[from..]))?;
            for v in &mut out[from..] {
                *v = u32::from_le(*v);
            }
            // A negative 32-bit label.
            if out[from..].iter().any(|&v| v > i32::MAX as u32) {
                return None;
            }
        } else {
            let mut raw = [0u8; 8];
            for _ in 0..count {
                blocks.read_into(&mut raw)?;
                out.push(u32::try_from(i64::from_le_bytes(raw)).ok()?);
            }
        }
    } else {
        blocks.items(count, |cur| {
            out.push(cur.label()?);
            Ok(())
        })?;
    }
    blocks.punct(b')')
}

/// `owner` or `neighbour`: the labels, and the line their count is on.
pub fn labels(path: &Path, block: usize) -> Option<(Vec<u32>, u64)> {
    let mut blocks = Blocks::open(path, block)?;
    let (h, count, line) = blocks.lex(|lx, _| {
        let h = header(lx).ok()?;
        lx.skip_space();
        let line = lx.line_at(lx.position());
        let count = lx.expect_count("").ok()?;
        Some((h, count, line))
    })?;
    if !blocks.holds(count, label_bytes(&h)) {
        return None;
    }
    blocks.punct(b'(')?;
    let mut out = Vec::new();
    label_body(&mut blocks, &h, count, &mut out)?;
    Some((out, line))
}

/// `faces`: a `faceCompactList` (offsets, then labels) or an ASCII `faceList`.
pub fn faces(path: &Path, npoints: usize, block: usize) -> Option<(Vec<usize>, Vec<u32>)> {
    let (offsets, nodes) = face_lists(path, block)?;
    let fits = crate::read::offsets_fit(&offsets, nodes.len())
        && nodes.iter().all(|&p| (p as usize) < npoints);
    fits.then_some((offsets, nodes))
}

fn face_lists(path: &Path, block: usize) -> Option<(Vec<usize>, Vec<u32>)> {
    let mut blocks = Blocks::open(path, block)?;
    let (h, count) = lead_in(&mut blocks, true, 1)?;
    let h = h?;
    if h.class == "faceCompactList" {
        let mut offsets = Vec::new();
        let min = label_bytes(&h);
        if !blocks.holds(count, min) {
            return None;
        }
        label_body(&mut blocks, &h, count, &mut offsets)?;
        let (_, m) = lead_in(&mut blocks, false, min)?;
        let mut nodes = Vec::new();
        label_body(&mut blocks, &h, m, &mut nodes)?;
        let offsets: Vec<usize> = offsets.into_iter().map(|o| o as usize).collect();
        return Some((offsets, nodes));
    }
    if h.encoding == Encoding::Binary || !blocks.holds(count, 8) {
        return None;
    }
    let mut offsets = Vec::with_capacity(count + 1);
    offsets.push(0);
    let mut nodes = Vec::with_capacity(count * 4);
    blocks.items(count, |cur| {
        let mark = nodes.len();
        let mut face = || {
            let k = cur.label()?;
            if k < 3 {
                return Err(Short::Bad);
            }
            cur.punct(b'(')?;
            for _ in 0..k {
                nodes.push(cur.label()?);
            }
            cur.punct(b')')
        };
        let read = face();
        match read {
            Ok(()) => offsets.push(nodes.len()),
            Err(_) => nodes.truncate(mark),
        }
        read
    })?;
    blocks.punct(b')')?;
    Some((offsets, nodes))
}

/// The points, the header, and the text before the count and after the list.
pub type PointsRead = (Vec<[f64; 3]>, Header, Vec<u8>, Vec<u8>);

/// `points`: the points, the header, and the bytes before the count and after the
/// list (as the whole-file read keeps them, for a rewrite in place).
pub fn points(path: &Path, block: usize) -> Option<PointsRead> {
    let mut blocks = Blocks::open(path, block)?;
    let (h, prefix) = blocks.lex(|lx, text| {
        let h = header(lx).ok()?;
        lx.skip_space();
        Some((h, text[..lx.position()].to_vec()))
    })?;
    let (_, count) = lead_in(&mut blocks, false, 1)?;
    let mut points = Vec::new();
    if h.encoding == Encoding::Binary {
        let w = h.scalar_bytes;
        if !blocks.holds(count, 3 * w) {
            return None;
        }
        points.try_reserve_exact(count).ok()?;
        if w == 8 {
            points.resize(count, [0.0; 3]);
            blocks.read_into(bytemuck::cast_slice_mut(&mut points))?;
            if cfg!(target_endian = "big") {
                for v in points.iter_mut().flatten() {
                    *v = f64::from_bits(u64::from_le(f64::to_bits(*v)));
                }
            }
        } else {
            let mut raw = [0u8; 12];
            for _ in 0..count {
                blocks.read_into(&mut raw)?;
                let x = |i: usize| {
                    f32::from_le_bytes([raw[i], raw[i + 1], raw[i + 2], raw[i + 3]]) as f64
                };
                points.push([x(0), x(4), x(8)]);
            }
        }
    } else {
        if !blocks.holds(count, 7) {
            return None;
        }
        points.try_reserve_exact(count).ok()?;
        blocks.items(count, |cur| {
            cur.punct(b'(')?;
            let v = [cur.scalar()?, cur.scalar()?, cur.scalar()?];
            cur.punct(b')')?;
            points.push(v);
            Ok(())
        })?;
    }
    blocks.punct(b')')?;
    // What follows the list (a comment line, as OpenFOAM writes it), kept.
    let suffix = blocks.want(WINDOW + 1)?;
    if suffix.len() > WINDOW {
        return None;
    }
    Some((points, h, prefix, suffix.to_vec()))
}
