//! The deterministic generator of the tests' and benches' random inputs: Marsaglia's
//! xorshift64 (13, 7, 17). Not for anything statistical (the baker has its own seeded
//! SplitMix64 per vertex); a fixed seed gives the same data on every machine.
#![deny(unsafe_code)]

/// The state is the last output; seed with any non-zero value.
#[derive(Clone, Debug)]
pub struct XorShift64(pub u64);

impl XorShift64 {
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    /// Uniform in [0, 1), from the top 53 bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [0, 1) in f32, from the top 24 bits (exact).
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// The top 32 bits.
    pub fn next_u32(&mut self) -> u32 {
        (self.next_u64() >> 32) as u32
    }

    /// Uniform in [−1, 1).
    pub fn signed(&mut self) -> f64 {
        2.0 * self.next_f64() - 1.0
    }

    /// Uniform in [−1, 1) in f32.
    pub fn signed_f32(&mut self) -> f32 {
        2.0 * self.next_f32() - 1.0
    }

    /// A uniformly distributed unit vector, by rejection from the cube (points too near the
    /// centre are rejected too, so the division is well conditioned).
    pub fn unit(&mut self) -> [f64; 3] {
        loop {
            let v = [self.signed(), self.signed(), self.signed()];
            let n2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
            if n2 > 1e-4 && n2 <= 1.0 {
                return v.map(|x| x / n2.sqrt());
            }
        }
    }
}
