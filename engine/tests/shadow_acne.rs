//! Shadow acne and peter-panning with the `[shadow]` defaults (no bias set in the scene).
//!
//! The shadow term is read as the ratio of two renders that differ only in the shadow: the
//! scene with its `[shadow]` light, and the same scene with that light as a plain `[[light]]`
//! (same position, direction, cone and colour, no depth map). Both pass the same shading, so
//! where the shadow term is 1 they agree to the float16 target's rounding. Under validation.
mod support;
use glam::{DVec3, DVec4, Vec3};
use std::path::Path;
use whiteout_engine::capture::{render_frames, CaptureRequest};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::scene::Scene;
use whiteout_engine::techniques::forward::view_proj;

const SIZE: u32 = 128;

#[derive(Clone, Copy, Debug)]
enum Kind {
    Spot,
    Directional,
}

/// A light `elevation_deg` above the horizon, on the −x side of `target`, shining towards +x.
struct LightSetup {
    kind: Kind,
    elevation_deg: f64,
    target: [f32; 3],
}

impl LightSetup {
    /// Unit vector towards the light, in f32 as the engine holds it.
    fn towards(&self) -> Vec3 {
        let e = self.elevation_deg.to_radians();
        Vec3::new(-e.cos() as f32, e.sin() as f32, 0.0)
    }

    fn position(&self) -> Vec3 {
        Vec3::from(self.target) + self.towards() * 8.0
    }

    const FOV_DEG: f32 = 30.0;

    /// The `[shadow]` block, with no bias, normal offset, size or PCF set: the defaults.
    fn shadow_block(&self) -> String {
        let kind = match self.kind {
            Kind::Spot => "spot",
            Kind::Directional => "directional",
        };
        format!(
            "[shadow]\nkind = \"{kind}\"\nposition = {:?}\ntarget = {:?}\ncolor = [1.0, 1.0, 1.0]\nfov_deg = {:?}\nextent = 3.0\n",
            self.position().to_array(),
            self.target,
            Self::FOV_DEG
        )
    }

    /// The same light with no depth map, as `view::shadow_light` turns the shadow light into
    /// a light: a spot's inner cone is 0.8 of its half-angle.
    fn light_block(&self) -> String {
        let dir = self.towards().to_array();
        match self.kind {
            Kind::Spot => {
                let half = 0.5 * Self::FOV_DEG;
                format!(
                    "[[light]]\nkind = \"spot\"\nposition = {:?}\ndirection = {dir:?}\ncolor = [1.0, 1.0, 1.0]\ninner_deg = {:?}\nouter_deg = {half:?}\n",
                    self.position().to_array(),
                    0.8 * half
                )
            }
            Kind::Directional => format!("[[light]]\nkind = \"directional\"\ndirection = {dir:?}\ncolor = [1.0, 1.0, 1.0]\n"),
        }
    }
}

/// A ground plane (and `extra` meshes), black ambient, one camera looking straight down at
/// `look` from `height` with `fov_deg`.
fn scene_text(extra: &str, look: [f32; 3], height: f32, fov_deg: f32, light: &str) -> String {
    format!(
        r#"
[scene]
name = "acne"
background = [0.0, 0.0, 0.0]
ambient = [0.0, 0.0, 0.0]
[[mesh]]
name = "ground"
plane = {{ size = 40.0 }}
albedo = [0.7, 0.7, 0.7]
roughness = 0.8
[[instance]]
mesh = "ground"
{extra}
[[camera]]
name = "c"
position = [{}, {height}, {}]
target = {look:?}
fov_deg = {fov_deg}
{light}
"#,
        look[0],
        look[2] + 1e-3,
    )
}

/// Per pixel: the ground point seen through the pixel centre, the shadowed and the
/// unshadowed radiance (first channel).
struct Pair {
    ground: Vec<DVec3>,
    shadowed: Vec<f64>,
    lit: Vec<f64>,
    scene: Scene,
}

fn render_pair(ctx: &Context, light: &LightSetup, extra: &str, look: [f32; 3], height: f32, fov_deg: f32) -> Pair {
    let with = Scene::parse("acne.toml", &scene_text(extra, look, height, fov_deg, &light.shadow_block()), Path::new(".")).unwrap();
    let without = Scene::parse("acne.toml", &scene_text(extra, look, height, fov_deg, &light.light_block()), Path::new(".")).unwrap();
    let red = |scene: &Scene| {
        let (frame, _) = render_frames(ctx, &CaptureRequest::new(scene.clone(), SIZE, SIZE)).unwrap();
        frame.hdr.chunks_exact(4).map(|p| p[0].to_f64()).collect::<Vec<f64>>()
    };
    let (shadowed, lit) = (red(&with), red(&without));
    let inv = view_proj(&with.cameras[0], 1.0).as_dmat4().inverse();
    let ground = (0..SIZE * SIZE)
        .map(|k| {
            let (i, j) = ((k % SIZE) as f64, (k / SIZE) as f64);
            let at = |z: f64| {
                let p = inv * DVec4::new((i + 0.5) / SIZE as f64 * 2.0 - 1.0, (j + 0.5) / SIZE as f64 * 2.0 - 1.0, z, 1.0);
                p.truncate() / p.w
            };
            let (near, far) = (at(0.0), at(1.0));
            let d = far - near;
            near + d * (-near.y / d.y)
        })
        .collect();
    Pair { ground, shadowed, lit, scene: with }
}

/// Where the two renders may differ with a shadow term of exactly 1: the lights agree to an
/// f32 ulp of their direction (the loader re-normalises it), a relative change far below the
/// float16 target's, so a pixel can round to the neighbouring float16 value: one ulp, at most
/// 2^-10 of the value (plus the smallest subnormal step, 2^-24, near 0).
fn fp16_tolerance(lit: f64) -> f64 {
    lit * 2f64.powi(-10) + 2f64.powi(-24)
}

/// Elevation of the light above the ground at `p` (degrees), and whether `p` is inside the
/// light's depth map (spot: inside its cone too).
fn light_at(light: &LightSetup, scene: &Scene, p: DVec3) -> (f64, bool) {
    let s = scene.shadow.as_ref().unwrap();
    let towards = match light.kind {
        Kind::Spot => (light.position().as_dvec3() - p).normalize(),
        Kind::Directional => light.towards().as_dvec3(),
    };
    let c = s.view_proj(0.0).as_dmat4() * p.extend(1.0);
    let ndc = c.truncate() / c.w;
    let in_map = c.w > 0.0 && ndc.x.abs() < 0.98 && ndc.y.abs() < 0.98 && (0.0..1.0).contains(&ndc.z);
    let in_cone = match light.kind {
        Kind::Spot => (-towards).dot(-light.towards().as_dvec3()) > (0.5 * LightSetup::FOV_DEG as f64).to_radians().cos(),
        Kind::Directional => true,
    };
    (towards.y.asin().to_degrees(), in_map && in_cone)
}

#[test]
fn a_flat_plane_never_shadows_itself_with_the_default_shadow_settings() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    for kind in [Kind::Spot, Kind::Directional] {
        for elevation_deg in [60.0, 30.0, 15.0, 5.0] {
            let light = LightSetup { kind, elevation_deg, target: [0.0, 0.0, 0.0] };
            // The camera looks down at the lit ground around the light's target.
            let pair = render_pair(&ctx, &light, "", [0.5, 0.0, 0.0], 5.0, 60.0);
            let (mut compared, mut min_elevation, mut worst) = (0, 90.0f64, 0.0f64);
            let brightest = pair.lit.iter().cloned().fold(0.0, f64::max);
            for k in 0..pair.ground.len() {
                let (elevation, inside) = light_at(&light, &pair.scene, pair.ground[k]);
                let lit = pair.lit[k];
                // Inside the cone and the map, lit (beyond the last 1 % of the spot's smoothstep
                // edge), and at 5° of elevation or more.
                if !inside || lit <= 0.01 * brightest || elevation < 5.0 {
                    continue;
                }
                compared += 1;
                min_elevation = min_elevation.min(elevation);
                let err = (pair.shadowed[k] - lit).abs();
                worst = worst.max(err / fp16_tolerance(lit));
                assert!(
                    err <= fp16_tolerance(lit),
                    "{kind:?} light at {elevation_deg}°: pixel {k} (ground {:?}, local elevation {elevation:.2}°) has shadow term {:.5}",
                    pair.ground[k],
                    pair.shadowed[k] / lit
                );
            }
            eprintln!("{kind:?} at {elevation_deg}°: {compared} pixels, lowest local elevation {min_elevation:.2}°, worst error / tolerance {worst:.3}");
            assert!(compared > 2000, "{kind:?} at {elevation_deg}°: only {compared} pixels compared");
        }
    }
    support::finish_clean(ctx);
}

/// The ground distance past `edge` (along +x) from which the shadow term must stay below ½,
/// checked for every lit pixel of the zoomed view; returns how many pixels were checked.
fn check_shadow_starts(pair: &Pair, light: &LightSetup, edge: f64, what: &str) -> usize {
    let s = pair.scene.shadow.as_ref().unwrap();
    let (mut compared, mut worst) = (0, 0.0f64);
    let brightest = pair.lit.iter().cloned().fold(0.0, f64::max);
    for k in 0..pair.ground.len() {
        let p = pair.ground[k];
        // One texel's world width on the ground across the edge: the depth-map texel at the
        // receiver's clip w, stretched by 1 / sin(elevation) along the light's path.
        let w = (s.view_proj(0.0).as_dmat4() * p.extend(1.0)).w;
        let texel = s.texel_at_unit_w() as f64 * w / light.elevation_deg.to_radians().sin();
        let beyond = p.x - edge;
        // Past one texel from the contact edge, and well inside the occluder's shadow (which
        // reaches 1 / tan(elevation) m): the shadow must have begun. PCF blurs the edge
        // symmetrically about where it falls, so the term is ½ there and below ½ past it.
        if beyond < texel || beyond > 0.15 || p.z.abs() > 0.3 || pair.lit[k] <= 0.01 * brightest {
            continue;
        }
        compared += 1;
        let term = pair.shadowed[k] / pair.lit[k];
        worst = worst.max(term);
        let (kind, e) = (light.kind, light.elevation_deg);
        assert!(term < 0.5, "{what}, {kind:?} light at {e}°: ground {p:?}, {beyond:.4} m past the contact edge (texel {texel:.4} m), shadow term {term:.3}");
    }
    eprintln!("{what}, {:?} at {}°: {compared} pixels past one texel, largest shadow term {worst:.3}", light.kind, light.elevation_deg);
    compared
}

#[test]
fn an_occluders_shadow_starts_within_one_shadow_texel_of_its_contact_edge() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    // The light shines from −x; each occluder's far side stands at x = 0.5 on the ground, so
    // its shadow lies on x > 0.5. A 1 m box (the light-map room: five faces, open towards +z),
    // and a thin wall (a 1 m plane stood up), which is where peter-panning shows first: its
    // depth is the receiver's at the contact.
    let occluders = [
        ("box", "[[mesh]]\nname = \"box\"\nroom = { size = 1.0 }\n[[instance]]\nmesh = \"box\"\ntranslation = [0.0, 0.5, 0.0]\n"),
        ("wall", "[[mesh]]\nname = \"wall\"\nplane = { size = 1.0 }\n[[instance]]\nmesh = \"wall\"\nrotation_deg = [0.0, 0.0, 90.0]\ntranslation = [0.5, 0.5, 0.0]\n"),
    ];
    let edge = 0.5;
    for (what, extra) in occluders {
        for (kind, elevation_deg) in [(Kind::Directional, 30.0), (Kind::Directional, 10.0), (Kind::Spot, 30.0), (Kind::Spot, 10.0)] {
            let light = LightSetup { kind, elevation_deg, target: [0.0, 0.0, 0.0] };
            // Zoomed in on the contact edge: 0.2 m across 128 pixels, finer than a shadow texel.
            let pair = render_pair(&ctx, &light, extra, [edge as f32 + 0.08, 0.0, 0.0], 2.0, 6.0);
            let compared = check_shadow_starts(&pair, &light, edge, what);
            assert!(compared > 1000, "{what}, {kind:?} at {elevation_deg}°: only {compared} pixels compared");
        }
    }
    support::finish_clean(ctx);
}
