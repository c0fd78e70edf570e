//! The `height_fog` pass in a frame, under validation: its uniform block, its blend onto the
//! scene colour and its reading of the MSAA depth, against the f64 twin (`height_fog::twin`).
//! The shader's mathematics is held to the twin ray by ray in `height_fog_math.rs`; here the
//! whole pass is, on rows whose answer does not depend on how precisely the GPU reconstructs
//! the distance to the far plane (see `insensitive`).
mod support;
use glam::DVec3;
use half::f16;
use std::path::Path;
use whiteout_engine::capture::{render_frames, CaptureRequest, CapturedFrame};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::scene::Scene;
use whiteout_engine::techniques::height_fog::twin::{self, Lighting, Medium, Sun};

const EYE: [f32; 3] = [0.0, 5.0, 0.0];
const TARGET: [f32; 3] = [0.0, 5.0, -10.0];
const FOV: f32 = 90.0;
const NEAR: f64 = 5.0;
const FAR: f64 = 1000.0;
const BACKGROUND: [f32; 3] = [0.25, 0.5, 0.75];
const AMBIENT: [f32; 3] = [0.1, 0.12, 0.16];
const SUN_TOWARDS: [f64; 3] = [0.3, 0.8, -0.52];
const SUN: [f32; 3] = [3.0, 2.8, 2.5];
const W: u32 = 48;
const H: u32 = 48;

/// An empty world (no meshes: every depth sample is the far plane) in fog, seen level from
/// inside the layer; `fog` is the block's body, or None for no block.
fn scene(fog: Option<&str>) -> Scene {
    let [bx, by, bz] = BACKGROUND;
    let [ax, ay, az] = AMBIENT;
    let l = DVec3::from(SUN_TOWARDS).normalize();
    let block = fog.map_or(String::new(), |f| format!("[height_fog]\n{f}\n"));
    let text = format!(
        "[scene]\nname = \"fog_test\"\nbackground = [{bx}, {by}, {bz}]\nambient = [{ax}, {ay}, {az}]\n\
         [[camera]]\nname = \"c\"\nposition = {EYE:?}\ntarget = {TARGET:?}\nfov_deg = {FOV}\nnear = {NEAR}\nfar = {FAR}\n\
         [[light]]\nkind = \"directional\"\ncolor = {SUN:?}\ndirection = [{}, {}, {}]\n{block}",
        l.x, l.y, l.z
    );
    Scene::parse("height_fog_test.toml", &text, Path::new(".")).unwrap()
}

fn capture(ctx: &Context, scene: Scene) -> CapturedFrame {
    render_frames(ctx, &CaptureRequest::new(scene, W, H)).unwrap().0
}

const MEDIUM: Medium = Medium { density: 0.005, height_falloff: 0.05, base_height: 0.0, start: 2.0 };
const G: f64 = 0.6;
const FOG: &str = "density = 0.005\nheight_falloff = 0.05\nbase_height = 0.0\nstart = 2.0\ncolor = [0.9, 0.8, 0.7]\nanisotropy = 0.6";
const ALBEDO: [f64; 3] = [0.9, 0.8, 0.7];

/// The camera's projection and view in f64, from its definition (not the engine's matrices):
/// right-handed look-at, Vulkan clip (y down, depth 0..1).
fn proj_view() -> (glam::DMat4, glam::DMat4) {
    let l = support::look_at(EYE, TARGET);
    let view = glam::DMat4::from_cols(
        glam::DVec4::new(l.right.x, l.up.x, -l.forward.x, 0.0),
        glam::DVec4::new(l.right.y, l.up.y, -l.forward.y, 0.0),
        glam::DVec4::new(l.right.z, l.up.z, -l.forward.z, 0.0),
        glam::DVec4::new(-l.right.dot(l.eye), -l.up.dot(l.eye), l.forward.dot(l.eye), 1.0),
    );
    let f = 1.0 / (0.5 * f64::from(FOV)).to_radians().tan();
    let proj = glam::DMat4::from_cols(
        glam::DVec4::new(f * f64::from(H) / f64::from(W), 0.0, 0.0, 0.0),
        glam::DVec4::new(0.0, -f, 0.0, 0.0),
        glam::DVec4::new(0.0, 0.0, FAR / (NEAR - FAR), -1.0),
        glam::DVec4::new(0.0, 0.0, NEAR * FAR / (NEAR - FAR), 0.0),
    );
    (proj, view)
}

fn abs(m: &glam::DMat4) -> glam::DMat4 {
    glam::DMat4::from_cols(m.x_axis.abs(), m.y_axis.abs(), m.z_axis.abs(), m.w_axis.abs())
}

/// A first-order bound on the relative error of the GPU's far-plane point at `ndc` (its
/// distance, and its direction as an angle), reconstructed with the f32 inverse X̂ of the f32
/// view-projection A = P·V. Componentwise: forming A in f32 perturbs it by ≤ γ₄·|P|·|V|, and
/// the inverse is taken as exact for a matrix within c·u·|A| of it (a componentwise backward
/// error, c = 4n = 16 for n = 4; Higham, "Accuracy and Stability of Numerical Algorithms",
/// §14.3), so |X̂ − A⁻¹| ≤ |A⁻¹|·(γ₄·|P||V| + 16u·|A|)·|A⁻¹| to first order; the product X̂·x
/// adds γ₄·(|X|·|x|) per component. Dividing by w, the point's relative error is that of w
/// plus that of xyz — large at the far plane, where w is a difference of two near-equal terms.
fn reconstruction_bound(ndc: (f64, f64)) -> f64 {
    let u = 2f64.powi(-24);
    let gamma4 = 4.0 * u / (1.0 - 4.0 * u);
    let (p, v) = proj_view();
    let a = p * v;
    let inv = a.inverse();
    let perturb = abs(&p) * abs(&v) * gamma4 + abs(&a) * (16.0 * u);
    let inverse_err = abs(&inv) * perturb * abs(&inv);
    let x = glam::DVec4::new(ndc.0, ndc.1, 1.0, 1.0);
    let abs_x = glam::DVec4::new(x.x.abs(), x.y.abs(), 1.0, 1.0);
    let h = inv * x;
    let delta = inverse_err * abs_x + abs(&inv) * abs_x * gamma4;
    delta.w / h.w.abs() + delta.truncate().length() / h.truncate().length()
}

/// dst·T + L_in of the twin along `dir` to `s`, per channel.
fn blended(light: &Lighting, dir: DVec3, s: f64) -> [f64; 3] {
    let (l, t) = twin::fog_pixel(&MEDIUM, light, EYE.map(f64::from), dir.normalize().to_array(), s, 0);
    [0, 1, 2].map(|c| f64::from(f16::from_f32(BACKGROUND[c]).to_f32()) * t + l[c])
}

/// How far the blended result moves over the box of reconstruction errors: the direction
/// tilted by `eps` along two axes across it, the distance scaled by 1 ± `eps`.
fn spread(light: &Lighting, dir: DVec3, s: f64, eps: f64) -> [f64; 3] {
    let centre = blended(light, dir, s);
    let across = dir.any_orthonormal_pair();
    let tilts = [across.0, -across.0, across.1, -across.1].map(|a| (dir + a * eps, s));
    let mut worst = [0.0f64; 3];
    for (d, dist) in tilts.into_iter().chain([(dir, s * (1.0 + eps)), (dir, s * (1.0 - eps))]) {
        let v = blended(light, d, dist);
        for c in 0..3 {
            worst[c] = worst[c].max((v[c] - centre[c]).abs());
        }
    }
    worst
}

/// The f16 the pass's target stores for `v`: round to nearest, so within half a unit in the
/// last place (2⁻¹¹ of v) plus the smallest subnormal step.
fn f16_step(v: f64) -> f64 {
    v.abs() * 2f64.powi(-11) + 2f64.powi(-25)
}

#[test]
fn fog_over_the_far_plane_matches_the_f64_twin() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let frame = capture(&ctx, scene(Some(FOG)));
    let sun = Sun { dir: DVec3::from(SUN_TOWARDS).normalize().to_array(), irradiance: SUN.map(f64::from) };
    let light = Lighting { albedo: ALBEDO, g: G, sun: Some(sun), ambient: AMBIENT.map(f64::from) };
    let forward = support::look_at(EYE, TARGET).forward;
    let (mut fogged, mut clear) = (0, 0);
    for j in 0..H {
        for i in 0..W {
            let dir = support::camera_ray(EYE, TARGET, FOV, (W, H), (f64::from(i) + 0.5, f64::from(j) + 0.5));
            // The far plane is at view depth FAR: along the ray, FAR / cos(angle to the axis).
            let s = FAR / dir.dot(forward);
            let ndc = ((f64::from(i) + 0.5) / f64::from(W) * 2.0 - 1.0, (f64::from(j) + 0.5) / f64::from(H) * 2.0 - 1.0);
            let eps = reconstruction_bound(ndc);
            assert!(eps < 1e-2, "the reconstruction bound {eps} is first-order only while small");
            let (l, t) = twin::fog_pixel(&MEDIUM, &light, EYE.map(f64::from), dir.to_array(), s, 0);
            if t < 0.5 { fogged += 1 } else if t > 0.85 { clear += 1 }
            let b = twin::f32_bound(&MEDIUM, &light, EYE.map(f64::from), dir.to_array(), s, 0);
            let (want, moved) = (blended(&light, dir, s), spread(&light, dir, s, eps));
            let got = &frame.hdr[((j * W + i) * 4) as usize..][..3];
            for c in 0..3 {
                let dst = f64::from(f16::from_f32(BACKGROUND[c]).to_f32());
                // The shader's f32 error for its inputs (through the blend: dst·ΔT + ΔL), how far
                // the reconstruction's error moves the answer, and the blend's f16 result (one
                // rounding of the stored value, one of the blender's arithmetic).
                let tolerance = dst * b.transmittance + b.in_scatter[c] + moved[c] + 2.0 * f16_step(want[c]);
                let err = (got[c].to_f64() - want[c]).abs();
                assert!(err <= tolerance, "pixel ({i},{j}) channel {c}: GPU {} twin {} (T {t}, L {}), tolerance {tolerance:e}", got[c].to_f64(), want[c], l[c]);
            }
        }
    }
    // The camera sees level from inside the layer: rows that look down into it, rows that look
    // up out of it.
    assert!(fogged > (W * H / 8) as usize && clear > (W * H / 8) as usize, "{fogged} fogged, {clear} clear pixels");
    support::finish_clean(ctx);
}

#[test]
fn fog_of_zero_density_leaves_the_frame_bit_for_bit() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let fogged = capture(&ctx, scene(Some("density = 0.0")));
    let clear = capture(&ctx, scene(None));
    assert_eq!(fogged.hdr.len(), clear.hdr.len());
    let differ = fogged.hdr.iter().zip(&clear.hdr).filter(|(a, b)| a.to_bits() != b.to_bits()).count();
    assert_eq!(differ, 0, "T = 1 and L_in = 0 must blend to the frame itself");
    support::finish_clean(ctx);
}

#[test]
fn a_scene_without_the_block_has_no_fog_pass() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let (_, with) = render_frames(&ctx, &CaptureRequest::new(scene(Some(FOG)), 16, 16)).unwrap();
    let (_, without) = render_frames(&ctx, &CaptureRequest::new(scene(None), 16, 16)).unwrap();
    assert!(with.passes.iter().any(|p| p == "height_fog"), "{:?}", with.passes);
    assert!(!without.passes.iter().any(|p| p == "height_fog"), "{:?}", without.passes);
    support::finish_clean(ctx);
}
