//! The terrain's height map: generated from a seed with fBm or ridged noise, in f64 and
//! deterministic (the `noise` crate's Perlin basis, its own permutation from the seed), or
//! loaded from a 16-bit greyscale PNG or a 16/32-bit float EXR. Heights are normalised to
//! [0, 1] and scaled by the scene's `height` when the mesh is built.
#![deny(unsafe_code)]
use crate::error::{EngineError, Result};
use noise::{Fbm, MultiFractal, NoiseFn, Perlin, RidgedMulti};
use std::path::Path;

/// How a height map is made from noise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseParams {
    pub seed: u32,
    /// Octaves of the fractal sum (1..=12).
    pub octaves: usize,
    /// Features across the map at the first octave.
    pub frequency: f64,
    /// Ridged multifractal (sharp crests, the seed's mountains) instead of plain fBm.
    pub ridged: bool,
}

/// A square grid of `samples` × `samples` heights in [0, 1], row-major (row j is z, column i
/// is x), `samples` = 2^n + 1 so that chunks of 2^k cells tile it.
#[derive(Clone, Debug, PartialEq)]
pub struct HeightMap {
    pub samples: usize,
    pub data: Vec<f32>,
}

impl HeightMap {
    /// The height at grid point (i, j), clamped to the grid.
    pub fn at(&self, i: isize, j: isize) -> f32 {
        let n = self.samples as isize - 1;
        self.data[(j.clamp(0, n) * self.samples as isize + i.clamp(0, n)) as usize]
    }

    /// `data` rescaled to exactly [0, 1] (flat: all 0). NaN never enters: the sources are
    /// finite by construction or checked on load.
    fn normalised(samples: usize, raw: Vec<f64>) -> HeightMap {
        let (lo, hi) = raw.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        let span = hi - lo;
        let data = raw.iter().map(|&v| if span > 0.0 { ((v - lo) / span) as f32 } else { 0.0 }).collect();
        HeightMap { samples, data }
    }
}

pub use crate::scene::terrain_samples_valid as valid_samples;

/// The height map of `p`, `samples` per side: noise evaluated in f64 at each grid point's
/// position in [0, 1]², then normalised. Same parameters, same bits, on every machine.
pub fn generate(p: &NoiseParams, samples: usize) -> HeightMap {
    let octaves = p.octaves.clamp(1, 12);
    let raw: Vec<f64> = if p.ridged {
        let n = RidgedMulti::<Perlin>::new(p.seed).set_octaves(octaves).set_frequency(p.frequency);
        sample_grid(&n, samples)
    } else {
        let n = Fbm::<Perlin>::new(p.seed).set_octaves(octaves).set_frequency(p.frequency);
        sample_grid(&n, samples)
    };
    HeightMap::normalised(samples, raw)
}

/// Flattens a valley at the centre: heights × smoothstep(r, 2r, distance from the centre), the
/// map spanning `size` metres. Deterministic like the map itself.
pub fn carve_valley(map: &mut HeightMap, size: f64, r: f64) {
    let last = (map.samples - 1) as f64;
    for k in 0..map.data.len() {
        let (x, z) = (((k % map.samples) as f64 / last - 0.5) * size, ((k / map.samples) as f64 / last - 0.5) * size);
        let t = (((x * x + z * z).sqrt() - r) / r).clamp(0.0, 1.0);
        map.data[k] = (map.data[k] as f64 * t * t * (3.0 - 2.0 * t)) as f32;
    }
}

fn sample_grid(n: &impl NoiseFn<f64, 2>, samples: usize) -> Vec<f64> {
    let last = (samples - 1) as f64;
    (0..samples * samples).map(|k| n.get([(k % samples) as f64 / last, (k / samples) as f64 / last])).collect()
}

fn bad(path: &Path, reason: String) -> EngineError {
    EngineError::Io { path: path.display().to_string(), reason }
}

/// A height map file: a 16-bit greyscale PNG, or an EXR whose first channel (16- or 32-bit
/// float) is the height. It must be square with 2^n + 1 samples per side.
pub fn load(path: &Path) -> Result<HeightMap> {
    let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    let (w, h, raw) = match ext.as_deref() {
        Some("png") => load_png16(path)?,
        Some("exr") => load_exr(path)?,
        _ => return Err(bad(path, "a height map is a 16-bit greyscale .png or a float .exr".into())),
    };
    if w != h || !valid_samples(w) {
        return Err(bad(path, format!("{w}x{h} samples; a height map is square with 2^n + 1 samples per side (e.g. 257, 513, 1025)")));
    }
    Ok(HeightMap::normalised(w, raw))
}

fn load_png16(path: &Path) -> Result<(usize, usize, Vec<f64>)> {
    let img = image::open(path).map_err(|e| bad(path, format!("cannot read the PNG: {e}")))?;
    if !matches!(img.color(), image::ColorType::L16) {
        return Err(bad(path, format!("a {:?} PNG; a height map PNG is 16-bit greyscale", img.color())));
    }
    let g = img.to_luma16();
    let raw = g.as_raw().iter().map(|&v| v as f64 / 65535.0).collect();
    Ok((g.width() as usize, g.height() as usize, raw))
}

fn load_exr(path: &Path) -> Result<(usize, usize, Vec<f64>)> {
    use exr::prelude::*;
    let image = read_first_flat_layer_from_file(path).map_err(|e| bad(path, format!("cannot read the EXR: {e}")))?;
    let size = image.layer_data.size;
    let channel = image.layer_data.channel_data.list.first().ok_or_else(|| bad(path, "the EXR has no channel".into()))?;
    let raw: Vec<f64> = channel.sample_data.values_as_f32().map(f64::from).collect();
    if let Some(k) = raw.iter().position(|v| !v.is_finite()) {
        return Err(bad(path, format!("height sample {k} (x {}, y {}) is not finite", k % size.0, k / size.0)));
    }
    Ok((size.0, size.1, raw))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(seed: u32, ridged: bool) -> NoiseParams {
        NoiseParams { seed, octaves: 6, frequency: 3.0, ridged }
    }

    #[test]
    fn the_same_seed_gives_the_same_bits_and_another_seed_another_map() {
        for ridged in [false, true] {
            let a = generate(&params(7, ridged), 65);
            let b = generate(&params(7, ridged), 65);
            assert!(a.data.iter().zip(&b.data).all(|(x, y)| x.to_bits() == y.to_bits()), "ridged {ridged}");
            let c = generate(&params(8, ridged), 65);
            let differ = a.data.iter().zip(&c.data).filter(|(x, y)| x != y).count();
            assert!(differ > 65 * 65 / 2, "ridged {ridged}: seeds 7 and 8 differ at only {differ} samples");
        }
    }

    #[test]
    fn heights_span_zero_to_one_and_are_finite() {
        let m = generate(&params(3, true), 129);
        assert!(m.data.iter().all(|v| v.is_finite() && (0.0..=1.0).contains(v)));
        assert_eq!(m.data.iter().cloned().fold(f32::INFINITY, f32::min), 0.0);
        assert_eq!(m.data.iter().cloned().fold(0.0, f32::max), 1.0);
    }

    #[test]
    fn a_carved_valley_is_flat_inside_its_radius_and_untouched_beyond_twice_it() {
        let mut m = generate(&params(5, true), 129);
        let before = m.clone();
        carve_valley(&mut m, 400.0, 50.0);
        let at = |i: usize, j: usize| j * 129 + i;
        assert_eq!(m.data[at(64, 64)], 0.0, "the centre is the valley floor");
        assert_eq!(m.data[at(64, 64 + 10)], 0.0, "31 m from the centre");
        assert_eq!(m.data[at(0, 0)], before.data[at(0, 0)], "a corner, 283 m out");
        assert!(m.data.iter().zip(&before.data).all(|(a, b)| a <= b));
    }

    #[test]
    fn sample_counts_must_be_a_power_of_two_plus_one() {
        assert!(valid_samples(3) && valid_samples(257) && valid_samples(8193));
        assert!(!valid_samples(2) && !valid_samples(256) && !valid_samples(16385));
    }

    #[test]
    fn a_16_bit_png_loads_and_an_8_bit_one_is_refused_with_the_path() {
        let dir = std::env::temp_dir().join(format!("whiteout-height-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good = dir.join("h.png");
        let img = image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_fn(17, 17, |x, y| image::Luma([(x * 1000 + y * 7) as u16]));
        img.save(&good).unwrap();
        let m = load(&good).unwrap();
        assert_eq!(m.samples, 17);
        assert_eq!((m.data[0], m.data[16 * 17 + 16]), (0.0, 1.0));
        let eight = dir.join("h8.png");
        image::GrayImage::from_pixel(17, 17, image::Luma([3])).save(&eight).unwrap();
        let e = load(&eight).unwrap_err().to_string();
        assert!(e.contains("h8.png") && e.contains("16-bit greyscale"), "{e}");
        let odd = dir.join("odd.png");
        image::ImageBuffer::<image::Luma<u16>, Vec<u16>>::from_pixel(16, 16, image::Luma([9])).save(&odd).unwrap();
        let e = load(&odd).unwrap_err().to_string();
        assert!(e.contains("odd.png") && e.contains("2^n + 1"), "{e}");
    }
}
