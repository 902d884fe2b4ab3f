//! A small seeded random generator (xoshiro256++ seeded by SplitMix64).
//!
//! Sampling configurations and simulated errors must be repeatable across platforms and
//! dependency versions, and must work in `no_std`; this generator is both. It is not for
//! cryptography. Public because [`crate::sim::random_configuration`] draws from it: a user
//! reproduces the simulator's configurations, or draws their own the same way, with it.

/// Seeded pseudo-random generator: xoshiro256++ (Blackman and Vigna).
#[derive(Clone, Debug)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// A generator whose whole state is derived from `seed` by SplitMix64.
    pub fn seed_from_u64(seed: u64) -> Self {
        let mut x = seed;
        let mut next = || {
            x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            z ^ (z >> 31)
        };
        Rng {
            s: [next(), next(), next(), next()],
        }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(23).wrapping_add(s[0]);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next_f64()
    }

    /// Uniform integer in `0..n` (`n > 0`; returns 0 for `n == 0`).
    pub fn below(&mut self, n: u64) -> u64 {
        if n == 0 {
            return 0;
        }
        // Lemire's multiply-shift; the bias is below 2^-64 * n, irrelevant here.
        ((u128::from(self.next_u64()) * u128::from(n)) >> 64) as u64
    }

    /// Standard normal deviate (Box-Muller, one of the pair).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.next_f64(); // (0, 1]
        let u2 = self.next_f64();
        crate::float::sqrt(-2.0 * libm::log(u1)) * libm::cos(core::f64::consts::TAU * u2)
    }
}

#[cfg(test)]
mod tests {
    use super::Rng;

    #[test]
    fn known_answers() {
        // Seed 0: the state is SplitMix64's published first four outputs for seed 0; the
        // outputs are xoshiro256++ of that state, computed from the algorithm's definition
        // independently of this code.
        let mut r = Rng::seed_from_u64(0);
        assert_eq!(
            r.s,
            [
                0xe220_a839_7b1d_cdaf,
                0x6e78_9e6a_a1b9_65f4,
                0x06c4_5d18_8009_454f,
                0xf88b_b8a8_724c_81ec
            ]
        );
        assert_eq!(
            [r.next_u64(), r.next_u64(), r.next_u64()],
            [
                0x5317_5d61_490b_23df,
                0x61da_6f3d_c380_d507,
                0x5c0f_df91_ec9a_7bfc
            ]
        );
        let mut r = Rng::seed_from_u64(42);
        assert_eq!(
            [r.next_u64(), r.next_u64(), r.next_u64()],
            [
                0xd076_4d4f_4476_689f,
                0x519e_4174_576f_3791,
                0xfbe0_7cfb_0c24_ed8c
            ]
        );
        // The derived draws: 53 bits to [0, 1), and Lemire's multiply-shift.
        let mut r = Rng::seed_from_u64(0);
        assert_eq!(
            r.next_f64(),
            (0x5317_5d61_490b_23df_u64 >> 11) as f64 / 2f64.powi(53)
        );
        assert_eq!(
            r.below(1000),
            ((0x61da_6f3d_c380_d507_u128 * 1000) >> 64) as u64
        );
    }

    #[test]
    fn seeded_and_repeatable() {
        let mut a = Rng::seed_from_u64(42);
        let mut b = Rng::seed_from_u64(42);
        let mut c = Rng::seed_from_u64(43);
        let xa: [u64; 4] = core::array::from_fn(|_| a.next_u64());
        let xb: [u64; 4] = core::array::from_fn(|_| b.next_u64());
        let xc: [u64; 4] = core::array::from_fn(|_| c.next_u64());
        assert_eq!(xa, xb);
        assert_ne!(xa, xc);
    }

    #[test]
    fn moments() {
        let mut r = Rng::seed_from_u64(1);
        let n = 100_000;
        let (mut m, mut v, mut mu) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let g = r.normal();
            m += g;
            v += g * g;
            mu += r.next_f64();
        }
        let (m, v, mu) = (m / n as f64, v / n as f64, mu / n as f64);
        assert!(m.abs() < 0.02, "normal mean {m}");
        assert!((v - 1.0).abs() < 0.02, "normal variance {v}");
        assert!((mu - 0.5).abs() < 0.01, "uniform mean {mu}");
        for _ in 0..1000 {
            assert!(r.below(7) < 7);
        }
    }
}
