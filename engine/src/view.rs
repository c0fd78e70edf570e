//! What a frame is seen through: the shot's camera (moved by its script), the lights and the
//! `Frame` uniform block. Computed once per frame (`frame_state::FrameState`) and read by every
//! technique, so no technique depends on another having prepared it first.
#![deny(unsafe_code)]
use crate::camera::{look_at_rh, perspective_vk};
use crate::scene::{Camera, Light, LightKind, Scene, Shadow, ShadowKind, ShotOverrides};
use glam::{Mat4, Vec3, Vec4};

/// Lights the forward shader takes (`glsl/include/forward.glsl`).
pub const MAX_LIGHTS: usize = 8;

/// One light in the `Frame` block (`glsl/include/forward.glsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
struct GpuLight {
    position: Vec4,
    radiance: Vec4,
    axis: Vec4,
    cone: Vec4,
}

/// The `Frame` uniform block, written by the host before each frame.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameUniforms {
    view_proj: Mat4,
    eye: Vec4,
    ambient: Vec4,
    fog_color: Vec4,
    fog: Vec4,
    shadow_view_proj: Mat4,
    shadow: Vec4,
    lights: [GpuLight; MAX_LIGHTS],
}

/// World → clip for `camera` at `aspect`.
pub fn view_proj(camera: &Camera, aspect: f32) -> Mat4 {
    view_proj_from(camera, camera.position, camera.target, aspect)
}

/// As [`view_proj`], with the camera moved (by a shot script) to `position`, looking at `target`.
fn view_proj_from(camera: &Camera, position: [f32; 3], target: [f32; 3], aspect: f32) -> Mat4 {
    let proj = perspective_vk(camera.fov_deg.to_radians(), aspect, camera.near, camera.far);
    proj * look_at_rh(Vec3::from(position), Vec3::from(target), Vec3::Y)
}

fn gpu_light(l: &Light) -> GpuLight {
    let kind = match l.kind {
        LightKind::Directional => 0.0,
        LightKind::Point => 1.0,
        LightKind::Spot => 2.0,
    };
    let towards = Vec3::from(l.direction.unwrap_or([0.0, 1.0, 0.0]));
    let position = if l.kind == LightKind::Directional { towards } else { Vec3::from(l.position.unwrap_or_default()) };
    let (inner, outer) = (l.spot_inner_deg.to_radians().cos(), l.spot_outer_deg.to_radians().cos());
    GpuLight {
        position: position.extend(kind),
        radiance: (Vec3::from(l.color) * l.intensity).extend(0.0),
        axis: (-towards).extend(outer),
        cone: Vec4::new(inner, 0.0, 0.0, 0.0),
    }
}

/// The shadow light at time `t` as a light of the `Frame` block.
fn shadow_light(s: &Shadow, t: f64) -> Light {
    let (eye, target) = s.placement(t);
    let towards = (eye - target).normalize();
    let (kind, position) = match s.kind {
        ShadowKind::Spot => (LightKind::Spot, Some(eye.to_array())),
        ShadowKind::Directional => (LightKind::Directional, None),
    };
    let half = 0.5 * s.fov_deg;
    Light { kind, color: s.color, intensity: s.intensity, direction: Some(towards.to_array()), position, spot_inner_deg: 0.8 * half, spot_outer_deg: half }
}

/// The camera a frame is seen from: the shot's, moved by its script where the script's values
/// are usable.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CameraState {
    pub view_proj: Mat4,
    pub eye: Vec3,
    pub target: Vec3,
    pub near: f32,
    pub far: f32,
}

/// The shot's camera at time `t`, with the script's overrides applied when they are usable:
/// finite, and a camera that looks somewhere; otherwise the scene file's stand.
pub fn camera_state(scene: &Scene, script: &ShotOverrides, t: f64, width: u32, height: u32) -> CameraState {
    let (shot, _) = scene.shot_at(t);
    let camera = &scene.cameras[scene.shots[shot].camera];
    let finite = |p: &[f32; 3]| p.iter().all(|x| x.is_finite());
    let mut position = script.camera_position.filter(finite).unwrap_or(camera.position);
    let mut target = script.camera_target.filter(finite).unwrap_or(camera.target);
    if position == target {
        (position, target) = (camera.position, camera.target);
    }
    let view_proj = view_proj_from(camera, position, target, width as f32 / height.max(1) as f32);
    CameraState { view_proj, eye: Vec3::from(position), target: Vec3::from(target), near: camera.near, far: camera.far }
}

/// The `Frame` block for simulated time `t`: the shot's camera and fog, every light, and the
/// shadow light (last) with its depth-map transform.
pub fn frame_uniforms(scene: &Scene, lights: &[Light], script: &ShotOverrides, t: f64, width: u32, height: u32) -> FrameUniforms {
    let (shot, _) = scene.shot_at(t);
    let shot = &scene.shots[shot];
    let c = camera_state(scene, script, t, width, height);
    let position = c.eye.to_array();
    let mut u = FrameUniforms {
        view_proj: c.view_proj,
        eye: Vec3::from(position).extend(1.0),
        ambient: Vec3::from(scene.ambient).extend(lights.len().min(MAX_LIGHTS) as f32),
        ..Default::default()
    };
    if let Some(f) = shot.fog {
        let density = script.fog_density.filter(|d| d.is_finite() && *d >= 0.0).unwrap_or(f.density);
        u.fog_color = Vec3::from(f.color).extend(density);
        u.fog = Vec4::new(f.start, 0.0, 0.0, 0.0);
    }
    if let Some(s) = &scene.snow {
        u.fog.y = s.amount_at(t, script.snow);
    }
    let gain = script.light_intensity.filter(|g| g.is_finite() && *g >= 0.0).unwrap_or(1.0);
    for (slot, l) in u.lights.iter_mut().zip(lights) {
        *slot = gpu_light(&Light { intensity: l.intensity * gain, ..*l });
    }
    u.shadow.z = -1.0;
    if let (Some(s), true) = (&scene.shadow, lights.len() < MAX_LIGHTS) {
        let n = lights.len();
        let light = shadow_light(s, t);
        u.lights[n] = gpu_light(&Light { intensity: light.intensity * gain, ..light });
        u.ambient.w = (n + 1) as f32;
        u.shadow_view_proj = s.view_proj(t);
        u.shadow = Vec4::new(1.0 / s.size as f32, s.pcf as f32, n as f32, s.normal_offset * s.texel_at_unit_w());
    }
    u
}
