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
