//! `whiteout bench`'s ice rows, on the `ice` scene: reflection rays per pixel (4 … 32) against
//! a 1024-ray reference. The error is the mean hit-fraction error of the N-ray cone against
//! 1024 rays (the f64 twin, at the sheet points the camera sees, aimed as the shader aims
//! them); the metric text adds the frame's FLIP mean against a 1024-ray render. The time is
//! the `ice` pass. On llvmpipe a draw pass's timestamp does not measure its rasterization, so
//! the times there are indicative only.
use super::common::{render_scene, rgb, scene_path, Group, Knob, Output, Row, Setup, Timing};
use anyhow::Result;
use glam::{DMat3, DVec3, DVec4};
use whiteout_engine::context::Context;
use whiteout_engine::scene::Scene;
use whiteout_engine::techniques::ice::reflection::{hit_fraction_f64, Obb};
use whiteout_engine::techniques::ice::Ice;

pub(super) const GROUP: Group = Group { name: "ice", words: &["ice"], knobs: &[Knob { name: "ice_rays", technique: "ice", reference: "1024-ray" }], run: ice_rows };

fn frame(ctx: &Context, w: u32, h: u32, runs: u32, rays: u32) -> Result<(Vec<u8>, Timing)> {
    let (ldr, stats) = render_scene(ctx, (w, h), "ice.toml", runs.max(1), |s| s.block_mut::<Ice>().expect("the ice scene has [ice]").rays = rays)?;
    Ok((ldr, Timing::of_capture(&stats, &|p| p == "ice", "the ice scene")?))
}

/// The sheet's top-face points seen through a 32 × 18 grid of pixels, with their reflection
/// vectors, and the hero's box at time 0 (her instance's model on the box the scene names, the
/// one the pass uses).
fn reflection_queries(s: &Scene) -> Result<(Obb, Vec<(DVec3, DVec3)>)> {
    let ice = s.block::<Ice>().expect("the ice scene has [ice]");
    let cam = &s.cameras[s.shots[0].camera];
    let inv = whiteout_engine::view::view_proj(cam, 16.0 / 9.0).as_dmat4().inverse();
    let eye = DVec3::from(cam.position.map(f64::from));
    let top = ice.position[1] as f64;
    let (cx, cz, hx, hz) = (ice.position[0] as f64, ice.position[2] as f64, 0.5 * ice.size[0] as f64, 0.5 * ice.size[1] as f64);
    let mut out = Vec::new();
    for j in 0..18 {
        for i in 0..32 {
            let at = |z: f64| {
                let p = inv * DVec4::new((i as f64 + 0.5) / 16.0 - 1.0, (j as f64 + 0.5) / 9.0 - 1.0, z, 1.0);
                p.truncate() / p.w
            };
            let (near, far) = (at(0.0), at(1.0));
            let d = far - near;
            if d.y.abs() < 1e-9 {
                continue;
            }
            let p = near + d * ((top - near.y) / d.y);
            if (p.x - cx).abs() < hx && (p.z - cz).abs() < hz && (p - eye).dot(d) > 0.0 {
                let v = (eye - p).normalize();
                out.push((p, -v + 2.0 * v.y * DVec3::Y));
            }
        }
    }
    let hero = ice.hero.and_then(|m| s.instances.iter().position(|i| i.mesh == m)).expect("the ice scene names its hero");
    let m = s.instances[hero].model(0.0).as_dmat4();
    let (c, h) = ice.hero_box.ok_or_else(|| anyhow::anyhow!("bench: the ice scene must name its hero box (hero_centre, hero_half)"))?;
    let (c, half) = (DVec3::from(c.map(f64::from)), DVec3::from(h.map(f64::from)));
    let cols = [m.x_axis.truncate(), m.y_axis.truncate(), m.z_axis.truncate()];
    let obb = Obb { centre: m.transform_point3(c), axes: DMat3::from_cols(cols[0].normalize(), cols[1].normalize(), cols[2].normalize()), half: half * DVec3::new(cols[0].length(), cols[1].length(), cols[2].length()) };
    Ok((obb, out))
}

fn ice_rows(setup: &Setup) -> Result<Output> {
    let (ctx, w, h, runs, mut out) = (setup.ctx, setup.width, setup.height, setup.runs, Output::default());
    let s = Scene::load(&scene_path("ice.toml"))?;
    let cos_half = (s.block::<Ice>().expect("the ice scene has [ice]").cone_deg as f64).to_radians().cos();
    let (obb, queries) = reflection_queries(&s)?;
    anyhow::ensure!(!queries.is_empty(), "bench: no sheet point in view of the ice scene's camera");
    let reference: Vec<f64> = queries.iter().map(|(p, r)| hit_fraction_f64(&obb, *p, *r, cos_half, 1024)).collect();
    let (ref_frame, _) = frame(ctx, w, h, runs, 1024)?;
    for rays in [4u32, 8, 12, 16, 32] {
        let err = queries.iter().zip(&reference).map(|((p, r), f)| (hit_fraction_f64(&obb, *p, *r, cos_half, rays) - f).abs()).sum::<f64>() / queries.len() as f64;
        let (px, ms) = frame(ctx, w, h, runs, rays)?;
        let (flip, _) = whiteout_ci::flip(&rgb(&ref_frame, w, h), &rgb(&px, w, h)).map_err(anyhow::Error::msg)?;
        let metric = format!("mean hit-fraction error vs 1024 rays at {} sheet points; frame FLIP mean {:.2e} vs a 1024-ray render", queries.len(), flip.mean);
        out.rows.push(Row { knob: "ice_rays", value: rays.to_string(), error: err, metric, time: ms, default: rays == whiteout_engine::scene::defaults::ICE_RAYS });
    }
    Ok(out)
}
