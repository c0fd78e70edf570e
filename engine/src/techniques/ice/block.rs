//! The `[ice]` block (registered with the technique): an ice sheet (the `ice` technique) that reflects the hero by rays against
//! her bounding box, refracts the scene behind it, and shows depth through its thickness.
use crate::scene::blocks::{BlockCx, BlockDecl, BlockValue, ErrAt as Err};
use crate::scene::check::finite;
use crate::scene::SceneError;
use serde::Deserialize;
use toml::Spanned;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IceDef {
    /// The sheet's top centre (world), its width (x) and depth (z), and its thickness (y).
    pub position: [f32; 3],
    pub size: [f32; 2],
    #[serde(default = "default_thickness")]
    pub thickness: f32,
    /// Reflection rays per pixel (the seed's 12) and the cone's half-angle.
    #[serde(default = "default_rays")]
    pub rays: u32,
    #[serde(default = "default_cone")]
    pub cone_deg: f32,
    /// The multi-layer depth: the refracted eye ray meets the layer below at this thickness.
    #[serde(default = "default_depth")]
    pub depth: f32,
    /// The ice's colour (what it does not absorb) and its absorption per metre.
    #[serde(default = "default_tint")]
    pub tint: [f32; 3],
    #[serde(default = "default_absorption")]
    pub absorption: f32,
    /// The mesh whose first instance is reflected (default: the `[prt]` hero), its bounding box
    /// in the mesh's own space (default: its skinned bind pose's bounds, else a standing
    /// figure's 0.56 × 1.8 × 0.36 box), and the flat colour the rays that hit it see.
    pub hero: Option<Spanned<String>>,
    pub hero_centre: Option<[f32; 3]>,
    pub hero_half: Option<[f32; 3]>,
    pub hero_color: Option<[f32; 3]>,
    /// Icicles hanging from a line (a ledge, an eave), drawn with the same ice.
    pub icicles: Option<IciclesDef>,
}

/// `count` icicles hanging from points evenly spaced from `from` to `to`, up to `length` long
/// and `radius` thick at the root (lengths vary deterministically along the line).
#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct IciclesDef {
    pub from: [f32; 3],
    pub to: [f32; 3],
    pub count: u32,
    #[serde(default = "default_icicle_length")]
    pub length: f32,
    #[serde(default = "default_icicle_radius")]
    pub radius: f32,
}

fn default_icicle_length() -> f32 {
    0.35
}
fn default_icicle_radius() -> f32 {
    0.03
}

fn default_thickness() -> f32 {
    0.08
}
fn default_rays() -> u32 {
    crate::scene::defaults::ICE_RAYS
}
fn default_cone() -> f32 {
    6.0
}
fn default_depth() -> f32 {
    0.06
}
fn default_tint() -> [f32; 3] {
    [0.75, 0.9, 1.0]
}
fn default_absorption() -> f32 {
    3.0
}

/// The ice sheet (see [`IceDef`]); `hero` is a mesh index, resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct Ice {
    pub position: [f32; 3],
    pub size: [f32; 2],
    pub thickness: f32,
    pub rays: u32,
    pub cone_deg: f32,
    pub depth: f32,
    pub tint: [f32; 3],
    pub absorption: f32,
    pub hero: Option<usize>,
    /// The box, when the block gives it (centre and half extents, mesh space).
    pub hero_box: Option<([f32; 3], [f32; 3])>,
    pub hero_color: Option<[f32; 3]>,
    pub icicles: Option<IciclesDef>,
}

/// Registered with the `ice` technique.
pub const SCENE_BLOCK: BlockDecl = BlockDecl { key: "ice", needs: &[], resolve };

fn resolve(cx: &BlockCx<'_>) -> Result<Option<BlockValue>, SceneError> {
    let Some(def) = cx.pick::<Spanned<IceDef>>("ice")? else { return Ok(None) };
    let mesh_names: Vec<String> = cx.scene.meshes.iter().map(|m| m.name.clone()).collect();
    let ice = resolve_def(&def, &mesh_names, cx.scene.prt.as_ref().map(|p| p.hero_mesh), &cx.err_at())?;
    Ok(Some(BlockValue::new(ice)))
}

// Range checks are written `!(x > lo)` so that NaN fails them too.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
fn resolve_def(s: &Spanned<IceDef>, mesh_names: &[String], prt_hero: Option<usize>, err: &Err) -> Result<Ice, SceneError> {
    let d = s.get_ref();
    let fail = |m: String| Err(err(s.span(), m));
    let hero_box = match (d.hero_centre, d.hero_half) {
        (Some(c), Some(h)) => Some((c, h)),
        (None, None) => None,
        _ => return fail("[ice] hero_centre and hero_half go together".into()),
    };
    let box_ok = hero_box.is_none_or(|(c, h)| finite(&[&c, &h]) && h.iter().all(|x| *x > 0.0));
    let all_finite = finite(&[&d.position, &d.tint]) && d.size.iter().all(|x| x.is_finite()) && box_ok;
    if !all_finite || !(d.size[0] > 0.0 && d.size[1] > 0.0 && d.thickness > 0.0 && d.thickness.is_finite()) {
        return fail("[ice] needs a finite position, size > 0, thickness > 0 and a hero box with half extents > 0".into());
    }
    if !(1..=1024).contains(&d.rays) || !(d.cone_deg > 0.0 && d.cone_deg < 45.0) {
        return fail(format!("[ice] needs 1..=1024 rays and 0 < cone_deg < 45 (got {} rays, {}°)", d.rays, d.cone_deg));
    }
    if !(d.depth >= 0.0 && d.depth.is_finite() && d.absorption >= 0.0 && d.absorption.is_finite()) {
        return fail("[ice] needs depth >= 0 and absorption >= 0".into());
    }
    if let Some(i) = &d.icicles {
        if !(finite(&[&i.from, &i.to]) && (1..=256).contains(&i.count) && i.length > 0.0 && i.length.is_finite() && i.radius > 0.0 && i.radius.is_finite()) {
            return fail("[ice] icicles need finite from/to, 1..=256 of them, length > 0 and radius > 0".into());
        }
    }
    let hero = match &d.hero {
        Some(name) => match mesh_names.iter().position(|m| m == name.get_ref()) {
            Some(k) => Some(k),
            None => return Err(err(name.span(), format!("[ice] hero: no mesh named {:?} (meshes: {})", name.get_ref(), mesh_names.join(", ")))),
        },
        None => prt_hero,
    };
    Ok(Ice {
        position: d.position,
        size: d.size,
        thickness: d.thickness,
        rays: d.rays,
        cone_deg: d.cone_deg,
        depth: d.depth,
        tint: d.tint,
        absorption: d.absorption,
        hero,
        hero_box,
        hero_color: d.hero_color,
        icicles: d.icicles,
    })
}
