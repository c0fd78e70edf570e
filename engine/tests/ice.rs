//! The ice's ray tests on the GPU (`glsl/include/ice.glsl` through `debug/ice_slab.comp` and
//! `debug/ice_cone.comp`) against their f64 twins, under validation: the robust slab test on
//! 10⁶ rays (random, axis-parallel, origins on faces, grazing), and the reflection cone's hit
//! fraction against the same N rays in f64 and against a 10⁴-ray Monte-Carlo reference.
mod support;
use ash::vk;
use glam::{DMat3, DQuat, DVec3};
use whiteout_engine::context::{Context, ContextDesc, SlotDesc};
use whiteout_engine::rng::XorShift64 as Rng;
use whiteout_engine::techniques::ice::reflection::{cone_ray_f64, hit_fraction_f64, Obb};
use whiteout_engine::techniques::ice::slab::{margin_f64, slab_f64};

/// f32 unit roundoff.
const U: f64 = f32::EPSILON as f64 / 2.0;
/// Rays this close to the box's boundary (slack relative to its size) may be classified
/// differently by f32 and f64: each slab's t is two roundings of a subtraction and one of a
/// division (2.5 ulp in Vulkan) of coordinates up to 4× the box's size, so 4·(2 + 2.5)u each,
/// and near and far two of them: 36u; doubled for the direction's own rounding.
const AMBIGUOUS: f64 = 72.0 * U;

fn slot(b: u32) -> SlotDesc {
    SlotDesc { binding: b, ty: vk::DescriptorType::STORAGE_BUFFER, stages: vk::ShaderStageFlags::COMPUTE }
}

#[repr(C)]
#[derive(Clone, Copy)]
struct SlabPush {
    lo: [f32; 4],
    hi: [f32; 4],
    count: u32,
    pad: [u32; 3],
}

/// A ray of one of the hard-case families, in f32 (what the GPU reads).
fn ray(rng: &mut Rng, k: usize, lo: [f32; 3], hi: [f32; 3]) -> ([f32; 3], [f32; 3]) {
    let mut o = [0.0f32; 3].map(|_| 3.0 * rng.signed_f32());
    let mut d = [0.0f32; 3].map(|_| rng.signed_f32());
    let axis = rng.next_u32() as usize % 3;
    match k % 4 {
        0 => {}
        // Axis-parallel: one or two components exactly zero.
        1 => {
            d[axis] = 0.0;
            if rng.next_u32() % 2 == 0 {
                d[(axis + 1) % 3] = 0.0;
            }
        }
        // The origin on a face.
        2 => o[axis] = if rng.next_u32() % 2 == 0 { lo[axis] } else { hi[axis] },
        // Grazing: on a face's plane and running in it.
        _ => {
            o[axis] = if rng.next_u32() % 2 == 0 { lo[axis] } else { hi[axis] };
            d[axis] = 0.0;
        }
    }
    if d == [0.0; 3] {
        d[(axis + 2) % 3] = 1.0;
    }
    (o, d)
}

#[test]
fn the_slab_test_matches_its_f64_reference_on_a_million_rays() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let (lo, hi) = ([-1.0f32, -0.5, -1.5], [1.0f32, 2.0, 0.75]);
    let mut rng = Rng(0x51ab);
    let n = 1_000_000usize;
    let rays: Vec<([f32; 3], [f32; 3])> = (0..n).map(|k| ray(&mut rng, k, lo, hi)).collect();
    let packed: Vec<[f32; 8]> = rays.iter().map(|(o, d)| [o[0], o[1], o[2], 0.0, d[0], d[1], d[2], 0.0]).collect();
    let pipeline = ctx.compute_pipeline("ice_slab_test", whiteout_spirv::get("debug/ice_slab.comp").unwrap(), &[slot(0), slot(1)], std::mem::size_of::<SlabPush>() as u32).unwrap();
    let input = support::storage(&ctx, "ice_rays", &packed);
    let push = SlabPush { lo: [lo[0], lo[1], lo[2], 0.0], hi: [hi[0], hi[1], hi[2], 0.0], count: n as u32, pad: [0; 3] };
    let got = support::floats(&support::run_compute(&ctx, pipeline, &[(0, input.buffer)], 1, n as u64 * 16, push, [(n as u32).div_ceil(64), 1, 1]));
    let v = |a: [f32; 3]| DVec3::new(a[0] as f64, a[1] as f64, a[2] as f64);
    let (lo64, hi64) = (v(lo), v(hi));
    let (mut compared, mut ambiguous, mut hits, mut touching) = ([0usize; 4], [0usize; 4], 0usize, 0usize);
    for (k, (o, d)) in rays.iter().enumerate() {
        let r = &got[4 * k..4 * k + 4];
        assert!(r.iter().all(|x| !x.is_nan()), "ray {k} (family {}): NaN in {r:?}", k % 4);
        let want = slab_f64(v(*o), v(*d), lo64, hi64);
        let margin = margin_f64(v(*o), v(*d), lo64, hi64);
        if margin == 0.0 && want == Some((0.0, 0.0)) {
            // An origin on a face, leaving at once: that axis's t is an exact 0 in f32 too, so
            // the shader must call it a hit (of no length) as well.
            touching += 1;
            assert_eq!((r[0], r[1], r[2]), (1.0, 0.0, 0.0), "ray {k} o {o:?} d {d:?} touches the box at its origin");
            continue;
        }
        if margin.abs() <= AMBIGUOUS {
            ambiguous[k % 4] += 1;
            continue;
        }
        compared[k % 4] += 1;
        assert_eq!(r[0] == 1.0, want.is_some(), "ray {k} (family {}) o {o:?} d {d:?}: GPU {r:?}, f64 {want:?}", k % 4);
        if let Some((near, far)) = want {
            hits += 1;
            let scale = 4.0 * (hi64 - lo64).max_element() / v(*d).length();
            for (g, w) in [(r[1], near), (r[2], far)] {
                assert!((g as f64 - w).abs() <= 36.0 * U * scale.max(w.abs()), "ray {k}: GPU ({}, {}), f64 ({near}, {far})", r[1], r[2]);
            }
        }
    }
    eprintln!("slab: compared per family {compared:?}, {hits} hits, {touching} touching at the origin, per family {ambiguous:?} within {AMBIGUOUS:.1e} of the boundary");
    assert!(compared.iter().all(|&c| c > 200_000) && hits > 100_000 && touching > 1000, "{compared:?} {hits} {touching}");
    assert!(ambiguous.iter().all(|&a| a < n / 4 / 1000), "too many rays left unchecked near the boundary: {ambiguous:?}");
    input.destroy(&ctx);
    ctx.release_pipeline(&pipeline);
    support::finish_clean(ctx);
}

#[repr(C)]
#[derive(Clone, Copy)]
struct ConePush {
    centre: [f32; 4],
    axes: [[f32; 4]; 3],
    half: [f32; 4],
    count: u32,
    rays: u32,
    pad: [u32; 2],
}

/// A uniformly random direction in the cap of `cos_half` around `axis`.
fn random_in_cap(rng: &mut Rng, axis: DVec3, cos_half: f64) -> DVec3 {
    let cos_t = 1.0 - rng.next_f64() * (1.0 - cos_half);
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let phi = std::f64::consts::TAU * rng.next_f64();
    let helper = if axis.x.abs() < 0.9 { DVec3::X } else { DVec3::Y };
    let t = axis.cross(helper).normalize();
    let b = axis.cross(t);
    t * (sin_t * phi.cos()) + b * (sin_t * phi.sin()) + axis * cos_t
}

#[test]
fn the_cone_hit_fraction_matches_its_twin_and_a_monte_carlo_reference() {
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let q = DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -0.7, 0.2);
    let obb = Obb { centre: DVec3::new(0.2, 1.0, -3.0), axes: DMat3::from_quat(q), half: DVec3::new(0.3, 0.9, 0.2) };
    let mut rng = Rng(0xc0ffee);
    // Shading points on an ice sheet in front of the box, reflection vectors aimed near it.
    let queries: Vec<(DVec3, DVec3, f64)> = (0..400)
        .map(|_| {
            let o = DVec3::new(2.0 * rng.signed_f32() as f64, 0.0, 1.0 + rng.next_f64());
            let aim = (obb.centre + DVec3::new(rng.signed_f32() as f64, rng.signed_f32() as f64, 0.0) * 0.8 - o).normalize();
            let cos_half = (5.0 + 20.0 * rng.next_f64()).to_radians().cos();
            // The f32 values the GPU reads, back in f64.
            let f = |v: DVec3| v.as_vec3().as_dvec3();
            (f(o), f(aim), cos_half as f32 as f64)
        })
        .collect();
    let packed: Vec<[f32; 8]> = queries.iter().map(|(o, a, c)| [o.x as f32, o.y as f32, o.z as f32, 0.0, a.x as f32, a.y as f32, a.z as f32, *c as f32]).collect();
    let pipeline = ctx.compute_pipeline("ice_cone_test", whiteout_spirv::get("debug/ice_cone.comp").unwrap(), &[slot(0), slot(1)], std::mem::size_of::<ConePush>() as u32).unwrap();
    let input = support::storage(&ctx, "ice_queries", &packed);
    let cols = obb.axes.to_cols_array_2d().map(|c| [c[0] as f32, c[1] as f32, c[2] as f32, 0.0]);
    let obb32 = Obb { centre: obb.centre.as_vec3().as_dvec3(), axes: DMat3::from_cols_array_2d(&cols.map(|c| [c[0] as f64, c[1] as f64, c[2] as f64])), half: obb.half.as_vec3().as_dvec3() };
    let (mut mean_err, mut worst_twin) = (0.0f64, 0.0f64);
    for n in [4u32, 12, 32] {
        let push = ConePush { centre: obb32.centre.as_vec3().extend(0.0).to_array(), axes: cols, half: obb32.half.as_vec3().extend(0.0).to_array(), count: queries.len() as u32, rays: n, pad: [0; 2] };
        let got = support::floats(&support::run_compute(&ctx, pipeline, &[(0, input.buffer)], 1, queries.len() as u64 * 4, push, [(queries.len() as u32).div_ceil(64), 1, 1]));
        let mut sum = 0.0;
        for (k, (o, axis, c)) in queries.iter().enumerate() {
            // The twin: the same n rays in f64; a ray within AMBIGUOUS of the box's boundary
            // may go either way, one ray = 1/n.
            let twin = hit_fraction_f64(&obb32, *o, *axis, *c, n);
            let to_box = obb32.axes.transpose();
            let unsure = (0..n).filter(|&j| margin_f64(to_box * (*o - obb32.centre), to_box * cone_ray_f64(*axis, *c, j, n), -obb32.half, obb32.half).abs() <= 1e-4).count();
            let err = (got[k] as f64 - twin).abs();
            worst_twin = worst_twin.max(err - unsure as f64 / n as f64);
            assert!(err <= unsure as f64 / n as f64 + 1e-6, "n {n}, query {k}: GPU {}, twin {twin} ({unsure} rays near the boundary)", got[k]);
            // The Monte-Carlo reference: 10⁴ uniform rays over the same cap.
            let mc = (0..10_000).filter(|_| obb32.hit(*o, random_in_cap(&mut rng, *axis, *c))).count() as f64 / 1e4;
            sum += (got[k] as f64 - mc).abs();
        }
        let mean = sum / queries.len() as f64;
        // n stratified rays do no worse than n independent ones, whose fraction has standard
        // deviation √(p(1−p)/n) ≤ 1/(2√n); the reference's own is ≤ 1/(2·100), and a mean of
        // absolute deviations stays below the standard deviation.
        let bound = 0.5 / (n as f64).sqrt() + 0.5 / 100.0;
        eprintln!("n {n}: mean |GPU − 10⁴-ray reference| {mean:.4} (bound {bound:.4})");
        assert!(mean <= bound, "n {n}: mean error {mean} against the Monte-Carlo reference exceeds {bound}");
        mean_err = mean;
    }
    assert!(mean_err < 0.1, "32 rays: {mean_err}");
    eprintln!("worst GPU − twin beyond the boundary rays: {worst_twin:e}");
    input.destroy(&ctx);
    ctx.release_pipeline(&pipeline);
    support::finish_clean(ctx);
}

/// The parallax/refraction offset on the GPU: within its f64 twin's value by the f32 error
/// (the division, inversesqrt (2 ulp), length (a sqrt) and products: about 12u of the offset,
/// plus the inputs' own rounding of sin θi, which tan θt amplifies by at most
/// 1/cos³θt = (1 − 1/η²)^−3/2 ≈ 3.7 near grazing; bound 64u of the offset's largest size),
/// finite for every direction (grazing and below the surface included), and never past
/// 1.18·d (η = 1.31).
#[test]
fn refraction_offsets_stay_bounded_at_grazing_angles() {
    use whiteout_engine::techniques::ice::refraction::{max_tan_transmitted, parallax_offset_f64};
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let mut rng = Rng(0x1ce);
    let mut eyes: Vec<[f32; 4]> = (0..50_000)
        .map(|_| {
            let v = DVec3::new(rng.signed_f32() as f64, rng.signed_f32() as f64, rng.next_f64()).normalize().as_vec3();
            [v.x, v.y, v.z, 0.05 + rng.next_f32()]
        })
        .collect();
    for deg in [0.0f64, 30.0, 60.0, 85.0, 89.0, 89.99, 90.0] {
        let e = deg.to_radians();
        eyes.push([e.sin() as f32, 0.0, e.cos() as f32, 1.0]);
        eyes.push([0.0, -e.sin() as f32, e.cos() as f32, 0.3]);
    }
    eyes.push([0.6, 0.8, 0.0, 1.0]);
    eyes.push([0.0, 0.0, 1.0, 1.0]);
    let pipeline = ctx.compute_pipeline("ice_parallax_test", whiteout_spirv::get("debug/ice_parallax.comp").unwrap(), &[slot(0), slot(1)], 4).unwrap();
    let input = support::storage(&ctx, "ice_eyes", &eyes);
    let n = eyes.len() as u32;
    let got = support::floats(&support::run_compute(&ctx, pipeline, &[(0, input.buffer)], 1, n as u64 * 8, n, [n.div_ceil(64), 1, 1]));
    let mut worst = 0.0f64;
    for (k, e) in eyes.iter().enumerate() {
        let to_eye = DVec3::new(e[0] as f64, e[1] as f64, e[2] as f64);
        let d = e[3] as f64;
        let want = parallax_offset_f64(to_eye, d);
        let g = glam::DVec2::new(got[2 * k] as f64, got[2 * k + 1] as f64);
        assert!(g.is_finite(), "eye {k} {e:?}: {g}");
        assert!(g.length() <= max_tan_transmitted() * d * (1.0 + 64.0 * U), "eye {k} {e:?}: offset {} past 1.18·d = {}", g.length(), max_tan_transmitted() * d);
        let err = (g - want).length();
        worst = worst.max(err);
        assert!(err <= 64.0 * U * max_tan_transmitted() * d, "eye {k} {e:?}: GPU {g}, twin {want}");
    }
    eprintln!("parallax: {} directions, worst |GPU − twin| {worst:.3e}", eyes.len());
    input.destroy(&ctx);
    ctx.release_pipeline(&pipeline);
    support::finish_clean(ctx);
}

/// The `ice` pass end to end on the `ice` scene: the hero's colour reaches the frame only
/// through the sheet's reflection (an HDR pixel outside the sheet never changes with it; some
/// on the sheet do), and the sheet never shows where the character stands in front of it.
#[test]
fn the_ice_sheet_reflects_the_hero_and_only_the_sheet_changes() {
    use whiteout_engine::capture::{render_frames, CaptureRequest};
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../demo/scenes/ice.toml");
    let scene = whiteout_engine::scene::Scene::load(&path).unwrap();
    let ctx = Context::new(&ContextDesc { validation: true, device: None }).unwrap();
    let render = |color: [f32; 3], ice: bool| {
        let mut s = scene.clone();
        match s.block_mut::<whiteout_engine::techniques::ice::Ice>() {
            Some(i) if ice => i.hero_color = Some(color),
            _ => s.blocks.remove("ice"),
        }
        render_frames(&ctx, &CaptureRequest { frames: 1, ..CaptureRequest::new(s, 160, 90) }).unwrap().0.hdr
    };
    let (dark, bright, bare) = (render([0.0; 3], true), render([20.0; 3], true), render([0.0; 3], false));
    let pixel = |img: &[half::f16], k: usize| [img[4 * k].to_f32(), img[4 * k + 1].to_f32(), img[4 * k + 2].to_f32()];
    let (mut sheet, mut reflected) = (0, 0);
    for k in 0..160 * 90 {
        let on_sheet = pixel(&dark, k) != pixel(&bare, k);
        if !on_sheet {
            assert_eq!(pixel(&bright, k), pixel(&dark, k), "pixel {k} off the sheet changed with the hero's colour");
            continue;
        }
        sheet += 1;
        reflected += (pixel(&bright, k) != pixel(&dark, k)) as usize;
    }
    eprintln!("{sheet} sheet pixels, {reflected} reflecting the hero");
    assert!(sheet > 2000, "the sheet covers only {sheet} pixels");
    assert!(reflected > 50 && reflected < sheet / 2, "{reflected} of {sheet} sheet pixels reflect the hero");
    support::finish_clean(ctx);
}
