//! Builds one frame's render graph for a scene and a target, and what the passes read per frame.
#![deny(unsafe_code)]
use crate::frame_state::FrameGraph;
pub use crate::display::readback_import;
use crate::display::{add_present_blit, add_readback};
pub use crate::frame_state::FrameParams;
use crate::objects::SceneObjects;
use crate::techniques::forward::ForwardInputs;
use ash::vk;
use rendergraph::{Access, BufferDesc, ImageDesc, ImageImport, ResourceId};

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

impl SceneObjects {
    /// The scene's frame graph for `target` (see [`build`]).
    pub fn build(&self, target: Target, views: Views, width: u32, height: u32) -> (FrameGraph, Outputs) {
        build(self, target, views, width, height)
    }

    /// Binds the imported resources that do not change per frame (the sky texture).
    pub fn bind_static(&self, executor: &mut rendergraph::executor::Executor<crate::frame_state::FrameState>, outputs: &Outputs) {
        if let (Some(id), Some(sky)) = (outputs.sky_texture, self.sky.as_ref()) {
            executor.bind_image(id, sky.texture.image, sky.texture.view);
        }
        for (&id, img) in outputs.lightmaps.iter().zip(self.geometry.lightmaps()) {
            executor.bind_image(id, img.image, img.view);
        }
        if let Some(id) = outputs.tone_state {
            executor.bind_buffer(id, self.tonemap.state_buffer());
        }
        if let (Some(id), Some(p)) = (outputs.particle_state, &self.particles) {
            executor.bind_buffer(id, p.sim.state.buffer);
        }
    }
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
