//! The forward pass's shading against its f64 CPU twin (`brdf_cos_f64`): a ground plane under
//! one directional light, seen from above, so every pixel has the same normal and light but
//! its own view vector (specular varies across the frame). Under validation. Each channel is
//! held to a tolerance derived for its pixel (see the test).
mod support;
use glam::DVec3;
use std::path::Path;
use whiteout_engine::capture::{render_frames, CaptureRequest};
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::scene::Scene;
use whiteout_engine::techniques::forward::brdf_cos_f64;

const ALBEDO: [f64; 3] = [0.6, 0.5, 0.4];
const ROUGHNESS: f64 = 0.35;
const E: [f64; 3] = [3.0, 2.5, 2.0];

// ---------------------------------------------------------------------------------------------
// The f32 error of lit.frag's shading, derived per pixel.
//
// The model is the Vulkan precision table for 32-bit floats: +, −, × correctly rounded (u = 2^-24
// of the result each; a fused multiply–add rounds once, which the bound covers), ÷ 2.5 ULP,
// inversesqrt 2 ULP, exp and exp2 3 + 2|x| ULP, log2 3 ULP (absolute 2^-21 on [0.5, 2]), pow
// inherited from exp2(y·log2 x). One ULP of x is at most 2u·|x|.
// ---------------------------------------------------------------------------------------------

const U: f64 = 1.0 / 16_777_216.0;
const ULP: f64 = 2.0 * U;

/// A value and a running bound on the error of its f32 evaluation (Wilkinson's running error
/// analysis: each operation propagates its operands' errors and adds its own rounding).
#[derive(Clone, Copy, Debug)]
struct Tr {
    v: f64,
    e: f64,
}

impl Tr {
    fn exact(v: f64) -> Self {
        Tr { v, e: 0.0 }
    }
    /// An f64 constant as the shader holds it: rounded to f32.
    fn f32_of(v: f64) -> Self {
        Tr { v, e: ((v as f32) as f64 - v).abs() }
    }
    fn is_exact_zero(self) -> bool {
        self.v == 0.0 && self.e == 0.0
    }
    fn rounded(v: f64, propagated: f64, rel: f64) -> Self {
        Tr { v, e: propagated + rel * (v.abs() + propagated) }
    }
    /// max(x, c): 1-Lipschitz, so x's error bound carries over whichever side the GPU takes.
    fn max_c(self, c: f64) -> Self {
        Tr { v: self.v.max(c), e: self.e }
    }
    fn inversesqrt(self) -> Self {
        let v = 1.0 / self.v.sqrt();
        // d(x^-½) = −½x^-3/2: a relative error ε of x gives ½ε.
        Tr::rounded(v, 0.5 * v * self.e / self.v, 2.0 * ULP)
    }
    /// pow(x, y) for constant y > 0 as exp2(y·log2 x).
    fn pow(self, y: f64) -> Self {
        let l = self.v.log2();
        let e_log = if (0.5..=2.0).contains(&self.v) { 2f64.powi(-21) } else { 3.0 * ULP * l.abs() };
        let z = y * l;
        let v = self.v.powf(y);
        // The input's error (y·x^(y−1)·e), log2's (×y, then ln 2 relative through exp2), the
        // product y·log2 x (u of z, ln 2 relative) and exp2's own 3 + 2|z| ULP.
        let propagated = y * self.v.powf(y - 1.0) * self.e + v * std::f64::consts::LN_2 * (y * e_log + U * z.abs());
        Tr::rounded(v, propagated, (3.0 + 2.0 * z.abs()) * ULP)
    }
}

impl std::ops::Add for Tr {
    type Output = Tr;
    fn add(self, o: Tr) -> Tr {
        let rel = if self.is_exact_zero() || o.is_exact_zero() { 0.0 } else { U };
        Tr::rounded(self.v + o.v, self.e + o.e, rel)
    }
}

impl std::ops::Sub for Tr {
    type Output = Tr;
    fn sub(self, o: Tr) -> Tr {
        self + Tr { v: -o.v, e: o.e }
    }
}

impl std::ops::Mul for Tr {
    type Output = Tr;
    fn mul(self, o: Tr) -> Tr {
        let exact = |t: Tr| t.e == 0.0 && (t.v == 0.0 || t.v.abs().log2().fract() == 0.0);
        let rel = if exact(self) || exact(o) { 0.0 } else { U };
        Tr::rounded(self.v * o.v, self.v.abs() * o.e + o.v.abs() * self.e + self.e * o.e, rel)
    }
}

impl std::ops::Div for Tr {
    type Output = Tr;
    fn div(self, o: Tr) -> Tr {
        let v = self.v / o.v;
        Tr::rounded(v, (self.e + v.abs() * o.e) / (o.v.abs() - o.e), 2.5 * ULP)
    }
}

fn tdot(a: [Tr; 3], b: [Tr; 3]) -> Tr {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn tnormalize(a: [Tr; 3]) -> [Tr; 3] {
    let s = tdot(a, a).inversesqrt();
    a.map(|x| x * s)
}

/// lit.frag's output channel `c` at the plane point `p` (its `world_pos`), step for step as the
/// shader computes it (`brdf_cos` in glsl/include/forward_light.glsl), on `Tr`.
fn shaded(p: DVec3, eye: DVec3, l: DVec3, c: usize) -> Tr {
    let ex = Tr::exact;
    // world_normal interpolates (0, 1, 0) at every vertex: x and z are exactly 0 and whatever y
    // the interpolation gives, normalize returns y·inversesqrt(y·y): u for the square (half of
    // it through the root), 2 ULP for inversesqrt, u for the product.
    let n = [ex(0.0), Tr { v: 1.0, e: 0.5 * U + 2.0 * ULP + U }, ex(0.0)];
    let world = [ex(p.x), ex(0.0), ex(p.z)];
    let eye = [ex(eye.x), ex(eye.y), ex(eye.z)];
    let v = tnormalize([eye[0] - world[0], eye[1] - world[1], eye[2] - world[2]]);
    let l = [ex(l.x), ex(l.y), ex(l.z)];
    let (albedo, roughness, pi, f0) = (Tr::f32_of(ALBEDO[c]), Tr::f32_of(ROUGHNESS), Tr::f32_of(std::f64::consts::PI), Tr::f32_of(0.04));
    let one = ex(1.0);
    let ndl = tdot(n, l).max_c(0.0);
    let ndv = tdot(n, v).max_c(1e-4);
    let h = tnormalize([l[0] + v[0], l[1] + v[1], l[2] + v[2]]);
    let a = (roughness * roughness).max_c(1e-3);
    let a2 = a * a;
    let ndh = tdot(n, h).max_c(0.0);
    let denom = ndh * ndh * (a2 - one) + one;
    let d = a2 / (pi * denom * denom);
    let k = ex(0.5) * a;
    let g = (ndl / (ndl * (one - k) + k)) * (ndv / (ndv * (one - k) + k));
    let f = f0 + (one - f0) * (one - tdot(v, h).max_c(0.0)).pow(5.0);
    let specular = d * g * f / (ex(4.0) * ndl * ndv);
    let brdf = (albedo / pi * (one - f) + specular) * ndl;
    // radiance = 0 (no ambient, light map or emission) + E·brdf; then mix(fog, radiance, t)
    // with no fog: t = exp(−0) within 3 ULP of 1 (≤ 6u), fog colour 0, so radiance·t.
    let radiance = ex(E[c]) * brdf;
    let t = Tr { v: 1.0, e: 3.0 * ULP };
    radiance * t
}

/// One float16 ULP at x (normal above 2^-14, else the subnormal spacing 2^-24).
fn ulp_f16(x: f64) -> f64 {
    2f64.powi((x.abs().log2().floor() as i32).max(-14) - 10)
}

#[test]
fn forward_shading_matches_the_f64_brdf() {
    let text = format!(
        r#"
[scene]
name = "brdf"
background = [0.0, 0.0, 0.0]
ambient = [0.0, 0.0, 0.0]
[[mesh]]
name = "ground"
plane = {{ size = 40.0 }}
albedo = [{}, {}, {}]
roughness = {ROUGHNESS}
[[instance]]
mesh = "ground"
[[camera]]
name = "c"
position = [0.0, 2.0, 1.0]
target = [0.0, 0.0, -1.0]
fov_deg = 50.0
[[light]]
kind = "directional"
direction = [0.3, 0.8, -0.5]
color = [{}, {}, {}]
"#,
        ALBEDO[0], ALBEDO[1], ALBEDO[2], E[0], E[1], E[2]
    );
    let scene = Scene::parse("brdf.toml", &text, Path::new(".")).unwrap();
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let (w, h) = (64u32, 40u32);
    let req = CaptureRequest::new(scene.clone(), w, h);
    let (frame, _) = render_frames(&ctx, &req).unwrap();
    let cam = &scene.cameras[0];
    let eye = DVec3::from(cam.position.map(f64::from));
    let l = DVec3::from(scene.lights[0].direction.unwrap().map(f64::from));
    // The GPU's pixel (i, j) against the twin at the plane point seen through its centre. What
    // may separate them, per channel:
    // - the float16 target: one ULP of the value (Vulkan leaves round-to-nearest or toward zero
    //   to the implementation; lavapipe truncates);
    // - the shading's f32 arithmetic: `shaded`'s running bound, per pixel (the GGX lobe is
    //   ill-conditioned near its peak: with a² = 0.015, denom = (n·h)²(a² − 1) + 1 has relative
    //   condition ≈ 2(1 − a²)/a² ≈ 130 in n·h, so the 2 ULP of the half vector's inversesqrt
    //   alone cost D ~1e-4 relative there);
    // - the rasterizer: framebuffer coordinates carry `subPixelPrecisionBits` of sub-pixel
    //   precision, so the attributes may be those of vertices moved by up to half a step on
    //   each axis, i.e. of the plane point seen through a position that far from the centre
    //   (a convex combination of the vertices' shifts): |∂f/∂x| + |∂f/∂y| (px, by central
    //   differences of the twin) times 2^-(bits+1). The interpolation's own f32 arithmetic, a
    //   convex combination of coordinates of magnitude ≤ 20 (the plane's corners; y interpolates
    //   zeros, exactly) with some ten roundings (areas, 1/w weights and their normalisation, the
    //   weighted sum), adds up to 10u·20 per coordinate: |∂f/∂p_x| + |∂f/∂p_z| times that.
    // No absolute term: the dimmest channel here is ~0.3, where one f16 ULP is ~2.4e-4.
    let snap = 2f64.powi(-(ctx.properties.limits.sub_pixel_precision_bits as i32) - 1);
    let interp = 10.0 * U * 20.0;
    let (mut compared, mut worst, mut widest) = (0, 0.0f64, 0.0f64);
    for j in 0..h {
        for i in 0..w {
            // The plane point seen through (i + 0.5 + di, j + 0.5 + dj), if it is in view.
            let seen = |di: f64, dj: f64| {
                let d = support::camera_ray(cam.position, cam.target, cam.fov_deg, (w, h), (i as f64 + 0.5 + di, j as f64 + 0.5 + dj));
                (d.y < -1e-9).then(|| eye + d * (-eye.y / d.y))
            };
            let Some(p) = seen(0.0, 0.0) else {
                continue; // above the horizon: background
            };
            if p.x.abs() > 19.0 || p.z.abs() > 19.0 || (p - eye).length() > 45.0 {
                continue; // near the plane's edge or the far plane
            }
            let twin = |q: DVec3| brdf_cos_f64(DVec3::Y, l, (eye - q).normalize(), ALBEDO, ROUGHNESS);
            let f = twin(p);
            let (hs, hp) = (1e-3, 1e-4);
            let central = |a: DVec3, b: DVec3, h: f64| (twin(a), twin(b), h);
            let screen = [central(seen(hs, 0.0).unwrap(), seen(-hs, 0.0).unwrap(), hs), central(seen(0.0, hs).unwrap(), seen(0.0, -hs).unwrap(), hs)];
            let world = [central(p + DVec3::X * hp, p - DVec3::X * hp, hp), central(p + DVec3::Z * hp, p - DVec3::Z * hp, hp)];
            let got = &frame.hdr[((j * w + i) * 4) as usize..][..3];
            for c in 0..3 {
                let want = f[c] * E[c];
                let slope = |d: &[([f64; 3], [f64; 3], f64); 2]| d.iter().map(|(a, b, h)| ((a[c] - b[c]) * E[c] / (2.0 * h)).abs()).sum::<f64>();
                let shade = shaded(p, eye, l, c);
                assert!((shade.v - want).abs() <= 1e-12 * want, "the replay {} is not the twin {want}", shade.v);
                let e32 = shade.e + slope(&screen) * snap + slope(&world) * interp;
                let tolerance = ulp_f16(want + e32) + e32;
                let err = (got[c].to_f64() - want).abs();
                worst = worst.max(err / tolerance);
                widest = widest.max(tolerance / ulp_f16(want));
                assert!(err <= tolerance, "pixel ({i},{j}) channel {c}: GPU {}, CPU {want}, tolerance {tolerance:e}", got[c].to_f64());
            }
            compared += 1;
        }
    }
    eprintln!("compared {compared} pixels; worst error / tolerance {worst:.3}; widest tolerance {widest:.3} float16 ULP");
    assert!(compared > 1000, "only {compared} pixels compared");
    support::finish_clean(ctx);
}
