//! The directions a vertex casts its rays along: a Hammersley set on the unit square, shifted by
//! a per-vertex Cranley–Patterson rotation, mapped to the hemisphere around the normal with
//! uniform solid-angle density (pdf 1/(2π)).
//!
//! Why uniform and not cosine-weighted: the same rays estimate both the cosine-weighted transfer
//! and the visibility bands (no cosine), and a cosine pdf would put 1/cosθ, unbounded at the
//! horizon, into the visibility estimator.
//!
//! Why a rotated low-discrepancy set: each rotated point is uniform on the square (so every
//! estimator stays unbiased, and its variance is at most the i.i.d. one that the tests bound
//! with), while the set as a whole is stratified, for any sample count (a jittered grid needs a
//! square count). Deterministic from (seed, vertex index) alone, so the result does not depend
//! on which thread bakes which vertex.

/// SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number generators",
/// OOPSLA 2014): a 64-bit state stepped by the golden-ratio increment, then mixed.
#[derive(Clone, Debug)]
pub struct SplitMix64(u64);

const GOLDEN: u64 = 0x9E37_79B9_7F4A_7C15;

/// The SplitMix64 output function (a bijective 64-bit mixer).
fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl SplitMix64 {
    /// The generator of vertex `vertex` under `seed`: the seed and the index are mixed
    /// separately so that nearby (seed, vertex) pairs start far apart.
    pub fn for_vertex(seed: u64, vertex: u64) -> Self {
        SplitMix64(mix64(seed.wrapping_add(GOLDEN)) ^ mix64(vertex.wrapping_mul(GOLDEN).wrapping_add(1)))
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(GOLDEN);
        mix64(self.0)
    }

    /// Uniform in [0, 1): the top 53 bits as a double.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// The van der Corput radical inverse in base 2 of `k` (bit reversal), in [0, 1).
fn radical_inverse_2(k: u32) -> f64 {
    k.reverse_bits() as f64 * (1.0 / 4_294_967_296.0)
}

/// An orthonormal tangent frame (t, b, n) around unit `n`, continuous everywhere except where it
/// must not be (Duff et al., "Building an Orthonormal Basis, Revisited", JCGT 6(1), 2017).
pub fn tangent_frame(n: [f64; 3]) -> [[f64; 3]; 3] {
    let sign = 1f64.copysign(n[2]);
    let a = -1.0 / (sign + n[2]);
    let b = n[0] * n[1] * a;
    let t = [1.0 + sign * n[0] * n[0] * a, sign * b, -sign * n[0]];
    let bt = [b, sign + n[1] * n[1] * a, -n[1]];
    [t, bt, n]
}

/// The `count` ray directions of one vertex: point k of the rotated Hammersley set
/// ((k + ½)/count, φ₂(k)) + (r₁, r₂) mod 1, mapped by cosθ = u₁, φ = 2πu₂ into `frame`'s
/// hemisphere (Archimedes: cosθ uniform ⇔ uniform solid angle). Also returns each direction's
/// cosine to the normal (= u₁).
pub struct HemisphereSamples {
    frame: [[f64; 3]; 3],
    shift: [f64; 2],
    count: u32,
}

impl HemisphereSamples {
    pub fn new(normal: [f64; 3], seed: u64, vertex: u64, count: u32) -> Self {
        let mut rng = SplitMix64::for_vertex(seed, vertex);
        let shift = [rng.next_f64(), rng.next_f64()];
        HemisphereSamples { frame: tangent_frame(normal), shift, count }
    }

    /// Direction `k` (< count) and its cosine to the normal.
    pub fn get(&self, k: u32) -> ([f64; 3], f64) {
        let u1 = ((k as f64 + 0.5) / self.count as f64 + self.shift[0]).fract();
        let u2 = (radical_inverse_2(k) + self.shift[1]).fract();
        let cos = u1;
        let sin = (1.0 - cos * cos).max(0.0).sqrt();
        let (s, c) = (2.0 * std::f64::consts::PI * u2).sin_cos();
        let (lx, ly, lz) = (sin * c, sin * s, cos);
        let [t, b, n] = self.frame;
        let d = [0, 1, 2].map(|i| lx * t[i] + ly * b[i] + lz * n[i]);
        (d, cos)
    }

    pub fn iter(&self) -> impl Iterator<Item = ([f64; 3], f64)> + '_ {
        (0..self.count).map(|k| self.get(k))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }

    #[test]
    fn tangent_frame_is_orthonormal_for_every_normal_including_the_poles() {
        let normals = [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.6, 0.0, -0.8], [0.0, -1.0, 0.0]];
        for n in normals {
            let f = tangent_frame(n);
            for i in 0..3 {
                assert!((dot(f[i], f[i]) - 1.0).abs() < 1e-14, "{n:?} axis {i}");
                for j in 0..i {
                    assert!(dot(f[i], f[j]).abs() < 1e-14, "{n:?} axes {i},{j}");
                }
            }
        }
    }

    #[test]
    fn hemisphere_samples_lie_above_the_normal_with_uniform_moments() {
        // In the frame (t, b, n) under the uniform hemisphere density: E[cosθ] = 1/2 with
        // variance 1/12, E[ω·t] = E[ω·b] = 0 with variance E[sin²θ]/2 = 1/3. Each mean must lie
        // within 4 i.i.d. standard errors (a stratified set can only do better).
        let n = [0.48, -0.6, 0.64];
        let count = 1024;
        let s = HemisphereSamples::new(n, 7, 3, count);
        let [t, b, _] = tangent_frame(n);
        let mut mean = [0.0; 3];
        for (d, cos) in s.iter() {
            assert!((dot(d, d) - 1.0).abs() < 1e-12);
            assert!((dot(d, n) - cos).abs() < 1e-12 && cos >= 0.0);
            let local = [dot(d, t), dot(d, b), cos];
            for i in 0..3 {
                mean[i] += local[i] / count as f64;
            }
        }
        let want = [(0.0, 1.0 / 3.0), (0.0, 1.0 / 3.0), (0.5, 1.0 / 12.0)];
        for (i, (m, var)) in want.iter().enumerate() {
            let tol = 4.0 * (var / count as f64).sqrt();
            assert!((mean[i] - m).abs() < tol, "axis {i}: {} vs {m} ± {tol}", mean[i]);
        }
    }

    #[test]
    fn a_vertex_generator_depends_only_on_seed_and_index() {
        let a: Vec<u64> = (0..4).map(|_| SplitMix64::for_vertex(5, 9).next_u64()).collect();
        assert!(a.iter().all(|&x| x == a[0]));
        assert_ne!(SplitMix64::for_vertex(5, 9).next_u64(), SplitMix64::for_vertex(5, 10).next_u64());
        assert_ne!(SplitMix64::for_vertex(5, 9).next_u64(), SplitMix64::for_vertex(6, 9).next_u64());
    }
}
