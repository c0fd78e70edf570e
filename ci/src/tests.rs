//! The comparer's rules on synthetic frames: each was seen to fail with the rule broken.
use super::*;

/// A smooth synthetic frame with edges: a shaded disc on a gradient.
fn frame(w: u32, h: u32, shift: i32) -> Rgb {
    let mut data = Vec::with_capacity((w * h * 3) as usize);
    for y in 0..h {
        for x in 0..w {
            let xs = x as i32 - shift;
            let (dx, dy) = (xs as f32 - w as f32 / 2.0, y as f32 - h as f32 / 2.0);
            let inside = dx * dx + dy * dy < (h as f32 / 3.0).powi(2);
            let g = (y * 255 / h) as u8;
            let px = if inside { [230, (xs.rem_euclid(7) * 30) as u8, 40] } else { [g / 4, g / 3, g / 2] };
            data.extend_from_slice(&px);
        }
    }
    Rgb { width: w, height: h, data }
}

/// Every 8-bit grey and a spread of colours, each in a 4×4 block (FLIP looks at neighbours).
fn colour_ramp() -> Rgb {
    let (w, h) = (256u32, 64u32);
    let mut data = Vec::with_capacity((w * h * 3) as usize);
    for y in 0..h {
        for x in 0..w {
            let (bx, by) = (x / 4, y / 4);
            let v = (bx * 4 + by % 4) as u8;
            let px = match by / 4 {
                0 => [v, v, v],
                1 => [v, 255 - v, 128],
                2 => [255 - v, v / 2, v],
                _ => [v / 3, v, 255 - v / 2],
            };
            data.extend_from_slice(&px);
        }
    }
    Rgb { width: w, height: h, data }
}

fn build(driver: &str) -> Build {
    Build { driver: driver.into(), device: "llvmpipe (LLVM 15.0.6, 256 bits)".into() }
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("flipcheck-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("golden")).unwrap();
    dir
}

fn with_pixel(img: &Rgb, x: u32, y: u32, px: [u8; 3]) -> Rgb {
    let mut out = img.clone();
    let i = ((y * img.width + x) * 3) as usize;
    out.data[i..i + 3].copy_from_slice(&px);
    out
}

#[test]
fn identical_frames_pass_on_either_build() {
    for same in [true, false] {
        let (r, _) = compare(&frame(128, 96, 0), &frame(128, 96, 0), same).unwrap();
        assert_eq!((r.differing_pixels, r.flip.visible, r.flip.mean), (0, 0, 0.0));
        assert!(r.passes());
    }
}

#[test]
fn one_code_value_in_one_pixel_fails_on_the_same_build() {
    let golden = frame(128, 96, 0);
    let i = ((40 * 128 + 10) * 3) as usize;
    let mut px = [golden.data[i], golden.data[i + 1], golden.data[i + 2]];
    px[1] += 1;
    let test = with_pixel(&golden, 10, 40, px);
    let (same, diff) = compare(&golden, &test, true).unwrap();
    assert_eq!((same.differing_pixels, same.max_code_difference), (1, 1));
    assert!(!same.passes(), "{same}");
    assert_eq!(&diff.data[i..i + 3], &[255, 0, 255], "the difference image marks the pixel");
    // Below what is visible: another build may round so.
    let (other, _) = compare(&golden, &test, false).unwrap();
    assert!(other.passes(), "{other}");
}

/// What [`VISIBLE_FLIP`] tolerates: every channel of every pixel moved by up to
/// [`ROUNDING_CODES`] (a fixed pseudo-random pattern), on the ramp and the synthetic frame.
#[test]
fn rounding_stays_below_the_visible_limit() {
    let mut worst = 0.0f32;
    for img in [colour_ramp(), frame(160, 120, 0)] {
        let mut state = 0x9e37_79b9u32;
        let moved = Rgb {
            data: img
                .data
                .iter()
                .map(|&c| {
                    state ^= state << 13;
                    state ^= state >> 17;
                    state ^= state << 5;
                    let step = (state % (2 * ROUNDING_CODES as u32 + 1)) as i32 - ROUNDING_CODES as i32;
                    (c as i32 + step).clamp(0, 255) as u8
                })
                .collect(),
            ..img.clone()
        };
        let (r, _) = compare(&img, &moved, false).unwrap();
        assert!(r.differing_pixels > 0);
        worst = worst.max(r.flip.worst);
    }
    eprintln!("worst FLIP of ±{ROUNDING_CODES} code values: {worst:.4}");
    assert!(worst <= VISIBLE_FLIP, "rounding scores {worst}, above {VISIBLE_FLIP}");
}

/// The smallest thing a golden keeps, a one-pixel line (a hair tip, the overlay's curve),
/// scores above [`VISIBLE_FLIP`] when it is lost, down to 8 code values from its ground (4 is
/// below: measured 0.048–0.049 on grounds 40…250).
#[test]
fn a_lost_one_pixel_line_is_visible() {
    for ground_value in [40u8, 120, 200, 250] {
        let ground = Rgb { width: 64, height: 64, data: vec![ground_value; 64 * 64 * 3] };
        let mut line = ground.clone();
        for y in 16..48 {
            line = with_pixel(&line, 31, y, [ground_value - 8; 3]);
        }
        let (r, _) = compare(&line, &ground, false).unwrap();
        assert!(r.flip.visible >= 32, "ground {ground_value}: {r}");
        assert!(!r.passes());
    }
}

#[test]
fn one_pixel_shift_fails() {
    let (r, _) = flip(&frame(128, 96, 0), &frame(128, 96, 1)).unwrap();
    assert!(r.mean > MEAN_LIMIT || r.p99 > P99_LIMIT, "a 1-pixel shift must fail: {r:?}");
    let (g, _) = compare(&frame(128, 96, 0), &frame(128, 96, 1), false).unwrap();
    assert!(!g.passes(), "{g}");
}

#[test]
fn size_mismatch_is_an_error_not_a_panic() {
    let e = flip(&frame(64, 48, 0), &frame(32, 48, 0)).unwrap_err();
    assert!(e.contains("size mismatch"), "{e}");
}

#[test]
fn missing_golden_writes_the_actual_image_and_fails() {
    let dir = scratch("missing");
    save_png(&dir.join("in.png"), &frame(16, 16, 0)).unwrap();
    std::fs::write(dir.join("golden").join(BUILD_FILE), build("Mesa 1").record()).unwrap();
    let out = check("nosuch", &dir.join("in.png"), &dir.join("golden"), &dir.join("report"), &build("Mesa 1"), false).unwrap();
    match &out {
        Outcome::MissingGolden { actual } => assert!(actual.starts_with(dir.join("report")) && actual.exists()),
        other => panic!("expected MissingGolden, got {other:?}"),
    }
    assert!(!out.passes());
    assert!(!dir.join("golden/nosuch.png").exists(), "a check must not write a golden");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn failing_check_writes_actual_and_difference() {
    let dir = scratch("fail");
    save_png(&dir.join("golden/s.png"), &frame(64, 48, 0)).unwrap();
    std::fs::write(dir.join("golden").join(BUILD_FILE), build("Mesa 1").record()).unwrap();
    save_png(&dir.join("s.png"), &frame(64, 48, 3)).unwrap();
    for running in ["Mesa 1", "Mesa 2"] {
        match check("s", &dir.join("s.png"), &dir.join("golden"), &dir.join("report"), &build(running), false).unwrap() {
            Outcome::Fail { actual, difference, report, .. } => {
                assert!(actual.exists() && difference.exists());
                assert_eq!(report.same_build, running == "Mesa 1");
            }
            other => panic!("expected Fail, got {other:?}"),
        }
    }
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_golden_without_its_build_record_is_an_error() {
    let dir = scratch("norecord");
    save_png(&dir.join("golden/s.png"), &frame(16, 16, 0)).unwrap();
    save_png(&dir.join("s.png"), &frame(16, 16, 0)).unwrap();
    let e = check("s", &dir.join("s.png"), &dir.join("golden"), &dir.join("report"), &build("Mesa 1"), false).unwrap_err();
    assert!(e.contains(BUILD_FILE) && e.contains("missing"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn update_writes_the_golden_and_the_build_and_refuses_another_build() {
    let dir = scratch("update");
    let (golden, png) = (dir.join("golden"), dir.join("s.png"));
    save_png(&png, &frame(32, 24, 0)).unwrap();
    let out = check("s", &png, &golden, &dir.join("report"), &build("Mesa 1"), true).unwrap();
    assert!(matches!(out, Outcome::Updated { before: None, .. }), "{out:?}");
    assert_eq!(Build::read(&golden.join(BUILD_FILE)).unwrap(), Some(build("Mesa 1")));
    assert_eq!(load_png(&golden.join("s.png")).unwrap(), frame(32, 24, 0));
    // Now it passes without the update, and a changed frame is refused on another build.
    assert!(check("s", &png, &golden, &dir.join("report"), &build("Mesa 1"), false).unwrap().passes());
    save_png(&png, &frame(32, 24, 1)).unwrap();
    let e = check("s", &png, &golden, &dir.join("report"), &build("Mesa 2"), true).unwrap_err();
    assert!(e.contains("Mesa 1") && e.contains("Mesa 2"), "{e}");
    assert_eq!(load_png(&golden.join("s.png")).unwrap(), frame(32, 24, 0), "refused, so unchanged");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn build_record_reads_back_and_names_a_missing_line() {
    let dir = scratch("record");
    let path = dir.join(BUILD_FILE);
    std::fs::write(&path, build("Mesa 22.3.6 (LLVM 15.0.6)").record()).unwrap();
    assert_eq!(Build::read(&path).unwrap(), Some(build("Mesa 22.3.6 (LLVM 15.0.6)")));
    std::fs::write(&path, "driver: Mesa\n").unwrap();
    let e = Build::read(&path).unwrap_err();
    assert!(e.contains("device:"), "{e}");
    assert_eq!(Build::read(&dir.join("none")).unwrap(), None);
    std::fs::remove_dir_all(&dir).ok();
}

