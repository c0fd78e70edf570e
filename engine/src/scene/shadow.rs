//! The `[shadow]` block: the hand-placed shadow light (the `shadow` technique draws its depth
//! map), its settings and their validation.
use super::prt::Err;
use super::error::SceneError;
use glam::{Mat4, Vec3};
use serde::Deserialize;
use toml::Spanned;

#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum ShadowKind {
    /// A perspective depth map from a point (the seed's hand-placed shadow light).
    Spot,
    /// An orthographic depth map over a box the scene names (`extent`).
    Directional,
}

/// The shadow light: a depth-mapped light placed (and animated) by hand for the best use of
/// shadow-map resolution, as in the seed.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShadowDef {
    pub kind: ShadowKind,
    pub position: [f32; 3],
    pub target: [f32; 3],
    /// Its light: irradiance at normal incidence (directional) or intensity (spot).
    pub color: [f32; 3],
    #[serde(default = "super::check::one")]
    pub intensity: f32,
    /// Spot: the full cone angle of the depth map.
    #[serde(default = "default_shadow_fov")]
    pub fov_deg: f32,
    /// Directional: half the width and height of the box the depth map covers.
    #[serde(default = "default_extent")]
    pub extent: f32,
    #[serde(default = "default_shadow_near")]
    pub near: f32,
    #[serde(default = "default_shadow_far")]
    pub far: f32,
    /// Depth map resolution (square).
    #[serde(default = "default_shadow_size")]
    pub size: u32,
    /// PCF kernel radius in texels: (2r+1)² comparison taps.
    #[serde(default = "default_pcf")]
    pub pcf: u32,
    /// Depth bias: constant (in units of the depth format's resolution) and slope-scaled.
    #[serde(default)]
    pub bias: f32,
    #[serde(default)]
    pub slope_bias: f32,
    /// Normal-offset shadows: the receiver's lookup point moves off its facet, along the
    /// facet's normal, by this multiple of the least offset that keeps a flat receiver from
    /// shadowing itself under PCF ((pcf + 1)·√2 texels' footprint times sin θ, plus a quarter
    /// texel for rounding; see `forward_light.glsl`). 1 is that least offset; 0 turns it off.
    #[serde(default = "super::check::one")]
    pub normal_offset: f32,
    /// Keyframes of the placement; between keys position and target move linearly.
    #[serde(default)]
    pub key: Vec<ShadowKey>,
}

#[derive(Clone, Copy, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ShadowKey {
    pub time: f32,
    pub position: [f32; 3],
    pub target: [f32; 3],
}

fn default_shadow_fov() -> f32 {
    50.0
}
fn default_extent() -> f32 {
    2.0
}
fn default_shadow_near() -> f32 {
    0.1
}
fn default_shadow_far() -> f32 {
    20.0
}
fn default_shadow_size() -> u32 {
    1024
}
fn default_pcf() -> u32 {
    1
}


// Range checks are written `!(x > lo)` so that NaN fails them too.
#[allow(clippy::neg_cmp_op_on_partial_ord)]
pub(super) fn resolve(s: &Spanned<ShadowDef>, err: &Err) -> Result<Shadow, SceneError> {
    let d = s.get_ref();
    let at = || s.span();
    if d.position == d.target || d.key.iter().any(|k| k.position == k.target) {
        return Err(err(at(), "shadow light position and target must differ".into()));
    }
    if !(d.near > 0.0 && d.far > d.near && d.far.is_finite()) {
        return Err(err(at(), "shadow light needs 0 < near < far < inf".into()));
    }
    let keys: Vec<&[f32; 3]> = d.key.iter().flat_map(|k| [&k.position, &k.target]).collect();
    let scalars_finite = [d.intensity, d.bias, d.slope_bias, d.normal_offset, d.extent, d.fov_deg].iter().all(|x| x.is_finite());
    if !super::check::finite(&[&d.position, &d.target, &d.color]) || !super::check::finite(&keys) || !scalars_finite || d.intensity < 0.0 {
        return Err(err(at(), "shadow light values must be finite (and intensity >= 0)".into()));
    }
    if d.kind == ShadowKind::Spot && !(d.fov_deg > 0.0 && d.fov_deg < 170.0) {
        return Err(err(at(), "a spot shadow light needs 0 < fov_deg < 170".into()));
    }
    if d.kind == ShadowKind::Directional && !(d.extent > 0.0) {
        return Err(err(at(), "a directional shadow light needs extent > 0".into()));
    }
    if !(16..=8192).contains(&d.size) {
        return Err(err(at(), format!("shadow map size must be 16..=8192 texels, got {}", d.size).into()));
    }
    if !(d.normal_offset >= 0.0 && d.normal_offset <= 16.0) {
        return Err(err(at(), format!("normal_offset is a multiple of the least self-shadowing offset, 0..=16, got {}", d.normal_offset).into()));
    }
    if d.pcf > 4 {
        return Err(err(at(), "pcf is a kernel radius of at most 4 texels".into()));
    }
    if d.key.windows(2).any(|w| !(w[1].time > w[0].time)) {
        return Err(err(at(), "shadow keys must have strictly increasing times".into()));
    }
    Ok(Shadow {
        kind: d.kind,
        position: d.position,
        target: d.target,
        color: d.color,
        intensity: d.intensity,
        fov_deg: d.fov_deg,
        extent: d.extent,
        near: d.near,
        far: d.far,
        size: d.size,
        pcf: d.pcf,
        bias: d.bias,
        slope_bias: d.slope_bias,
        normal_offset: d.normal_offset,
        keys: d.key.clone(),
    })
}

/// The shadow light (see [`ShadowDef`] for the fields' meaning).
#[derive(Clone, Debug, PartialEq)]
pub struct Shadow {
    pub kind: ShadowKind,
    pub position: [f32; 3],
    pub target: [f32; 3],
    pub color: [f32; 3],
    pub intensity: f32,
    pub fov_deg: f32,
    pub extent: f32,
    pub near: f32,
    pub far: f32,
    pub size: u32,
    pub pcf: u32,
    pub bias: f32,
    pub slope_bias: f32,
    pub normal_offset: f32,
    /// Sorted by time.
    pub keys: Vec<ShadowKey>,
}

impl Shadow {
    /// Position and target at simulated time `t`: linear between keys, held outside them.
    pub fn placement(&self, t: f64) -> (Vec3, Vec3) {
        let t = t as f32;
        let (Some(first), Some(last)) = (self.keys.first(), self.keys.last()) else {
            return (Vec3::from(self.position), Vec3::from(self.target));
        };
        if t <= first.time {
            return (Vec3::from(first.position), Vec3::from(first.target));
        }
        for w in self.keys.windows(2) {
            if t < w[1].time {
                let a = (t - w[0].time) / (w[1].time - w[0].time);
                let lerp = |p: [f32; 3], q: [f32; 3]| Vec3::from(p).lerp(Vec3::from(q), a);
                return (lerp(w[0].position, w[1].position), lerp(w[0].target, w[1].target));
            }
        }
        (Vec3::from(last.position), Vec3::from(last.target))
    }

    /// The world-space width of one depth-map texel at clip w = 1: a spot light's texel grows
    /// with the distance along its axis (clip w), a directional light's is constant (w = 1).
    pub fn texel_at_unit_w(&self) -> f32 {
        let half_width = match self.kind {
            ShadowKind::Spot => (0.5 * self.fov_deg).to_radians().tan(),
            ShadowKind::Directional => self.extent,
        };
        2.0 * half_width / self.size as f32
    }

    /// World → the depth map's clip space at time `t`.
    pub fn view_proj(&self, t: f64) -> Mat4 {
        let (eye, target) = self.placement(t);
        let view = crate::camera::look_at_rh(eye, target, Vec3::Y);
        let proj = match self.kind {
            ShadowKind::Spot => crate::camera::perspective_vk(self.fov_deg.to_radians(), 1.0, self.near, self.far),
            ShadowKind::Directional => crate::camera::orthographic_vk(self.extent, self.extent, self.near, self.far),
        };
        proj * view
    }
}

