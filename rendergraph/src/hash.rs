//! A fixed, allocation-free hasher for `Graph::shape_hash`.
//!
//! The std `RandomState` is seeded per process, which would make plan caches and golden files
//! depend on the run. This is FNV-1a (Fowler–Noll–Vo, 64-bit offset basis and prime) applied
//! to whole little-endian words instead of single bytes: integers are one xor-multiply step
//! each and byte strings go eight bytes at a time, which makes a cache hit several times
//! cheaper. Each step `h = (h ^ w) * PRIME` is a bijection of the state for a fixed word, so
//! two inputs that differ in a single word always hash differently.
#![deny(unsafe_code)]

use std::hash::Hasher;

const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x0000_0100_0000_01b3;

#[derive(Clone, Copy, Debug)]
pub struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Fnv1a(OFFSET_BASIS)
    }
}

impl Fnv1a {
    #[inline]
    fn mix(&mut self, word: u64) {
        self.0 = (self.0 ^ word).wrapping_mul(PRIME);
    }
}

impl Hasher for Fnv1a {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            self.mix(u64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]));
        }
        for &b in chunks.remainder() {
            self.mix(u64::from(b));
        }
    }

    // Integers are mixed as fixed-width values, so the hash depends on neither the host's
    // endianness nor its pointer width.
    fn write_u8(&mut self, i: u8) {
        self.mix(u64::from(i));
    }

    fn write_u16(&mut self, i: u16) {
        self.mix(u64::from(i));
    }

    fn write_u32(&mut self, i: u32) {
        self.mix(u64::from(i));
    }

    fn write_u64(&mut self, i: u64) {
        self.mix(i);
    }

    fn write_u128(&mut self, i: u128) {
        self.mix(i as u64);
        self.mix((i >> 64) as u64);
    }

    fn write_usize(&mut self, i: usize) {
        self.mix(i as u64);
    }

    fn write_isize(&mut self, i: isize) {
        self.mix(i as i64 as u64);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn short_byte_strings_hash_exactly_as_fnv1a() {
        // FNV-1a 64 of "a" from the reference test vectors.
        let mut h = Fnv1a::default();
        h.write(b"a");
        assert_eq!(h.finish(), 0xaf63_dc4c_8601_ec8c);
    }

    #[test]
    fn one_changed_word_changes_the_hash() {
        let hash = |words: &[u64]| {
            let mut h = Fnv1a::default();
            words.iter().for_each(|&w| h.write_u64(w));
            h.finish()
        };
        assert_ne!(hash(&[1, 2, 3]), hash(&[1, 2 | 1 << 63, 3]));
        assert_ne!(hash(&[1, 2, 3]), hash(&[3, 2, 1]));
    }
}
