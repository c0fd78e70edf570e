//! One frame's state, computed once from `(Scene, FrameParams)` before any pass is recorded:
//! the shot script's overrides, the camera, the lights and the `Frame` uniform block. Every
//! technique reads it (`PassContext::frame` hands it to each pass), so none depends on another
//! having prepared its camera first.
#![deny(unsafe_code)]
use crate::context::Context;
use crate::error::{EngineError, Result};
use crate::memory::Ring;
use crate::scene::{Light, Scene, ShotOverrides, ShotScript};
use crate::view::{camera_state, frame_uniforms, CameraState, FrameUniforms, MAX_LIGHTS};
use ash::vk;

/// Per-frame values every pass closure can read through `PassContext::frame`.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameParams {
    /// Simulated seconds since the shot started (frame / fps).
    pub time: f64,
    pub width: u32,
    pub height: u32,
    /// The shot playing (index into `Scene::shots`).
    pub shot: usize,
    /// A cut: the first frame, a new shot, or a jump in time. Temporal state (exposure
    /// adaptation) starts over instead of blending from the previous frame.
    pub reset: bool,
    /// Simulated seconds since the previous frame.
    pub dt: f32,
}

impl FrameParams {
    /// Frame parameters at simulated time `time` of `scene`, following `prev` (None: the first
    /// frame). A change of shot, or time not moving forward, is a cut.
    pub fn at(scene: &crate::scene::Scene, time: f64, width: u32, height: u32, prev: Option<&FrameParams>) -> Self {
        let (shot, _) = scene.shot_at(time);
        let dt = prev.map_or(0.0, |p| time - p.time);
        let reset = prev.is_none_or(|p| p.shot != shot || !(dt > 0.0));
        FrameParams { time, width, height, shot, reset, dt: dt.max(0.0) as f32 }
    }
}

/// What every pass of one frame reads.
#[derive(Clone, Copy, Debug)]
pub struct FrameState {
    pub params: FrameParams,
    /// The shot script's values (only the usable ones are applied).
    pub overrides: ShotOverrides,
    pub camera: CameraState,
    pub uniforms: FrameUniforms,
    /// The in-flight slot this frame is recorded into: per-frame buffers (`memory::Ring`) are
    /// written and read at this index.
    pub slot: usize,
    /// Each instance's transform and material at this frame's time, as the lit-mesh push block
    /// holds them (`draw::push_for`); `instance_count` are valid.
    pub instances: [crate::draw::ForwardPush; crate::scene::MAX_INSTANCES],
    /// Each instance's model matrix (object → world) at this frame's time.
    pub models: [glam::Mat4; crate::scene::MAX_INSTANCES],
    pub instance_count: usize,
}

impl Default for FrameState {
    fn default() -> Self {
        FrameState {
            params: FrameParams::default(),
            overrides: ShotOverrides::default(),
            camera: CameraState::default(),
            uniforms: FrameUniforms::default(),
            slot: 0,
            instances: [crate::draw::ForwardPush::default(); crate::scene::MAX_INSTANCES],
            models: [glam::Mat4::IDENTITY; crate::scene::MAX_INSTANCES],
            instance_count: 0,
        }
    }
}

impl FrameState {
    /// Simulated seconds since the shot started.
    pub fn time(&self) -> f64 {
        self.params.time
    }

    /// Instance `i`'s push block at this frame's time (transform, material).
    pub fn push(&self, i: usize) -> crate::draw::ForwardPush {
        self.instances[i]
    }

    /// Instance `i`'s model matrix at this frame's time.
    pub fn model(&self, i: usize) -> glam::Mat4 {
        self.models[i]
    }

    /// Fills the instances' transforms of `scene` at this frame's time.
    pub fn with_instances(mut self, scene: &Scene) -> Self {
        let n = scene.instances.len().min(crate::scene::MAX_INSTANCES);
        for i in 0..n {
            self.instances[i] = crate::draw::push_for(scene, i, self.params.time);
            self.models[i] = scene.instances[i].model(self.params.time);
        }
        self.instance_count = n;
        self
    }
}

/// The frame constants: the lights of the `Frame` block, the shot scripts, and the uniform
/// buffers the block is written into (one per frame in flight).
pub struct FrameConstants {
    buffer: Ring,
    lights: Vec<Light>,
    /// Per shot, its Lua script if it has one, and the last error reported from it.
    scripts: Vec<Option<ShotScript>>,
    last_script_error: Option<String>,
}

impl FrameConstants {
    /// `extra_lights`: lights the scene implies, such as the sun extracted from its sky.
    pub fn new(ctx: &Context, scene: &Scene, extra_lights: &[Light]) -> Result<Self> {
        let lights: Vec<Light> = scene.lights.iter().chain(extra_lights).copied().collect();
        let shadow_slots = scene.shadow.is_some() as usize;
        if lights.len() + shadow_slots > MAX_LIGHTS {
            return Err(EngineError::Io {
                path: scene.path.clone(),
                reason: format!("{} lights (counting the sky's sun and the shadow light); the forward pass takes {MAX_LIGHTS}", lights.len() + shadow_slots),
            });
        }
        // Scripts load before anything is made, so a bad one leaks nothing.
        let scripts = scene.shots.iter().map(|s| s.script.as_deref().map(ShotScript::load).transpose()).collect::<std::result::Result<Vec<_>, _>>().map_err(EngineError::Script)?;
        let buffer = Ring::with_data(ctx, "frame_constants", vk::BufferUsageFlags::UNIFORM_BUFFER, &[FrameUniforms::default()])?;
        Ok(FrameConstants { buffer, lights, scripts, last_script_error: None })
    }

    /// Runs the shot's script, if any (an error is reported once and its last good values
    /// stay), and computes the frame's camera and uniform block.
    pub fn state(&mut self, scene: &Scene, params: &FrameParams, slot: usize) -> FrameState {
        let (shot, local) = scene.shot_at(params.time);
        let overrides = match self.scripts.get_mut(shot).and_then(Option::as_mut) {
            None => ShotOverrides::default(),
            Some(script) => {
                let (o, err) = script.update(local);
                if err.is_some() && err != self.last_script_error {
                    eprintln!("shot script error, keeping its last good values: {}", err.as_deref().unwrap_or_default());
                }
                self.last_script_error = err;
                o
            }
        };
        let uniforms = frame_uniforms(scene, &self.lights, &overrides, params.time, params.width, params.height);
        let camera = camera_state(scene, &overrides, params.time, params.width, params.height);
        FrameState { params: *params, overrides, camera, uniforms, slot, ..FrameState::default() }.with_instances(scene)
    }

    /// Writes the frame's uniform block. Call after the previous frame's fence was waited on.
    pub fn write(&mut self, state: &FrameState) -> Result<()> {
        self.buffer.write(state.slot, &[state.uniforms])
    }

    /// The `Frame` uniform buffer of in-flight slot `slot` (forward, shadow, sky, cube capture
    /// and the frustum view read it).
    pub fn buffer(&self, slot: usize) -> vk::Buffer {
        self.buffer.buffer(slot)
    }

    /// The lights of the `Frame` block, in order (the scene's, then the sky's sun).
    pub fn lights(&self) -> &[Light] {
        &self.lights
    }

    pub fn destroy(self, ctx: &Context) {
        self.buffer.destroy(ctx);
    }
}

/// Every engine frame graph: its passes read the frame's [`FrameState`].
pub type FrameGraph = rendergraph::Graph<FrameState>;

impl From<FrameParams> for FrameState {
    /// A frame state with only its parameters (runners and tests without a scene camera).
    fn from(params: FrameParams) -> Self {
        FrameState { params, ..Default::default() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> crate::scene::Scene {
        let text = "[scene]\nname = \"t\"\n[[camera]]\nname = \"c\"\nposition = [0.0, 0.0, 1.0]\ntarget = [0.0, 0.0, 0.0]\n\
                    [[shot]]\nname = \"a\"\ncamera = \"c\"\nduration = 1.0\n[[shot]]\nname = \"b\"\ncamera = \"c\"\nduration = 1.0\n";
        crate::scene::Scene::parse("t.toml", text, std::path::Path::new(".")).unwrap()
    }

    #[test]
    fn the_first_frame_a_new_shot_and_a_jump_back_are_cuts() {
        let s = scene();
        let first = FrameParams::at(&s, 0.0, 8, 8, None);
        assert!(first.reset && first.shot == 0 && first.dt == 0.0);
        let next = FrameParams::at(&s, 0.5, 8, 8, Some(&first));
        assert!(!next.reset && next.shot == 0 && (next.dt - 0.5).abs() < 1e-6);
        let cut = FrameParams::at(&s, 1.2, 8, 8, Some(&next));
        assert!(cut.reset && cut.shot == 1, "a new shot is a cut");
        let back = FrameParams::at(&s, 1.1, 8, 8, Some(&cut));
        assert!(back.reset && back.dt == 0.0, "time going back is a cut");
    }
}
