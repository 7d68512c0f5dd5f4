//! Image I/O: EXR and PNG round trips, Mitsuba-style EXR layouts, atomic writes, error messages.

use std::fs;
use std::path::{Path, PathBuf};

use exr::prelude::{
    AnyChannel, AnyChannels, Encoding, FlatSamples, Image as ExrImage, Layer, LayerAttributes,
    SmallVec, WritableImage,
};
use raycheck::image::tonemap::{quantize8, to_srgb8};
use raycheck::image::{
    read_exr, read_image, read_png, srgb_decode, srgb_encode, write_atomic, write_exr, write_png,
    Image, ImageError,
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
    let mut img = Image::new(w, h);
    // Deliberately not alphabetical: the recorded order must come back.
    for (k, name) in [
        "t", "R", "G", "B", "N.X", "N.Y", "N.Z", "mask", "shape", "prim",
    ]
    .iter()
    .enumerate()
    {
        img.set_channel(name, awkward_values(w * h, k as u64 + 1));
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
    assert_eq!(img.channel("dd.y").unwrap(), &vec![4.5f32; n][..]);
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
    assert_eq!(read_exr(&path).unwrap(), img);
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
    let mut img = Image::new(w, h);
    let codes: Vec<u8> = (0..w * h).map(|i| (i % 256) as u8).collect();
    // Three channels with different codes so a channel swap shows.
    let plane = |shift: usize| -> Vec<f32> {
        (0..w * h)
            .map(|i| srgb_decode(f32::from(codes[(i + shift) % (w * h)]) / 255.0))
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
                    (x + 10 * y) as f32,
                    "{name} R({x},{y})"
                );
                assert_eq!(img.channel("G").unwrap()[i], 0.5 * x as f32, "{name}");
                assert_eq!(img.channel("B").unwrap()[i], 0.25 * y as f32, "{name}");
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
