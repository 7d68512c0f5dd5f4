//! Decoding fuzz bytes into numbers: the [`Bytes`] cursor, the selector map [`number`] and the
//! raw-bits [`encode`] that seeds are written with.
//!
//! A case is a mode byte, then the case's fields in order. Every number is 9 bytes: a selector
//! byte and 8 payload bytes (little-endian, missing bytes read as 0). The selector picks how the
//! payload becomes an `f64` ([`number`]): raw bits (NaN, ±∞, subnormals, anything), small
//! integers, short dyadics or log-uniform magnitudes. The mode ([`Bytes::new`]) restricts three
//! cases in four to the finite, moderate selectors, so that the fuzzer reaches real hits and exact
//! edge cases, not only NaNs. [`encode`] writes a value back as raw bits, for seeds.

/// A cursor over the fuzz input; reads past the end give zeros (as `arbitrary` does), so every
/// input, even an empty one, decodes to a case.
pub struct Bytes<'a> {
    data: &'a [u8],
    /// Every number of the case in a sane range (see [`Bytes::new`]).
    sane: bool,
}

impl<'a> Bytes<'a> {
    /// Reads a case from the start of `data`. Its first byte is the case's *mode*: when its low
    /// two bits are not both 0 (three inputs in four), every number of the case is drawn from
    /// the finite, moderately sized selectors 2–6 of [`number`], so the fuzzer spends most of its
    /// time on cases that can hit and that the watertight check can judge; mode 0 lets every
    /// number be anything (raw bits included), and is what [`encode`] writes.
    #[must_use]
    pub fn new(data: &'a [u8]) -> Self {
        let mut b = Bytes { data, sane: false };
        b.sane = b.u8() & 3 != 0;
        b
    }

    /// The next byte (0 past the end).
    pub fn u8(&mut self) -> u8 {
        match self.data.split_first() {
            Some((&b, rest)) => {
                self.data = rest;
                b
            }
            None => 0,
        }
    }

    /// The next 8 bytes as a little-endian `u64`, zero-padded.
    pub fn u64(&mut self) -> u64 {
        let mut buf = [0u8; 8];
        let n = self.data.len().min(8);
        buf[..n].copy_from_slice(&self.data[..n]);
        self.data = &self.data[n..];
        u64::from_le_bytes(buf)
    }

    /// One number: a selector byte and 8 payload bytes, mapped by [`number`].
    pub fn num(&mut self) -> f64 {
        let sel = self.u8();
        let bits = self.u64();
        number(if self.sane { 2 + sel % 5 } else { sel }, bits)
    }

    /// Three numbers.
    pub fn vec3(&mut self) -> [f64; 3] {
        [self.num(), self.num(), self.num()]
    }
}

/// Maps a selector and a payload to an `f64`:
/// - `0`: the raw bits (any `f64`: NaN, ±∞, ±0, subnormals, huge values);
/// - `1`: the low 32 bits as a raw `f32` (its extremes and subnormals, exactly);
/// - `2`: a small integer in `[−8, 8]` (exact coordinates: rays through vertices and edges);
/// - `3`: a short dyadic `m / 2^k`, `|m| < 2^15`, `k < 40` (exact, few significant bits);
/// - `4`, `5`: `±(1 + f)·2^e` with `|e| ≤ 8` (the unit-scale scenes everybody renders);
/// - `6`: the same with `|e| ≤ 64` (pbrt's `10^U(−8,8)` and beyond: far from the origin, tiny
///   features);
/// - `7`: the same with `|e| ≤ 1000` (the whole `f64` range, overflowing `f32`).
#[must_use]
pub fn number(sel: u8, bits: u64) -> f64 {
    // A log-uniform magnitude: the top bit is the sign, the next 16 bits pick the exponent and the
    // low 52 bits the fraction.
    let logu = |emax: i64| {
        let sign = if bits >> 63 == 1 { -1.0 } else { 1.0 };
        let e = ((bits >> 47) & 0xffff) as i64 % (2 * emax + 1) - emax;
        let frac = f64::from_bits(0x3ff0_0000_0000_0000 | (bits & ((1 << 52) - 1)));
        sign * frac * 2f64.powi(e as i32)
    };
    match sel % 8 {
        0 => f64::from_bits(bits),
        1 => f64::from(f32::from_bits(bits as u32)),
        2 => (bits % 17) as f64 - 8.0,
        3 => {
            let m = f64::from((bits & 0xffff) as u16 as i16 >> 1);
            m / 2f64.powi(((bits >> 16) % 40) as i32)
        }
        4 | 5 => logu(8),
        6 => logu(64),
        _ => logu(1000),
    }
}

/// The 9-byte encoding of `x` that decodes back to exactly `x` in a mode-0 case (selector 0, raw
/// bits): how seeds are written.
#[must_use]
pub fn encode(x: f64) -> [u8; 9] {
    let mut out = [0u8; 9];
    out[1..].copy_from_slice(&x.to_bits().to_le_bytes());
    out
}

/// The mode byte of an encoded case: every number as its raw bits.
pub const MODE_EXACT: u8 = 0;

/// Appends the encodings of `xs` to `out`.
pub fn encode_all(out: &mut Vec<u8>, xs: &[f64]) {
    for &x in xs {
        out.extend_from_slice(&encode(x));
    }
}
