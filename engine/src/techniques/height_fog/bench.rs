//! `height_fog`'s bench group: the integral along each ray in closed form (the default) or by
//! N midpoint steps, against the f64 twin's closed form, and what each costs. The frame is an
//! empty world seen level from inside the layer (every depth sample on the far plane), so the
//! rays span grazing, rising out of the fog and sinking into it.
use super::twin::{self, Lighting, Medium, Sun};
use crate::error::Result;
use crate::scene::Scene;
use crate::seam::bench::{BenchGroup, BenchKnob, BenchRow, BenchSetup};
use glam::DVec3;
use std::path::Path;

pub const GROUP: BenchGroup = BenchGroup { name: "height_fog", knobs: &[BenchKnob { name: "height_fog_steps", reference: "f64 twin" }], run };

const EYE: [f64; 3] = [0.0, 5.0, 0.0];
const TARGET: [f64; 3] = [0.0, 5.0, -10.0];
const FOV_DEG: f64 = 90.0;
const FAR: f64 = 1000.0;
const MEDIUM: Medium = Medium { density: 0.01, height_falloff: 0.05, base_height: 0.0, start: 0.0 };
const ALBEDO: [f64; 3] = [0.9, 0.9, 0.9];
const G: f64 = 0.6;
const SUN: [f64; 3] = [3.0, 3.0, 3.0];
const AMBIENT: [f64; 3] = [0.1, 0.1, 0.1];

fn sun_towards() -> DVec3 {
    DVec3::new(0.3, 0.8, -0.52).normalize()
}

/// The bench's scene with `steps` (0: closed form), black behind the fog.
fn scene(steps: u32) -> Result<Scene> {
    let l = sun_towards();
    let text = format!(
        "[scene]\nname = \"height_fog_bench\"\nbackground = [0.0, 0.0, 0.0]\nambient = {AMBIENT:?}\n\
         [[camera]]\nname = \"c\"\nposition = {EYE:?}\ntarget = {TARGET:?}\nfov_deg = {FOV_DEG}\nnear = 5.0\nfar = {FAR}\n\
         [[light]]\nkind = \"directional\"\ncolor = {SUN:?}\ndirection = [{}, {}, {}]\n\
         [height_fog]\ndensity = {}\nheight_falloff = {}\nbase_height = {}\nstart = {}\ncolor = {ALBEDO:?}\nanisotropy = {G}\nsteps = {steps}\n",
        l.x, l.y, l.z, MEDIUM.density, MEDIUM.height_falloff, MEDIUM.base_height, MEDIUM.start
    );
    Ok(Scene::parse("height_fog_bench.toml", &text, Path::new("."))?)
}

/// The view ray through pixel (x, y) of a w × h frame, from the camera's definition in f64
/// (right-handed, world +y up, Vulkan's y down).
fn ray(w: u32, h: u32, x: f64, y: f64) -> DVec3 {
    let forward = (DVec3::from(TARGET) - DVec3::from(EYE)).normalize();
    let right = forward.cross(DVec3::Y).normalize();
    let up = right.cross(forward);
    let tan = (0.5 * FOV_DEG).to_radians().tan();
    let (sx, sy) = (x / f64::from(w) * 2.0 - 1.0, 1.0 - y / f64::from(h) * 2.0);
    (forward + right * (sx * tan * f64::from(w) / f64::from(h)) + up * (sy * tan)).normalize()
}

/// The largest |GPU − twin| over the frame's channels: what the fog adds over black, L_in.
fn max_error(hdr: &[half::f16], w: u32, h: u32) -> f64 {
    let light = Lighting { albedo: ALBEDO, g: G, sun: Some(Sun { dir: sun_towards().to_array(), irradiance: SUN }), ambient: AMBIENT };
    let forward = (DVec3::from(TARGET) - DVec3::from(EYE)).normalize();
    let mut worst = 0.0f64;
    for j in 0..h {
        for i in 0..w {
            let d = ray(w, h, f64::from(i) + 0.5, f64::from(j) + 0.5);
            let (l, _) = twin::fog_pixel(&MEDIUM, &light, EYE, d.to_array(), FAR / d.dot(forward), 0);
            let px = &hdr[((j * w + i) * 4) as usize..][..3];
            for c in 0..3 {
                worst = worst.max((px[c].to_f64() - l[c]).abs());
            }
        }
    }
    worst
}

fn run(setup: &BenchSetup<'_>) -> Result<Vec<BenchRow>> {
    let (w, h) = (setup.width, setup.height);
    // One frame first, so that no row pays for the driver's first compile of the pass.
    (setup.render)(scene(0)?, (w, h), 1)?;
    let mut rows = Vec::new();
    for steps in [0u32, 2, 8, 32, 128] {
        let (hdr, stats) = (setup.render)(scene(steps)?, (w, h), setup.runs)?;
        let gpu_ms = stats.pass_gpu_samples.get("height_fog").cloned().unwrap_or_default();
        let value = if steps == 0 { "closed form".to_string() } else { format!("{steps} steps") };
        let metric = "max |GPU − f64 closed form| of L_in over a level view from inside the layer (linear radiance; f16 target)".to_string();
        rows.push(BenchRow { knob: "height_fog_steps", value, error: max_error(&hdr, w, h), metric, gpu_ms, wall_ms: stats.frame_wall_samples, default: steps == super::block::HeightFog::default().steps });
    }
    Ok(rows)
}
