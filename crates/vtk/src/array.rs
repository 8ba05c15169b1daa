//! Typed data arrays: VTK's scalar types, byte order, and the binary encodings of
//! XML files (base64 with its byte-count header, zlib-compressed blocks).
//!
//! Compressed blocks are inflated by libdeflate (the `libdeflater` crate), not by
//! flate2 which writes them: each block's size is in the header, so the whole-buffer
//! decoder fits, and with it `meshmorph.read` of pyvista's compressed million-cell
//! VTU (`scripts/bench_python.py`'s) took 0.040 s where flate2's zlib-rs took
//! 0.044-0.050 (medians of 15 reads in one interpreter, three interleaved runs).

use rayon::prelude::*;

/// VTK's scalar types.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    I64,
    U64,
    F32,
    F64,
}

impl Scalar {
    /// From an XML `type` attribute or a legacy type word.
    pub fn parse(name: &str) -> Option<Scalar> {
        Some(match name.to_ascii_lowercase().as_str() {
            "int8" | "char" | "signed_char" | "vtktypeint8" => Scalar::I8,
            "uint8" | "unsigned_char" | "bit" | "vtktypeuint8" => Scalar::U8,
            "int16" | "short" | "vtktypeint16" => Scalar::I16,
            "uint16" | "unsigned_short" | "vtktypeuint16" => Scalar::U16,
            "int32" | "int" | "vtktypeint32" => Scalar::I32,
            "uint32" | "unsigned_int" | "vtktypeuint32" => Scalar::U32,
            "int64" | "long" | "vtktypeint64" | "vtkidtype" | "long_long" => Scalar::I64,
            "uint64" | "unsigned_long" | "vtktypeuint64" | "unsigned_long_long" => Scalar::U64,
            "float32" | "float" => Scalar::F32,
            "float64" | "double" => Scalar::F64,
            _ => return None,
        })
    }

    pub fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::I64 | Scalar::U64 | Scalar::F64 => 8,
        }
    }

    pub fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }

    pub fn xml_name(self) -> &'static str {
        match self {
            Scalar::I8 => "Int8",
            Scalar::U8 => "UInt8",
            Scalar::I16 => "Int16",
            Scalar::U16 => "UInt16",
            Scalar::I32 => "Int32",
            Scalar::U32 => "UInt32",
            Scalar::I64 => "Int64",
            Scalar::U64 => "UInt64",
            Scalar::F32 => "Float32",
            Scalar::F64 => "Float64",
        }
    }
}

/// Decoded values: floats as `f64`, integers as `i64`.
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    F64(Vec<f64>),
    I64(Vec<i64>),
}

impl Values {
    pub fn len(&self) -> usize {
        match self {
            Values::F64(v) => v.len(),
            Values::I64(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn into_f64(self) -> Vec<f64> {
        match self {
            Values::F64(v) => v,
            Values::I64(v) => v.into_iter().map(|x| x as f64).collect(),
        }
    }

    /// Integers; floats must be whole numbers.
    pub fn into_i64(self) -> Option<Vec<i64>> {
        match self {
            Values::I64(v) => Some(v),
            Values::F64(v) => v
                .into_iter()
                .map(|x| (x.fract() == 0.0 && x.abs() < 9.2e18).then_some(x as i64))
                .collect(),
        }
    }
}

/// Decode `count` values of `scalar` from raw bytes.
pub fn decode_raw(bytes: &[u8], scalar: Scalar, big_endian: bool, count: usize) -> Option<Values> {
    let size = scalar.size();
    let bytes = bytes.get(..count.checked_mul(size)?)?;
    macro_rules! ints {
        ($t:ty) => {{
            Values::I64(
                bytes
                    .chunks_exact(size)
                    .map(|c| {
                        let a: [u8; std::mem::size_of::<$t>()] = c.try_into().unwrap_or_default();
                        (if big_endian {
                            <$t>::from_be_bytes(a)
                        } else {
                            <$t>::from_le_bytes(a)
                        }) as i64
                    })
                    .collect(),
            )
        }};
    }
    Some(match scalar {
        Scalar::I8 => ints!(i8),
        Scalar::U8 => ints!(u8),
        Scalar::I16 => ints!(i16),
        Scalar::U16 => ints!(u16),
        Scalar::I32 => ints!(i32),
        Scalar::U32 => ints!(u32),
        Scalar::I64 => ints!(i64),
        Scalar::U64 => ints!(u64),
        Scalar::F32 => Values::F64(
            bytes
                .chunks_exact(4)
                .map(|c| {
                    let a: [u8; 4] = c.try_into().unwrap_or_default();
                    (if big_endian {
                        f32::from_be_bytes(a)
                    } else {
                        f32::from_le_bytes(a)
                    }) as f64
                })
                .collect(),
        ),
        Scalar::F64 => Values::F64(
            bytes
                .chunks_exact(8)
                .map(|c| {
                    let a: [u8; 8] = c.try_into().unwrap_or_default();
                    if big_endian {
                        f64::from_be_bytes(a)
                    } else {
                        f64::from_le_bytes(a)
                    }
                })
                .collect(),
        ),
    })
}

/// Decode base64 that may be several streams one after another (VTK encodes the
/// header and the data of a compressed array separately): split after each run of
/// padding and decode the parts in turn. Whitespace is ignored.
///
/// Decoded by `base64-simd` (SIMD, chosen at run time), a large stream in slices of
/// whole quads on every core: the base64 of a million-cell mesh's connectivity is most
/// of what reading its inline VTU costs.
pub fn decode_base64(text: &[u8]) -> Result<Vec<u8>, String> {
    let text = text.trim_ascii();
    // One stream and no inner whitespace (meshmorph's and meshio's uncompressed
    // arrays), tried first: the text is read once. A header stream of its own (VTK's
    // writers, compressed arrays) shows as padding near the start.
    let head = &text[..text.len().min(1 << 16).saturating_sub(2)];
    if memchr::memchr(b'=', head).is_none() {
        let mut out = zeroed::<u8>(decoded_len(text))?;
        if decode_stream(text, &mut out).is_ok() {
            return Ok(out);
        }
    }
    // Whitespace only around the data (as VTK and meshmorph write it): no copy.
    let inner_space = memchr::memchr3(b' ', b'\n', b'\r', text).is_some()
        || memchr::memchr(b'\t', text).is_some();
    let clean: std::borrow::Cow<[u8]> = if inner_space {
        std::borrow::Cow::Owned(
            text.iter()
                .copied()
                .filter(|b| !b.is_ascii_whitespace())
                .collect(),
        )
    } else {
        std::borrow::Cow::Borrowed(text)
    };
    // Each run of padding ends one stream.
    let mut streams = Vec::new();
    let mut start = 0;
    while let Some(i) = memchr::memchr(b'=', &clean[start..]).map(|i| start + i) {
        let mut end = i;
        while end < clean.len() && clean[end] == b'=' {
            end += 1;
        }
        streams.push(&clean[start..end]);
        start = end;
    }
    if start < clean.len() {
        streams.push(&clean[start..]);
    }
    let sizes: Vec<usize> = streams.iter().map(|s| decoded_len(s)).collect();
    let mut out = zeroed::<u8>(sizes.iter().sum())?;
    let mut rest = out.as_mut_slice();
    for (stream, &size) in streams.iter().zip(&sizes) {
        let (dst, tail) = rest.split_at_mut(size);
        decode_stream(stream, dst).map_err(|e| format!("bad base64: {e}"))?;
        rest = tail;
    }
    Ok(out)
}

/// The bytes a base64 stream decodes to (an upper bound when it is malformed, which
/// its decoding then reports).
fn decoded_len(stream: &[u8]) -> usize {
    let pad = stream
        .iter()
        .rev()
        .take(2)
        .take_while(|&&b| b == b'=')
        .count();
    (stream.len() / 4 * 3 + [0, 0, 1, 2][stream.len() % 4]).saturating_sub(pad)
}

/// One base64 stream into `dst` (exactly its decoded size), in parallel slices of
/// whole quads when it is large.
fn decode_stream(stream: &[u8], dst: &mut [u8]) -> Result<(), String> {
    const QUADS: usize = 1 << 18;
    let decode = |src: &[u8], dst: &mut [u8]| -> Result<(), String> {
        let n = base64_simd::STANDARD
            .decode(src, base64_simd::Out::from_slice(dst))
            .map_err(|e| e.to_string())?
            .len();
        if n == dst.len() {
            Ok(())
        } else {
            Err(format!("{n} bytes where {} were expected", dst.len()))
        }
    };
    if stream.len() <= 4 * QUADS {
        return decode(stream, dst);
    }
    // Every slice but the last is whole quads without padding, so decodes alone.
    let whole = (stream.len() - 1) / (4 * QUADS) * (4 * QUADS);
    let (head, tail) = stream.split_at(whole);
    let (dst_head, dst_tail) = dst.split_at_mut(whole / 4 * 3);
    let (a, b) = rayon::join(
        || {
            head.par_chunks(4 * QUADS)
                .zip(dst_head.par_chunks_mut(3 * QUADS))
                .try_for_each(|(s, d)| decode(s, d))
        },
        || decode(tail, dst_tail),
    );
    a.and(b)
}

/// An uncompressed inline array decoded from base64 straight into a vector of `T`
/// (native byte order assumed by the caller), header read and dropped: no byte
/// buffer, no copy. `None` when the text is not the plain case (inner whitespace,
/// a count the text cannot hold, bad base64): the general path then decodes it and
/// says what is wrong.
pub fn decode_base64_as<T: bytemuck::Pod>(text: &[u8], header: Scalar) -> Option<Vec<T>> {
    let text = text.trim_ascii();
    let h = header.size();
    let groups = h.div_ceil(3);
    let head_chars = 4 * groups;
    let head = text.get(..head_chars)?;
    let mut first = [0u8; 12];
    let decoded = base64_simd::STANDARD
        .decode(head, base64_simd::Out::from_slice(&mut first[..3 * groups]))
        .ok()?
        .len();
    let n = read_header_int(&first, 0, header, false)?;
    let size = std::mem::size_of::<T>();
    let rest = &text[head_chars..];
    if n % size != 0 || n > rest.len() / 4 * 3 + 3 {
        return None;
    }
    let mut out = zeroed::<T>(n / size).ok()?;
    let bytes: &mut [u8] = bytemuck::cast_slice_mut(&mut out);
    // VTK's writers encode the header as a stream of its own (padded); meshmorph's
    // and meshio's, header and data as one, whose first quads hold data bytes too.
    // A short first quad run (padding inside the header) is no header.
    let lead = decoded.checked_sub(h)?;
    if lead > n || decoded_len(rest) != n - lead {
        return None;
    }
    bytes[..lead].copy_from_slice(&first[h..decoded]);
    decode_stream(rest, &mut bytes[lead..]).ok()?;
    Some(out)
}

fn read_header_int(bytes: &[u8], at: usize, header: Scalar, big_endian: bool) -> Option<usize> {
    let v = decode_raw(bytes.get(at..)?, header, big_endian, 1)?.into_i64()?;
    usize::try_from(*v.first()?).ok()
}

/// From the bytes of one binary array (header then data), the data bytes (borrowed
/// when uncompressed) and how many bytes were used. Handles zlib's block layout.
pub fn unpack_binary(
    bytes: &[u8],
    header: Scalar,
    big_endian: bool,
    zlib: bool,
) -> Result<(std::borrow::Cow<'_, [u8]>, usize), String> {
    let h = header.size();
    let short = || "the binary array ends before its header says".to_string();
    if !zlib {
        let n = read_header_int(bytes, 0, header, big_endian).ok_or_else(short)?;
        let data = bytes
            .get(h..h.checked_add(n).ok_or_else(short)?)
            .ok_or_else(short)?;
        return Ok((std::borrow::Cow::Borrowed(data), h + n));
    }
    let layout = zlib_layout(bytes, header, big_endian)?;
    let mut out = zeroed::<u8>(layout.total)?;
    inflate_blocks(bytes, &layout, &mut out)?;
    Ok((std::borrow::Cow::Owned(out), layout.end))
}

/// `n` zeroed values, or an error when the machine cannot hold them: a size from a
/// file's header must not abort the process. The probe reserves address space only;
/// the vector itself comes zeroed from the allocator (fresh pages, no memset).
pub(crate) fn zeroed<T: bytemuck::Pod>(n: usize) -> Result<Vec<T>, String> {
    meshmorph_core::buffer::try_zeroed(n).map_err(|_| {
        format!(
            "the array's {} bytes do not fit in memory",
            n.saturating_mul(std::mem::size_of::<T>())
        )
    })
}

/// Where a compressed array's blocks lie (VTK's zlib layout: block count, block size,
/// last block's size, then each block's compressed size).
struct ZlibLayout {
    total: usize,
    block_size: usize,
    starts: Vec<usize>,
    sizes: Vec<usize>,
    /// Where the array's bytes end.
    end: usize,
}

fn zlib_layout(bytes: &[u8], header: Scalar, big_endian: bool) -> Result<ZlibLayout, String> {
    let h = header.size();
    let short = || "the binary array ends before its header says".to_string();
    let blocks = read_header_int(bytes, 0, header, big_endian).ok_or_else(short)?;
    let block_size = read_header_int(bytes, h, header, big_endian).ok_or_else(short)?;
    let last_size = read_header_int(bytes, 2 * h, header, big_endian).ok_or_else(short)?;
    if blocks > bytes.len() / h {
        return Err(short());
    }
    let mut sizes = Vec::with_capacity(blocks);
    for b in 0..blocks {
        sizes.push(read_header_int(bytes, (3 + b) * h, header, big_endian).ok_or_else(short)?);
    }
    let at = (3 + blocks) * h;
    // Every size is the file's claim: sums that overflow are refused, not wrapped.
    let claimed =
        || "the compressed array's header claims more bytes than there can be".to_string();
    let total = if blocks == 0 {
        0
    } else {
        let last = if last_size == 0 {
            block_size
        } else {
            last_size
        };
        block_size
            .checked_mul(blocks - 1)
            .and_then(|t| t.checked_add(last))
            .ok_or_else(claimed)?
    };
    let compressed = sizes
        .iter()
        .try_fold(0usize, |sum, &size| sum.checked_add(size))
        .ok_or_else(short)?;
    let end = at.checked_add(compressed).ok_or_else(short)?;
    if end > bytes.len() {
        return Err(short());
    }
    // Each start is at most `end`, which fits.
    let starts: Vec<usize> = sizes
        .iter()
        .scan(at, |next, &size| {
            let start = *next;
            *next += size;
            Some(start)
        })
        .collect();
    // The header's total is a claim: zlib expands at most ~1032:1, so a header that
    // claims more than that of the bytes there is refused before anything is allocated.
    if total > compressed.saturating_mul(1032).saturating_add(1 << 16)
        || (blocks > 1 && block_size == 0)
    {
        return Err(format!(
            "the compressed array's header claims {total} bytes from {compressed} compressed"
        ));
    }
    let chunk = block_size.max(1);
    if total.div_ceil(chunk) != blocks && total > 0 {
        return Err(format!(
            "the compressed array has {blocks} blocks, its sizes make {}",
            total.div_ceil(chunk)
        ));
    }
    Ok(ZlibLayout {
        total,
        block_size,
        starts,
        sizes,
        end,
    })
}

/// Blocks are independent streams: inflate them in parallel, each into its own slice
/// of `out` (`layout.total` bytes). A block that inflates to other than its size is
/// an error.
fn inflate_blocks(bytes: &[u8], layout: &ZlibLayout, out: &mut [u8]) -> Result<(), String> {
    debug_assert_eq!(out.len(), layout.total);
    out.par_chunks_mut(layout.block_size.max(1))
        .zip(layout.starts.par_iter().zip(layout.sizes.par_iter()))
        // One decompressor a thread: a new one for each 32 KiB block would cost
        // an allocation and its tables each time.
        .try_for_each_init(
            libdeflater::Decompressor::new,
            |inflate, (dst, (&start, &size))| -> Result<(), String> {
                let src = &bytes[start..start + size];
                match inflate.zlib_decompress(src, dst) {
                    Ok(n) if n == dst.len() => Ok(()),
                    Ok(_) | Err(libdeflater::DecompressionError::InsufficientSpace) => {
                        Err(format!(
                            "a compressed block holds other than the {} bytes its header says",
                            dst.len()
                        ))
                    }
                    Err(libdeflater::DecompressionError::BadData) => {
                        Err("zlib: a compressed block is not valid zlib data".into())
                    }
                }
            },
        )
}

/// A compressed array's values inflated straight into a vector of `T` (native byte
/// order assumed by the caller), saving the byte buffer and its copy that
/// [`unpack_binary`] then needs: for a 100 k-cell mesh, 8.7 MB written twice.
pub fn unpack_zlib_as<T: bytemuck::Pod>(
    bytes: &[u8],
    header: Scalar,
    big_endian: bool,
) -> Result<Vec<T>, String> {
    let layout = zlib_layout(bytes, header, big_endian)?;
    let size = std::mem::size_of::<T>();
    if layout.total % size != 0 {
        return Err(format!(
            "{} bytes are not a whole number of {size}-byte values",
            layout.total
        ));
    }
    let mut out = zeroed::<T>(layout.total / size)?;
    inflate_blocks(bytes, &layout, bytemuck::cast_slice_mut(&mut out))?;
    Ok(out)
}

/// Points (three floats each) straight from binary data.
pub fn decode_points(bytes: &[u8], scalar: Scalar, big_endian: bool) -> Option<Vec<[f64; 3]>> {
    match (scalar, big_endian) {
        (Scalar::F64, false) => {
            let mut out = meshmorph_core::buffer::try_with_capacity(bytes.len() / 24).ok()?;
            bytes
                .par_chunks_exact(24)
                .map(|c| {
                    let f = |k: usize| {
                        f64::from_le_bytes(c[8 * k..8 * k + 8].try_into().unwrap_or_default())
                    };
                    [f(0), f(1), f(2)]
                })
                .collect_into_vec(&mut out);
            Some(out)
        }
        _ => {
            let v = decode_raw(bytes, scalar, big_endian, bytes.len() / scalar.size())?.into_f64();
            Some(v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
        }
    }
}

/// Non-negative integers straight from binary data (`None` if one is negative).
pub fn decode_indices(bytes: &[u8], scalar: Scalar, big_endian: bool) -> Option<Vec<usize>> {
    // Little-endian Int64 and Int32 (what VTK, meshio and meshmorph write): one
    // parallel pass into the indices, a negative value wrapping to above isize::MAX
    // (so one comparison finds it).
    macro_rules! little_endian {
        ($t:ty) => {{
            let mut out =
                meshmorph_core::buffer::try_with_capacity(bytes.len() / std::mem::size_of::<$t>())
                    .ok()?;
            bytes
                .par_chunks_exact(std::mem::size_of::<$t>())
                .map(|c| <$t>::from_le_bytes(c.try_into().unwrap_or_default()) as i64 as usize)
                .collect_into_vec(&mut out);
            no_negative(out)
        }};
    }
    match (scalar, big_endian) {
        (Scalar::I64, false) => little_endian!(i64),
        (Scalar::I32, false) => little_endian!(i32),
        _ => decode_raw(bytes, scalar, big_endian, bytes.len() / scalar.size())?
            .into_i64()?
            .into_iter()
            .map(|x| usize::try_from(x).ok())
            .collect(),
    }
}

/// Indices cast from signed values, or `None` if one was negative.
pub(crate) fn no_negative(v: Vec<usize>) -> Option<Vec<usize>> {
    let negative = v.par_iter().any(|&x| x > isize::MAX as usize);
    (!negative).then_some(v)
}

/// Header and data for one binary array, little endian, UInt64 header.
pub fn pack_binary(data: &[u8], zlib: bool) -> Vec<u8> {
    use std::io::Write;
    if !zlib {
        let mut out = Vec::with_capacity(8 + data.len());
        out.extend_from_slice(&(data.len() as u64).to_le_bytes());
        out.extend_from_slice(data);
        return out;
    }
    const BLOCK: usize = 1 << 16;
    let blocks: Vec<Vec<u8>> = data
        .chunks(BLOCK)
        .map(|c| {
            let mut e = flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::fast());
            // Writing to a Vec cannot fail.
            let _ = e.write_all(c);
            e.finish().unwrap_or_default()
        })
        .collect();
    let last = if data.is_empty() {
        0
    } else {
        (data.len() - 1) % BLOCK + 1
    };
    let mut out = Vec::new();
    for v in [blocks.len(), BLOCK, last] {
        out.extend_from_slice(&(v as u64).to_le_bytes());
    }
    for b in &blocks {
        out.extend_from_slice(&(b.len() as u64).to_le_bytes());
    }
    for b in &blocks {
        out.extend_from_slice(b);
    }
    out
}

/// Little-endian bytes of values.
pub fn f64_bytes(v: &[f64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

pub fn i64_bytes(v: &[i64]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Parse whitespace-separated ASCII numbers.
pub fn parse_ascii(text: &[u8], scalar: Scalar, count: usize) -> Result<Values, String> {
    let mut tokens = text
        .split(|b| b.is_ascii_whitespace())
        .filter(|t| !t.is_empty());
    if scalar.is_float() {
        // Every value needs at least two bytes of text: reserve no more than that.
        let mut v = Vec::with_capacity(count.min(text.len() / 2 + 1));
        // A Float32 array holds the nearest f32 to its text, as VTK reads it.
        let single = scalar == Scalar::F32;
        for _ in 0..count {
            let t = tokens.next().ok_or("fewer values than declared")?;
            let x = parse_f64(t)
                .ok_or_else(|| format!("not a number: {:?}", String::from_utf8_lossy(t)))?;
            v.push(if single { x as f32 as f64 } else { x });
        }
        Ok(Values::F64(v))
    } else {
        // Every value needs at least two bytes of text: reserve no more than that.
        let mut v = Vec::with_capacity(count.min(text.len() / 2 + 1));
        for _ in 0..count {
            let t = tokens.next().ok_or("fewer values than declared")?;
            v.push(
                lexical_core::parse::<i64>(t)
                    .map_err(|_| format!("not an integer: {:?}", String::from_utf8_lossy(t)))?,
            );
        }
        Ok(Values::I64(v))
    }
}

pub fn parse_f64(t: &[u8]) -> Option<f64> {
    lexical_core::parse::<f64>(t).ok().or_else(|| {
        let s = std::str::from_utf8(t).ok()?.to_ascii_lowercase();
        match s.as_str() {
            "nan" | "-nan" => Some(f64::NAN),
            "inf" | "infinity" => Some(f64::INFINITY),
            "-inf" | "-infinity" => Some(f64::NEG_INFINITY),
            _ => None,
        }
    })
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use base64::Engine;

    fn b64(bytes: &[u8]) -> String {
        base64::engine::general_purpose::STANDARD.encode(bytes)
    }

    /// Values, their byte-count header (`h` bytes), then base64 as one stream
    /// (meshmorph's, meshio's) and as header and data streams (VTK's).
    fn encodings(values: &[i64], h: usize) -> [String; 2] {
        let data: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let head = (data.len() as u64).to_le_bytes()[..h].to_vec();
        let mut one = head.clone();
        one.extend_from_slice(&data);
        [b64(&one), format!("{}{}", b64(&head), b64(&data))]
    }

    #[test]
    fn inline_arrays_decode_straight_into_values_in_either_layout() {
        // Large enough for the parallel slices (over 4 * 2^18 characters).
        let values: Vec<i64> = (0..200_000).map(|i| i * 7 - 3).collect();
        for (h, header) in [(4, Scalar::U32), (8, Scalar::U64)] {
            for text in encodings(&values, h) {
                let direct = decode_base64_as::<i64>(text.as_bytes(), header);
                assert_eq!(direct.as_deref(), Some(&values[..]), "header {h}");
                // The general path agrees.
                let raw = decode_base64(text.as_bytes()).unwrap();
                assert_eq!(&raw[h..], bytemuck::cast_slice::<i64, u8>(&values));
            }
        }
    }

    #[test]
    fn inline_arrays_not_in_the_plain_form_go_to_the_general_path() {
        let [one, _] = encodings(&[1, 2, 3, 4, 5], 8);
        // Wrapped lines: decoded by the general path only.
        let wrapped = format!("{}\n{}", &one[..16], &one[16..]);
        assert_eq!(
            decode_base64_as::<i64>(wrapped.as_bytes(), Scalar::U64),
            None
        );
        assert_eq!(decode_base64(wrapped.as_bytes()).unwrap().len(), 8 + 40);
        // A header claiming more than the text holds: nothing is allocated for it.
        let mut claim = (1u64 << 60).to_le_bytes().to_vec();
        claim.extend_from_slice(&[0; 40]);
        assert_eq!(
            decode_base64_as::<i64>(b64(&claim).as_bytes(), Scalar::U64),
            None
        );
        // Padding inside the header's quads: seven bytes where eight are the header.
        let short = format!("{}{}", b64(&[8, 0, 0, 0, 0, 0, 0]), b64(&[0; 8]));
        assert_eq!(decode_base64_as::<i64>(short.as_bytes(), Scalar::U64), None);
        // A count that is not whole values.
        let mut odd = 12u64.to_le_bytes().to_vec();
        odd.extend_from_slice(&[0; 12]);
        assert_eq!(
            decode_base64_as::<i64>(b64(&odd).as_bytes(), Scalar::U64),
            None
        );
    }
}
