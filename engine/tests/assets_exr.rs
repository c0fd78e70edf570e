//! EXR loading on Blender's studio-light skies (blender-data), on small generated files whose
//! every pixel is known, and on broken files (one-line errors that start with the path, no panic).

#[path = "assets/util.rs"]
mod util;

use std::path::{Path, PathBuf};

use util::*;
use whiteout_engine::assets::*;

const SKY_NAMES: [&str; 8] = [
    "city",
    "courtyard",
    "forest",
    "interior",
    "night",
    "studio",
    "sunrise",
    "sunset",
];

fn sky(name: &str) -> PathBuf {
    Path::new(SKIES).join(format!("{name}.exr"))
}

fn load_err(p: &Path) -> AssetError {
    match no_panic(&p.display().to_string(), || load_exr_rgb(p)) {
        Ok(_) => panic!("{} loaded, but it is broken on purpose", p.display()),
        Err(e) => e,
    }
}

#[test]
fn sunrise_is_1024x512_with_peak_luminance_near_32744() {
    let img = load_exr_rgb(&sky("sunrise")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        (img.width, img.height, img.data.len()),
        (1024, 512, 1024 * 512)
    );
    let (peak, x, y) = img.peak_luminance().unwrap();
    eprintln!("sunrise peak luminance {peak} at ({x}, {y})");
    assert!(peak > 30_000.0 && peak < 35_000.0, "sunrise peak {peak}");
    // Measured 32,744.45 at (614, 233): the sun, in the upper half (above the horizon).
    assert!(
        (peak - 32_744.45).abs() < 0.01 * 32_744.45,
        "sunrise peak {peak}"
    );
    assert!(y < 256, "the sun is above the horizon (row {y})");
}

#[test]
fn courtyard_peak_luminance_is_about_52() {
    let img = load_exr_rgb(&sky("courtyard")).unwrap_or_else(|e| panic!("{e}"));
    let (peak, ..) = img.peak_luminance().unwrap();
    eprintln!("courtyard peak luminance {peak}");
    assert!(peak > 50.0 && peak < 55.0, "courtyard peak {peak}");
}

#[test]
fn all_eight_skies_load_as_finite_1024x512_rgb() {
    for name in SKY_NAMES {
        let img = load_exr_rgb(&sky(name)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((img.width, img.height), (1024, 512), "{name}");
        assert_eq!(img.nonfinite, 0, "{name}");
        assert!(
            img.data.iter().flatten().all(|v| v.is_finite()),
            "{name}: non-finite"
        );
        // DWAB is lossy: a few samples come back slightly negative. They are kept as decoded.
        let min = img.data.iter().flatten().fold(f32::MAX, |a, &v| a.min(v));
        let negative = img
            .data
            .iter()
            .filter(|p| p.iter().any(|&v| v < 0.0))
            .count();
        let (peak, ..) = img.peak_luminance().unwrap();
        eprintln!("{name}: peak luminance {peak}, min sample {min}, {negative} pixels with a negative sample");
        assert!(min > -0.01, "{name}: min sample {min}");
        assert!(peak > 50.0, "{name}: peak {peak} is not HDR");
        let r = img.channel(0);
        assert_eq!(r.len(), img.data.len());
        assert!(r
            .iter()
            .zip(&img.data)
            .all(|(a, p)| a.to_bits() == p[0].to_bits()));
    }
}

#[test]
fn pixels_are_row_major_top_row_first_and_nonfinite_are_kept_and_counted() {
    let dir = temp_dir("exr-order");
    let p = dir.join("ramp.exr");
    let (w, h) = (5usize, 3usize);
    let value = |x: usize, y: usize| -> (f32, f32, f32) {
        match (x, y) {
            (1, 0) => (f32::NAN, 0.0, 0.0),
            (4, 2) => (0.0, f32::INFINITY, 0.0),
            _ => (x as f32, y as f32, (10 * y + x) as f32 + 0.5),
        }
    };
    exr::prelude::write_rgb_file(&p, w, h, value).unwrap();
    let img = load_exr_rgb(&p).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!((img.width, img.height), (w, h));
    assert_eq!(img.nonfinite, 2);
    assert!(img.get(1, 0)[0].is_nan());
    assert_eq!(img.get(4, 2)[1], f32::INFINITY);
    for y in 0..h {
        for x in 0..w {
            if (x, y) == (1, 0) || (x, y) == (4, 2) {
                continue;
            }
            let (r, g, b) = value(x, y);
            assert_eq!(img.data[y * w + x], [r, g, b], "pixel ({x}, {y})");
        }
    }
    // The peak skips non-finite pixels.
    assert_eq!(img.peak_luminance().map(|(_, x, y)| (x, y)), Some((3, 2)));
}

#[test]
fn an_exr_without_rgb_channels_is_rejected_clearly() {
    use exr::prelude::*;
    let p = temp_dir("exr-luma").join("luma.exr");
    let pixels = SpecificChannels::build()
        .with_channel("Y")
        .with_pixel_fn(|pos: Vec2<usize>| (pos.x() as f32,));
    Image::from_channels((4, 4), pixels)
        .write()
        .to_file(&p)
        .unwrap();
    let e = load_err(&p);
    assert_error_line(&e, &p, &["no RGB channels", "found layer 0: Y"]);
    assert_eq!(e.kind, ErrorKind::Unsupported);
}

#[test]
fn missing_exr_says_cannot_open() {
    let p = temp_dir("exr-missing").join("nope.exr");
    let e = load_err(&p);
    assert_eq!(
        e.to_string(),
        format!("{}: cannot open: No such file or directory", p.display())
    );
}

#[test]
fn truncated_exr_is_an_error_not_a_panic() {
    let dir = temp_dir("exr-truncated");
    let bytes = std::fs::read(sky("sunrise")).unwrap();
    let p = dir.join("sunrise-half.exr");
    std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
    let e = load_err(&p);
    eprintln!("{e}");
    assert_error_line(&e, &p, &[]);
    assert_error_line(&e, &p, &["truncated: the image data ends early"]);
    assert_eq!(e.kind, ErrorKind::Truncated);
    // Every prefix of a small file fails cleanly too (header cut, offset table cut, data cut).
    let small = dir.join("small.exr");
    exr::prelude::write_rgb_file(&small, 16, 8, |x, y| (x as f32, y as f32, 1.0)).unwrap();
    let whole = std::fs::read(&small).unwrap();
    let cut = dir.join("cut.exr");
    for n in 0..whole.len() {
        std::fs::write(&cut, &whole[..n]).unwrap();
        let e = match no_panic(&format!("prefix {n}"), || load_exr_rgb(&cut)) {
            Ok(_) => panic!("a {n}-byte prefix of a {}-byte EXR loaded", whole.len()),
            Err(e) => e,
        };
        assert_error_line(&e, &cut, &[]);
    }
}

#[test]
fn random_bytes_named_exr_are_not_an_exr() {
    let dir = temp_dir("exr-random");
    let mut rng = whiteout_engine::rng::XorShift64(0x2545_F491_4F6C_DD1D);
    let mut bytes: Vec<u8> = (0..8192).map(|_| (rng.next_u64() >> 32) as u8).collect();
    let p = dir.join("random.exr");
    std::fs::write(&p, &bytes).unwrap();
    let e = load_err(&p);
    assert_error_line(&e, &p, &["not an OpenEXR file: expected magic 76 2f 31 01"]);
    assert_eq!(e.kind, ErrorKind::NotFormat);
    // The right magic followed by garbage gets past the magic check and fails in the decoder.
    bytes[..4].copy_from_slice(&[0x76, 0x2f, 0x31, 0x01]);
    let p = dir.join("magic-then-garbage.exr");
    std::fs::write(&p, &bytes).unwrap();
    let e = load_err(&p);
    assert_error_line(&e, &p, &[]);
    assert!(
        matches!(e.kind, ErrorKind::Decode | ErrorKind::Truncated),
        "{e}"
    );
}
