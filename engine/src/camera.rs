//! Camera matrices (right-handed, camera looking down −Z, Vulkan clip space: depth 0..1, +y
//! down). The glam build on these machines lacks the projection helpers, so they live here.
#![deny(unsafe_code)]
use glam::{Mat4, Vec3, Vec4};

/// Perspective projection for Vulkan: vertical field of view `fovy` (radians), depth in
/// [0, 1] from `near` to `far`, and y flipped so that +y is up on screen.
pub fn perspective_vk(fovy: f32, aspect: f32, near: f32, far: f32) -> Mat4 {
    let f = 1.0 / (0.5 * fovy).tan();
    let r = far / (near - far);
    Mat4::from_cols(
        Vec4::new(f / aspect, 0.0, 0.0, 0.0),
        Vec4::new(0.0, -f, 0.0, 0.0),
        Vec4::new(0.0, 0.0, r, -1.0),
        Vec4::new(0.0, 0.0, r * near, 0.0),
    )
}

/// Orthographic projection for Vulkan: the box [-half_w, half_w] × [-half_h, half_h] ×
/// [-near, -far] of view space to clip space, depth in [0, 1], y flipped like `perspective_vk`.
pub fn orthographic_vk(half_w: f32, half_h: f32, near: f32, far: f32) -> Mat4 {
    let r = 1.0 / (near - far);
    Mat4::from_cols(
        Vec4::new(1.0 / half_w, 0.0, 0.0, 0.0),
        Vec4::new(0.0, -1.0 / half_h, 0.0, 0.0),
        Vec4::new(0.0, 0.0, r, 0.0),
        Vec4::new(0.0, 0.0, r * near, 1.0),
    )
}

/// World → view for an eye at `eye` looking at `target`, with `up` roughly up. Looking along
/// `up` itself (straight up or down) uses another up vector rather than producing NaN.
pub fn look_at_rh(eye: Vec3, target: Vec3, up: Vec3) -> Mat4 {
    let f = (target - eye).normalize();
    let side = f.cross(up);
    let side = if side.length_squared() > 1e-10 { side } else { f.cross(up.any_orthonormal_vector()) };
    let s = side.normalize();
    let u = s.cross(f);
    Mat4::from_cols(
        Vec4::new(s.x, u.x, -f.x, 0.0),
        Vec4::new(s.y, u.y, -f.y, 0.0),
        Vec4::new(s.z, u.z, -f.z, 0.0),
        Vec4::new(-s.dot(eye), -u.dot(eye), f.dot(eye), 1.0),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clip(m: Mat4, p: Vec3) -> Vec3 {
        let c = m * p.extend(1.0);
        c.truncate() / c.w
    }

    #[test]
    fn near_and_far_planes_map_to_vulkan_depth_0_and_1() {
        let p = perspective_vk(1.0, 1.5, 0.1, 50.0);
        assert!((clip(p, Vec3::new(0.0, 0.0, -0.1)).z - 0.0).abs() < 1e-6);
        assert!((clip(p, Vec3::new(0.0, 0.0, -50.0)).z - 1.0).abs() < 1e-5);
        // +y in view space goes to −y in Vulkan clip space (the top of the screen).
        assert!(clip(p, Vec3::new(0.0, 1.0, -2.0)).y < 0.0);
    }

    #[test]
    fn orthographic_maps_its_box_to_vulkan_clip_space() {
        let p = orthographic_vk(2.0, 1.0, 0.5, 10.0);
        assert!((clip(p, Vec3::new(2.0, 1.0, -0.5)) - Vec3::new(1.0, -1.0, 0.0)).length() < 1e-6);
        assert!((clip(p, Vec3::new(-2.0, -1.0, -10.0)) - Vec3::new(-1.0, 1.0, 1.0)).length() < 1e-6);
    }

    #[test]
    fn looking_straight_down_is_finite() {
        let v = look_at_rh(Vec3::new(0.0, 5.0, 0.0), Vec3::ZERO, Vec3::Y);
        assert!(v.is_finite(), "{v:?}");
        let t = v * glam::Vec4::new(0.0, 0.0, 0.0, 1.0);
        assert!((t.z + 5.0).abs() < 1e-5, "{t:?}");
    }

    #[test]
    fn look_at_puts_the_target_on_the_negative_z_axis() {
        let v = look_at_rh(Vec3::new(0.0, 0.8, 3.2), Vec3::ZERO, Vec3::Y);
        let t = v * glam::Vec4::new(0.0, 0.0, 0.0, 1.0);
        assert!(t.x.abs() < 1e-6 && t.y.abs() < 1e-6 && t.z < 0.0);
        let eye = v * glam::Vec4::new(0.0, 0.8, 3.2, 1.0);
        assert!(eye.truncate().length() < 1e-6);
    }
}
