//! The shadow light's depth map on the GPU against its f64 CPU twin (`scenes::shadow::depth_f64`,
//! a ray cast through each sampled texel's centre), for a torus over a ground plane, under validation.
mod support;
use whiteout_engine::frame_state::FrameGraph;
use ash::vk;
use glam::{DMat4, DVec3, DVec4};
use gpu_allocator::MemoryLocation;
use rendergraph::executor::Executor;
use rendergraph::{Access, BufferDesc, BufferImport, PassKind};
use std::path::Path;
use whiteout_engine::context::{Context, ContextDesc};
use whiteout_engine::frame::FrameParams;
use whiteout_engine::memory::Buffer;
use whiteout_engine::mesh::{plane, torus, MeshData};
use whiteout_engine::renderer::{compile, SceneObjects};
use whiteout_engine::scene::Scene;
use whiteout_engine::techniques::shadow::depth_f64;

const SIZE: u32 = 128;

const SCENE: &str = r#"
[scene]
name = "shadow-test"
[[mesh]]
name = "torus"
torus = { major = 0.8, minor = 0.3, rings = 48, sides = 24 }
[[mesh]]
name = "ground"
plane = { size = 6.0 }
[[instance]]
mesh = "torus"
rotation_deg = [70.0, 20.0, 0.0]
[[instance]]
mesh = "ground"
translation = [0.0, -0.7, 0.0]
[[camera]]
name = "c"
position = [0.0, 1.0, 3.0]
target = [0.0, 0.0, 0.0]
[shadow]
kind = "spot"
position = [1.2, 3.5, 1.8]
target = [0.0, -0.3, 0.0]
color = [1.0, 1.0, 1.0]
fov_deg = 55.0
size = 128
"#;

/// The procedural mesh an instance draws (the test scene has no other kind).
fn mesh_data(scene: &Scene, inst: &whiteout_engine::scene::Instance) -> MeshData {
    match &scene.meshes[inst.mesh].source {
        whiteout_engine::scene::MeshSource::Torus(t) => torus(t.major, t.minor, t.rings, t.sides),
        whiteout_engine::scene::MeshSource::Plane(p) => plane(p.size),
        other => panic!("{other:?}"),
    }
}

/// World-space triangles of every instance, in f64.
fn triangles(scene: &Scene) -> Vec<[DVec3; 3]> {
    let mut out = Vec::new();
    for inst in &scene.instances {
        let data = mesh_data(scene, inst);
        let m = inst.model(0.0).as_dmat4();
        let world: Vec<DVec3> = data.vertices.iter().map(|v| m.transform_point3(DVec3::from(v.position.map(f64::from)))).collect();
        out.extend(data.indices.chunks_exact(3).map(|t| [world[t[0] as usize], world[t[1] as usize], world[t[2] as usize]]));
    }
    out
}

/// f32 unit roundoff.
const U: f64 = 1.0 / 16_777_216.0;

/// γ_n = n·u/(1 − n·u): the relative error bound of n rounded operations in a row (Higham §3.1).
fn gamma(n: usize) -> f64 {
    n as f64 * U / (1.0 - n as f64 * U)
}

/// The shadow light's world → clip transform written from its definition in f64, not the
/// engine's matrix (`Shadow::view_proj`, which the GPU gets in f32): a right-handed look-at
/// from `position` to `target` with world +y up, then the spot's perspective (vertical `fov_deg`,
/// square) or the directional light's box (half-width `extent`), to Vulkan's clip space (depth
/// 0 at `near`, 1 at `far`, +y down on the map). Also a per-entry bound on how far the f32
/// matrix the GPU is given may lie from it:
/// - the view's rows are unit vectors built by a normalize (a subtraction, a 3-term dot, a
///   square root and a division: ≤ 6u), a cross product and a normalize (≤ 2u + 6u on top of
///   its inputs' 6u) and another cross product: each component within 24u absolutely; its
///   translations, 3-term dots with the eye, within (24 + 3)u·|eye|₁;
/// - the projection's entries: the spot's cot takes the f32 degrees-to-radians product (≤ 2u
///   with the constant's rounding), which tan magnifies by 2x/sin 2x (< 1.6 below 90°), tan
///   itself (an ulp, ≤ 2u) and the reciprocal (u): < 6.5u; far/(near − far) and its product with
///   near, 2u and 3u; the box's 1/extent and r·near fewer: within 8u of their own magnitude;
/// - their product, 4-term dot products: γ₄ of |P|·|V| (Higham §3.5).
///   So |VP̃ − VP| ≤ (γ₄ + 8u)·|P|·|V| + 27u·|P|·M, M the view's error pattern above.
struct LightMatrix {
    vp: DMat4,
    err: DMat4,
}

fn light_matrix(scene: &Scene) -> LightMatrix {
    use whiteout_engine::scene::ShadowKind;
    let s = scene.shadow.as_ref().unwrap();
    assert!(s.keys.is_empty(), "the test's light does not move");
    let support::LookAt { eye, right: side, up, forward: f } = support::look_at(s.position, s.target);
    // Rows of the view: right, up, and back (the light looks down its −z).
    let rows = [side, up, -f];
    let view = DMat4::from_cols_array_2d(&std::array::from_fn(|k| {
        std::array::from_fn(|r| if r == 3 { if k == 3 { 1.0 } else { 0.0 } } else if k == 3 { -rows[r].dot(eye) } else { rows[r][k] })
    }));
    let (near, far) = (f64::from(s.near), f64::from(s.far));
    // Clip z·(near − far) = far·z_view + near·far, so z/w runs 0 → 1 from −near to −far.
    let depth = [far / (near - far), near * far / (near - far)];
    let proj = match s.kind {
        ShadowKind::Spot => {
            let cot = 1.0 / (0.5 * f64::from(s.fov_deg)).to_radians().tan();
            DMat4::from_cols_array_2d(&[[cot, 0.0, 0.0, 0.0], [0.0, -cot, 0.0, 0.0], [0.0, 0.0, depth[0], -1.0], [0.0, 0.0, depth[1], 0.0]])
        }
        ShadowKind::Directional => {
            let e = f64::from(s.extent);
            let r = 1.0 / (near - far);
            DMat4::from_cols_array_2d(&[[1.0 / e, 0.0, 0.0, 0.0], [0.0, -1.0 / e, 0.0, 0.0], [0.0, 0.0, r, 0.0], [0.0, 0.0, r * near, 1.0]])
        }
    };
    let abs = |m: DMat4| DMat4::from_cols_array(&m.to_cols_array().map(f64::abs));
    let eye1 = eye.x.abs() + eye.y.abs() + eye.z.abs();
    let pattern = DMat4::from_cols_array_2d(&std::array::from_fn(|k| std::array::from_fn(|r| if r == 3 { 0.0 } else if k == 3 { eye1 } else { 1.0 })));
    let pv = abs(proj) * abs(view);
    let err = pv * (gamma(4) + 8.0 * U) + abs(proj) * pattern * (27.0 * U);
    LightMatrix { vp: proj * view, err }
}

/// One triangle as the shadow pass rasterizes it, in f64: its vertices in texel coordinates
/// (x, y; texel (i, j) has its centre at (i + ½, j + ½)) and depth z, with bounds on how far
/// the GPU's f32 vertex transform (`shadow/depth.vert`, then the viewport) may have moved them.
struct Projected {
    xy: [[f64; 2]; 3],
    z: [f64; 3],
    /// Bound on any vertex's position error, in texels.
    exy: f64,
    /// Bound on any vertex's depth error.
    ez: f64,
}

/// Every instance's triangles, projected. Per vertex, world = model·p (4-term dot products:
/// γ₄ of the terms' magnitudes), clip = VP·world (the same, plus VP times world's error, plus
/// the f32 matrix's own error against the f64 one, `light_matrix`), then the division by w (u)
/// and the viewport's scale and offset (u each, relative to SIZE).
fn projected(scene: &Scene) -> Vec<Projected> {
    let LightMatrix { vp, err } = light_matrix(scene);
    let mut out = Vec::new();
    for inst in &scene.instances {
        let data = mesh_data(scene, inst);
        let m = inst.model(0.0).as_dmat4();
        let vertex = |p: [f32; 3]| {
            let p = DVec4::from((DVec3::from(p.map(f64::from)), 1.0));
            let world = m * p;
            let dworld: [f64; 4] = std::array::from_fn(|r| if r == 3 { 0.0 } else { gamma(4) * (0..4).map(|k| (m.col(k)[r] * p[k]).abs()).sum::<f64>() });
            let clip = vp * world;
            let dclip: [f64; 4] = std::array::from_fn(|r| (0..4).map(|k| gamma(4) * (vp.col(k)[r].abs() + err.col(k)[r]) * world[k].abs() + (vp.col(k)[r].abs() + err.col(k)[r]) * dworld[k] + err.col(k)[r] * world[k].abs()).sum());
            assert!(clip.w > 0.0, "a vertex behind the light: the projection below assumes none");
            let ndc = clip.truncate() / clip.w;
            let half = SIZE as f64 / 2.0;
            let d = |k: usize| (dclip[k] + ndc[k].abs() * dclip[3]) / clip.w + U * ndc[k].abs();
            let xy = [(ndc.x + 1.0) * half, (ndc.y + 1.0) * half];
            let exy = d(0).max(d(1)) * half + 2.0 * U * SIZE as f64;
            (xy, ndc.z, exy, d(2))
        };
        let v: Vec<_> = data.vertices.iter().map(|v| vertex(v.position)).collect();
        for t in data.indices.chunks_exact(3) {
            let [a, b, c] = [0, 1, 2].map(|k| &v[t[k] as usize]);
            out.push(Projected { xy: [a.0, b.0, c.0], z: [a.1, b.1, c.1], exy: a.2.max(b.2).max(c.2), ez: a.3.max(b.3).max(c.3) });
        }
    }
    out
}

/// Where the GPU's depth at texel centre `p` can lie, from the geometry alone: `[low, high]`,
/// and whether any triangle's coverage of the centre is in doubt there.
///
/// The rasterizer holds framebuffer coordinates to `bits` of sub-pixel precision, so each
/// vertex may sit up to 2^-(bits+1) texel off on each axis (rounding to the grid), plus its f32
/// transform error: an edge, whose points are convex combinations of its endpoints, moves by at
/// most r = √2·2^-(bits+1) + e_xy. A triangle certainly covers the centre when the centre lies
/// at least r inside all three edges, certainly not when it lies more than r outside one, and
/// is in doubt otherwise: exactly when a triangle edge passes within r of the centre. Where it
/// covers the centre, its depth there is its depth plane at the centre, moved by the vertices'
/// shift (|∂z/∂x| + |∂z/∂y| times 2^-(bits+1) + e_xy; the plane is affine in x, y) and their depth
/// error e_z, and a convex combination of its vertices' depths. The stored value is the least
/// depth over the triangles that cover the centre, the certain ones and any of those in doubt:
/// at least the least lower end over both, at most the least upper end over the certain ones
/// (or the clear value 1 if none is certain). The twin's ray cast lies in the same interval.
fn depth_interval(tris: &[Projected], p: [f64; 2], bits: u32) -> (f64, f64, bool) {
    let snap = 2f64.powi(-(bits as i32) - 1);
    let (mut low, mut high, mut doubt) = (f64::INFINITY, 1.0f64, false);
    for t in tris {
        let r = std::f64::consts::SQRT_2 * snap + t.exy;
        let [a, b, c] = t.xy;
        let area2 = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]);
        // Signed distance from p to each edge's line, positive inside.
        let inside = (0..3)
            .map(|k| {
                let (u, v) = (t.xy[k], t.xy[(k + 1) % 3]);
                let len = ((v[0] - u[0]).powi(2) + (v[1] - u[1]).powi(2)).sqrt();
                area2.signum() * ((v[0] - u[0]) * (p[1] - u[1]) - (v[1] - u[1]) * (p[0] - u[0])) / len
            })
            .fold(f64::INFINITY, f64::min);
        if !(inside >= -r) {
            continue; // certainly not covered (NaN: a zero-length edge, no area)
        }
        let certain = inside >= r && area2 != 0.0;
        // The depth range: the plane through the three vertices at p, ± the shift, within the
        // vertices' range.
        let (zmin, zmax) = (t.z[0].min(t.z[1]).min(t.z[2]), t.z[0].max(t.z[1]).max(t.z[2]));
        let (mut lo, mut hi) = (zmin, zmax);
        if area2 != 0.0 {
            let gx = ((t.z[1] - t.z[0]) * (c[1] - a[1]) - (t.z[2] - t.z[0]) * (b[1] - a[1])) / area2;
            let gy = ((t.z[2] - t.z[0]) * (b[0] - a[0]) - (t.z[1] - t.z[0]) * (c[0] - a[0])) / area2;
            let at = t.z[0] + gx * (p[0] - a[0]) + gy * (p[1] - a[1]);
            let shift = (gx.abs() + gy.abs()) * (snap + t.exy);
            (lo, hi) = (lo.max(at - shift), hi.min(at + shift));
        }
        // The vertices' depth error, z's interpolation across the triangle (its plane
        // evaluated in f32 at the sample: a few roundings of depths ≤ 1, 3u) and the D32 store
        // (u).
        let e = t.ez + 4.0 * U;
        low = low.min(lo - e);
        if certain {
            high = high.min(hi + e);
        } else if lo - e <= high {
            doubt = true;
        }
    }
    (low.min(high), high, doubt)
}

#[test]
fn shadow_depth_matches_a_cpu_ray_cast_through_texel_centres() {
    let scene = Scene::parse("shadow-test.toml", SCENE, Path::new(".")).unwrap();
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let mut objects = SceneObjects::new(&ctx, &scene).unwrap();
    let mut g = FrameGraph::typed();
    let shadow = whiteout_engine::techniques::shadow::build(&ctx, &objects.shared_without_sky()).unwrap().expect("the scene has [shadow]");
    let mut binds = Vec::new();
    let frame_size = std::mem::size_of::<whiteout_engine::view::FrameUniforms>() as u64;
    let frame = whiteout_engine::seam::import_uniforms(&mut g, &mut binds, "frame_constants", objects.constants.buffer(0), frame_size);
    let map = shadow.add_pass(&mut g, &frame, objects.geometry.draws(), &[]);
    let bytes = (SIZE * SIZE * 4) as u64;
    let import = BufferImport { initial: None, final_access: Access::HostRead, read_only: false };
    let mut out = g.import_buffer("depth_out", BufferDesc { size: bytes, usage: vk::BufferUsageFlags::empty() }, import);
    let (m, o) = (map.id(), out.id());
    let mut copy = g.add_pass("copy_depth", PassKind::Transfer);
    copy.read_image(&map, Access::TransferSrc);
    copy.write_buffer(&mut out, Access::TransferDst);
    copy.record(move |ctx| ctx.copy_image_to_buffer(m, o));
    g.export_buffer(&out);
    let plan = compile(&ctx, &g).unwrap();
    let gpu = ctx.gpu();
    let mut exec = Executor::new(&gpu, &mut ctx.allocator(), &mut g, plan).unwrap();
    let readback = Buffer::new(&ctx, "depth_out", bytes, vk::BufferUsageFlags::TRANSFER_DST, MemoryLocation::GpuToCpu).unwrap();
    exec.bind_buffer(o, readback.buffer);
    exec.bind_buffer(frame.id(), objects.constants.buffer(0));
    let params = FrameParams { time: 0.0, width: 64, height: 64, ..Default::default() };
    let slot = ctx.frame_slot("shadow-test").unwrap();
    ctx.begin_frame(&slot).unwrap();
    let state = objects.prepare_frame(&params).unwrap();
    exec.record(&gpu, slot.cmd, &state).unwrap();
    ctx.submit_frame(&slot, None, None).unwrap();
    ctx.wait_frame(&slot).unwrap();
    let got: Vec<f32> = readback.read_bytes().unwrap().chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]])).collect();
    let c = ctx.validation_counts();
    assert_eq!((c.errors, c.warnings), (0, 0), "{:#?}", ctx.validation_messages());

    // Each sampled texel against the f64 twin (a ray cast through its centre) and against the
    // interval the geometry allows the GPU there (`depth_interval`). Texels that a triangle edge
    // passes within the snapping radius of are the ambiguous ones: there the GPU may store
    // either surface, and the interval spans both; everywhere else it is the one surface's depth
    // ± its vertices' snapping and f32 errors.
    let vp = light_matrix(&scene).vp;
    let tris = triangles(&scene);
    let projected = projected(&scene);
    let bits = ctx.properties.limits.sub_pixel_precision_bits;
    let (mut compared, mut ambiguous, mut covered, mut widest) = (0, 0, 0, 0.0f64);
    for j in (2..SIZE - 2).step_by(3) {
        for i in (2..SIZE - 2).step_by(3) {
            let want = depth_f64(vp, &tris, SIZE, i, j);
            let gpu_d = got[(j * SIZE + i) as usize] as f64;
            let (low, high, doubt) = depth_interval(&projected, [i as f64 + 0.5, j as f64 + 0.5], bits);
            assert!(low <= want && want <= high, "texel ({i},{j}): the twin's {want} outside its own interval [{low}, {high}]");
            compared += 1;
            ambiguous += doubt as usize;
            covered += (want < 1.0) as usize;
            if !doubt {
                widest = widest.max(high - low);
            }
            assert!(low <= gpu_d && gpu_d <= high, "texel ({i},{j}): GPU {gpu_d}, CPU {want}, allowed [{low}, {high}]");
        }
    }
    assert!(compared > 1000 && covered > 1000, "compared {compared}, covered {covered}");
    eprintln!("shadow_map: compared {compared} texels, {covered} covered, {ambiguous} ambiguous (an edge within the snapping radius); widest interval elsewhere {widest:e}");
    readback.destroy(&ctx);
    ctx.destroy_frame_slot(slot);
    exec.destroy(&gpu, &mut ctx.allocator());
    shadow.destroy(&ctx);
    objects.destroy(&ctx);
    support::finish_clean(ctx);
}
