//! What the particle passes share on the GPU: the per-frame `ParticleFrame` block (the shadow
//! light's and the camera's frames) and the static emitter table (`glsl/include/particles.glsl`).
use crate::context::Context;
use crate::error::Result;
use crate::memory::{Buffer, Ring};
use crate::scene::{Particles, Shadow, ShadowKind};
use crate::view::CameraState;
use ash::vk;
use glam::{Mat4, UVec4, Vec3, Vec4};

#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct ParticleFrame {
    pub light_view_proj: Mat4,
    pub light_eye: Vec4,
    pub light_forward: Vec4,
    pub light_right: Vec4,
    pub light_up: Vec4,
    pub light_towards: Vec4,
    pub light_radiance: Vec4,
    pub view_proj: Mat4,
    pub eye: Vec4,
    pub camera_right: Vec4,
    pub camera_up: Vec4,
    pub counts: UVec4,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct EmitterGpu {
    pub albedo_opacity: Vec4,
    pub shape: Vec4,
    pub range: UVec4,
}

/// The emitter table, in scene order, with each emitter's first particle.
pub fn emitter_table(p: &Particles) -> Vec<EmitterGpu> {
    let mut first = 0;
    p.emitters
        .iter()
        .map(|e| {
            let row = EmitterGpu {
                albedo_opacity: Vec3::from(e.albedo).extend(e.opacity),
                shape: Vec4::new(e.size, e.density, e.g, 0.0),
                range: UVec4::new(first, e.count, 0, 0),
            };
            first += e.count;
            row
        })
        .collect()
}

/// The block for time `t`: the shadow light at its keyed placement, the camera as the forward
/// pass sees it, and the soft-particle scale.
pub fn particle_frame(shadow: &Shadow, camera: &CameraState, p: &Particles, sh_coeffs: u32, t: f64) -> ParticleFrame {
    let (eye, target) = shadow.placement(t);
    let forward = (target - eye).normalize();
    let view = crate::camera::look_at_rh(eye, target, Vec3::Y);
    let (right, up) = (view.row(0).truncate(), view.row(1).truncate());
    let (towards, radiance) = match shadow.kind {
        ShadowKind::Spot => (eye.extend(1.0), (Vec3::from(shadow.color) * shadow.intensity).extend((0.5 * shadow.fov_deg).to_radians().cos())),
        ShadowKind::Directional => ((-forward).extend(0.0), (Vec3::from(shadow.color) * shadow.intensity).extend(-1.0)),
    };
    let cam_forward = (camera.target - camera.eye).normalize_or(Vec3::NEG_Z);
    let cam_right = cam_forward.cross(Vec3::Y).normalize_or(Vec3::X);
    let cam_up = cam_right.cross(cam_forward);
    ParticleFrame {
        light_view_proj: shadow.view_proj(t),
        light_eye: eye.extend(shadow.near),
        light_forward: forward.extend(shadow.far),
        light_right: right.extend(0.0),
        light_up: up.extend(0.0),
        light_towards: towards,
        light_radiance: radiance,
        view_proj: camera.view_proj,
        eye: camera.eye.extend(camera.near),
        camera_right: cam_right.extend(camera.far),
        camera_up: cam_up.extend(p.soft_scale),
        counts: UVec4::new(p.emitters.len() as u32, sh_coeffs, p.total(), 0),
    }
}

/// The scene's constant ambient radiance as one SH coefficient (c0 = √(4π)·L), the ambient of
/// particles and hair in scenes without PRT's captured SH.
pub fn ambient_sh(ctx: &Context, scene: &crate::scene::Scene, name: &str) -> Result<Buffer> {
    let c0 = scene.ambient.map(|a| a * (4.0 * std::f32::consts::PI).sqrt());
    Buffer::with_data(ctx, name, vk::BufferUsageFlags::STORAGE_BUFFER, &[[c0[0], c0[1], c0[2], 0.0]])
}

/// The host-written buffers: the frame block (one per frame in flight) and the emitter table.
pub struct ParticleBuffers {
    pub frame: Ring,
    pub emitters: Buffer,
}

impl ParticleBuffers {
    pub fn new(ctx: &Context, p: &Particles) -> Result<Self> {
        let frame = Ring::with_data(ctx, "particle_frame", vk::BufferUsageFlags::UNIFORM_BUFFER, &[ParticleFrame::default()])?;
        match Buffer::with_data(ctx, "particles.emitters", vk::BufferUsageFlags::STORAGE_BUFFER, &emitter_table(p)) {
            Ok(emitters) => Ok(ParticleBuffers { frame, emitters }),
            Err(e) => {
                frame.destroy(ctx);
                Err(e)
            }
        }
    }

    pub fn destroy(self, ctx: &Context) {
        self.frame.destroy(ctx);
        self.emitters.destroy(ctx);
    }
}
