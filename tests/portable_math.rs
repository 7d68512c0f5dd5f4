//! Results must not depend on the machine: no transcendental function of the C library in the
//! product's code.
//!
//! `f64::sin`, `cos`, `tan`, `powf`, `exp`, `ln`, `log10`, `atan2` … are calls into the platform's
//! libm, which is not correctly rounded and picks its kernel by CPU at load time: on this
//! machine's glibc 2.36, 20 million `sin`/`cos`/`tan` values on `[0, 2π)` differ in thousands
//! of last bits between its FMA kernels and its non-FMA ones (`GLIBC_TUNABLES=glibc.cpu.hwcaps=-AVX2,-FMA`
//! forces the latter), and in about 3 % of them from musl's. A camera's `tan(fov/2)`, a sample
//! direction's `cos φ`, a Phong lobe's `powf`, a metric's `log10` would then change a render, a
//! probe table or a verdict between machines. The product therefore calls the `libm` crate (a
//! pure-Rust port of musl's functions: the same IEEE operations in the same order on every
//! x86-64 and every other target), and this test keeps it so by reading the sources:
//! `src/`, `examples/` and `benches/` may not call the standard library's transcendental
//! methods. (Correctly rounded or exact operations — `sqrt`, `mul_add`, `powi`, `floor`,
//! `to_radians`, MPFR's functions — are not in the list.) The tests themselves may: they
//! compare with tolerances and do not decide a verdict.

mod support;

use std::path::Path;

use support::{code_of, rust_files};

/// The standard library's `f32`/`f64` methods that go to the platform's libm.
const PLATFORM_LIBM: &[&str] = &[
    "sin", "cos", "tan", "sin_cos", "asin", "acos", "atan", "atan2", "sinh", "cosh", "tanh",
    "asinh", "acosh", "atanh", "exp", "exp2", "exp_m1", "ln", "ln_1p", "log", "log2", "log10",
    "powf", "cbrt", "hypot",
];

/// The calls of [`PLATFORM_LIBM`] methods in `text` (a method call `.name(` or a path call
/// `f64::name(` / `f32::name(` in code, not in a `//` comment), as `line: text`.
fn platform_calls(text: &str) -> Vec<String> {
    let mut found = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let code = code_of(line);
        for name in PLATFORM_LIBM {
            // The pattern ends in the parenthesis, so a longer name (`.cosine(`, `.sin_ref(`)
            // is not matched, and neither is a call of the `libm` crate (`libm::sin(`).
            let hit = [".", "f64::", "f32::"]
                .iter()
                .any(|pre| code.contains(&format!("{pre}{name}(")));
            if hit {
                found.push(format!("{}: {}", i + 1, line.trim()));
            }
        }
    }
    found
}

#[test]
fn product_code_calls_no_platform_libm() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    for dir in ["src", "examples", "benches"] {
        rust_files(&root.join(dir), &mut files);
    }
    assert!(files.len() > 50, "too few sources found: {}", files.len());
    let mut bad = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        for call in platform_calls(&text) {
            bad.push(format!(
                "{}:{call}",
                f.strip_prefix(root).unwrap().display()
            ));
        }
    }
    assert!(
        bad.is_empty(),
        "calls into the platform's libm (use the libm crate, see this file's docs):\n{}",
        bad.join("\n")
    );
}

/// The scan is not vacuous: each form of call it must catch is caught, and the forms it must
/// let through (the `libm` crate, comments, correctly rounded methods) are let through.
#[test]
fn a_platform_call_is_caught() {
    for caught in [
        "let c = phi.cos();",
        "let t = (fov * 0.5).tan();",
        "x.powf(2.4)",
        "f64::sin(x)",
        "let (s, c) = a.sin_cos();",
        "let v = 10.0 * (a / b).log10(); // psnr",
    ] {
        assert_eq!(platform_calls(caught).len(), 1, "{caught}");
    }
    for passed in [
        "let c = libm::cos(phi);",
        "// phi.cos() in a comment",
        "x.sqrt().mul_add(y, z).powi(2)",
        "a.cosine(b)",
        "f.sin_ref()",
    ] {
        assert!(platform_calls(passed).is_empty(), "{passed}");
    }
}

/// `libm::sincos` is `(libm::sin, libm::cos)` bit for bit on the sampling angles `2π·u`
/// (`render::sampling::unit_circle` takes the pair from it: one argument reduction instead of
/// two). Checked on 2 million angles from random `u ∈ [0, 1)`, the smallest `u` (where the tiny-
/// argument branches of the three functions differ in their thresholds), and the multiples of
/// π/4 around which the reduction switches quadrant; a weak pair (sine as `cos(π/2 − φ)`) is
/// told apart.
#[test]
fn sincos_is_sin_and_cos() {
    use rand::{Rng, SeedableRng};
    let mut rng = rand::rngs::SmallRng::seed_from_u64(0x51_C05);
    let mut angles: Vec<f64> = (0..2_000_000)
        .map(|_| std::f64::consts::TAU * rng.random::<f64>())
        .collect();
    for k in -60..0 {
        let u = 2f64.powi(k);
        angles.extend([u, u.next_up(), u.next_down()].map(|u| std::f64::consts::TAU * u));
    }
    for q in 0..=8 {
        let a = f64::from(q) * std::f64::consts::FRAC_PI_4;
        angles.extend([a, a.next_up(), a.next_down()]);
    }
    angles.extend([0.0, f64::MIN_POSITIVE, 5e-324]);
    let mut weak_differs = 0;
    for &phi in &angles {
        let (s, c) = libm::sincos(phi);
        assert_eq!(
            (s.to_bits(), c.to_bits()),
            (libm::sin(phi).to_bits(), libm::cos(phi).to_bits()),
            "φ = {phi:e}"
        );
        let weak = libm::cos(std::f64::consts::FRAC_PI_2 - phi);
        weak_differs += usize::from(weak.to_bits() != s.to_bits());
    }
    assert!(
        weak_differs > angles.len() / 10,
        "the weak pair went unnoticed"
    );
}
