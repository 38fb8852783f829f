//! The hasher of the graph's tables (the hash-consing index, the derivative's memo): a
//! multiply-rotate hash of the words a key is made of (ids, a constant's bits, lengths), much
//! cheaper than the default SipHash for such small keys. The tables are looked up, never
//! iterated, so the hasher changes nothing but their speed.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// A hash map keyed by nodes, ids or symbols of the graph.
pub(crate) type Map<K, V> = HashMap<K, V, BuildHasherDefault<WordHasher>>;

/// The multiply-rotate hash of the words written to it.
#[derive(Debug, Default, Clone, Copy)]
pub(crate) struct WordHasher(u64);

impl WordHasher {
    /// Takes in one word.
    #[inline]
    fn add(&mut self, word: u64) {
        self.0 = (self.0.rotate_left(5) ^ word).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
}

impl Hasher for WordHasher {
    #[inline]
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for chunk in bytes.chunks(8) {
            let mut word = [0u8; 8];
            word[..chunk.len()].copy_from_slice(chunk);
            self.add(u64::from_le_bytes(word));
        }
    }

    #[inline]
    fn write_u8(&mut self, x: u8) {
        self.add(u64::from(x));
    }

    #[inline]
    fn write_u32(&mut self, x: u32) {
        self.add(u64::from(x));
    }

    #[inline]
    fn write_u64(&mut self, x: u64) {
        self.add(x);
    }

    #[inline]
    fn write_usize(&mut self, x: usize) {
        self.add(x as u64);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::hash::{BuildHasher, BuildHasherDefault};

    #[test]
    fn equal_keys_hash_alike_and_nearby_keys_apart() {
        let b = BuildHasherDefault::<WordHasher>::default();
        assert_eq!(b.hash_one([1u32, 2, 3]), b.hash_one([1u32, 2, 3]));
        assert_ne!(b.hash_one([1u32, 2, 3]), b.hash_one([1u32, 3, 2]));
        assert_ne!(b.hash_one(1u64), b.hash_one(2u64));
    }
}
