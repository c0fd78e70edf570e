//! The main mountain shader's material choice, as its f64 twin: a programmable slope-based
//! snow/rock blend, overridden by vertex colours exactly as the seed has it — R forces bumpy
//! snow, G forces bumpy rock, B forces smooth snow (the overrides also hide UV seams).
#![deny(unsafe_code)]

/// The blend's knobs (`[terrain]`): snow lies where the surface is flatter than `slope_snow`
/// (cos of the angle from vertical, i.e. n·up) and fades out to rock by `slope_rock`, above
/// `snow_line` (normalised height) with a fade of `snow_fade` either side.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlendParams {
    pub slope_snow: f64,
    pub slope_rock: f64,
    pub snow_line: f64,
    pub snow_fade: f64,
}

/// What a terrain point is made of: `snow` in [0, 1] (the rest rock), and `bumpy` in [0, 1]
/// (1: the detail normal map applies; 0: smooth snow).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Material {
    pub snow: f64,
    pub bumpy: f64,
}

fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    if e1 <= e0 {
        return if x < e0 { 0.0 } else { 1.0 };
    }
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The slope/altitude blend alone: snow on surfaces facing up (n·up ≥ `slope_snow`) above the
/// snow line, rock on steep ones (n·up ≤ `slope_rock`); a vertical face gets none.
pub fn slope_snow_f64(up: f64, height: f64, p: &BlendParams) -> f64 {
    let slope = smoothstep(p.slope_rock, p.slope_snow, up);
    let altitude = smoothstep(p.snow_line - p.snow_fade, p.snow_line + p.snow_fade, height);
    slope * altitude
}

/// The material with the vertex-colour overrides (`rgb` in [0, 1]): each channel pulls the
/// slope blend towards its own material by its weight, in the seed's order of precedence —
/// G (bumpy rock) over R (bumpy snow) over B (smooth snow), so a vertex painted G is rock
/// whatever else it holds. The untouched remainder keeps the slope blend, and is bumpy where
/// it is rock or snow alike.
pub fn material_f64(up: f64, height: f64, rgb: [f64; 3], p: &BlendParams) -> Material {
    let [r, g, b] = rgb.map(|c| c.clamp(0.0, 1.0));
    let base = slope_snow_f64(up, height, p);
    // Smooth snow first, then bumpy snow, then bumpy rock on top: the later wins where both.
    let (mut snow, mut bumpy) = (base, 1.0);
    snow += (1.0 - snow) * b;
    bumpy *= 1.0 - b;
    snow += (1.0 - snow) * r;
    bumpy += (1.0 - bumpy) * r;
    snow *= 1.0 - g;
    bumpy += (1.0 - bumpy) * g;
    Material { snow, bumpy }
}

/// Vertex colours painted by rules: ridges (a convex crest: the Laplacian of the height below
/// −`ridge`, per metre) get R, cliffs steeper than `slope_rock` get G, and low flat ground
/// below the snow line gets B (valley floors of smooth drifted snow).
pub fn paint_rule(up: f64, height: f64, laplacian: f64, ridge: f64, p: &BlendParams) -> [f32; 4] {
    let r = (laplacian < -ridge && up > p.slope_rock) as u8 as f32;
    let g = (up < p.slope_rock) as u8 as f32;
    let b = (height < p.snow_line - p.snow_fade && up > p.slope_snow) as u8 as f32;
    [r, g, b, 1.0]
}

#[cfg(test)]
mod tests {
    use super::*;

    const P: BlendParams = BlendParams { slope_snow: 0.85, slope_rock: 0.6, snow_line: 0.4, snow_fade: 0.05 };

    #[test]
    fn a_vertical_face_gets_no_snow_and_flat_ground_above_the_line_all_of_it() {
        assert_eq!(slope_snow_f64(0.0, 1.0, &P), 0.0);
        assert_eq!(slope_snow_f64(1.0, 1.0, &P), 1.0);
        assert_eq!(slope_snow_f64(1.0, 0.0, &P), 0.0, "below the snow line");
        let mid = slope_snow_f64(0.725, 1.0, &P);
        assert!(mid > 0.0 && mid < 1.0);
    }

    #[test]
    fn the_overrides_follow_the_seed() {
        // Unpainted: the slope blend, bumpy.
        assert_eq!(material_f64(1.0, 1.0, [0.0; 3], &P), Material { snow: 1.0, bumpy: 1.0 });
        assert_eq!(material_f64(0.0, 1.0, [0.0; 3], &P), Material { snow: 0.0, bumpy: 1.0 });
        // R forces bumpy snow, even on a cliff.
        assert_eq!(material_f64(0.0, 0.0, [1.0, 0.0, 0.0], &P), Material { snow: 1.0, bumpy: 1.0 });
        // G forces bumpy rock, even on a flat snowfield.
        assert_eq!(material_f64(1.0, 1.0, [0.0, 1.0, 0.0], &P), Material { snow: 0.0, bumpy: 1.0 });
        // B forces smooth snow.
        assert_eq!(material_f64(0.0, 0.0, [0.0, 0.0, 1.0], &P), Material { snow: 1.0, bumpy: 0.0 });
        // G wins over R and B.
        assert_eq!(material_f64(1.0, 1.0, [1.0, 1.0, 1.0], &P).snow, 0.0);
    }

    #[test]
    fn the_material_stays_in_range_and_moves_monotonically_with_each_weight() {
        let mut rng = crate::rng::XorShift64(5);
        for _ in 0..10_000 {
            let (up, h) = (rng.next_f64(), rng.next_f64());
            let rgb = [rng.next_f64(), rng.next_f64(), rng.next_f64()];
            let m = material_f64(up, h, rgb, &P);
            assert!((0.0..=1.0).contains(&m.snow) && (0.0..=1.0).contains(&m.bumpy), "{m:?}");
            let more_g = material_f64(up, h, [rgb[0], (rgb[1] + 0.1).min(1.0), rgb[2]], &P);
            assert!(more_g.snow <= m.snow + 1e-15, "more G, more rock");
            let more_r = material_f64(up, h, [(rgb[0] + 0.1).min(1.0), rgb[1], rgb[2]], &P);
            assert!(more_r.snow >= m.snow - 1e-15 && more_r.bumpy >= m.bumpy - 1e-15, "more R, more bumpy snow");
        }
    }
}
