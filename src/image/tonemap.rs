//! Tonemapping helpers: exposure, the sRGB transfer function, 8-bit quantisation.
//!
//! These define the display-referred ("LDR") view of a linear image used by PNG output, LDR-FLIP
//! and SSIM: `v ↦ round(255 · srgb_encode(clamp(v · 2^stops, 0, 1)))`.

/// The linear scale factor of an exposure of `stops` photographic stops: `2^stops`.
#[must_use]
pub fn exposure_scale(stops: f32) -> f32 {
    libm::exp2f(stops)
}

/// The sRGB opto-electronic transfer function (IEC 61966-2-1) of a linear value in `[0, 1]`:
/// `12.92·v` for `v ≤ 0.0031308`, else `1.055·v^(1/2.4) − 0.055`. Values outside `[0, 1]` are
/// clamped first; NaN maps to 0.
#[must_use]
pub fn srgb_encode(linear: f32) -> f32 {
    let v = if linear.is_nan() {
        0.0
    } else {
        linear.clamp(0.0, 1.0)
    };
    // Computed in f64 so that the 8-bit round trip of `srgb_decode` is exact for every code.
    let v = f64::from(v);
    let e = if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * libm::pow(v, 1.0 / 2.4) - 0.055
    };
    #[allow(clippy::cast_possible_truncation)]
    let e = e as f32;
    e
}

/// The inverse sRGB transfer function of an encoded value in `[0, 1]`: `e/12.92` for
/// `e ≤ 0.04045`, else `((e + 0.055)/1.055)^2.4`. Values outside `[0, 1]` are clamped first; NaN
/// maps to 0.
#[must_use]
pub fn srgb_decode(encoded: f32) -> f32 {
    let e = if encoded.is_nan() {
        0.0
    } else {
        encoded.clamp(0.0, 1.0)
    };
    let e = f64::from(e);
    let v = if e <= 0.040_45 {
        e / 12.92
    } else {
        libm::pow((e + 0.055) / 1.055, 2.4)
    };
    #[allow(clippy::cast_possible_truncation)]
    let v = v as f32;
    v
}

/// Quantises an encoded value in `[0, 1]` to 8 bits: `round(255 · clamp(e, 0, 1))`.
#[must_use]
pub fn quantize8(encoded: f32) -> u8 {
    let e = if encoded.is_nan() {
        0.0
    } else {
        encoded.clamp(0.0, 1.0)
    };
    // In range [0, 255] after the clamp, so the cast is exact.
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let q = (e * 255.0).round() as u8;
    q
}

/// A linear value as the display pipeline takes it: rounded to the nearest `f32` (8-bit output
/// cannot see the difference, and it keeps PNGs identical to those of f32 images).
#[must_use]
pub fn display_value(linear: f64) -> f32 {
    // Step: round to nearest f32 (ties to even).
    #[allow(clippy::cast_possible_truncation)]
    let v = linear as f32;
    v
}

/// The display value of a linear value: `quantize8(srgb_encode(v · scale))`, with
/// `scale = exposure_scale(stops)`.
#[must_use]
pub fn to_srgb8(linear: f32, scale: f32) -> u8 {
    quantize8(srgb_encode(linear * scale))
}

/// Interleaved 8-bit sRGB (`RGBRGB…`, row 0 first) of three linear planes at an exposure of
/// `stops`.
///
/// # Panics
/// When the three planes differ in length.
#[must_use]
pub fn tonemap_rgb8(planes: [&[f64]; 3], stops: f32) -> Vec<u8> {
    let [r, g, b] = planes;
    assert!(
        r.len() == g.len() && g.len() == b.len(),
        "tonemap_rgb8: planes of {}, {} and {} values",
        r.len(),
        g.len(),
        b.len()
    );
    let scale = exposure_scale(stops);
    let mut out = Vec::with_capacity(3 * r.len());
    for i in 0..r.len() {
        out.push(to_srgb8(display_value(r[i]), scale));
        out.push(to_srgb8(display_value(g[i]), scale));
        out.push(to_srgb8(display_value(b[i]), scale));
    }
    out
}
