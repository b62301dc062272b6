//! A fast hash map for lookups keyed by the crate's own data.
//!
//! What it is for: memo tables keyed by states' words, trajectories, node
//! or skill indices, and the checker's name tables. The standard SipHash
//! is built to resist hash flooding, which none of these keys can do (they
//! come from the user's own files and our own simulation), and it was a
//! tenth of refinement's time on large domains. This is rustc's Fx hash.
//!
//! What it must never do: decide anything printed. A [`FastMap`] is only
//! ever looked up, never iterated where the order could reach output (its
//! order depends on the hash); every use says so beside it.

use std::collections::{HashMap, HashSet};
use std::hash::{BuildHasherDefault, Hasher};

/// The Fx hash (rustc's): a rotate, xor and multiply per word.
#[derive(Default, Clone, Copy)]
pub struct FxHasher(u64);

const K: u64 = 0x51_7c_c1_b7_27_22_0a_95;

impl FxHasher {
    #[inline]
    fn add(&mut self, w: u64) {
        self.0 = (self.0.rotate_left(5) ^ w).wrapping_mul(K);
    }
}

impl Hasher for FxHasher {
    fn write(&mut self, bytes: &[u8]) {
        let mut chunks = bytes.chunks_exact(8);
        for c in &mut chunks {
            let mut w = [0u8; 8];
            w.copy_from_slice(c);
            self.add(u64::from_le_bytes(w));
        }
        for &b in chunks.remainder() {
            self.add(u64::from(b));
        }
    }
    #[inline]
    fn write_u8(&mut self, i: u8) {
        self.add(u64::from(i));
    }
    #[inline]
    fn write_u32(&mut self, i: u32) {
        self.add(u64::from(i));
    }
    #[inline]
    fn write_u64(&mut self, i: u64) {
        self.add(i);
    }
    #[inline]
    fn write_usize(&mut self, i: usize) {
        self.add(i as u64);
    }
    fn finish(&self) -> u64 {
        self.0
    }
}

/// A `HashMap` with the [`FxHasher`]: for lookups only (see the module).
pub type FastMap<K, V> = HashMap<K, V, BuildHasherDefault<FxHasher>>;

/// A `HashSet` with the [`FxHasher`]: for lookups only.
pub type FastSet<K> = HashSet<K, BuildHasherDefault<FxHasher>>;
