//! The ice's refraction and multi-layer parallax: the eye ray, refracted into ice of index
//! `ETA` (1.31), reaches a rock layer at constant thickness d under the surface at a
//! tangent-space offset (u′ − u, v′ − v) = d·tan θt in the refracted ray's direction. Snell's
//! law bounds it even at grazing incidence: sin θt ≤ 1/η, so tan θt ≤ 1/√(η² − 1) ≈ 1.18
//! and the offset never exceeds 1.18·d. The same offset, scaled to the screen, shifts the
//! lookup into the copy of the scene colour. `glsl/include/ice.glsl` `ice_parallax_offset` is
//! the shader's.
#![deny(unsafe_code)]
use glam::{DVec2, DVec3};

/// The refractive index of ice.
pub const ETA: f64 = 1.31;

/// The largest tan θt refraction into ice can give: 1/√(η² − 1), at grazing incidence.
pub fn max_tan_transmitted() -> f64 {
    1.0 / (ETA * ETA - 1.0).sqrt()
}

/// The tangent-space offset at which the refracted eye ray meets the layer `thickness` under
/// the surface. `to_eye`: unit vector from the surface towards the eye, tangent space (z along
/// the normal). An eye below the surface (z ≤ 0) is treated as grazing.
pub fn parallax_offset_f64(to_eye: DVec3, thickness: f64) -> DVec2 {
    let lateral = DVec2::new(to_eye.x, to_eye.y);
    let sin_i = lateral.length().min(1.0);
    if sin_i == 0.0 {
        return DVec2::ZERO;
    }
    let sin_t = sin_i / ETA;
    let tan_t = sin_t / (1.0 - sin_t * sin_t).sqrt();
    // The ray travels away from the eye: its lateral direction is −lateral.
    -lateral / sin_i * (thickness * tan_t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_offset_is_bounded_at_grazing_angles_and_zero_head_on() {
        assert!((max_tan_transmitted() - 1.18).abs() < 0.002);
        assert_eq!(parallax_offset_f64(DVec3::Z, 0.3), DVec2::ZERO);
        for deg in [0.0f64, 1e-6, 0.1, 10.0, 45.0, 80.0, 89.999, 90.0] {
            let e = deg.to_radians();
            let to_eye = DVec3::new(e.sin(), 0.0, e.cos());
            let off = parallax_offset_f64(to_eye, 1.0);
            assert!(off.is_finite() && off.length() <= max_tan_transmitted() + 1e-12, "{deg}°: {off}");
        }
        let below = parallax_offset_f64(DVec3::new(0.6, 0.8, -0.1).normalize(), 2.0);
        assert!(below.is_finite() && below.length() <= 2.0 * max_tan_transmitted() + 1e-12);
    }
}
