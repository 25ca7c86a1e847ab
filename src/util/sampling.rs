//! Portable, random-access sampling: every variant's point is computed from (seed, index)
//! alone, so a million-variant study is never held in memory and any slice (a shard, a
//! resumed run) draws exactly the points an uninterrupted run would.

use super::hash::hash_words;

/// A uniform number in [0, 1) from (seed, stream, index): 53 random bits.
#[inline]
pub fn uniform(seed: u64, stream: u64, index: u64) -> f64 {
    (hash_words(&[seed, stream, index]) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Feistel rounds of [`permute`]; four make a good pseudo-random permutation.
const FEISTEL_ROUNDS: u64 = 4;

/// A pseudo-random permutation of 0..n applied to `index`, keyed by `key`: a balanced Feistel
/// network on the smallest even number of bits covering n, with cycle walking back into
/// range. Bijective, so every stratum of a Latin hypercube is used exactly once.
pub fn permute(index: u64, n: u64, key: u64) -> u64 {
    assert!(index < n, "index {index} out of 0..{n}");
    if n <= 1 {
        return 0;
    }
    let bits = (64 - (n - 1).leading_zeros()).max(2);
    let bits = bits + bits % 2;
    let half = bits / 2;
    let mask = (1u64 << half) - 1;
    let mut x = index;
    loop {
        let (mut left, mut right) = (x >> half, x & mask);
        for round in 0..FEISTEL_ROUNDS {
            let f = hash_words(&[key, round, right]) & mask;
            (left, right) = (right, left ^ f);
        }
        x = (left << half) | right;
        if x < n {
            return x;
        }
    }
}

/// Latin hypercube coordinate of point `index` of `n` in dimension `dim`: one point per
/// stratum [k/n, (k+1)/n), jittered uniformly inside it (McKay, Beckman and Conover, 1979).
pub fn latin_hypercube(index: u64, n: u64, dim: u64, seed: u64) -> f64 {
    let stratum = permute(index, n, hash_words(&[seed, 0x4C48_5300, dim]));
    (stratum as f64 + uniform(seed, 0x4C48_5301 ^ dim, index)) / n as f64
}

/// Most Sobol dimensions available (direction numbers of Joe and Kuo, 2008).
pub const SOBOL_MAX_DIMENSIONS: usize = 16;

/// Joe and Kuo's direction-number data for dimensions 2..=16 ("new-joe-kuo-6.21201"):
/// degree s, polynomial coefficients a, initial m_1..m_s.
const JOE_KUO: [(u32, u32, &[u32]); SOBOL_MAX_DIMENSIONS - 1] = [
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
    (4, 4, &[1, 3, 5, 13]),
    (5, 2, &[1, 1, 5, 5, 17]),
    (5, 4, &[1, 1, 5, 5, 5]),
    (5, 7, &[1, 1, 7, 11, 19]),
    (5, 11, &[1, 1, 5, 1, 1]),
    (5, 13, &[1, 1, 1, 3, 11]),
    (5, 14, &[1, 3, 5, 5, 31]),
    (6, 1, &[1, 3, 3, 9, 7, 49]),
    (6, 13, &[1, 1, 1, 15, 21, 21]),
    (6, 16, &[1, 3, 1, 13, 27, 49]),
];

/// 32 direction numbers v_k (as 32-bit fractions) of Sobol dimension `dim` (0-based).
fn directions(dim: usize) -> [u32; 32] {
    let mut v = [0u32; 32];
    if dim == 0 {
        for (k, vk) in v.iter_mut().enumerate() {
            *vk = 1 << (31 - k);
        }
        return v;
    }
    let (s, a, m) = JOE_KUO[dim - 1];
    let s = s as usize;
    for k in 0..s {
        v[k] = m[k] << (31 - k);
    }
    for k in s..32 {
        let mut x = v[k - s] ^ (v[k - s] >> s);
        for j in 1..s {
            if (a >> (s - 1 - j)) & 1 == 1 {
                x ^= v[k - j];
            }
        }
        v[k] = x;
    }
    v
}

/// Point `index` of the Sobol sequence in dimension `dim`, digitally shifted by a seeded
/// 32-bit mask (which keeps the net's stratification). Random access: no state.
pub fn sobol(index: u64, dim: usize, seed: u64) -> f64 {
    assert!(
        dim < SOBOL_MAX_DIMENSIONS,
        "Sobol dimension {dim} unavailable"
    );
    assert!(index < 1 << 32, "Sobol index {index} beyond 2^32");
    let v = directions(dim);
    let mut x = 0u32;
    let mut i = index;
    let mut k = 0;
    while i != 0 {
        if i & 1 == 1 {
            x ^= v[k];
        }
        i >>= 1;
        k += 1;
    }
    let shift = hash_words(&[seed, 0x534F_424C, dim as u64]) as u32;
    f64::from(x ^ shift) / 4_294_967_296.0
}
