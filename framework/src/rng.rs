//! A small, fast, deterministic pseudo-random generator for seeded experiments.
//!
//! [`Rng`] is xoshiro256** seeded by SplitMix64, written out here rather than taken
//! from the `rand` crate, whose streams may change between versions: the stream of a
//! seed is fixed by this code alone, the same on every platform and in every version
//! of copath's dependencies. The seeded graph generators (`copath-generate`), the
//! local-search bounder and GCN training draw from it.
//!
//! ## References
//! - S. Vigna, "Further scramblings of Marsaglia's xorshift generators", 2017
//!   (SplitMix64); D. Blackman, S. Vigna, "Scrambled linear pseudorandom number
//!   generators", ACM TOMS 47(4), 2021 (xoshiro256**).
//! - D. Lemire, "Fast random integer generation in an interval", ACM TOMACS 29(1), 2019
//!   (the unbiased multiply-shift of [`Rng::below`]).

/// One SplitMix64 step: advances `state` and returns the next output.
///
/// Used to expand a single `u64` seed into the four words of [`Rng`]'s state, as the
/// xoshiro authors recommend: nearby seeds give unrelated states.
#[inline]
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// A small, fast, deterministic pseudo-random generator: xoshiro256** seeded by
/// SplitMix64.
///
/// The stream for a seed is fixed by this code alone, so it is the same on every
/// platform and never changes with a dependency's version. Not cryptographically
/// secure; meant for generating test data.
///
/// # Example
/// ```
/// use copath_framework::rng::Rng;
/// let mut a = Rng::new(42);
/// let mut b = Rng::new(42);
/// assert_eq!(a.next_u64(), b.next_u64());
/// let x = a.below(10);
/// assert!(x < 10);
/// let u = a.unit_f64();
/// assert!((0.0..1.0).contains(&u));
/// let mut v = [1, 2, 3, 4];
/// a.shuffle(&mut v);
/// ```
///
/// ## References
/// - D. Blackman, S. Vigna, "Scrambled linear pseudorandom number generators", 2021.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// A generator whose whole stream is determined by `seed`.
    ///
    /// The state is four consecutive SplitMix64 outputs; SplitMix64 is a bijection of
    /// distinct inputs, so at most one of them is zero and the state is never all zero
    /// (the one state xoshiro cannot leave).
    pub fn new(seed: u64) -> Rng {
        let mut sm = seed;
        Rng {
            s: [
                splitmix64(&mut sm),
                splitmix64(&mut sm),
                splitmix64(&mut sm),
                splitmix64(&mut sm),
            ],
        }
    }

    /// The next 64 uniformly distributed bits (xoshiro256**).
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// A uniform integer in `0..n`, without modulo bias (Lemire's multiply-shift with
    /// rejection). Returns 0 when `n` is 0 or 1.
    #[inline]
    pub fn below(&mut self, n: usize) -> usize {
        let n = n as u64;
        if n <= 1 {
            return 0;
        }
        let mut m = u128::from(self.next_u64()) * u128::from(n);
        let mut low = m as u64;
        if low < n {
            // 2^64 mod n: the lowest `threshold` values of `low` would over-represent
            // some results, so they are redrawn.
            let threshold = n.wrapping_neg() % n;
            while low < threshold {
                m = u128::from(self.next_u64()) * u128::from(n);
                low = m as u64;
            }
        }
        (m >> 64) as usize
    }

    /// A uniform float in `[0, 1)`: the top 53 bits of [`Rng::next_u64`] over 2⁵³,
    /// so every value is exact and the same everywhere.
    #[inline]
    pub fn unit_f64(&mut self) -> f64 {
        let top = (self.next_u64() >> 11) as f64;
        top * (1.0 / (1u64 << 53) as f64)
    }

    /// A uniform float in `[lo, hi)`.
    #[inline]
    pub fn range_f64(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit_f64()
    }

    /// True with probability `p` (never when `p ≤ 0`, always when `p ≥ 1`).
    #[inline]
    pub fn chance(&mut self, p: f64) -> bool {
        self.unit_f64() < p
    }

    /// Shuffles `items` uniformly in place (Fisher–Yates, from the back).
    pub fn shuffle<T>(&mut self, items: &mut [T]) {
        for i in (1..items.len()).rev() {
            let j = self.below(i + 1);
            items.swap(i, j);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_and_xoshiro_match_the_reference_algorithms() {
        // SplitMix64 from state 0: the published first outputs.
        let mut s = 0u64;
        assert_eq!(splitmix64(&mut s), 0xe220_a839_7b1d_cdaf);
        assert_eq!(splitmix64(&mut s), 0x6e78_9e6a_a1b9_65f4);
        // Pinned stream: a change here changes every generated graph.
        let mut r = Rng::new(0);
        let first: Vec<u64> = (0..3).map(|_| r.next_u64()).collect();
        assert_eq!(first, PINNED_STREAM);
    }

    const PINNED_STREAM: [u64; 3] = [
        11_091_344_671_253_066_420,
        13_793_997_310_169_335_082,
        1_900_383_378_846_508_768,
    ];

    #[test]
    fn rng_helpers_stay_in_range_and_are_unbiased_enough() {
        let mut r = Rng::new(17);
        let mut counts = [0usize; 6];
        for _ in 0..60_000 {
            counts[r.below(6)] += 1;
        }
        assert!(
            counts.iter().all(|&c| (9_000..11_000).contains(&c)),
            "{counts:?}"
        );
        assert_eq!(r.below(0), 0);
        assert_eq!(r.below(1), 0);
        for _ in 0..1000 {
            let u = r.unit_f64();
            assert!((0.0..1.0).contains(&u));
            let x = r.range_f64(1.0, 1.5);
            assert!((1.0..1.5).contains(&x));
        }
        let mut v: Vec<u32> = (0..100).collect();
        r.shuffle(&mut v);
        assert_ne!(v, (0..100).collect::<Vec<_>>());
        v.sort_unstable();
        assert_eq!(v, (0..100).collect::<Vec<_>>());
        assert_ne!(Rng::new(1).next_u64(), Rng::new(2).next_u64());
    }
}
