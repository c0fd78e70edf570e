//! The wrinkle normal map, generated (no package ships one): folds as a tileable height field
//! of sharp ridges, `h = Σ_k a_k · (1 − |sin(π (f_k · x) + φ_k)|)^2` over a few integer
//! directions f_k (so it tiles on the unit square), with a slow wobble along each fold; its
//! tangent-space normal `normalize(−depth · ∇h, 1)` stored as n · 0.5 + 0.5 in RGBA8.
#![deny(unsafe_code)]

/// The map's side in texels.
pub const SIZE: usize = 256;

/// Fold directions (integer, so the map tiles), amplitudes and phases.
const FOLDS: [([f64; 2], f64, f64); 5] = [([3.0, 1.0], 1.0, 0.3), ([5.0, -2.0], 0.6, 1.9), ([2.0, 4.0], 0.45, 4.1), ([7.0, 3.0], 0.3, 2.6), ([1.0, -6.0], 0.35, 5.3)];

fn height(x: f64, y: f64) -> f64 {
    let pi = std::f64::consts::PI;
    FOLDS
        .iter()
        .map(|&([fx, fy], a, phase)| {
            let wobble = 0.35 * (2.0 * pi * (fy * x - fx * y) + phase).sin();
            let s = (pi * (fx * x + fy * y) + phase + wobble).sin().abs();
            a * (1.0 - s).powi(2)
        })
        .sum()
}

/// The map's texels, row-major, `depth` scaling the folds' slopes.
pub fn texels(depth: f64) -> Vec<[u8; 4]> {
    let h = 1.0 / SIZE as f64;
    (0..SIZE * SIZE)
        .map(|i| {
            let (x, y) = ((i % SIZE) as f64 * h, (i / SIZE) as f64 * h);
            let dx = (height(x + h, y) - height(x - h, y)) / (2.0 * h);
            let dy = (height(x, y + h) - height(x, y - h)) / (2.0 * h);
            // Slopes in height units per UV unit, scaled into a tilt a texel can show.
            let s = depth * 0.04;
            let n = [-s * dx, -s * dy, 1.0];
            let l = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            let q = |c: f64| ((c / l * 0.5 + 0.5) * 255.0).round().clamp(0.0, 255.0) as u8;
            [q(n[0]), q(n[1]), q(n[2]), 255]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_map_tiles_and_tilts() {
        let t = super::texels(1.0);
        let n = super::SIZE;
        // Some texels lean well away from flat (folds), none points below the surface.
        let tilted = t.iter().filter(|p| p[2] < 240).count();
        assert!(tilted > n * n / 20, "only {tilted} texels tilt");
        assert!(t.iter().all(|p| p[2] >= 128));
        // Tileable: the height's wrap-around neighbours match (the folds' frequencies are integers).
        assert!((super::height(0.0, 0.3) - super::height(1.0, 0.3)).abs() < 1e-9);
        assert!((super::height(0.3, 0.0) - super::height(0.3, 1.0)).abs() < 1e-9);
    }
}
