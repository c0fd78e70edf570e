//! The ray/box slab test, robust: a direction component of 0 gives the slab (−∞, +∞) when the
//! origin lies within it (an origin on a face included) and no hit otherwise — never the
//! 0·∞ = NaN of the textbook (bmin − o)·(1/d); a grazing ray (in a face's plane) hits.
//! `slab_f64` is the reference; `glsl/include/ice.glsl` `ice_slab` is the shader's, in f32.
#![deny(unsafe_code)]
use glam::DVec3;

/// The ray o + t·d (t ≥ 0) against the box [lo, hi]: the parameter interval inside it, or
/// None. An origin inside the box gives t_near = 0.
pub fn slab_f64(o: DVec3, d: DVec3, lo: DVec3, hi: DVec3) -> Option<(f64, f64)> {
    let (mut near, mut far) = (0.0f64, f64::INFINITY);
    for a in 0..3 {
        if d[a] == 0.0 {
            if o[a] < lo[a] || o[a] > hi[a] {
                return None;
            }
            continue;
        }
        let (t1, t2) = ((lo[a] - o[a]) / d[a], (hi[a] - o[a]) / d[a]);
        near = near.max(t1.min(t2));
        far = far.min(t1.max(t2));
    }
    (near <= far).then_some((near, far))
}

/// How deep a hit is, or how far a miss passes, relative to the box's size: the slack of the
/// intersected slabs ((far − near)·|d| / size, positive for a hit). Where it is near 0 the f32
/// shader and this f64 reference may classify differently and neither is wrong. A zero
/// direction component's own comparison is exact in both, so it does not enter.
pub fn margin_f64(o: DVec3, d: DVec3, lo: DVec3, hi: DVec3) -> f64 {
    let (mut near, mut far) = (0.0f64, f64::INFINITY);
    for a in 0..3 {
        if d[a] == 0.0 {
            continue;
        }
        let (t1, t2) = ((lo[a] - o[a]) / d[a], (hi[a] - o[a]) / d[a]);
        near = near.max(t1.min(t2));
        far = far.min(t1.max(t2));
    }
    let scale = (hi - lo).max_element().max(1e-30);
    if far.is_infinite() { f64::INFINITY } else { (far - near) * d.length() / scale }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LO: DVec3 = DVec3::new(-1.0, -2.0, -0.5);
    const HI: DVec3 = DVec3::new(1.0, 2.0, 0.5);

    #[test]
    fn parallel_rays_hit_inside_their_slab_and_miss_outside() {
        assert!(slab_f64(DVec3::new(0.0, 0.0, -3.0), DVec3::Z, LO, HI).is_some());
        assert!(slab_f64(DVec3::new(1.5, 0.0, -3.0), DVec3::Z, LO, HI).is_none());
        // On a face, running along it: inside the closed slab.
        assert_eq!(slab_f64(DVec3::new(1.0, 0.0, -3.0), DVec3::Z, LO, HI), Some((2.5, 3.5)));
    }

    #[test]
    fn an_origin_inside_starts_at_zero_and_a_box_behind_is_missed() {
        assert_eq!(slab_f64(DVec3::ZERO, DVec3::X, LO, HI), Some((0.0, 1.0)));
        assert!(slab_f64(DVec3::new(3.0, 0.0, 0.0), DVec3::X, LO, HI).is_none());
        assert!(slab_f64(DVec3::new(3.0, 0.0, 0.0), -DVec3::X, LO, HI).is_some());
    }

    #[test]
    fn a_grazing_ray_along_an_edge_hits() {
        let r = slab_f64(DVec3::new(-3.0, 2.0, 0.5), DVec3::X, LO, HI);
        assert_eq!(r, Some((2.0, 4.0)));
    }
}
