//! Equirectangular (longitude–latitude) sky images: direction ↔ pixel,
//! exact per-texel solid angle, luminance and radiant energy.
//!
//! The mapping is the one in `shared/conventions.md`, which outside tools
//! and tests rely on:
//! u = 0.5 + atan2(d.x, −d.z)/(2π), v = acos(clamp(d.y, −1, 1))/π, with
//! (u, v) = (0, 0) at the top-left texel corner and pixel centres at
//! ((i + 0.5)/W, (j + 0.5)/H). So the centre column (u = 0.5) looks down −Z,
//! the top row is the zenith (+Y), and the u = 0/1 seam looks down +Z.

use std::f64::consts::PI;

/// A linear-RGB radiance image in equirectangular layout: row-major, top row
/// (zenith) first, `data.len() == width * height`.
#[derive(Clone, Debug, PartialEq)]
pub struct EquirectImage {
    pub width: usize,
    pub height: usize,
    pub data: Vec<[f32; 3]>,
}

impl EquirectImage {
    /// A `width × height` image filled with one radiance.
    pub fn filled(width: usize, height: usize, rgb: [f32; 3]) -> Self {
        Self {
            width,
            height,
            data: vec![rgb; width * height],
        }
    }

    pub fn texel(&self, i: usize, j: usize) -> [f32; 3] {
        self.data[j * self.width + i]
    }

    /// Unit direction through the centre of texel (i, j).
    pub fn texel_direction(&self, i: usize, j: usize) -> [f64; 3] {
        uv_to_direction(
            (i as f64 + 0.5) / self.width as f64,
            (j as f64 + 0.5) / self.height as f64,
        )
    }

    /// Texel (i, j) whose area contains direction `d`.
    pub fn direction_to_texel(&self, d: [f64; 3]) -> (usize, usize) {
        let (u, v) = direction_to_uv(d);
        // u = 1 and v = 1 are the far edges of the last column/row.
        let i = ((u * self.width as f64) as usize).min(self.width - 1);
        let j = ((v * self.height as f64) as usize).min(self.height - 1);
        (i, j)
    }
}

/// (u, v) of a direction, per conventions.md. `d` need not be normalized.
pub fn direction_to_uv(d: [f64; 3]) -> (f64, f64) {
    let n = norm(d);
    let y = if n > 0.0 { d[1] / n } else { 1.0 };
    let u = 0.5 + d[0].atan2(-d[2]) / (2.0 * PI);
    let v = y.clamp(-1.0, 1.0).acos() / PI;
    (u, v)
}

/// Inverse of [`direction_to_uv`]: θ = vπ from +Y, φ = (u − 0.5)·2π with
/// sin φ along +X and cos φ along −Z.
pub fn uv_to_direction(u: f64, v: f64) -> [f64; 3] {
    let theta = v * PI;
    let phi = (u - 0.5) * 2.0 * PI;
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    [st * sp, ct, -st * cp]
}

/// Exact solid angle of one texel in row `j` of a `width × height` equirect
/// image: ΔΩ = Δφ·(cos θ₀ − cos θ₁), the integral of sin θ dθ dφ over the
/// texel. The midpoint form sin θ·Δθ·Δφ is only approximate and is worst at
/// the poles; see techniques.md §C for why exact weights matter when a sun is
/// 10⁵× the sky.
///
/// cos θ₀ − cos θ₁ is evaluated as 2·sin((θ₀+θ₁)/2)·sin((θ₁−θ₀)/2), the same
/// value without the cancellation of two nearly equal cosines near the poles.
pub fn texel_solid_angle(j: usize, width: usize, height: usize) -> f64 {
    let d_phi = 2.0 * PI / width as f64;
    let d_theta = PI / height as f64;
    let theta_mid = (j as f64 + 0.5) * d_theta;
    d_phi * 2.0 * theta_mid.sin() * (0.5 * d_theta).sin()
}

/// [`texel_solid_angle`] for every row; every texel of a row has the same one.
pub fn row_solid_angles(width: usize, height: usize) -> Vec<f64> {
    (0..height)
        .map(|j| texel_solid_angle(j, width, height))
        .collect()
}

/// Luminance of linear Rec.709 RGB, computed in f32 as conventions.md says.
pub fn luminance(rgb: [f32; 3]) -> f32 {
    0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]
}

/// The same weights in f64, for radiance differences accumulated in f64.
pub fn luminance_f64(rgb: [f64; 3]) -> f64 {
    0.2126 * rgb[0] + 0.7152 * rgb[1] + 0.0722 * rgb[2]
}

/// A texel with a NaN or ±Inf channel carries no usable radiance: it is read
/// as black everywhere in this module (and counted by the callers that care).
pub fn is_finite_texel(rgb: [f32; 3]) -> bool {
    rgb.iter().all(|c| c.is_finite())
}

/// Radiant energy per channel, Σ L·ΔΩ over the sphere (for a uniform sky of
/// radiance L this is 4πL). Non-finite texels count as 0. Summed in f64 row by
/// row, so that the 10⁵ dynamic range of a sun does not swamp the sky.
pub fn sky_energy(img: &EquirectImage) -> [f64; 3] {
    let omegas = row_solid_angles(img.width, img.height);
    let mut total = [0.0f64; 3];
    for (j, omega) in omegas.iter().enumerate() {
        let mut row = [0.0f64; 3];
        for px in &img.data[j * img.width..(j + 1) * img.width] {
            if is_finite_texel(*px) {
                for c in 0..3 {
                    row[c] += px[c] as f64;
                }
            }
        }
        for c in 0..3 {
            total[c] += row[c] * omega;
        }
    }
    total
}

pub(crate) fn norm(d: [f64; 3]) -> f64 {
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// Angle between two directions in radians, via atan2(|a×b|, a·b), which
/// stays accurate for the sub-degree angles the tests compare.
pub fn angle_between(a: [f64; 3], b: [f64; 3]) -> f64 {
    let cross = [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ];
    let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    norm(cross).atan2(dot)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texel_solid_angles_sum_to_four_pi() {
        for &(w, h) in &[(4, 2), (64, 32), (1024, 512), (4096, 2048)] {
            let sum: f64 = row_solid_angles(w, h).iter().map(|o| o * w as f64).sum();
            let rel = (sum - 4.0 * PI).abs() / (4.0 * PI);
            assert!(rel < 1e-9, "{w}x{h}: Σ ΔΩ = {sum}, rel err {rel:e}");
        }
    }

    #[test]
    fn exact_solid_angle_differs_from_midpoint_form_at_the_pole() {
        // At the top row the midpoint form sin θ·Δθ·Δφ is off by ~Δθ²/24
        // relative; the exact form must not equal it there.
        let (w, h) = (16, 8);
        let exact = texel_solid_angle(0, w, h);
        let dt = PI / h as f64;
        let midpoint = (0.5 * dt).sin() * dt * (2.0 * PI / w as f64);
        assert!((exact - midpoint).abs() / exact > 1e-3);
        let direct = (2.0 * PI / w as f64) * (1.0 - dt.cos());
        assert!((exact - direct).abs() / exact < 1e-14);
    }

    #[test]
    fn direction_pixel_round_trip_matches_conventions() {
        // Centre column looks down −Z, top row is +Y, the seam is +Z.
        let (u, v) = direction_to_uv([0.0, 0.0, -1.0]);
        assert!((u - 0.5).abs() < 1e-15 && (v - 0.5).abs() < 1e-15);
        let (u, _) = direction_to_uv([1.0, 0.0, 0.0]);
        assert!((u - 0.75).abs() < 1e-15);
        let (u, _) = direction_to_uv([0.0, 0.0, 1.0]);
        assert!(u.abs() < 1e-15 || (u - 1.0).abs() < 1e-15);
        let (_, v) = direction_to_uv([0.0, 1.0, 0.0]);
        assert!(v.abs() < 1e-15);

        let img = EquirectImage::filled(64, 32, [0.0; 3]);
        for j in 0..32 {
            for i in 0..64 {
                let d = img.texel_direction(i, j);
                assert!((norm(d) - 1.0).abs() < 1e-14);
                assert_eq!(img.direction_to_texel(d), (i, j));
            }
        }
    }

    #[test]
    fn uniform_sky_energy_is_four_pi_radiance() {
        let img = EquirectImage::filled(128, 64, [1.0, 2.0, 0.5]);
        let e = sky_energy(&img);
        for (c, want) in [1.0, 2.0, 0.5].iter().enumerate() {
            assert!((e[c] - 4.0 * PI * want).abs() < 1e-9 * 4.0 * PI * want);
        }
    }

    #[test]
    fn luminance_weights_sum_to_one() {
        assert!((luminance([1.0, 1.0, 1.0]) - 1.0).abs() < 1e-6);
        assert_eq!(luminance([0.0, 1.0, 0.0]), 0.7152);
    }
}
