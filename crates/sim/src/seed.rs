//! Seed derivation. Every random stream of a run derives from the experiment seed, the condition's
//! name and the dyad's index, never from the order in which work is scheduled, so the thread count
//! cannot change a result.

use rand::SeedableRng;

/// The RNG type used throughout: the one alias, defined by the adaptive layer (whose
/// [`crl_adaptive::Learner`] trait names it) and taken by the body and the game as any
/// [`rand::Rng`].
pub use crl_adaptive::SimRng;

/// SplitMix64 finaliser: a bijective 64-bit mix with good avalanche.
pub fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// FNV-1a 64 of a string: a stable (platform- and version-independent) hash of a name.
pub fn fnv1a(s: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in s.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// The seed of one dyad: a function of the experiment seed, the condition name and the index.
pub fn dyad_seed(experiment_seed: u64, condition: &str, dyad: u64) -> u64 {
    mix(mix(experiment_seed ^ fnv1a(condition)) ^ mix(dyad.wrapping_add(0x5851_F42D_4C95_7F2D)))
}

/// The independent random streams of a dyad.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stream {
    /// Spot draws and the random spot of `none` under a ballistic driver.
    Game = 0,
    /// Player 1's learner.
    Learner1 = 1,
    /// Player 2's learner.
    Learner2 = 2,
    /// Sensor noise of both bodies.
    Noise = 3,
}

/// An RNG for one stream of a dyad. Separate streams mean, for example, that switching the noise
/// off does not shift the learners' draws.
pub fn rng(dyad_seed: u64, stream: Stream) -> SimRng {
    SimRng::seed_from_u64(mix(dyad_seed ^ mix(stream as u64 + 1)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seeds_depend_on_every_part() {
        let s = dyad_seed(1, "high-dynamic", 0);
        assert_ne!(s, dyad_seed(2, "high-dynamic", 0));
        assert_ne!(s, dyad_seed(1, "low-dynamic", 0));
        assert_ne!(s, dyad_seed(1, "high-dynamic", 1));
        assert_eq!(s, dyad_seed(1, "high-dynamic", 0));
        // Pinned: a change here silently changes every published number.
        assert_eq!(fnv1a("a"), 0xaf63dc4c8601ec8c);
    }
}
