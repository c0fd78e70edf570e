//! From the parsed file to a [`Scene`]: references resolved to indices, ranges checked, each
//! error placed at the value that caused it.
use super::file::{LightDef, LightKind, MeshDef, SceneFile};
use super::{Camera, Instance, Light, Mesh, MeshSource, Scene, SceneError, Shot};
use std::path::Path;
use toml::Spanned;

struct Ctx<'a> {
    path: &'a str,
    text: &'a str,
}

impl Ctx<'_> {
    fn err<T>(&self, span: std::ops::Range<usize>, message: impl Into<String>) -> Result<T, SceneError> {
        Err(SceneError::at(self.path, self.text, Some(span), message))
    }

    /// The index of `name` in `names`, or an error at the reference listing what exists.
    fn lookup(&self, what: &str, r: &Spanned<String>, names: &[String]) -> Result<usize, SceneError> {
        names.iter().position(|n| n == r.get_ref()).map_or_else(
            || self.err(r.span(), format!("unknown {what} {:?}; expected one of: {}", r.get_ref(), names.join(", "))),
            Ok,
        )
    }

    fn unique(&self, what: &str, names: &[&Spanned<String>]) -> Result<(), SceneError> {
        for (i, n) in names.iter().enumerate() {
            if names[..i].iter().any(|m| m.get_ref() == n.get_ref()) {
                return self.err(n.span(), format!("duplicate {what} name {:?}; names must be unique", n.get_ref()));
            }
        }
        Ok(())
    }
}

#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x > 0)` rejects NaN too.
fn mesh(c: &Ctx, m: &MeshDef, dir: &Path) -> Result<Mesh, SceneError> {
    if let Some(f) = &m.face {
        if m.gltf.is_some() || m.torus.is_some() || m.plane.is_some() || m.room.is_some() {
            return c.err(m.name.span(), format!("mesh {:?} needs exactly one source; it has `face` and another", m.name.get_ref()));
        }
        let err: super::prt::Err = {
            let (path, text) = (c.path.to_string(), c.text.to_string());
            Box::new(move |span, message| SceneError::at(&path, &text, Some(span), message))
        };
        if let Some(l) = &m.lightmap {
            return c.err(l.span(), format!("mesh {:?}: a face rig has no light-map UVs (remove `lightmap`)", m.name.get_ref()));
        }
        let face = super::morph::face(f, &err)?;
        return finish_mesh(c, m, MeshSource::Face(face), None);
    }
    let source = match (&m.gltf, &m.torus, &m.plane, &m.room) {
        (None, None, None, Some(r)) => {
            if !(r.get_ref().size > 0.0 && r.get_ref().size.is_finite()) {
                return c.err(r.span(), "room size must be positive");
            }
            MeshSource::Room(*r.get_ref())
        }
        (None, None, Some(p), None) => {
            if !(p.get_ref().size > 0.0) {
                return c.err(p.span(), "plane size must be positive");
            }
            MeshSource::Plane(*p.get_ref())
        }
        (Some(g), None, None, None) => {
            let p = dir.join(g.get_ref());
            if !p.is_file() {
                return c.err(g.span(), format!("glTF file {} not found (expected a path relative to the scene file, or absolute)", p.display()));
            }
            // A broken file is reported at the line that names it.
            if let Err(e) = crate::assets::check_gltf(&p) {
                return c.err(g.span(), format!("mesh {:?}: {e}", m.name.get_ref()));
            }
            MeshSource::Gltf(p)
        }
        (None, Some(t), None, None) => {
            let v = *t.get_ref();
            if !(v.minor > 0.0 && v.major > v.minor && v.major.is_finite() && (3..=4096).contains(&v.rings) && (3..=4096).contains(&v.sides)) {
                return c.err(t.span(), "torus needs finite major > minor > 0 and 3 to 4096 rings and sides");
            }
            MeshSource::Torus(v)
        }
        _ => return c.err(m.name.span(), format!("mesh {:?} needs exactly one source: `gltf = \"file.glb\"`, `torus = {{ major, minor }}`, `plane = {{ size }}`, `room = {{ size }}` or `face = {{ targets }}`", m.name.get_ref())),
    };
    let lightmap = match &m.lightmap {
        None => None,
        Some(l) => {
            let p = dir.join(l.get_ref());
            if !p.is_file() {
                return c.err(l.span(), format!("light map {} not found (expected an EXR path relative to the scene file, or absolute)", p.display()));
            }
            if let Err(e) = crate::assets::check_exr(&p) {
                return c.err(l.span(), format!("light map: {e}"));
            }
            Some(p)
        }
    };
    finish_mesh(c, m, source, lightmap)
}

#[allow(clippy::neg_cmp_op_on_partial_ord)] // `!(x > 0)` rejects NaN too.
fn finish_mesh(c: &Ctx, m: &MeshDef, source: MeshSource, lightmap: Option<std::path::PathBuf>) -> Result<Mesh, SceneError> {
    let gltf_materials = matches!(source, MeshSource::Gltf(_)) && m.albedo.is_none() && m.roughness.is_none();
    let (albedo, roughness) = (m.albedo.unwrap_or(super::file::DEFAULT_ALBEDO), m.roughness.unwrap_or(super::file::DEFAULT_ROUGHNESS));
    if !(albedo.iter().all(|a| (0.0..=1.0).contains(a)) && roughness > 0.0 && roughness <= 1.0) {
        return c.err(m.name.span(), "albedo must be in [0, 1] and roughness in (0, 1]");
    }
    if !m.emission.iter().all(|e| e.is_finite() && *e >= 0.0) {
        return c.err(m.name.span(), format!("mesh {:?}: emission must be finite and >= 0", m.name.get_ref()));
    }
    Ok(Mesh { name: m.name.get_ref().clone(), source, lightmap, albedo, roughness, emission: m.emission, gltf_materials })
}

use super::check::finite;

fn unit(v: [f32; 3]) -> Option<[f32; 3]> {
    let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    (len.is_finite() && len > 1e-6).then(|| v.map(|x| x / len))
}

fn light(c: &Ctx, l: &Spanned<LightDef>) -> Result<Light, SceneError> {
    let d = l.get_ref();
    let needs_dir = matches!(d.kind, LightKind::Directional | LightKind::Spot);
    let needs_pos = matches!(d.kind, LightKind::Point | LightKind::Spot);
    let direction = match (needs_dir, d.direction) {
        (true, None) => return c.err(l.span(), format!("a {:?} light needs `direction = [x, y, z]`", d.kind).to_lowercase()),
        (true, Some(v)) => Some(unit(v).map_or_else(|| c.err(l.span(), "light direction must be a non-zero vector"), Ok)?),
        (false, _) => None,
    };
    if needs_pos && d.position.is_none() {
        return c.err(l.span(), format!("a {:?} light needs `position = [x, y, z]`", d.kind).to_lowercase());
    }
    if d.position.is_some_and(|p| !finite(&[&p])) {
        return c.err(l.span(), "light position must be finite");
    }
    if d.color.iter().chain([&d.intensity]).any(|x| !x.is_finite() || *x < 0.0) {
        return c.err(l.span(), "light color and intensity must be finite and non-negative");
    }
    if d.kind == LightKind::Spot && !(0.0 <= d.inner_deg && d.inner_deg < d.outer_deg && d.outer_deg < 90.0) {
        return c.err(l.span(), "a spot light needs 0 <= inner_deg < outer_deg < 90");
    }
    Ok(Light { kind: d.kind, color: d.color, intensity: d.intensity, direction, position: d.position, spot_inner_deg: d.inner_deg, spot_outer_deg: d.outer_deg })
}

/// The blocks the core still reads (see `module_graph.rs`'s `NOT_YET_MOVED`), resolved.
struct CoreBlocks {
    sky: Option<super::Sky>,
    shadow: Option<super::Shadow>,
    terrain: Option<super::Terrain>,
    prt: Option<super::Prt>,
    light_cards: Vec<super::LightCard>,
    particles: Option<super::Particles>,
    snow: Option<super::Snow>,
    cloth: Option<super::Cloth>,
    texture_filtering: super::TextureFiltering,
}

pub(super) fn resolve(f: SceneFile, path: &str, text: &str, dir: &Path) -> Result<Scene, SceneError> {
    let c = Ctx { path, text };
    c.unique("mesh", &f.mesh.iter().map(|m| &m.name).collect::<Vec<_>>())?;
    c.unique("camera", &f.camera.iter().map(|m| &m.name).collect::<Vec<_>>())?;
    let meshes = f.mesh.iter().map(|m| mesh(&c, m, dir)).collect::<Result<Vec<_>, _>>()?;
    if !finite(&[&f.scene.background, &f.scene.ambient]) {
        return Err(SceneError::at(path, text, Some(0..0), "[scene] background and ambient must be finite"));
    }
    let instances = instances(&c, &f, &meshes)?;
    let cameras = f.camera.iter().map(|cam| camera(&c, cam)).collect::<Result<Vec<_>, _>>()?;
    if cameras.is_empty() {
        return Err(SceneError::at(path, text, Some(0..0), "the scene needs at least one [[camera]]"));
    }
    let camera_names: Vec<String> = cameras.iter().map(|c| c.name.clone()).collect();
    let mut shots = f.shot.iter().map(|s| shot(&c, s, &camera_names, dir)).collect::<Result<Vec<_>, _>>()?;
    if shots.is_empty() {
        // A scene without shots plays its first camera forever.
        shots.push(Shot { name: "default".into(), camera: 0, duration: f32::INFINITY, exposure: 0.0, luminance_scale: 100.0, fog: None, script: None, tone: Default::default(), post: Default::default() });
    }
    let lights = f.light.iter().map(|l| light(&c, l)).collect::<Result<Vec<_>, _>>()?;
    let b = core_blocks(&c, &f, &meshes, &instances, dir)?;
    Ok(Scene {
        particles: b.particles,
        prt: b.prt,
        light_cards: b.light_cards,
        path: path.to_string(),
        name: f.scene.name,
        description: f.scene.description,
        background: f.scene.background,
        scene_colour: f.scene.scene_colour,
        ambient: f.scene.ambient,
        meshes,
        instances,
        cameras,
        lights,
        shots,
        sky: b.sky,
        shadow: b.shadow,
        terrain: b.terrain,
        snow: b.snow,
        cloth: b.cloth,
        texture_filtering: b.texture_filtering,
        blocks: Default::default(),
    })
}

// Range checks are written `!(x > lo)` so that NaN fails them too.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn instances(c: &Ctx, f: &SceneFile, meshes: &[Mesh]) -> Result<Vec<Instance>, SceneError> {
    let mesh_names: Vec<String> = meshes.iter().map(|m| m.name.clone()).collect();
    let mut instances = Vec::new();
    for (k, i) in f.instance.iter().enumerate() {
        if k >= super::MAX_INSTANCES {
            return c.err(i.mesh.span(), format!("more than {} instances; the frame state holds at most that many", super::MAX_INSTANCES));
        }
        let mesh = c.lookup("mesh", &i.mesh, &mesh_names)?;
        if !(i.scale.is_finite() && i.scale > 0.0) {
            return c.err(i.mesh.span(), "instance scale must be positive");
        }
        let spin = i.spin.map_or([0.0; 3], |s| [s.x, s.y, 0.0]);
        if !finite(&[&i.translation, &i.rotation_deg, &spin]) {
            return c.err(i.mesh.span(), "instance translation, rotation_deg and spin must be finite");
        }
        instances.push(Instance { mesh, translation: i.translation, rotation_deg: i.rotation_deg, scale: i.scale, spin: i.spin.unwrap_or_default() });
    }
    Ok(instances)
}

#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn camera(c: &Ctx, cam: &super::file::CameraDef) -> Result<Camera, SceneError> {
    let fov = *cam.fov_deg.get_ref();
    if !(fov > 0.0 && fov < 180.0) {
        return c.err(cam.fov_deg.span(), format!("fov_deg must be in (0, 180), got {fov}"));
    }
    if !(cam.near > 0.0 && cam.far > cam.near && cam.far.is_finite() && finite(&[&cam.position, &cam.target])) {
        return c.err(cam.name.span(), "camera needs finite position and target and 0 < near < far < inf");
    }
    if cam.position == cam.target {
        return c.err(cam.name.span(), "camera position and target must differ");
    }
    Ok(Camera { name: cam.name.get_ref().clone(), position: cam.position, target: cam.target, fov_deg: fov, near: cam.near, far: cam.far })
}

#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn shot(c: &Ctx, s: &super::file::ShotDef, camera_names: &[String], dir: &Path) -> Result<Shot, SceneError> {
    let camera = c.lookup("camera", &s.camera, camera_names)?;
    let duration = *s.duration.get_ref();
    if !(duration.is_finite() && duration > 0.0) {
        return c.err(s.duration.span(), format!("shot duration must be positive seconds, got {duration}"));
    }
    if let Some(fog) = &s.fog {
        if !(fog.density >= 0.0 && fog.density.is_finite() && fog.start.is_finite() && finite(&[&fog.color])) {
            return c.err(s.duration.span(), format!("shot {:?}: fog needs finite colour and start and a density >= 0", s.name));
        }
    }
    let luminance_scale = *s.luminance_scale.get_ref();
    if !(luminance_scale.is_finite() && luminance_scale > 0.0) {
        return c.err(s.luminance_scale.span(), "luminance_scale must be positive (cd/m² per unit radiance)");
    }
    let script = match &s.script {
        None => None,
        Some(p) => {
            let path = dir.join(p.get_ref());
            if !path.is_file() {
                return c.err(p.span(), format!("shot script {} not found (expected a path relative to the scene file, or absolute)", path.display()));
            }
            Some(path)
        }
    };
    if !(s.post.saturation >= 0.0 && s.post.saturation.is_finite() && (0.0..=1.0).contains(&s.post.vignette) && s.exposure.is_finite()) {
        return c.err(s.duration.span(), format!("shot {:?}: needs a finite exposure, post.saturation >= 0 and post.vignette in [0, 1]", s.name));
    }
    if let Err(e) = tone(&s.tone) {
        return c.err(s.duration.span(), format!("shot {:?}: tone: {e}", s.name));
    }
    Ok(Shot { name: s.name.clone(), camera, duration, exposure: s.exposure, luminance_scale, fog: s.fog, script, tone: s.tone, post: s.post })
}

/// The technique blocks the core still reads, with their cross-block rules.
fn core_blocks(c: &Ctx, f: &SceneFile, meshes: &[Mesh], instances: &[Instance], dir: &Path) -> Result<CoreBlocks, SceneError> {
    let err: super::prt::Err = {
        let (path, text) = (c.path.to_string(), c.text.to_string());
        Box::new(move |span, message| SceneError::at(&path, &text, Some(span), message))
    };
    let mesh_names: Vec<String> = meshes.iter().map(|m| m.name.clone()).collect();
    let instance_meshes: Vec<usize> = instances.iter().map(|i| i.mesh).collect();
    let sky = f.sky.as_ref().map(|s| super::sky::resolve(s, dir, &err)).transpose()?;
    let shadow = f.shadow.as_ref().map(|s| super::shadow::resolve(s, &err)).transpose()?;
    let terrain = f.terrain.as_ref().map(|t| super::terrain::resolve(t, dir, &err)).transpose()?;
    let prt = f.prt.as_ref().map(|p| super::prt::resolve(p, &mesh_names, &instance_meshes, &err)).transpose()?;
    let light_cards = f.light_card.iter().map(|l| super::prt::light_card(l, &err)).collect::<Result<Vec<_>, _>>()?;
    if let (Some(card), None) = (f.light_card.first(), &prt) {
        return c.err(card.size.span(), "light_card needs a [prt] block: cards are drawn only into its cube capture");
    }
    let particles = f.particles.as_ref().map(|p| super::particles::resolve(p, &f.emitter, &err)).transpose()?;
    // Flakes per second of the snow emitters (count / lifetime each), for `[snow]`.
    let snow_emission = particles.as_ref().map(|p| p.emitters.iter().filter(|e| e.kind == super::particles::EmitterKind::Snow).map(|e| e.count as f32 / e.lifetime).sum::<f32>()).filter(|r| *r > 0.0);
    let snow = f.snow.as_ref().map(|s| super::snow::resolve(s, snow_emission, &err)).transpose()?;
    let texture_filtering = f.materials.as_ref().map(|m| super::materials::resolve(m, &err)).transpose()?.unwrap_or_default();
    if let (Some(e), None) = (f.emitter.first(), &particles) {
        return c.err(e.count.span(), "emitter needs a [particles] block");
    }
    if let (Some(p), None) = (&f.particles, &shadow) {
        return c.err(p.min_max_size.span(), "[particles] needs a [shadow] light: their self-shadowing is seen from it");
    }
    let cloth = f.cloth.as_ref().map(|cl| super::cloth::resolve(cl, &mesh_names, &instance_meshes, &err)).transpose()?;
    if let (Some(cl), Some(d)) = (&cloth, &f.cloth) {
        if !matches!(meshes[cl.mesh].source, MeshSource::Gltf(_)) {
            return c.err(d.character.span(), format!("cloth character {:?} must be a skinned glTF mesh", d.character.get_ref()));
        }
    }
    Ok(CoreBlocks { sky, shadow, terrain, prt, light_cards, particles, snow, cloth, texture_filtering })
}

/// A shot's tone settings: the curve must be a monotonic function, the LUT size usable and the
/// adaptation speeds finite and non-negative.
fn tone(t: &super::Tone) -> Result<(), String> {
    super::tone::curve_controls(&t.curve).validate()?;
    if t.lut_size == 1 || t.lut_size > super::tone::MAX_CURVE_LUT {
        return Err(format!("lut_size must be 0 (analytic) or 2..={}, got {}", super::tone::MAX_CURVE_LUT, t.lut_size));
    }
    if !(t.adapt_up >= 0.0 && t.adapt_up.is_finite() && t.adapt_down >= 0.0 && t.adapt_down.is_finite()) {
        return Err("adapt_up and adapt_down must be finite and >= 0 (per second)".into());
    }
    Ok(())
}
