//! Sun extraction: the talk's "Sun removed from HDR sky map and added back in
//! as a direct light. Extreme HDR lighting value painted down" (Wiley &
//! Scheuermann, *The Art and Technology of Whiteout*, Cube Map Setup slide).
//!
//! The sun is one connected region of texels brighter than a threshold, grown
//! from the brightest texel. Its texels are painted down to the level of the
//! sky around it, and the energy taken out, E = Σ (L − L_painted)·ΔΩ per
//! channel, becomes a directional light of that irradiance at normal
//! incidence. Nothing is lost: sky_energy(painted) + E = sky_energy(original)
//! up to f64 rounding, which is what makes the split safe to feed to both the
//! SH projection (sky) and the shadowed direct light (sun).
//!
//! Everything is f64 on the CPU: this runs once per sky at load time, and the
//! sun is 10³–10⁵ times the sky, where f32 sums lose the sky (techniques.md §C).

use std::collections::VecDeque;

use super::equirect::{
    is_finite_texel, luminance, luminance_f64, norm, row_solid_angles, EquirectImage,
};

/// Knobs of [`extract_sun`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SunSettings {
    /// The sun is the texels brighter than `threshold_k × median sky
    /// luminance` (median weighted by solid angle). Default 50, measured on
    /// sunrise.exr (median 0.128, peak 32,744; see the
    /// `sunrise_direction_is_stable_across_threshold_k` test): k = 20…100 all
    /// give the same painted-sky peak (17.9, a ground glint 11.8° away that is
    /// not part of the sun) and directions within 0.1°; k = 10 swallows
    /// 0.45 sr of sky, k ≥ 200 leaves aureole up to 25–59 behind. 50 sits in
    /// the middle of that plateau. The aureole it takes along is ~2 % of the
    /// sun's energy. A sky whose peak is under 50× its median (uniform,
    /// overcast) has no sun, and all its light stays in the SH sky.
    pub threshold_k: f64,
    /// Absolute floor on the threshold, in the image's radiance units.
    /// Default 0: the relative threshold alone decides. Raise it for a sky
    /// whose median is ~0 (a black backdrop), where k × median would call
    /// every lit texel "sun".
    pub min_luminance: f64,
    /// Width in texels of the ring of sky just outside the sun whose
    /// per-channel median becomes the painted-down level. Default 2: the
    /// texels right at the edge sit just under the threshold; a median over
    /// two rings leans on the sky a little further out.
    pub ring_width: usize,
}

impl Default for SunSettings {
    fn default() -> Self {
        Self {
            threshold_k: 50.0,
            min_luminance: 0.0,
            ring_width: 2,
        }
    }
}

/// The sun taken out of a sky, as a directional light.
#[derive(Clone, Debug, PartialEq)]
pub struct SunExtraction {
    /// Unit vector pointing to the sun: the (ΔL luminance × ΔΩ)-weighted mean
    /// of the region's texel directions, normalized.
    pub direction: [f64; 3],
    /// Σ ΔΩ over the sun's texels, in steradians.
    pub solid_angle: f64,
    /// Solid-angle-weighted mean of (L − L_painted) over the sun's texels,
    /// per channel, so that `radiance × solid_angle = irradiance`.
    pub radiance: [f64; 3],
    /// E = Σ (L − L_painted)·ΔΩ per channel: irradiance on a surface facing
    /// the sun, the directional light's intensity.
    pub irradiance: [f64; 3],
    /// Number of texels in the sun's region.
    pub texels: usize,
    /// Luminance threshold the region was grown with.
    pub threshold: f64,
    /// Per-channel radiance the sun's texels were painted down to.
    pub background: [f64; 3],
    /// Texels with a NaN or ±Inf channel, read as black (and written back as
    /// black in the painted sky).
    pub nonfinite_texels: usize,
}

/// Takes the sun out of `img`. Returns the sky with the sun painted down and
/// the sun as a directional light, or `None` when no texel is brighter than
/// the threshold (an overcast or uniform sky).
///
/// Non-finite texels are black: ignored by the median, never the sun, and 0 in
/// the painted sky, so the outputs have no NaN.
pub fn extract_sun(
    img: &EquirectImage,
    settings: &SunSettings,
) -> Option<(EquirectImage, SunExtraction)> {
    let (w, h) = (img.width, img.height);
    if w == 0 || h == 0 || img.data.len() != w * h {
        return None;
    }
    let (lum, nonfinite_texels) = sanitized_luminance(img);
    let omegas = row_solid_angles(w, h);
    let median = weighted_median_luminance(img, &omegas)?;
    let threshold = (settings.threshold_k * median).max(settings.min_luminance);

    let seed = brightest_texel(&lum)?;
    if (lum[seed] as f64) <= threshold {
        return None;
    }
    let region = grow_region(&lum, seed, threshold, w, h);
    let ring = ring_around(&region, settings.ring_width, w, h);
    let background = ring_median(img, &ring);

    let mut painted = sanitized_image(img);
    let light = paint_down(&mut painted, &region, background, &omegas);
    Some((
        painted,
        SunExtraction {
            direction: light.direction,
            solid_angle: light.solid_angle,
            radiance: light.radiance,
            irradiance: light.irradiance,
            texels: region.len(),
            threshold,
            background,
            nonfinite_texels,
        },
    ))
}

/// Per-texel luminance with non-finite texels read as 0, and their count.
fn sanitized_luminance(img: &EquirectImage) -> (Vec<f32>, usize) {
    let mut nonfinite = 0;
    let lum = img
        .data
        .iter()
        .map(|&px| {
            if is_finite_texel(px) {
                luminance(px)
            } else {
                nonfinite += 1;
                0.0
            }
        })
        .collect();
    (lum, nonfinite)
}

/// `img` with non-finite texels set to black.
fn sanitized_image(img: &EquirectImage) -> EquirectImage {
    let data = img
        .data
        .iter()
        .map(|&px| if is_finite_texel(px) { px } else { [0.0; 3] })
        .collect();
    EquirectImage {
        width: img.width,
        height: img.height,
        data,
    }
}

/// Median luminance weighted by solid angle, over finite texels only.
///
/// Weighted because an equirect map spends as many texels on the polar cap
/// rows as on the horizon: an unweighted median would be mostly zenith sky
/// and nadir ground. Non-finite texels are left out rather than counted as
/// black, so a broken patch cannot drag the threshold down.
fn weighted_median_luminance(img: &EquirectImage, omegas: &[f64]) -> Option<f64> {
    let w = img.width;
    let mut pairs: Vec<(f32, f64)> = img
        .data
        .iter()
        .enumerate()
        .filter(|(_, px)| is_finite_texel(**px))
        .map(|(k, &px)| (luminance(px), omegas[k / w]))
        .collect();
    if pairs.is_empty() {
        return None;
    }
    pairs.sort_unstable_by(|a, b| a.0.total_cmp(&b.0));
    let half = 0.5 * pairs.iter().map(|p| p.1).sum::<f64>();
    let mut acc = 0.0;
    for &(l, o) in &pairs {
        acc += o;
        if acc >= half {
            return Some(l as f64);
        }
    }
    pairs.last().map(|p| p.0 as f64)
}

/// Index of the brightest texel; the first one on ties.
fn brightest_texel(lum: &[f32]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (k, &l) in lum.iter().enumerate() {
        if best.is_none_or(|b| l > lum[b]) {
            best = Some(k);
        }
    }
    best
}

/// The 8 neighbours of texel `k` on the sphere. Columns wrap at u = 0/1.
/// Across a pole, row 0's upward neighbours are row 0 half a turn away
/// (i + W/2), and likewise for the bottom row, so a sun on the zenith is one
/// region rather than a ring of fragments.
pub(crate) fn sphere_neighbours(k: usize, w: usize, h: usize) -> impl Iterator<Item = usize> {
    let (i, j) = ((k % w) as isize, (k / w) as isize);
    let (wi, hi) = (w as isize, h as isize);
    (-1isize..=1).flat_map(move |dj| {
        (-1isize..=1).filter_map(move |di| {
            if di == 0 && dj == 0 {
                return None;
            }
            let (mut ni, mut nj) = (i + di, j + dj);
            if nj < 0 || nj >= hi {
                nj = nj.clamp(0, hi - 1);
                ni += wi / 2;
            }
            let ni = ni.rem_euclid(wi);
            let nk = (nj * wi + ni) as usize;
            (nk != k).then_some(nk)
        })
    })
}

/// The 8-connected region of texels with luminance > `threshold` that
/// contains `seed`, by breadth-first flood fill.
fn grow_region(lum: &[f32], seed: usize, threshold: f64, w: usize, h: usize) -> Vec<usize> {
    let mut inside = vec![false; lum.len()];
    let mut region = vec![seed];
    let mut queue = VecDeque::from([seed]);
    inside[seed] = true;
    while let Some(k) = queue.pop_front() {
        for n in sphere_neighbours(k, w, h) {
            if !inside[n] && (lum[n] as f64) > threshold {
                inside[n] = true;
                region.push(n);
                queue.push_back(n);
            }
        }
    }
    region
}

/// Texels within `width` steps of `region` but outside it (non-finite ones
/// included; [`ring_median`] skips them).
fn ring_around(region: &[usize], width: usize, w: usize, h: usize) -> Vec<usize> {
    let mut seen = vec![false; w * h];
    for &k in region {
        seen[k] = true;
    }
    let mut frontier = region.to_vec();
    let mut ring = Vec::new();
    for _ in 0..width.max(1) {
        let mut next = Vec::new();
        for &k in &frontier {
            for n in sphere_neighbours(k, w, h) {
                if !seen[n] {
                    seen[n] = true;
                    next.push(n);
                }
            }
        }
        ring.extend_from_slice(&next);
        frontier = next;
    }
    ring
}

/// Per-channel median radiance of the finite ring texels; black if none
/// (only when the "sun" is the whole sphere).
fn ring_median(img: &EquirectImage, ring: &[usize]) -> [f64; 3] {
    let mut out = [0.0; 3];
    for (c, o) in out.iter_mut().enumerate() {
        let mut vals: Vec<f32> = ring
            .iter()
            .map(|&k| img.data[k])
            .filter(|px| is_finite_texel(*px))
            .map(|px| px[c])
            .collect();
        if vals.is_empty() {
            continue;
        }
        let mid = vals.len() / 2;
        let (_, m, _) = vals.select_nth_unstable_by(mid, |a, b| a.total_cmp(b));
        *o = *m as f64;
    }
    out
}

/// What painting a region down took out of the sky.
struct RemovedLight {
    direction: [f64; 3],
    solid_angle: f64,
    radiance: [f64; 3],
    irradiance: [f64; 3],
}

/// Paints the region down to `background` and returns the light it removed.
///
/// Each channel goes to min(L, background), never up, so the light keeps
/// non-negative radiance and no texel is brightened. ΔL is measured against
/// the f32 value actually written, so the painted sky plus the light sums to
/// the original exactly up to f64 rounding.
fn paint_down(
    painted: &mut EquirectImage,
    region: &[usize],
    background: [f64; 3],
    omegas: &[f64],
) -> RemovedLight {
    let w = painted.width;
    let mut irradiance = [0.0f64; 3];
    let mut solid_angle = 0.0f64;
    let mut weighted_dir = [0.0f64; 3];
    let mut area_dir = [0.0f64; 3];
    for &k in region {
        let (i, j) = (k % w, k / w);
        let omega = omegas[j];
        let before = painted.data[k];
        let mut after = before;
        for c in 0..3 {
            after[c] = before[c].min(background[c] as f32);
        }
        painted.data[k] = after;
        let dl = [0, 1, 2].map(|c| before[c] as f64 - after[c] as f64);
        for c in 0..3 {
            irradiance[c] += dl[c] * omega;
        }
        solid_angle += omega;
        let d = painted.texel_direction(i, j);
        let wt = luminance_f64(dl) * omega;
        for c in 0..3 {
            weighted_dir[c] += wt * d[c];
            area_dir[c] += omega * d[c];
        }
    }
    // Weighting by removed luminance puts the light on the disc's centre of
    // energy, not on the halo's; fall back to the area centroid if nothing
    // was removed (a region no brighter than its ring).
    let dir = if norm(weighted_dir) > 0.0 {
        weighted_dir
    } else {
        area_dir
    };
    let n = norm(dir);
    let direction = if n > 0.0 {
        dir.map(|x| x / n)
    } else {
        [0.0, 1.0, 0.0]
    };
    let radiance = irradiance.map(|e| {
        if solid_angle > 0.0 {
            e / solid_angle
        } else {
            0.0
        }
    });
    RemovedLight {
        direction,
        solid_angle,
        radiance,
        irradiance,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neighbours_wrap_at_the_seam_and_cross_the_pole() {
        let (w, h) = (8, 4);
        let n: Vec<usize> = sphere_neighbours(0, w, h).collect();
        assert!(n.contains(&7), "left of column 0 is column 7: {n:?}");
        assert!(n.contains(&(w + 7)));
        // Above (0, 0) across the pole: (4, 0) and its row-0 neighbours.
        assert!(n.contains(&4) && n.contains(&3) && n.contains(&5), "{n:?}");
        let bottom: Vec<usize> = sphere_neighbours(3 * w + 1, w, h).collect();
        assert!(bottom.contains(&(3 * w + 5)), "{bottom:?}");
    }

    #[test]
    fn weighted_median_ignores_the_overcounted_pole_rows() {
        // Rows 0 and 3 (poles, small ΔΩ) are bright; rows 1–2 dim. Unweighted
        // the median would be a tie; weighted it must be the dim rows.
        let (w, h) = (8, 4);
        let data = (0..w * h)
            .map(|k| {
                if k / w == 0 || k / w == 3 {
                    [100.0; 3]
                } else {
                    [1.0; 3]
                }
            })
            .collect();
        let img = EquirectImage {
            width: w,
            height: h,
            data,
        };
        let m = weighted_median_luminance(&img, &row_solid_angles(w, h)).unwrap();
        assert_eq!(m, 1.0);
    }

    #[test]
    fn region_stops_at_threshold() {
        let (w, h) = (8, 4);
        let mut lum = vec![1.0f32; w * h];
        lum[9] = 10.0;
        lum[10] = 10.0;
        lum[20] = 10.0; // not connected to 9/10
        let r = grow_region(&lum, 9, 5.0, w, h);
        assert_eq!(r.len(), 2);
    }
}
