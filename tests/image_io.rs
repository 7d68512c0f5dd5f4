//! Image I/O: EXR, NPZ and PNG round trips, the NPZ layout NumPy reads, bad NPZ input, Mitsuba-style EXR layouts, atomic writes, error messages.

use std::fs;
use std::path::{Path, PathBuf};

use exr::prelude::{
    AnyChannel, AnyChannels, Encoding, FlatSamples, Image as ExrImage, Layer, LayerAttributes,
    SmallVec, WritableImage,
};
use ndarray::ShapeBuilder;
use ndarray_npy::NpzWriter;
use raycheck::image::tonemap::{quantize8, to_srgb8};
use raycheck::image::{
    format_storage, read_exr, read_image, read_npz, read_png, srgb_decode, srgb_encode,
    write_atomic, write_exr, write_npz, write_png, Image, ImageError, Storage,
};

/// A fresh, empty scratch folder for one test (under the target dir, removed first).
fn scratch(name: &str) -> PathBuf {
    let base = std::env::var_os("CARGO_TARGET_TMPDIR")
        .map_or_else(std::env::temp_dir, PathBuf::from)
        .join("image_io")
        .join(name);
    let _ = fs::remove_dir_all(&base);
    fs::create_dir_all(&base).unwrap();
    base
}

/// Names of the files in `dir`, sorted.
fn files_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// Deterministic pseudo-random f32 bit patterns (including subnormals, ±0, ±∞, NaNs).
fn awkward_values(n: usize, seed: u64) -> Vec<f32> {
    let mut s = seed;
    (0..n)
        .map(|i| match i % 17 {
            0 => -0.0,
            1 => f32::MIN_POSITIVE / 8.0, // subnormal
            2 => f32::INFINITY,
            3 => f32::from_bits(0x7fc0_1234), // NaN with a payload
            4 => f32::MAX,
            _ => {
                s = s
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                // Any finite bit pattern.
                let bits = (s >> 32) as u32;
                let f = f32::from_bits(bits);
                if f.is_finite() {
                    f
                } else {
                    1.5
                }
            }
        })
        .collect()
}

#[test]
fn exr_round_trip_is_bit_exact_with_names_and_order() {
    let dir = scratch("exr_round_trip");
    let (w, h) = (13, 7); // odd sizes catch row/column mix-ups
    let mut img = Image::with_storage(w, h, Storage::F32);
    // Deliberately not alphabetical: the recorded order must come back.
    for (k, name) in [
        "t", "R", "G", "B", "N.X", "N.Y", "N.Z", "mask", "shape", "prim",
    ]
    .iter()
    .enumerate()
    {
        let v = awkward_values(w * h, k as u64 + 1);
        img.set_channel(name, v.iter().map(|&x| f64::from(x)).collect());
    }
    let path = dir.join("aov.exr");
    write_exr(&path, &img).unwrap();
    let back = read_exr(&path).unwrap();
    assert_eq!((back.width, back.height), (w, h));
    assert_eq!(back.channel_names(), img.channel_names());
    for c in &img.channels {
        let got = back.channel(&c.name).unwrap();
        for (i, (x, y)) in c.data.iter().zip(got).enumerate() {
            assert_eq!(
                x.to_bits(),
                y.to_bits(),
                "channel {} pixel {i}: wrote {x:e} read {y:e}",
                c.name
            );
        }
    }
    assert_eq!(
        files_in(&dir),
        vec!["aov.exr".to_string()],
        "temporary file left behind"
    );
}

#[test]
fn exr_row_zero_is_the_top_row() {
    let dir = scratch("exr_rows");
    let mut img = Image::new(3, 2);
    img.set_channel("Y", vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
    let path = dir.join("rows.exr");
    write_exr(&path, &img).unwrap();
    // Read with the exr crate directly: pixel (x = 2, y = 0) must be the third value.
    let raw = exr::prelude::read_first_flat_layer_from_file(&path).unwrap();
    let FlatSamples::F32(v) = &raw.layer_data.channel_data.list[0].sample_data else {
        panic!("not f32");
    };
    assert_eq!(v, &vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
}

/// Writes an EXR the way Mitsuba's `Bitmap::write` lays one out: one part, channels sorted by
/// name, no raycheck order attribute, half or float samples.
fn write_foreign_exr(path: &Path, w: usize, h: usize, channels: Vec<(&str, FlatSamples)>) {
    let mut list: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
    for (name, samples) in channels {
        list.push(AnyChannel::new(name, samples));
    }
    let layer = Layer::new(
        (w, h),
        LayerAttributes::default(),
        Encoding::FAST_LOSSLESS,
        AnyChannels::sort(list),
    );
    ExrImage::from_layer(layer).write().to_file(path).unwrap();
}

#[test]
fn reads_mitsuba_style_rgba_half_exr() {
    let dir = scratch("exr_mitsuba_rgba");
    let (w, h) = (4, 3);
    let n = w * h;
    let half = |f: fn(usize) -> f32| {
        FlatSamples::F16((0..n).map(|i| exr::prelude::f16::from_f32(f(i))).collect())
    };
    let path = dir.join("mitsuba_rgba.exr");
    write_foreign_exr(
        &path,
        w,
        h,
        vec![
            ("A", half(|_| 1.0)),
            ("B", half(|i| 0.25 * i as f32)),
            ("G", half(|i| 0.5 * i as f32)),
            ("R", half(|i| i as f32)),
        ],
    );
    let img = read_exr(&path).unwrap();
    // R G B A first, whatever the file order (EXR sorts A B G R).
    assert_eq!(img.channel_names(), vec!["R", "G", "B", "A"]);
    assert_eq!(img.channel("R").unwrap()[5], 5.0);
    assert_eq!(img.channel("G").unwrap()[5], 2.5);
    assert_eq!(img.channel("B").unwrap()[4], 1.0);
    assert!(img.rgb().is_some());
}

#[test]
fn reads_mitsuba_style_multichannel_aov_exr() {
    let dir = scratch("exr_mitsuba_aov");
    let (w, h) = (5, 2);
    let n = w * h;
    let f = |v: f32| FlatSamples::F32(vec![v; n]);
    let path = dir.join("mitsuba_aov.exr");
    // An `aov` film: colour plus `dd.y` depth, `nn.X` normals, `shape_index` as uint.
    write_foreign_exr(
        &path,
        w,
        h,
        vec![
            ("R", f(0.1)),
            ("G", f(0.2)),
            ("B", f(0.3)),
            ("A", f(1.0)),
            ("dd.y", f(4.5)),
            ("nn.X", f(0.0)),
            ("nn.Y", f(1.0)),
            ("nn.Z", f(0.0)),
            ("shape_index", FlatSamples::U32(vec![7; n])),
        ],
    );
    let img = read_exr(&path).unwrap();
    assert_eq!(
        img.channel_names(),
        vec![
            "R",
            "G",
            "B",
            "A",
            "dd.y",
            "nn.X",
            "nn.Y",
            "nn.Z",
            "shape_index"
        ]
    );
    assert_eq!(img.channel("dd.y").unwrap(), &vec![4.5f64; n][..]);
    assert_eq!(img.channel("shape_index").unwrap()[3], 7.0);
    assert_eq!(img.channel("nn.Y").unwrap()[0], 1.0);
}

#[test]
fn reads_multi_part_exr_with_part_prefixes() {
    let dir = scratch("exr_multipart");
    let (w, h) = (2, 2);
    let part = |name: &str, ch: &str, v: f32| {
        let mut list: SmallVec<[AnyChannel<FlatSamples>; 4]> = SmallVec::new();
        list.push(AnyChannel::new(ch, FlatSamples::F32(vec![v; w * h])));
        Layer::new(
            (w, h),
            LayerAttributes::named(name),
            Encoding::UNCOMPRESSED,
            AnyChannels::sort(list),
        )
    };
    let layers: SmallVec<[_; 2]> =
        SmallVec::from_vec(vec![part("albedo", "R", 0.5), part("normal", "X", -1.0)]);
    let path = dir.join("parts.exr");
    ExrImage::from_layers(
        exr::prelude::ImageAttributes::new(exr::prelude::IntegerBounds::from_dimensions((w, h))),
        layers,
    )
    .write()
    .to_file(&path)
    .unwrap();
    let img = read_exr(&path).unwrap();
    assert_eq!(img.channel("albedo.R").unwrap()[0], 0.5);
    assert_eq!(img.channel("normal.X").unwrap()[3], -1.0);
}

#[test]
fn unreadable_files_are_errors_that_name_the_file() {
    let dir = scratch("exr_errors");
    let missing = dir.join("nope.exr");
    let e = read_exr(&missing).unwrap_err();
    assert!(matches!(e, ImageError::Io { .. }), "{e:?}");
    assert!(e.to_string().contains("nope.exr"), "{e}");

    let garbage = dir.join("garbage.exr");
    fs::write(&garbage, b"this is not an OpenEXR file").unwrap();
    let e = read_exr(&garbage).unwrap_err();
    assert!(matches!(e, ImageError::Exr { .. }), "{e:?}");
    assert!(e.to_string().contains("garbage.exr"), "{e}");

    let garbage_png = dir.join("garbage.png");
    fs::write(&garbage_png, b"\x89PNG but then nothing").unwrap();
    let e = read_png(&garbage_png).unwrap_err();
    assert!(matches!(e, ImageError::Png { .. }), "{e:?}");
    assert!(e.to_string().contains("garbage.png"), "{e}");

    let e = read_image(dir.join("picture.tiff")).unwrap_err();
    assert!(matches!(e, ImageError::UnsupportedFormat { .. }), "{e:?}");
    assert!(e.to_string().contains("picture.tiff"), "{e}");
}

#[test]
fn missing_channel_error_names_file_and_channel() {
    let mut img = Image::new(1, 1);
    img.set_channel("R", vec![0.0]);
    let e = img
        .require_channel(Path::new("render.exr"), "N.X")
        .unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("render.exr") && msg.contains("N.X") && msg.contains('R'),
        "{msg}"
    );
}

#[test]
fn invalid_images_are_refused_before_any_file_appears() {
    let dir = scratch("invalid");
    let mut img = Image::new(2, 2);
    img.set_channel("R", vec![0.0; 4]);
    img.channels[0].data.pop(); // 3 values for 4 pixels
    let path = dir.join("bad.exr");
    let e = write_exr(&path, &img).unwrap_err();
    assert!(matches!(e, ImageError::InvalidImage { .. }), "{e:?}");
    assert!(
        e.to_string().contains("bad.exr") && e.to_string().contains('R'),
        "{e}"
    );
    let e = write_png(dir.join("bad.png"), &img, 0.0).unwrap_err();
    assert!(matches!(e, ImageError::InvalidImage { .. }), "{e:?}");
    let empty = Image::new(0, 0);
    assert!(write_exr(dir.join("empty.exr"), &empty).is_err());
    assert!(files_in(&dir).is_empty(), "left: {:?}", files_in(&dir));
}

#[test]
fn failed_write_leaves_old_file_intact_and_no_temp_file() {
    let dir = scratch("atomic");
    let path = dir.join("out.exr");
    fs::write(&path, b"old content").unwrap();
    // A writer that fails half-way through, after bytes went to the temporary file.
    let e = write_atomic(&path, |w| {
        use std::io::Write;
        w.write_all(&[0u8; 100_000]).unwrap();
        Err(ImageError::Exr {
            path: path.clone(),
            message: "simulated failure mid-write".into(),
        })
    })
    .unwrap_err();
    assert!(e.to_string().contains("simulated"), "{e}");
    assert_eq!(fs::read(&path).unwrap(), b"old content");
    assert_eq!(files_in(&dir), vec!["out.exr".to_string()]);

    // And a successful one replaces the file and leaves nothing else.
    let mut img = Image::new(1, 1);
    img.set_channel("Y", vec![0.5]);
    write_exr(&path, &img).unwrap();
    assert_eq!(read_exr(&path).unwrap(), img.rounded_to(Storage::F32));
    assert_eq!(files_in(&dir), vec!["out.exr".to_string()]);
}

#[test]
fn write_into_missing_folder_is_an_io_error_naming_the_file() {
    let dir = scratch("no_folder");
    let path = dir.join("does").join("not").join("exist.png");
    let mut img = Image::new(1, 1);
    img.set_channel("Y", vec![0.5]);
    let e = write_png(&path, &img, 0.0).unwrap_err();
    assert!(matches!(e, ImageError::Io { .. }), "{e:?}");
    assert!(e.to_string().contains("exist.png"), "{e}");
}

#[test]
fn srgb_transfer_known_values() {
    // IEC 61966-2-1: the linear segment meets the power segment at 0.0031308 ↦ 0.04045.
    assert!((srgb_encode(0.003_130_8) - 0.040_45).abs() < 1e-6);
    assert_eq!(srgb_encode(0.0), 0.0);
    assert_eq!(srgb_encode(1.0), 1.0);
    // Linear 0.5 ↦ 0.735357 (1.055·0.5^(1/2.4) − 0.055).
    assert!(
        (srgb_encode(0.5) - 0.735_357).abs() < 1e-6,
        "{}",
        srgb_encode(0.5)
    );
    assert!((srgb_decode(0.735_357) - 0.5).abs() < 1e-6);
    // Clamping and NaN.
    assert_eq!(srgb_encode(2.0), 1.0);
    assert_eq!(srgb_encode(-1.0), 0.0);
    assert_eq!(srgb_encode(f32::NAN), 0.0);
    assert_eq!(quantize8(0.5), 128);
    // +1 stop: 0.25 ↦ 0.5 ↦ 0.735357·255 = 187.5 ↦ 188.
    assert_eq!(to_srgb8(0.25, 2.0), 188);
}

#[test]
fn png_round_trip_is_exact_for_every_8_bit_code() {
    let dir = scratch("png_round_trip");
    let (w, h) = (256, 3);
    let mut img = Image::with_storage(w, h, Storage::F32);
    let codes: Vec<u8> = (0..w * h).map(|i| (i % 256) as u8).collect();
    // Three channels with different codes so a channel swap shows.
    let plane = |shift: usize| -> Vec<f64> {
        (0..w * h)
            .map(|i| f64::from(srgb_decode(f32::from(codes[(i + shift) % (w * h)]) / 255.0)))
            .collect()
    };
    img.set_channel("R", plane(0));
    img.set_channel("G", plane(85));
    img.set_channel("B", plane(170));
    let path = dir.join("codes.png");
    write_png(&path, &img, 0.0).unwrap();
    let raw = image::open(&path).unwrap().into_rgb8();
    for (i, px) in raw.pixels().enumerate() {
        assert_eq!(px.0[0], codes[i % (w * h)], "R at {i}");
        assert_eq!(px.0[1], codes[(i + 85) % (w * h)], "G at {i}");
        assert_eq!(px.0[2], codes[(i + 170) % (w * h)], "B at {i}");
    }
    let back = read_png(&path).unwrap();
    assert_eq!(back.channel_names(), vec!["R", "G", "B"]);
    assert_eq!(
        back, img,
        "read_png must invert write_png exactly on 8-bit codes"
    );
    assert_eq!(files_in(&dir), vec!["codes.png".to_string()]);
}

#[test]
fn single_channel_png_is_grey_and_exposure_applies() {
    let dir = scratch("png_grey");
    let mut img = Image::new(4, 1);
    img.set_channel("t", vec![0.0, 0.125, 0.25, 10.0]);
    let path = dir.join("grey.png");
    write_png(&path, &img, 1.0).unwrap();
    let raw = image::open(&path).unwrap();
    assert_eq!(raw.color(), image::ColorType::L8);
    let codes = raw.into_luma8().into_raw();
    // ×2: 0, 0.25, 0.5 (↦ 188), 20 (clamped ↦ 255).
    assert_eq!(codes, vec![0, to_srgb8(0.25, 1.0), 188, 255]);
    let back = read_png(&path).unwrap();
    assert_eq!(back.channel_names(), vec!["Y"]);

    // Two channels without R G B: nothing sensible to show.
    let mut two = Image::new(1, 1);
    two.set_channel("u", vec![0.0]);
    two.set_channel("v", vec![0.0]);
    let e = write_png(dir.join("two.png"), &two, 0.0).unwrap_err();
    assert!(matches!(e, ImageError::MissingChannel { .. }), "{e:?}");
}

/// The committed fixtures written by Mitsuba 3.9.1's `mi.Bitmap.write`
/// (`tests/data/metrics/mitsuba_fixtures.py`).
fn mitsuba_fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data/metrics")
        .join(name)
}

#[test]
fn reads_exrs_written_by_mitsuba_bitmap() {
    for name in ["mitsuba_rgba_f32.exr", "mitsuba_rgba_f16.exr"] {
        let img = read_exr(mitsuba_fixture(name)).unwrap();
        assert_eq!((img.width, img.height), (4, 3), "{name}");
        assert_eq!(img.channel_names(), vec!["R", "G", "B", "A"], "{name}");
        for y in 0..3 {
            for x in 0..4 {
                let i = y * 4 + x;
                // Every value is exact in half too.
                assert_eq!(
                    img.channel("R").unwrap()[i],
                    (x + 10 * y) as f64,
                    "{name} R({x},{y})"
                );
                assert_eq!(img.channel("G").unwrap()[i], 0.5 * x as f64, "{name}");
                assert_eq!(img.channel("B").unwrap()[i], 0.25 * y as f64, "{name}");
                assert_eq!(img.channel("A").unwrap()[i], 1.0, "{name}");
            }
        }
    }
}

#[test]
fn reads_a_mitsuba_aov_film() {
    // 6×4 `aov` render of a unit sphere from z = 5: depth `dd.y.T`, normal `nn.*`, ids `*.I`.
    let img = read_exr(mitsuba_fixture("mitsuba_aov.exr")).unwrap();
    assert_eq!((img.width, img.height), (6, 4));
    assert_eq!(
        img.channel_names(),
        vec!["R", "G", "B", "dd.y.T", "nn.X", "nn.Y", "nn.Z", "pi.I", "si.I"]
    );
    let depth = img.channel("dd.y.T").unwrap();
    // Row 1, columns 2 and 3 look near the sphere's centre; the corners miss (depth 0).
    assert!(
        (depth[6 + 2] - 4.067_589_3).abs() < 1e-6,
        "{}",
        depth[6 + 2]
    );
    assert_eq!(depth[6 + 2], depth[6 + 3], "left-right symmetry");
    assert_eq!(depth[0], 0.0);
    let (nx, ny, nz) = (
        img.channel("nn.X").unwrap(),
        img.channel("nn.Y").unwrap(),
        img.channel("nn.Z").unwrap(),
    );
    for i in 0..24 {
        let len = (nx[i] * nx[i] + ny[i] * ny[i] + nz[i] * nz[i]).sqrt();
        if depth[i] > 0.0 {
            assert!((len - 1.0).abs() < 1e-5, "pixel {i}: |n| = {len}");
        } else {
            assert_eq!(len, 0.0, "pixel {i}");
        }
    }
    // Row 0 top: the normal at row 1 points up (+y) as the image is not flipped.
    assert!(ny[6 + 2] > 0.0);
}

// ---------------------------------------------------------------------------------------------
// NPZ: the lossless output

/// Deterministic f64 bit patterns: ±0, subnormals (the least one too), the largest finite
/// value, values one ulp off 1 and off f32-representable numbers, and random finite patterns.
fn awkward_f64(n: usize, seed: u64) -> Vec<f64> {
    let mut s = seed;
    (0..n)
        .map(|i| match i % 13 {
            0 => -0.0,
            1 => 0.0,
            2 => f64::from_bits(1),        // least subnormal
            3 => -f64::MIN_POSITIVE / 3.0, // a negative subnormal
            4 => f64::MAX,
            5 => -1e300,
            6 => 1.0 + f64::EPSILON,          // not an f32
            7 => f64::from(0.1f32).next_up(), // an f32 value plus one f64 ulp
            _ => {
                s = s
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                let f = f64::from_bits(s);
                if f.is_finite() {
                    f
                } else {
                    1.5
                }
            }
        })
        .collect()
}

/// Names without a fixed domain, so any finite or non-finite pattern is allowed in them.
const FREE_NAMES: [&str; 4] = ["depth.raw", "u", "weird name", "z"];

#[test]
fn npz_round_trip_is_bit_exact_for_f64_with_names_and_order() {
    let dir = scratch("npz_round_trip");
    let (w, h) = (13, 7);
    let mut img = Image::new(w, h);
    for (k, name) in FREE_NAMES.iter().enumerate() {
        img.set_channel(name, awkward_f64(w * h, k as u64 + 1));
    }
    // Conventional channels with values of their domains, f64 values that f32 cannot hold.
    let t: Vec<f64> = (0..w * h).map(|i| 1.0 / 3.0 + i as f64 * 1e-17).collect();
    img.set_channel("t", t);
    img.set_channel("mask", (0..w * h).map(|i| (i % 2) as f64).collect());
    img.set_channel("shape", (0..w * h).map(|i| (i % 5) as f64 - 1.0).collect());
    for (k, n) in ["P.X", "P.Y", "P.Z"].iter().enumerate() {
        img.set_channel(n, awkward_f64(w * h, 40 + k as u64));
    }
    let path = dir.join("aov.npz");
    write_npz(&path, &img).unwrap();
    let back = read_npz(&path).unwrap();
    assert_eq!(back.storage, Storage::F64);
    assert_eq!((back.width, back.height), (w, h));
    assert_eq!(back.channel_names(), img.channel_names());
    for c in &img.channels {
        let got = back.channel(&c.name).unwrap();
        for (i, (x, y)) in c.data.iter().zip(got).enumerate() {
            assert_eq!(
                x.to_bits(),
                y.to_bits(),
                "channel {} pixel {i}: wrote {x:e} read {y:e}",
                c.name
            );
        }
    }
    assert_eq!(
        read_image(&path).unwrap(),
        back,
        "read_image dispatches .npz"
    );
    assert_eq!(
        files_in(&dir),
        vec!["aov.npz".to_string()],
        "temp file left"
    );
    // Byte-identical on rewrite (no timestamps): baselines do not churn.
    let first = fs::read(&path).unwrap();
    write_npz(&path, &img).unwrap();
    assert_eq!(fs::read(&path).unwrap(), first);
}

/// The `.npy` header dictionary and data of one archive entry, parsed by hand from the NumPy
/// format specification (magic `\x93NUMPY`, version, little-endian header length, an ASCII
/// Python dict padded to 64 bytes, then the raw data).
fn parse_npy(bytes: &[u8]) -> (String, &[u8]) {
    assert_eq!(&bytes[..6], b"\x93NUMPY", "magic");
    let (major, header_len, start) = match bytes[6] {
        1 => (1, usize::from(u16::from_le_bytes([bytes[8], bytes[9]])), 10),
        m => (
            m,
            u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize,
            12,
        ),
    };
    assert!(major <= 3, "version {major}");
    assert_eq!((start + header_len) % 64, 0, "header padded to 64 bytes");
    let header = std::str::from_utf8(&bytes[start..start + header_len]).unwrap();
    assert!(header.ends_with('\n'));
    (header.to_string(), &bytes[start + header_len..])
}

#[test]
fn npz_has_the_layout_numpy_reads() {
    let dir = scratch("npz_layout");
    let (w, h) = (3, 2);
    let mut img = Image::new(w, h);
    // Row-major from the top: pixel (x, y) holds 10·y + x, plus a non-f32 fraction.
    let v: Vec<f64> = (0..w * h)
        .map(|i| (10 * (i / w) + i % w) as f64 + 0.1)
        .collect();
    img.set_channel("P.X", v.clone());
    img.set_channel("P.Y", v.iter().map(|x| -x).collect());
    img.set_channel("P.Z", vec![0.0; w * h]);
    let path = dir.join("layout.npz");
    write_npz(&path, &img).unwrap();
    let mut zip = zip::ZipArchive::new(fs::File::open(&path).unwrap()).unwrap();
    let names: Vec<String> = zip.file_names().map(|n| n.unwrap().into_owned()).collect();
    let mut sorted = names.clone();
    sorted.sort();
    assert_eq!(
        sorted,
        ["P.X.npy", "P.Y.npy", "P.Z.npy"],
        "one .npy per channel"
    );
    for (name, want) in [
        ("P.X.npy", v.clone()),
        ("P.Y.npy", v.iter().map(|x| -x).collect()),
    ] {
        let mut bytes = Vec::new();
        std::io::Read::read_to_end(&mut zip.by_name(name).unwrap(), &mut bytes).unwrap();
        let (header, data) = parse_npy(&bytes);
        let squeezed: String = header.chars().filter(|c| !c.is_whitespace()).collect();
        assert!(squeezed.contains("'descr':'<f8'"), "{header}");
        assert!(squeezed.contains("'fortran_order':False"), "{header}");
        assert!(
            squeezed.contains("'shape':(2,3)"),
            "(height, width): {header}"
        );
        assert_eq!(data.len(), 8 * w * h);
        let got: Vec<f64> = data
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(got, want, "{name}: row 0 first, little-endian float64");
    }
}

/// Adds one array to an `.npz` being written.
type AddArray = Box<dyn Fn(&mut NpzWriter<fs::File>)>;

/// Writes an `.npz` with arbitrary arrays (as a user's NumPy script might).
fn write_raw_npz(path: &Path, arrays: Vec<AddArray>) {
    let mut npz = NpzWriter::new(fs::File::create(path).unwrap());
    for add in &arrays {
        add(&mut npz);
    }
    npz.finish().unwrap();
}

#[test]
fn bad_npz_input_errors_name_the_file_and_the_array() {
    let dir = scratch("npz_bad");
    let p = |n: &str| dir.join(n);
    let a2 = |v: f64| ndarray::Array2::<f64>::from_elem((2, 3), v);
    let zeros = |r: usize, c: usize| ndarray::Array2::<f64>::zeros((r, c));
    let one = |name: &'static str, a: ndarray::Array2<f64>| -> AddArray {
        Box::new(move |z| z.add_array(name, &a).unwrap())
    };
    let mut nan_t = ndarray::Array2::<f64>::ones((2, 3));
    nan_t[[1, 2]] = f64::NAN;
    let cases: Vec<(&str, Vec<AddArray>, &str, &str)> = vec![
        (
            "f32.npz",
            vec![Box::new(|z| {
                z.add_array("t", &ndarray::Array2::<f32>::zeros((2, 3)))
                    .unwrap();
            })],
            "array `t`",
            "float64",
        ),
        (
            "int.npz",
            vec![Box::new(|z| {
                z.add_array("shape", &ndarray::Array2::<i32>::zeros((2, 3)))
                    .unwrap();
            })],
            "array `shape`",
            "dtype",
        ),
        (
            "one_d.npz",
            vec![Box::new(|z| {
                z.add_array("t", &ndarray::Array1::<f64>::zeros(6)).unwrap();
            })],
            "array `t`",
            "2-D",
        ),
        (
            "shapes.npz",
            vec![one("t", a2(1.0)), one("mask", zeros(3, 2))],
            "array `mask`",
            "first array `t`",
        ),
        (
            "nan_mask.npz",
            vec![one("mask", a2(f64::NAN))],
            "array `mask`",
            "pixel (0, 0)",
        ),
        (
            "nan_t.npz",
            vec![one("t", nan_t)],
            "array `t`",
            "pixel (2, 1)",
        ),
        (
            "fractional_prim.npz",
            vec![one("prim", a2(0.5))],
            "array `prim`",
            "integer",
        ),
        (
            "partial_group.npz",
            vec![one("P.X", a2(0.0)), one("P.Y", a2(0.0))],
            "no channel `P.Z`",
            "P.X, P.Y",
        ),
        ("empty.npz", vec![], "no array", "NPZ"),
    ];
    for (file, arrays, must1, must2) in cases {
        write_raw_npz(&p(file), arrays);
        let e = read_npz(p(file)).unwrap_err().to_string();
        for must in [file, must1, must2] {
            assert!(e.contains(must), "{file}: `{e}` lacks `{must}`");
        }
    }
    // Not a zip archive; a missing file.
    fs::write(p("text.npz"), "hello").unwrap();
    let e = read_npz(p("text.npz")).unwrap_err().to_string();
    assert!(e.contains("text.npz") && e.contains("not an .npz"), "{e}");
    let e = read_image(p("absent.npz")).unwrap_err().to_string();
    assert!(e.contains("absent.npz"), "{e}");
}

#[test]
fn npz_reads_fortran_order_and_big_endian_in_logical_order() {
    let dir = scratch("npz_fortran");
    let path = dir.join("f.npz");
    // A Fortran-ordered (column-major) 2×3 array: logical [[0, 1, 2], [10, 11, 12]].
    let logical = ndarray::array![[0.0f64, 1.0, 2.0], [10.0, 11.0, 12.0]];
    let mut fortran = ndarray::Array2::<f64>::zeros((2, 3).f());
    fortran.assign(&logical);
    assert!(!fortran.is_standard_layout());
    let mut npz = NpzWriter::new(fs::File::create(&path).unwrap());
    npz.add_array("u", &fortran).unwrap();
    npz.finish().unwrap();
    let img = read_npz(&path).unwrap();
    assert_eq!(
        img.channel("u").unwrap(),
        &[0.0, 1.0, 2.0, 10.0, 11.0, 12.0]
    );
}

#[test]
fn npz_writes_refuse_values_outside_a_channel_domain_and_leave_no_file() {
    let dir = scratch("npz_refuse");
    let mut img = Image::new(2, 2);
    img.set_channel("t", vec![1.0, 2.0, -3.0, 4.0]);
    let e = write_npz(dir.join("neg_t.npz"), &img)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("neg_t.npz") && e.contains("array `t`") && e.contains("pixel (0, 1)"),
        "{e}"
    );
    let mut img = Image::new(2, 1);
    img.set_channel("R", vec![0.5, f64::NAN]);
    img.set_channel("G", vec![0.5, 0.5]);
    img.set_channel("B", vec![0.5, 0.5]);
    let e = write_npz(dir.join("nan_r.npz"), &img)
        .unwrap_err()
        .to_string();
    assert!(e.contains("array `R`") && e.contains("NaN"), "{e}");
    // ±∞ radiance is a value (an overflowing sum), not a format error.
    img.set_channel("R", vec![0.5, f64::INFINITY]);
    write_npz(dir.join("inf_r.npz"), &img).unwrap();
    assert_eq!(files_in(&dir), vec!["inf_r.npz".to_string()]);
}

#[test]
fn exr_of_an_f64_image_is_its_f32_rounding_and_npz_keeps_it() {
    let dir = scratch("exr_vs_npz");
    let mut img = Image::new(4, 1);
    // 1/3 in f64; a value half-way between two f32s rounds to even; one beyond f32's range.
    let half = f64::from(1.0f32) + f64::from(f32::EPSILON) / 2.0;
    img.set_channel("u", vec![1.0 / 3.0, half, 1e300, -1e-50]);
    write_exr(dir.join("u.exr"), &img).unwrap();
    write_npz(dir.join("u.npz"), &img).unwrap();
    let exr = read_exr(dir.join("u.exr")).unwrap();
    assert_eq!(exr.storage, Storage::F32);
    assert_eq!(
        exr.channel("u").unwrap(),
        &[f64::from(1.0f32 / 3.0), 1.0, f64::INFINITY, -0.0]
    );
    assert_eq!(exr, img.rounded_to(Storage::F32));
    assert_eq!(read_npz(dir.join("u.npz")).unwrap(), img);
    assert_eq!(format_storage(Path::new("a.NPZ")), Some(Storage::F64));
    assert_eq!(format_storage(Path::new("a.exr")), Some(Storage::F32));
}
