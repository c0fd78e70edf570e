//! glTF animations and their sampling: LINEAR (slerp for rotations), STEP and CUBICSPLINE, as
//! the glTF 2.0 specification defines them (§3.11 and Appendix C).
//!
//! Interpolation is computed in f64 from the f32 keys. A time equal to a key's time returns that
//! key's value exactly; times before the first key or after the last are clamped to them.

use glam::{Quat, Vec3};

use super::accessor;
use super::gltf_file::GltfFile;
use super::gltf_scene::Trs;
use super::error::{AssetError, ErrorKind};

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Property {
    Translation,
    Rotation,
    Scale,
    /// Morph target weights.
    Weights,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    Linear,
    Step,
    CubicSpline,
}

/// One animated property of one node.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    pub node: usize,
    pub property: Property,
    pub interpolation: Interpolation,
    /// Key times in seconds, strictly increasing.
    pub times: Vec<f32>,
    /// Flat key values, `width` floats per element: for LINEAR and STEP one element per key; for
    /// CUBICSPLINE three per key (in-tangent, value, out-tangent), as stored in glTF.
    pub values: Vec<f32>,
    /// 3 for translation and scale, 4 for rotation (x, y, z, w), the morph target count for weights.
    pub width: usize,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Animation {
    pub name: Option<String>,
    pub channels: Vec<Channel>,
    /// The last key time over all channels.
    pub duration: f32,
}

/// Per-node transforms and morph weights (index = node index).
#[derive(Clone, Debug, PartialEq)]
pub struct Pose {
    pub trs: Vec<Trs>,
    /// Morph weights per node; empty for nodes without morph targets.
    pub weights: Vec<Vec<f32>>,
}

impl Channel {
    pub fn key_count(&self) -> usize {
        self.times.len()
    }

    /// The value of key `k` (for CUBICSPLINE the value, not a tangent).
    pub fn key_value(&self, k: usize) -> &[f32] {
        let w = self.width;
        match self.interpolation {
            Interpolation::CubicSpline => &self.values[(3 * k + 1) * w..(3 * k + 2) * w],
            _ => &self.values[k * w..(k + 1) * w],
        }
    }

    fn in_tangent(&self, k: usize) -> &[f32] {
        &self.values[3 * k * self.width..(3 * k + 1) * self.width]
    }

    fn out_tangent(&self, k: usize) -> &[f32] {
        &self.values[(3 * k + 2) * self.width..(3 * k + 3) * self.width]
    }

    /// The channel's value at time `t` (`width` floats).
    pub fn sample(&self, t: f32) -> Vec<f32> {
        let mut out = vec![0.0; self.width];
        let mut scratch = vec![0.0; 3 * self.width];
        self.sample_into(t, &mut out, &mut scratch);
        out
    }

    /// A translation, rotation or scale channel's value at time `t`, without allocating (the
    /// per-frame skinning path): the same arithmetic as [`Self::sample`] on stack arrays.
    pub fn sample_trs(&self, t: f32) -> [f32; 4] {
        let mut out = [0.0f32; 4];
        let mut scratch = [0.0f64; 12];
        let w = self.width.min(4);
        self.sample_into(t, &mut out[..w], &mut scratch[..3 * w]);
        out
    }

    /// Writes the value at `t` into `out` (`width` floats); `scratch` holds `3 × width` f64s.
    pub fn sample_into(&self, t: f32, out: &mut [f32], scratch: &mut [f64]) {
        let n = self.times.len();
        let last = n - 1;
        let copy = |out: &mut [f32], k: usize| out.copy_from_slice(&self.key_value(k)[..out.len()]);
        if n == 1 || t.is_nan() || t <= self.times[0] {
            return copy(out, 0);
        }
        if t >= self.times[last] {
            return copy(out, last);
        }
        // times[k] <= t < times[k + 1]
        let k = self.times.partition_point(|&x| x <= t) - 1;
        if t == self.times[k] || self.interpolation == Interpolation::Step {
            return copy(out, k);
        }
        let (t0, t1) = (self.times[k] as f64, self.times[k + 1] as f64);
        let td = t1 - t0;
        let s = (t as f64 - t0) / td;
        let w = out.len();
        let (a, rest) = scratch.split_at_mut(w);
        let (b, v) = rest.split_at_mut(w);
        a.iter_mut().zip(self.key_value(k)).for_each(|(d, &x)| *d = x as f64);
        b.iter_mut().zip(self.key_value(k + 1)).for_each(|(d, &x)| *d = x as f64);
        match self.interpolation {
            Interpolation::Linear if self.property == Property::Rotation => slerp_into(a, b, s, v),
            Interpolation::Linear => v.iter_mut().zip(a.iter().zip(b.iter())).for_each(|(o, (a, b))| *o = (1.0 - s) * a + s * b),
            Interpolation::CubicSpline => {
                let (s2, s3) = (s * s, s * s * s);
                let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
                let h10 = s3 - 2.0 * s2 + s;
                let h01 = -2.0 * s3 + 3.0 * s2;
                let h11 = s3 - s2;
                let bk = self.out_tangent(k);
                let ak1 = self.in_tangent(k + 1);
                for i in 0..w {
                    v[i] = h00 * a[i] + h10 * td * bk[i] as f64 + h01 * b[i] + h11 * td * ak1[i] as f64;
                }
                if self.property == Property::Rotation {
                    normalize(v);
                }
            }
            Interpolation::Step => unreachable!("handled above"),
        }
        out.iter_mut().zip(v.iter()).for_each(|(o, &x)| *o = x as f32);
    }
}

fn normalize(v: &mut [f64]) {
    let l = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if l > 0.0 {
        v.iter_mut().for_each(|x| *x /= l);
    }
}

/// Spherical linear interpolation along the shorter arc (f64, quaternions as x, y, z, w).
#[cfg(test)]
pub(crate) fn slerp(a: &[f64], b: &[f64], s: f64) -> Vec<f64> {
    let mut out = vec![0.0; a.len()];
    slerp_into(a, b, s, &mut out);
    out
}

/// [`slerp`] into `out` (no allocation).
fn slerp_into(a: &[f64], b: &[f64], s: f64, out: &mut [f64]) {
    let mut d: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
    let sign = if d < 0.0 {
        d = -d;
        -1.0
    } else {
        1.0
    };
    if d > 0.9999 {
        // Nearly parallel: sin θ → 0; normalised lerp is accurate to well below f32 precision.
        out.iter_mut().zip(a.iter().zip(b)).for_each(|(o, (x, y))| *o = (1.0 - s) * x + s * sign * y);
        normalize(out);
        return;
    }
    let theta = d.min(1.0).acos();
    let (wa, wb) = (((1.0 - s) * theta).sin() / theta.sin(), (s * theta).sin() / theta.sin() * sign);
    out.iter_mut().zip(a.iter().zip(b)).for_each(|(o, (x, y))| *o = wa * x + wb * y);
}

/// Samples every channel of `anim` at time `t`, over `rest` (properties no channel animates
/// keep their rest values).
pub fn sample(anim: &Animation, rest: &Pose, t: f32) -> Pose {
    let mut pose = rest.clone();
    for ch in &anim.channels {
        let v = ch.sample(t);
        let trs = &mut pose.trs[ch.node];
        match ch.property {
            Property::Translation => trs.translation = Vec3::new(v[0], v[1], v[2]),
            Property::Rotation => trs.rotation = Quat::from_xyzw(v[0], v[1], v[2], v[3]),
            Property::Scale => trs.scale = Vec3::new(v[0], v[1], v[2]),
            Property::Weights => pose.weights[ch.node] = v,
        }
    }
    pose
}

/// Loads and checks every animation. `morph_counts[node]` is the morph target count of the
/// node's mesh (`None` without a mesh), which fixes the width of a weights channel.
pub(crate) fn load_animations(
    file: &GltfFile,
    morph_counts: &[Option<usize>],
) -> Result<Vec<Animation>, AssetError> {
    let mut out = Vec::new();
    for anim in file.doc.animations() {
        let mut channels = Vec::new();
        for ch in anim.channels() {
            let at = format!("animation {} channel {}", anim.index(), ch.index());
            let c = load_channel(file, &ch, morph_counts).map_err(|e| e.within(&at))?;
            channels.push(c);
        }
        let duration = channels
            .iter()
            .filter_map(|c| c.times.last().copied())
            .fold(0.0f32, f32::max);
        out.push(Animation {
            name: anim.name().map(str::to_string),
            channels,
            duration,
        });
    }
    Ok(out)
}

fn load_channel(
    file: &GltfFile,
    ch: &gltf::animation::Channel,
    morph_counts: &[Option<usize>],
) -> Result<Channel, AssetError> {
    use gltf::animation::Property as P;
    let invalid = |m: String| file.err(ErrorKind::Invalid, m);
    let node = ch.target().node().index();
    let sampler = ch.sampler();
    let property = match ch.target().property() {
        P::Translation => Property::Translation,
        P::Rotation => Property::Rotation,
        P::Scale => Property::Scale,
        P::MorphTargetWeights => Property::Weights,
    };
    let interpolation = match sampler.interpolation() {
        gltf::animation::Interpolation::Linear => Interpolation::Linear,
        gltf::animation::Interpolation::Step => Interpolation::Step,
        gltf::animation::Interpolation::CubicSpline => Interpolation::CubicSpline,
    };
    let times = key_times(file, &sampler)?;
    let out_acc = sampler.output();
    let values = accessor::read_flat(file, &out_acc).map_err(|e| e.within("output"))?;
    let per_key = if interpolation == Interpolation::CubicSpline {
        3
    } else {
        1
    };
    let width = match property {
        Property::Translation | Property::Scale => 3,
        Property::Rotation => 4,
        Property::Weights => match morph_counts.get(node).copied().flatten() {
            Some(n) if n > 0 => n,
            _ => {
                return Err(invalid(format!(
                    "animates morph weights of node {node}, which has no morph targets"
                )))
            }
        },
    };
    let want_dims = match property {
        Property::Translation | Property::Scale => gltf::accessor::Dimensions::Vec3,
        Property::Rotation => gltf::accessor::Dimensions::Vec4,
        Property::Weights => gltf::accessor::Dimensions::Scalar,
    };
    if out_acc.dimensions() != want_dims {
        return Err(invalid(format!(
            "output accessor {} has type {} (expected {} for {property:?})",
            out_acc.index(),
            accessor::dims_name(out_acc.dimensions()),
            accessor::dims_name(want_dims)
        )));
    }
    let need = times.len() * per_key * width;
    if values.len() != need {
        return Err(invalid(format!(
            "{} output values for {} keys (expected {need}: {per_key} × {width} per key)",
            values.len(),
            times.len()
        )));
    }
    Ok(Channel {
        node,
        property,
        interpolation,
        times,
        values,
        width,
    })
}

/// A sampler's key times: at least one, finite and strictly increasing.
fn key_times(file: &GltfFile, sampler: &gltf::animation::Sampler) -> Result<Vec<f32>, AssetError> {
    let invalid = |m: String| file.err(ErrorKind::Invalid, m);
    let times = accessor::read_scalars(file, &sampler.input()).map_err(|e| e.within("input"))?;
    if times.is_empty() {
        return Err(invalid("no keyframes (expected at least one)".into()));
    }
    if let Some(k) = (0..times.len()).find(|&k| !times[k].is_finite() || (k > 0 && times[k] <= times[k - 1])) {
        return Err(invalid(format!(
            "key time {k} is {} after {} (expected finite, strictly increasing times)",
            times[k],
            if k > 0 { times[k - 1] } else { f32::NAN }
        )));
    }
    Ok(times)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ch(
        property: Property,
        interpolation: Interpolation,
        times: Vec<f32>,
        values: Vec<f32>,
        width: usize,
    ) -> Channel {
        Channel {
            node: 0,
            property,
            interpolation,
            times,
            values,
            width,
        }
    }

    #[test]
    fn linear_step_and_clamping() {
        let c = ch(
            Property::Translation,
            Interpolation::Linear,
            vec![1.0, 3.0],
            vec![0.0, 0.0, 0.0, 2.0, 4.0, 6.0],
            3,
        );
        assert_eq!(c.sample(0.0), vec![0.0, 0.0, 0.0]);
        assert_eq!(c.sample(2.0), vec![1.0, 2.0, 3.0]);
        assert_eq!(c.sample(3.0), vec![2.0, 4.0, 6.0]);
        assert_eq!(c.sample(9.0), vec![2.0, 4.0, 6.0]);
        let s = Channel {
            interpolation: Interpolation::Step,
            ..c
        };
        assert_eq!(s.sample(2.9), vec![0.0, 0.0, 0.0]);
        assert_eq!(s.sample(3.0), vec![2.0, 4.0, 6.0]);
    }

    #[test]
    fn cubic_spline_hits_keys_and_follows_tangents() {
        // Scalar-like use through width 3: v0 = 0, v1 = 1, out-tangent of key 0 = 0, in of key 1 = 0:
        // a smoothstep, which at s = 0.5 is 0.5 and at s = 0.25 is 0.15625.
        let z = [0.0f32; 3];
        let one = [1.0f32; 3];
        let values: Vec<f32> = [z, z, z, z, one, z].concat();
        let c = ch(
            Property::Scale,
            Interpolation::CubicSpline,
            vec![0.0, 2.0],
            values,
            3,
        );
        assert_eq!(c.sample(0.0), vec![0.0; 3]);
        assert_eq!(c.sample(2.0), vec![1.0; 3]);
        assert!((c.sample(1.0)[0] - 0.5).abs() < 1e-7);
        assert!((c.sample(0.5)[1] - 0.15625).abs() < 1e-7);
        // Slope at the start equals the out-tangent: with b0 = 1 per second, p(ε) ≈ ε.
        let values: Vec<f32> = [z, z, one, z, z, z].concat();
        let c = ch(
            Property::Scale,
            Interpolation::CubicSpline,
            vec![0.0, 2.0],
            values,
            3,
        );
        let e = 1e-3;
        assert!((c.sample(e)[0] - e).abs() < 1e-5, "{}", c.sample(e)[0]);
    }

    #[test]
    fn slerp_takes_the_short_way_and_keeps_unit_length() {
        let a = [0.0, 0.0, 0.0, 1.0];
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let b = [0.0, 0.0, -h, -h]; // same rotation as (0,0,h,h) with the sign flipped
        let m = slerp(&a, &b, 0.5);
        let q = Quat::from_xyzw(
            0.0,
            0.0,
            (std::f32::consts::PI / 8.0).sin(),
            (std::f32::consts::PI / 8.0).cos(),
        );
        assert!(
            (m[2] - q.z as f64).abs() < 1e-7 && (m[3] - q.w as f64).abs() < 1e-7,
            "{m:?}"
        );
    }
}
