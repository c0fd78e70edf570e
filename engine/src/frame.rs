//! Builds one frame's render graph for a scene and a target, and what the passes read per frame.
use crate::frame_state::FrameGraph;
use crate::display::{add_present_blit, add_readback};
use crate::renderer::SceneObjects;
use crate::techniques::forward::ForwardInputs;
use ash::vk;
use rendergraph::{Access, BufferDesc, BufferImport, ImageDesc, ImageImport, ResourceId};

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

/// Where a frame goes.
#[derive(Clone, Copy, Debug)]
pub enum Target {
    /// Read the encoded and the linear HDR image back to the host.
    Capture,
    /// Blit onto a swapchain image of this format; with `screenshot`, also read the encoded
    /// frame back (for `run --screenshot`).
    Window { format: vk::Format, screenshot: bool },
}

/// Debug views an artist can turn on; each is a pass that exists only while it is on.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Views {
    /// The shadow light's frustum as lines (key F in `run`, `--view shadow_frustum`).
    pub shadow_frustum: bool,
    /// The tone-map overlay: histogram, ceilings, map, curve, exposure (key H, `--overlay`).
    pub overlay: bool,
    /// Particles and hair cards show their self-shadowing term alone (key T in `run`,
    /// `--view hair-shadow`).
    pub hair_shadow: bool,
}

impl Views {
    /// Parses `--view NAME`.
    pub fn parse(names: &[String]) -> Result<Views, String> {
        let mut v = Views::default();
        for n in names {
            match n.as_str() {
                "shadow_frustum" => v.shadow_frustum = true,
                "hair-shadow" => v.hair_shadow = true,
                other => return Err(format!("unknown view {other:?}; expected one of: shadow_frustum, hair-shadow")),
            }
        }
        Ok(v)
    }
}

/// The imported resources the caller binds every frame.
#[derive(Clone, Debug, Default)]
pub struct Outputs {
    pub ldr_readback: Option<ResourceId>,
    pub hdr_readback: Option<ResourceId>,
    pub swapchain: Option<ResourceId>,
    /// The imported sky texture, bound once.
    pub sky_texture: Option<ResourceId>,
    /// The imported light maps (index as in `Forward::lightmaps`), bound once.
    pub lightmaps: Vec<ResourceId>,
    /// The tone map's persistent state buffer, bound once.
    pub tone_state: Option<ResourceId>,
    /// Capture only: the host buffer the frame's SH coefficients are copied into (PRT scenes).
    pub sh_readback: Option<ResourceId>,
    /// The particles' persistent state buffer, bound once.
    pub particle_state: Option<ResourceId>,
}

/// Bytes per pixel of the two readbacks (HDR: the default float16 scene colour;
/// `techniques::hdr::bytes` gives it for any).
pub const LDR_BYTES: u64 = 4;
pub const HDR_BYTES: u64 = 8;

/// How a host readback buffer is imported: written by the frame, read by the host after it.
pub fn readback_import() -> BufferImport {
    BufferImport { initial: None, final_access: Access::HostRead, read_only: false }
}

/// A scene's frame graph: its passes, the display encode, and the target's output passes.
pub fn build(objects: &SceneObjects, target: Target, views: Views, width: u32, height: u32) -> (FrameGraph, Outputs) {
    let SceneObjects { scene, geometry, constants, sky, shadow, skinning, forward, display, frustum_view, tonemap, prt, particles, hair } = objects;
    let frame = constants.buffer();
    let (sky, shadow) = (sky.as_ref(), shadow.as_ref());
    let mut g = FrameGraph::typed();
    let mut out = Outputs::default();
    let skinned = skinning.as_ref().map(|s| s.add_pass(&mut g, &geometry.skinned)).unwrap_or_default();
    let shadow_map = shadow.map(|s| s.add_pass(&mut g, frame, geometry.draws(), &skinned, scene));
    let lightmap_images = geometry.import_lightmaps(&mut g);
    let sky_texture = sky.map(|s| s.import(&mut g));
    out.sky_texture = sky_texture.as_ref().map(|t| t.id());
    let prt_out = prt.as_ref().map(|p| {
        let inputs = crate::techniques::prt::cube_capture::CaptureInputs {
            sky: sky.zip(sky_texture.as_ref()).map(|(s, t)| (t, s.intensity())),
            lightmaps: &lightmap_images,
            frame,
            draws: geometry.draws(),
        };
        p.add_passes(&mut g, scene, inputs)
    });
    let hair_vertices = hair.as_ref().map(|h| h.add_cards_pass(&mut g, scene, &skinned));
    // The frame block the hair is seen through: the particles' when the scene has them.
    let hair_frame = hair.as_ref().map(|h| particles.as_ref().map_or(h.frame.buffer, |p| p.buffers.frame.buffer));
    let cards = hair.as_ref().zip(hair_vertices.as_ref()).zip(hair_frame).map(|((h, v), f)| h.min_max_source(v, f));
    let particle_shadow = particles.as_ref().map(|p| p.add_shadow_passes(&mut g, cards));
    let hair_min_max = match (hair, &hair_vertices, &particle_shadow) {
        (Some(h), Some(v), None) => h.min_max.as_ref().map(|m| m.add_passes_with(&mut g, None, Some(h.min_max_source(v, h.frame.buffer)))),
        _ => None,
    };
    out.particle_state = particle_shadow.as_ref().map(|(s, _)| s.id());
    let mut msaa = forward.create_target(&mut g, width, height);
    if let (Some(sky), Some(texture)) = (sky, &sky_texture) {
        sky.add_pass_with(&mut g, texture, &mut msaa, frame);
    }
    let hero = prt.as_ref().zip(prt_out.as_ref()).map(|(p, o)| p.hero.hero_draw(&o.coeffs, &o.world, &o.atlas));
    let draws = geometry.draws();
    let inputs = ForwardInputs { msaa, load: sky.is_some(), shadow: shadow_map.as_ref(), skinned: &skinned, lightmaps: &lightmap_images, draws, frame, hero, width, height };
    let (mut hdr, lightmaps, depth) = forward.add_passes(&mut g, inputs);
    if let (Some(h), Some(v), Some(f), Some(shadow_map)) = (hair, &hair_vertices, hair_frame, &shadow_map) {
        let min_max = particle_shadow.as_ref().map(|(_, m)| m).or(hair_min_max.as_ref()).expect("hair has a min/max target");
        let coeffs = prt_out.as_ref().map(|o| &o.coeffs);
        let sh = match coeffs {
            Some(c) => rendergraph::executor::Binding::StorageBuffer { binding: 4, buffer: c.id() },
            None => rendergraph::executor::Binding::ExternalStorage { binding: 4, buffer: h.ambient.buffer },
        };
        h.add_draw_pass(&mut g, f, v, min_max, shadow_map, &depth, sh, coeffs, views.hair_shadow, &mut hdr);
    }
    if let (Some(p), Some((state, min_max)), Some(shadow_map)) = (particles, &particle_shadow, &shadow_map) {
        let sh = prt.as_ref().zip(prt_out.as_ref()).map(|(p, o)| (&o.coeffs, p.project.coefficient_count() as u32));
        let inputs = crate::techniques::particles::passes::FrameInputs { shadow_map, scene_depth: &depth, sh, shadow_view: views.hair_shadow };
        p.add_draw_passes(&mut g, state, min_max, inputs, &mut hdr);
    }
    out.lightmaps = lightmaps;
    if let (true, Some(view)) = (views.shadow_frustum, frustum_view) {
        view.add_pass(&mut g, &mut hdr, frame);
    }
    let tone = tonemap.add_passes(&mut g, &hdr, width, height, views.overlay);
    out.tone_state = Some(tone.state.id());
    let ldr = display.add_encode(&mut g, &tone.display, width, height);
    let pixels = width as u64 * height as u64;
    match target {
        Target::Capture => {
            out.ldr_readback = Some(add_ldr_readback(&mut g, &ldr, pixels));
            let mut hdr_buf = g.import_buffer(
                "hdr_readback",
                BufferDesc { size: pixels * crate::techniques::hdr::bytes(scene.scene_colour), usage: vk::BufferUsageFlags::TRANSFER_DST },
                readback_import(),
            );
            add_readback(&mut g, "readback_hdr", &hdr, &mut hdr_buf);
            g.export_buffer(&hdr_buf);
            out.hdr_readback = Some(hdr_buf.id());
            if let (Some(p), Some(o)) = (prt, &prt_out) {
                let mut sh = g.import_buffer("sh_readback", BufferDesc { size: p.project.coeffs_desc().size, usage: vk::BufferUsageFlags::TRANSFER_DST }, readback_import());
                crate::display::add_buffer_readback(&mut g, "readback_sh", &o.coeffs, &mut sh);
                g.export_buffer(&sh);
                out.sh_readback = Some(sh.id());
            }
        }
        Target::Window { format, screenshot } => {
            if screenshot {
                out.ldr_readback = Some(add_ldr_readback(&mut g, &ldr, pixels));
            }
            let desc = ImageDesc::new_2d(format, width, height);
            let import = ImageImport { initial: None, final_access: Access::Present, read_only: false };
            let mut swap = g.import_image("swapchain", desc, import);
            add_present_blit(&mut g, &ldr, &mut swap);
            g.export_image(&swap);
            out.swapchain = Some(swap.id());
        }
    }
    (g, out)
}

fn add_ldr_readback(g: &mut FrameGraph, ldr: &rendergraph::ImageHandle, pixels: u64) -> ResourceId {
    let desc = BufferDesc { size: pixels * LDR_BYTES, usage: vk::BufferUsageFlags::TRANSFER_DST };
    let mut buf = g.import_buffer("ldr_readback", desc, readback_import());
    add_readback(g, "readback_ldr", ldr, &mut buf);
    g.export_buffer(&buf);
    buf.id()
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
