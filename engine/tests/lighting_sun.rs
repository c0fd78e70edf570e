//! Sun extraction from HDR skies: the talk's "Sun removed from HDR sky map and
//! added back in as a direct light", checked on synthetic skies with a known
//! answer and on Blender's eight studio-light worlds.
//!
//! Run with `--nocapture` for the per-sky table.

use std::f64::consts::PI;
use std::path::Path;

use whiteout_engine::lighting::equirect::{
    angle_between, luminance, row_solid_angles, uv_to_direction,
};
use whiteout_engine::lighting::{extract_sun, sky_energy, EquirectImage, SunSettings};

const WORLDS: &str = "/usr/share/blender/datafiles/studiolights/world";
const SKIES: [&str; 8] = [
    "city",
    "courtyard",
    "forest",
    "interior",
    "night",
    "studio",
    "sunrise",
    "sunset",
];

fn load_sky(name: &str) -> EquirectImage {
    let path = Path::new(WORLDS).join(format!("{name}.exr"));
    let image = whiteout_engine::assets::load_exr_rgb(&path).unwrap_or_else(|e| panic!("{e}"));
    EquirectImage { width: image.width, height: image.height, data: image.data }
}

fn deg(rad: f64) -> f64 {
    rad.to_degrees()
}

/// Direction at elevation `elev` above the horizon and azimuth `azim` from
/// −Z towards +X, both in degrees (so azim = 180 is the u = 0/1 seam).
fn dir_from(elev: f64, azim: f64) -> [f64; 3] {
    let (e, a) = (elev.to_radians(), azim.to_radians());
    [e.cos() * a.sin(), e.sin(), -e.cos() * a.cos()]
}

/// A constant sky plus a hard-edged disc: every texel whose centre is within
/// `radius_deg` of `sun` gets `sun_radiance` added. Returns the image and the
/// exact irradiance that was added (Σ L_sun·ΔΩ over the disc's texels).
fn sky_with_disc(
    w: usize,
    h: usize,
    sky: [f32; 3],
    sun: [f64; 3],
    radius_deg: f64,
    sun_radiance: [f32; 3],
) -> (EquirectImage, Disc) {
    let mut img = EquirectImage::filled(w, h, sky);
    let omegas = row_solid_angles(w, h);
    let mut disc = Disc::default();
    for (j, &omega) in omegas.iter().enumerate() {
        for i in 0..w {
            let d = img.texel_direction(i, j);
            if deg(angle_between(d, sun)) <= radius_deg {
                let px = &mut img.data[j * w + i];
                for c in 0..3 {
                    px[c] += sun_radiance[c];
                    disc.added[c] += sun_radiance[c] as f64 * omega;
                    disc.centroid[c] += omega * d[c];
                }
                disc.omega += omega;
                disc.texels += 1;
            }
        }
    }
    (img, disc)
}

/// The texels a disc was added to: the radiance added times their solid angles (per channel),
/// their solid angle, their Ω-weighted direction sum and their count.
#[derive(Default)]
struct Disc {
    added: [f64; 3],
    omega: f64,
    centroid: [f64; 3],
    texels: usize,
}

fn disc_solid_angle(radius_deg: f64) -> f64 {
    2.0 * PI * (1.0 - radius_deg.to_radians().cos())
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn max_luminance(img: &EquirectImage) -> f32 {
    img.data.iter().map(|&p| luminance(p)).fold(0.0, f32::max)
}

/// Worst per-channel relative error of sky_energy(painted) + E against
/// sky_energy(original).
fn energy_error(original: &EquirectImage, painted: &EquirectImage, e_sun: [f64; 3]) -> f64 {
    let before = sky_energy(original);
    let after = sky_energy(painted);
    (0..3)
        .map(|c| rel(after[c] + e_sun[c], before[c]))
        .fold(0.0, f64::max)
}

/// Mean luminance of the texels between `inner` and `outer` degrees from `d`.
fn annulus_mean_luminance(img: &EquirectImage, d: [f64; 3], inner: f64, outer: f64) -> f64 {
    let omegas = row_solid_angles(img.width, img.height);
    let (mut sum, mut area) = (0.0, 0.0);
    for (j, &omega) in omegas.iter().enumerate() {
        for i in 0..img.width {
            let a = deg(angle_between(img.texel_direction(i, j), d));
            if a >= inner && a < outer {
                sum += luminance(img.texel(i, j)) as f64 * omega;
                area += omega;
            }
        }
    }
    sum / area
}

#[test]
fn sunrise_sun_is_painted_down_and_energy_is_conserved() {
    let sky = load_sky("sunrise");
    let peak_before = max_luminance(&sky);
    let (painted, sun) = extract_sun(&sky, &SunSettings::default()).expect("sunrise has a sun");

    // The surroundings: the 2° annulus just outside the farthest texel that
    // painting changed.
    let mut radius = 0.0f64;
    for j in 0..sky.height {
        for i in 0..sky.width {
            if painted.texel(i, j) != sky.texel(i, j) {
                radius = radius.max(deg(angle_between(sky.texel_direction(i, j), sun.direction)));
            }
        }
    }
    let surroundings = annulus_mean_luminance(&painted, sun.direction, radius, radius + 2.0);
    let ring = whiteout_engine::lighting::equirect::luminance_f64(sun.background);
    let peak_after = max_luminance(&painted) as f64;
    let mut peak_near = 0.0f64;
    for j in 0..sky.height {
        for i in 0..sky.width {
            if deg(angle_between(sky.texel_direction(i, j), sun.direction)) < radius + 2.0 {
                peak_near = peak_near.max(luminance(painted.texel(i, j)) as f64);
            }
        }
    }
    let err = energy_error(&sky, &painted, sun.irradiance);
    println!(
        "sunrise: peak {peak_before:.0} -> {peak_after:.2} (anywhere; {peak_near:.2} within \
         {:.2}° of the sun); ring level {ring:.2} (ratio {:.2}); annulus {radius:.2}–{:.2}° mean \
         {surroundings:.2} (ratio {:.2}); threshold {:.2}, {} texels; energy rel err {err:.2e}",
        radius + 2.0,
        peak_after / ring,
        radius + 2.0,
        peak_near / surroundings,
        sun.threshold,
        sun.texels
    );
    assert!(
        peak_before > 10_000.0,
        "the test sky changed: peak {peak_before}"
    );
    // Anywhere in the sky, nothing is left above 4× the ring the sun was
    // painted down to (measured 3.1×: a 3-texel glint on the ground 11.8°
    // away, not connected to the sun; before painting it was 5,700×).
    assert!(
        peak_after <= 4.0 * ring,
        "hot spot left: {peak_after} vs ring {ring}"
    );
    // Around the former sun, the painted patch sits within 4× of the sky
    // just outside it (an independent annulus, not the extraction's ring).
    assert!(
        peak_near <= 4.0 * surroundings,
        "{peak_near} vs annulus {surroundings}"
    );
    assert!(err < 0.01, "energy not conserved: {err:e}");
}

#[test]
fn sun_direction_is_within_half_a_degree_of_the_brightest_cluster_centroid() {
    let sky = load_sky("sunrise");
    let (_, sun) = extract_sun(&sky, &SunSettings::default()).unwrap();

    // Independent centroid: luminance-weighted mean direction of the texels
    // at ≥ 50 % of the peak (no solid angle, no background subtraction).
    let peak = max_luminance(&sky);
    let mut acc = [0.0f64; 3];
    let mut n = 0;
    for j in 0..sky.height {
        for i in 0..sky.width {
            let l = luminance(sky.texel(i, j));
            if l >= 0.5 * peak {
                let d = sky.texel_direction(i, j);
                for c in 0..3 {
                    acc[c] += l as f64 * d[c];
                }
                n += 1;
            }
        }
    }
    let err = deg(angle_between(sun.direction, acc));
    println!("sunrise: {n} texels ≥ 50 % of peak; extracted vs centroid: {err:.4}°");
    assert!(
        err < 0.5,
        "sun direction {:?} is {err}° from the cluster",
        sun.direction
    );
}

#[test]
fn synthetic_disc_sun_is_recovered() {
    let (w, h) = (2048, 1024);
    let bg = [0.5f32, 0.6, 0.8];
    let l_sun = [20_000.0f32, 18_000.0, 15_000.0];
    let r = 2.5;
    let truth = dir_from(35.0, -60.0);
    let (img, disc) = sky_with_disc(w, h, bg, truth, r, l_sun);
    let (painted, sun) = extract_sun(&img, &SunSettings::default()).unwrap();

    let dir_err = deg(angle_between(sun.direction, truth));
    let omega_err = rel(sun.solid_angle, disc_solid_angle(r));
    let e_err = (0..3)
        .map(|c| rel(sun.irradiance[c], l_sun[c] as f64 * disc_solid_angle(r)))
        .fold(0.0, f64::max);
    println!(
        "disc r={r}°: dir err {dir_err:.4}°, Ω {:.6e} vs {:.6e} ({omega_err:.2e}), E rel err \
         {e_err:.2e}, radiance {:?}, {} texels",
        sun.solid_angle,
        disc_solid_angle(r),
        sun.radiance,
        sun.texels
    );
    // The continuous disc's figures above are printed, not asserted: the texels whose centres
    // fall inside it differ from it by up to the rim's band of half a texel diagonal δ, an
    // annulus of 4π·sin r·sin δ — 20 % of the disc here (δ = 0.124°), far above what
    // cancellation leaves (2e-4). The extraction is held to the texels the disc was added to:
    // exactly those texels, their solid angle, and their Ω-weighted mean direction (every one
    // holds the same float, so the extraction's ΔL·ΔΩ weights are ΔΩ times one constant). Each
    // is a sum of n positive f64 terms in another order than here (≤ n·ε relative), the
    // direction two of them per axis and a normalisation (≤ 4·n·ε rad).
    assert_eq!(sun.texels, disc.texels, "the region is the disc's texels");
    let n_eps = disc.texels as f64 * f64::EPSILON;
    let omega_err = rel(sun.solid_angle, disc.omega);
    let dir_err = angle_between(sun.direction, disc.centroid);
    println!("against the disc's texels: Ω rel err {omega_err:.2e} (bound {n_eps:.2e}), direction {dir_err:.2e} rad (bound {:.2e})", 4.0 * n_eps);
    assert!(omega_err <= n_eps, "Ω {} vs the texels' {}", sun.solid_angle, disc.omega);
    assert!(dir_err <= 4.0 * n_eps, "direction {:?} is {dir_err:e} rad from the texels' centroid", sun.direction);
    for c in 0..3 {
        assert!(
            rel(sun.background[c], bg[c] as f64) < 1e-6,
            "background {:?}",
            sun.background
        );
        assert!(
            rel(sun.radiance[c], l_sun[c] as f64) < 1e-3,
            "radiance {:?}",
            sun.radiance
        );
        // The region is exactly the disc, so E is exactly what was added.
        assert!(rel(sun.irradiance[c], disc.added[c]) < 1e-6);
    }
    assert!(max_luminance(&painted) <= luminance(bg) * 1.000_001);
}

#[test]
fn sun_straddling_the_seam_is_one_region() {
    let (w, h) = (1024, 512);
    let truth = dir_from(10.0, 180.0); // u = 0/1
    let r = 2.0;
    let (img, _disc) = sky_with_disc(w, h, [1.0; 3], truth, r, [5_000.0; 3]);
    let (painted, sun) = extract_sun(&img, &SunSettings::default()).unwrap();
    let dir_err = deg(angle_between(sun.direction, truth));
    let omega_err = rel(sun.solid_angle, disc_solid_angle(r));
    println!(
        "seam: dir err {dir_err:.4}°, Ω rel err {omega_err:.2e}, {} texels",
        sun.texels
    );
    assert!(
        dir_err < 0.1,
        "averaging u across the seam would put it at u = 0.5"
    );
    assert!(omega_err < 0.05);
    // Both halves were painted: no texel on either edge column stays hot.
    for j in 0..h {
        assert!(luminance(painted.texel(0, j)) <= 1.0 + 1e-6);
        assert!(luminance(painted.texel(w - 1, j)) <= 1.0 + 1e-6);
    }
}

#[test]
fn sun_near_the_zenith_is_one_region_across_the_pole() {
    let (w, h) = (1024, 512);
    for &(elev, r) in &[(88.5, 3.0), (89.0, 1.5)] {
        let truth = dir_from(elev, 40.0);
        let (img, _disc) = sky_with_disc(w, h, [1.0; 3], truth, r, [5_000.0; 3]);
        let (painted, sun) = extract_sun(&img, &SunSettings::default()).unwrap();
        let dir_err = deg(angle_between(sun.direction, truth));
        let omega_err = rel(sun.solid_angle, disc_solid_angle(r));
        println!(
            "zenith elev {elev}° r {r}°: dir err {dir_err:.4}°, Ω rel err {omega_err:.2e}, {} texels",
            sun.texels
        );
        assert!(dir_err < 0.1);
        assert!(omega_err < 0.05);
        assert!(
            max_luminance(&painted) <= 1.0 + 1e-6,
            "part of the polar disc was left"
        );
    }
}

#[test]
fn streak_through_the_zenith_is_joined_across_the_pole() {
    // A thin bright streak along the meridian plane x = 0, within 3° of the
    // zenith: in every row its two halves (towards −Z and towards +Z) are
    // separate arcs, joined only across the pole. Half a streak would put the
    // light ~1.5° off the zenith.
    let (w, h) = (1024, 512);
    let mut img = EquirectImage::filled(w, h, [1.0; 3]);
    let mut lit = 0;
    for j in 0..h {
        for i in 0..w {
            let d = img.texel_direction(i, j);
            if d[0].abs() < 0.1f64.to_radians().sin() && d[1] > 3.0f64.to_radians().cos() {
                img.data[j * w + i] = [1_000.0; 3];
                lit += 1;
            }
        }
    }
    let (_, sun) = extract_sun(&img, &SunSettings::default()).unwrap();
    let dir_err = deg(angle_between(sun.direction, [0.0, 1.0, 0.0]));
    println!(
        "zenith streak: {lit} lit texels, {} in the region, dir err {dir_err:.4}°",
        sun.texels
    );
    assert_eq!(sun.texels, lit, "the streak was split at the pole");
    assert!(dir_err < 0.1);
}

#[test]
fn single_texel_sun_is_extracted_exactly() {
    let (w, h) = (256, 128);
    let mut img = EquirectImage::filled(w, h, [2.0; 3]);
    let (i, j) = (17, 40);
    img.data[j * w + i] = [1.0e6, 2.0e6, 3.0e6];
    let (painted, sun) = extract_sun(&img, &SunSettings::default()).unwrap();
    let omega = row_solid_angles(w, h)[j];
    assert_eq!(sun.texels, 1);
    assert!(rel(sun.solid_angle, omega) < 1e-12);
    assert!(deg(angle_between(sun.direction, img.texel_direction(i, j))) < 1e-9);
    assert!(rel(sun.irradiance[2], (3.0e6 - 2.0) * omega) < 1e-9);
    assert_eq!(painted.texel(i, j), [2.0; 3]);
}

#[test]
fn overcast_sky_has_no_sun() {
    let uniform = EquirectImage::filled(512, 256, [3.0, 3.0, 3.2]);
    assert!(extract_sun(&uniform, &SunSettings::default()).is_none());

    // CIE-overcast-like gradient: zenith 3× the horizon, ground dim. Bright
    // sky, no sun.
    let (w, h) = (512, 256);
    let mut img = EquirectImage::filled(w, h, [0.0; 3]);
    for j in 0..h {
        let y = uv_to_direction(0.5, (j as f64 + 0.5) / h as f64)[1];
        let l = if y > 0.0 {
            (1.0 + 2.0 * y) / 3.0 * 8.0
        } else {
            0.8
        } as f32;
        for i in 0..w {
            img.data[j * w + i] = [l; 3];
        }
    }
    assert!(extract_sun(&img, &SunSettings::default()).is_none());

    let all_nan = EquirectImage::filled(64, 32, [f32::NAN; 3]);
    assert!(extract_sun(&all_nan, &SunSettings::default()).is_none());
}

#[test]
fn nonfinite_texels_are_never_the_sun_and_never_reach_the_outputs() {
    let (w, h) = (1024, 512);
    let truth = dir_from(20.0, 30.0);
    let (mut img, _disc) = sky_with_disc(w, h, [1.0; 3], truth, 1.0, [10_000.0; 3]);
    // +Inf far from the sun would be the brightest texel if read as a value;
    // NaN and −Inf inside and right next to the disc must not spoil the sums.
    let far = img.direction_to_texel(dir_from(-30.0, -120.0));
    img.data[far.1 * w + far.0] = [f32::INFINITY; 3];
    let (ci, cj) = img.direction_to_texel(truth);
    img.data[cj * w + ci] = [f32::NAN, 1.0, 1.0];
    img.data[cj * w + ci + 1] = [1.0, f32::NEG_INFINITY, 1.0];
    for k in (0..w * h).step_by(997) {
        img.data[k] = [f32::NAN; 3];
    }
    let nonfinite = img
        .data
        .iter()
        .filter(|p| p.iter().any(|c| !c.is_finite()))
        .count();

    let (painted, sun) = extract_sun(&img, &SunSettings::default()).unwrap();
    let dir_err = deg(angle_between(sun.direction, truth));
    println!("nonfinite: {nonfinite} bad texels, dir err {dir_err:.4}°, {sun:?}");
    assert_eq!(sun.nonfinite_texels, nonfinite);
    assert!(dir_err < 0.1, "picked a non-finite texel as the sun");
    let scalars = [sun.solid_angle, sun.threshold]
        .into_iter()
        .chain(sun.direction)
        .chain(sun.radiance)
        .chain(sun.irradiance)
        .chain(sun.background);
    for x in scalars {
        assert!(x.is_finite(), "{sun:?}");
    }
    assert!(painted.data.iter().all(|p| p.iter().all(|c| c.is_finite())));
    assert!(energy_error(&img, &painted, sun.irradiance) < 1e-9);
}

#[test]
fn sunrise_direction_is_stable_across_threshold_k() {
    let sky = load_sky("sunrise");
    let base = extract_sun(&sky, &SunSettings::default()).unwrap().1;
    for k in [10.0, 20.0, 100.0, 200.0, 1000.0] {
        let s = SunSettings {
            threshold_k: k,
            ..SunSettings::default()
        };
        let (painted, sun) = extract_sun(&sky, &s).unwrap();
        let d = deg(angle_between(sun.direction, base.direction));
        println!(
            "sunrise k={k:>6}: threshold {:>8.2}, {:>5} texels, Ω {:.3e} sr, E lum {:>8.3}, \
             painted peak {:>8.2}, Δdir {d:.3}°",
            sun.threshold,
            sun.texels,
            sun.solid_angle,
            whiteout_engine::lighting::equirect::luminance_f64(sun.irradiance),
            max_luminance(&painted)
        );
        assert!(d < 0.5, "k={k}: direction moved {d}°");
    }
}

#[test]
fn all_blender_skies_extract_with_finite_outputs_and_conserved_energy() {
    println!(
        "{:<10} {:>9} {:>9} {:>7} {:>6} {:>7} {:>10} {:>10} {:>26} {:>29} {:>9}",
        "sky",
        "peak",
        "thresh",
        "texels",
        "elev°",
        "azim°",
        "Ω sr",
        "ang.rad°",
        "direction",
        "irradiance E (rgb)",
        "energy err"
    );
    let mut with_sun = Vec::new();
    for name in SKIES {
        let sky = load_sky(name);
        let peak = max_luminance(&sky);
        let Some((painted, sun)) = extract_sun(&sky, &SunSettings::default()) else {
            println!("{name:<10} {peak:>9.2}  no sun above threshold");
            continue;
        };
        with_sun.push(name);
        let d = sun.direction;
        let elev = deg(d[1].clamp(-1.0, 1.0).asin());
        let azim = deg(d[0].atan2(-d[2]));
        let ang_rad = deg((1.0 - sun.solid_angle / (2.0 * PI)).acos());
        let err = energy_error(&sky, &painted, sun.irradiance);
        println!(
            "{name:<10} {peak:>9.2} {:>9.3} {:>7} {elev:>6.2} {azim:>7.2} {:>10.3e} {ang_rad:>10.3} \
             [{:>7.4},{:>7.4},{:>7.4}] [{:>8.3},{:>8.3},{:>8.3}] {err:>9.1e}",
            sun.threshold,
            sun.texels,
            sun.solid_angle,
            d[0],
            d[1],
            d[2],
            sun.irradiance[0],
            sun.irradiance[1],
            sun.irradiance[2],
        );
        let scalars = [sun.solid_angle, sun.threshold]
            .into_iter()
            .chain(d)
            .chain(sun.radiance)
            .chain(sun.irradiance)
            .chain(sun.background);
        for x in scalars {
            assert!(x.is_finite(), "{name}: {sun:?}");
        }
        assert!(((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt() - 1.0).abs() < 1e-12);
        assert!(sun.irradiance.iter().all(|&e| e >= 0.0), "{name}: {sun:?}");
        assert!(err < 0.01, "{name}: energy rel err {err:e}");
    }
    // Every sky yields a sun with the default settings (measured 2026-12-22: the table above;
    // the faintest, studio, at a threshold of 0.21). The loop's checks must not pass by
    // skipping skies the extraction stopped finding a sun in. (Seen failing with an empty
    // expected list: all eight were found.)
    assert_eq!(with_sun, SKIES, "the skies the default settings extract a sun from");
}
