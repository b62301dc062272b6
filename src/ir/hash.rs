//! The hash maps for lookups keyed by the crate's own data.
//!
//! What it is for: memo tables keyed by states' words, trajectories, node
//! or skill indices, and the checker's name tables. The standard SipHash
//! is built to resist hash flooding, which none of these keys can do (they
//! come from the user's own files and our own simulation), and it was a
//! tenth of refinement's time on large domains. These are the `rustc-hash`
//! crate's Fx maps (rustc's own hash), under the names the crate uses.
//!
//! What it must never do: decide anything printed. A [`FastMap`] is only
//! ever looked up, never iterated where the order could reach output (its
//! order depends on the hash); every use says so beside it. The identity
//! outputs were unchanged when the hash function itself changed (the copy
//! of rustc's 2019 Fx hash this module held before, for `rustc-hash` 2's).

/// A `HashMap` with the Fx hash: for lookups only (see the module).
pub type FastMap<K, V> = rustc_hash::FxHashMap<K, V>;

/// A `HashSet` with the Fx hash: for lookups only.
pub type FastSet<K> = rustc_hash::FxHashSet<K>;

/// FNV-1a, 64 bits (offset basis 0xcbf29ce484222325, prime 0x100000001b3):
/// a hash whose value is part of hpdc's output and behaviour (a domain's
/// fingerprint, `--choice keyed`), so it must be the same on every
/// platform and release, which Fx and SipHash do not promise.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// `a` and `b` mixed into one well-spread 64-bit value (splitmix64's
/// finaliser over `a ^ b·φ`): a keyed choice's score of a candidate.
pub fn mix(a: u64, b: u64) -> u64 {
    let mut z = a ^ b.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}
