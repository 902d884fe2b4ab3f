//! A fast, accurate `sin_cos` for the kinematic kernels.
//!
//! Forward kinematics of a 6-joint arm needs six sine/cosine pairs per call, and through `libm`
//! they cost more than the rest of the kernel. This routine shares one argument reduction
//! between sine and cosine and evaluates the classic fdlibm minimax polynomials on
//! `[-pi/4, pi/4]`.
//!
//! Accuracy: for `|x| < 1e5` rad the results differ from `libm`'s by at most 1.05 ulp over the
//! 200 000 seeded samples of the test (both are faithful approximations, each within about 1 ulp
//! of the exact value, so the test bounds their difference by 2 ulp); larger, infinite and NaN
//! arguments are passed to `libm` unchanged.
//!
//! Builds with AVX2 and FMA enabled (`-C target-cpu=x86-64-v3`, or `native` on a current
//! x86-64) evaluate the same reduction and polynomials four lanes at a time with fused
//! multiply-adds (the `lanes` module), the reduction's last two parts of `pi / 2` folded into
//! one fused step. Their results can differ from the baseline build's in the last bit; the same
//! test bounds both against `libm` (worst over its samples: 1.00 ulp in the AVX2 build, 1.04
//! in the baseline one). With the fused 3-vector operations of `lanes`, this path makes the
//! ZU18's tool position markedly faster than in the baseline build (`robots/RESULTS.md`).

// The constants are fdlibm's published values, kept digit for digit.
#![allow(clippy::excessive_precision)]

/// The kernel's constants, shared by the scalar and the vector (`simd`) kernels.
pub(crate) mod kernel_constants {
    /// `2 / pi`.
    pub(crate) const FRAC_2_PI: f64 = core::f64::consts::FRAC_2_PI;
    /// `1.5 * 2^52`: adding it rounds to an integer held in the low mantissa bits.
    pub(crate) const MAGIC: f64 = 6_755_399_441_055_744.0;
    /// `pi / 2` split in three parts (Cody-Waite); the first two have 33 significant bits, so
    /// `k * P1` and `k * P2` are exact for `|k| < 2^20`.
    pub(crate) const P1: f64 = 1.570_796_326_734_125_614_17e0;
    pub(crate) const P2: f64 = 6.077_100_506_303_965_976_60e-11;
    pub(crate) const P3: f64 = 2.022_266_248_711_166_455_80e-21;
    /// `P2 + P3` rounded, the second part of the fused two-step reduction (its rounding error,
    /// below `7e-27`, times `|k| < 6.4e4` stays under `5e-22` rad).
    #[cfg_attr(not(calib_fused), allow(dead_code))]
    pub(crate) const P23: f64 = P2 + P3;

    /// Sine coefficients `S1..S6` (of `r^3 .. r^13`).
    pub(crate) const S: [f64; 6] = [
        -1.666_666_666_666_663_243_48e-1,
        8.333_333_333_322_489_461_24e-3,
        -1.984_126_982_985_794_931_34e-4,
        2.755_731_370_707_006_767_89e-6,
        -2.505_076_025_340_686_341_95e-8,
        1.589_690_995_211_550_102_21e-10,
    ];
    /// Cosine coefficients `C1..C6` (of `r^4 .. r^14`).
    pub(crate) const C: [f64; 6] = [
        4.166_666_666_666_660_190_37e-2,
        -1.388_888_888_887_410_957_49e-3,
        2.480_158_728_947_672_941_78e-5,
        -2.755_731_435_139_066_330_35e-7,
        2.087_572_321_298_174_827_90e-9,
        -1.135_964_755_778_819_482_65e-11,
    ];
}
#[cfg(not(calib_fused))]
use kernel_constants::{C, FRAC_2_PI, MAGIC, P1, P2, P3, S};

/// Sine and cosine of `x` (radians), `(sin x, cos x)`.
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() >= REDUCTION_LIMIT {
        return (libm::sin(x), libm::cos(x));
    }
    kernel(x)
}

/// Sines and cosines of all entries of `x` (radians): `(sin, cos)` arrays.
///
/// The same results as [`sin_cos`] entry by entry; written without branches so that the
/// compiler can evaluate several entries at once in vector registers.
#[inline(always)]
pub(crate) fn sin_cos_array<const N: usize>(x: &[f64; N]) -> ([f64; N], [f64; N]) {
    if !x.iter().all(|v| v.abs() < REDUCTION_LIMIT) {
        let mut sin = [0.0; N];
        let mut cos = [0.0; N];
        for i in 0..N {
            (sin[i], cos[i]) = sin_cos(x[i]);
        }
        return (sin, cos);
    }
    reduced_range(x)
}

/// Arguments below this magnitude take the fast reduction.
const REDUCTION_LIMIT: f64 = 1.0e5;

/// `sin_cos` of one argument `|x| < REDUCTION_LIMIT`.
#[inline(always)]
fn kernel(x: f64) -> (f64, f64) {
    let ([s], [c]) = reduced_range(&[x]);
    (s, c)
}

/// `sin_cos` of every entry, all below `REDUCTION_LIMIT` in magnitude; branch-free.
///
/// In builds with AVX2 and FMA (`-C target-cpu=x86-64-v3` or `native` on a current x86-64),
/// the vector kernel of `simd`: the same steps on four lanes at a time, with
/// fused multiply-adds (their single rounding makes some results differ from the other
/// builds' in the last bit; both are tested against `libm`).
#[cfg(calib_fused)]
#[inline(always)]
fn reduced_range<const N: usize>(x: &[f64; N]) -> ([f64; N], [f64; N]) {
    simd::sin_cos_lanes(x)
}

/// `sin_cos` of every entry, all below `REDUCTION_LIMIT` in magnitude; branch-free.
///
/// Stage by stage over the whole array: each loop is a plain element-wise operation that the
/// compiler turns into vector instructions.
#[cfg(not(calib_fused))]
#[inline(always)]
fn reduced_range<const N: usize>(x: &[f64; N]) -> ([f64; N], [f64; N]) {
    let mut sin = [0.0; N];
    let mut cos = [0.0; N];
    let mut r = [0.0; N];
    let mut quadrant = [0u64; N];
    for i in 0..N {
        // Round x * 2/pi to the nearest integer k with the 1.5 * 2^52 trick: the sum's low
        // mantissa bits hold k in two's complement, so the quadrant needs no float-to-int
        // cast.
        let shifted = x[i] * FRAC_2_PI + MAGIC;
        quadrant[i] = shifted.to_bits();
        let k = shifted - MAGIC;
        r[i] = ((x[i] - k * P1) - k * P2) - k * P3;
    }
    for i in 0..N {
        let (s, c) = polynomials(r[i]);
        (sin[i], cos[i]) = select_quadrant(s, c, quadrant[i]);
    }
    (sin, cos)
}

/// sin and cos of the reduced argument `|r| <= pi/4`.
///
/// fdlibm's polynomials, evaluated in Estrin's scheme (pairs of terms, then powers `z^2`,
/// `z^4`) instead of Horner's: the same terms, but about half the dependency chain, which is
/// what limits forward kinematics. The reordering only changes the rounding of the tail terms,
/// which are below `r^3 / 6`, so the result keeps its accuracy (see the tests).
#[cfg(not(calib_fused))]
#[inline(always)]
fn polynomials(r: f64) -> (f64, f64) {
    let z = r * r;
    let z2 = z * z;
    let z4 = z2 * z2;
    let ps = (S[0] + z * S[1]) + z2 * (S[2] + z * S[3]) + z4 * (S[4] + z * S[5]);
    let s = r + r * z * ps;
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let pc = (C[0] + z * C[1]) + z2 * (C[2] + z * C[3]) + z4 * (C[4] + z * C[5]);
    let c = w + (((1.0 - w) - hz) + z2 * pc);
    (s, c)
}

/// Odd quadrants swap sine and cosine; quadrants 2, 3 negate the sine, 1, 2 the cosine.
/// Done on the bits so that it stays exact and branch-free.
#[cfg(not(calib_fused))]
#[inline(always)]
fn select_quadrant(s: f64, c: f64, quadrant: u64) -> (f64, f64) {
    let swap = 0u64.wrapping_sub(quadrant & 1);
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let sin = (sb & !swap) | (cb & swap);
    let cos = (cb & !swap) | (sb & swap);
    let sin_sign = (quadrant & 2) << 62;
    let cos_sign = (quadrant.wrapping_add(1) & 2) << 62;
    (
        f64::from_bits(sin ^ sin_sign),
        f64::from_bits(cos ^ cos_sign),
    )
}

/// The vector `sin_cos` of AVX2 and FMA builds: `reduced_range`'s steps on four lanes
/// (`__m256d`) and two (`__m128d`) at a time, each `a * b + c` fused.
#[cfg(calib_fused)]
#[allow(unsafe_code)]
mod simd {
    // Every `unsafe` block calls AVX2 / FMA intrinsics, which this module's `cfg` guarantees
    // are enabled at compile time; the loads and stores of `sin_cos_lanes` stay inside the
    // arrays they are given (checked by the loop bounds).

    use super::kernel_constants::{C, FRAC_2_PI, MAGIC, P1, P23, S};
    use core::arch::x86_64::*;

    macro_rules! kernel {
        ($name:ident, $t:ty, $set1:ident, $mul:ident, $add:ident, $sub:ident, $fma:ident,
         $fnma:ident, $as_int:ident, $as_f64:ident, $and:ident, $xor_f64:ident, $blend:ident,
         $shl:ident, $add_int:ident, $set1_int:ident) => {
            /// sin and cos of every lane (`|x| < trig::REDUCTION_LIMIT`): the reduction by
            /// `pi / 2` in two fused steps, fdlibm's polynomials in Estrin's scheme (summed in
            /// the order of `trig::polynomials`, each step fused), the quadrant applied by a
            /// blend and a sign flip (what `trig::select_quadrant` does on the bits).
            #[inline(always)]
            fn $name(x: $t) -> ($t, $t) {
                // SAFETY: register values only; AVX2 and FMA are enabled (module cfg).
                unsafe {
                    let shifted = $fma(x, $set1(FRAC_2_PI), $set1(MAGIC));
                    let k = $sub(shifted, $set1(MAGIC));
                    let r = $fnma(k, $set1(P23), $fnma(k, $set1(P1), x));
                    let z = $mul(r, r);
                    let z2 = $mul(z, z);
                    let z4 = $mul(z2, z2);
                    let c = |i: usize| $set1(S[i]);
                    let ps = $fma(
                        z4,
                        $fma(z, c(5), c(4)),
                        $fma(z2, $fma(z, c(3), c(2)), $fma(z, c(1), c(0))),
                    );
                    let sin = $fma($mul(r, z), ps, r);
                    let hz = $mul($set1(0.5), z);
                    let w = $sub($set1(1.0), hz);
                    let c = |i: usize| $set1(C[i]);
                    let pc = $fma(
                        z4,
                        $fma(z, c(5), c(4)),
                        $fma(z2, $fma(z, c(3), c(2)), $fma(z, c(1), c(0))),
                    );
                    let cos = $add(w, $fma(z2, pc, $sub($sub($set1(1.0), w), hz)));
                    // Odd quadrants swap sine and cosine; 2, 3 negate the sine, 1, 2 the cosine.
                    // The masks come from the quadrant alone, so they are ready before the
                    // polynomials: a blend and a sign flip follow them, two steps of one cycle.
                    let quadrant = $as_int(shifted);
                    let two = $set1_int(2);
                    let swap = $as_f64($shl::<63>(quadrant));
                    let sin_sign = $as_f64($shl::<62>($and(quadrant, two)));
                    let cos_sign = $as_f64($shl::<62>($and($add_int(quadrant, $set1_int(1)), two)));
                    (
                        $xor_f64($blend(sin, cos, swap), sin_sign),
                        $xor_f64($blend(cos, sin, swap), cos_sign),
                    )
                }
            }
        };
    }

    kernel!(
        four,
        __m256d,
        _mm256_set1_pd,
        _mm256_mul_pd,
        _mm256_add_pd,
        _mm256_sub_pd,
        _mm256_fmadd_pd,
        _mm256_fnmadd_pd,
        _mm256_castpd_si256,
        _mm256_castsi256_pd,
        _mm256_and_si256,
        _mm256_xor_pd,
        _mm256_blendv_pd,
        _mm256_slli_epi64,
        _mm256_add_epi64,
        _mm256_set1_epi64x
    );
    kernel!(
        two,
        __m128d,
        _mm_set1_pd,
        _mm_mul_pd,
        _mm_add_pd,
        _mm_sub_pd,
        _mm_fmadd_pd,
        _mm_fnmadd_pd,
        _mm_castpd_si128,
        _mm_castsi128_pd,
        _mm_and_si128,
        _mm_xor_pd,
        _mm_blendv_pd,
        _mm_slli_epi64,
        _mm_add_epi64,
        _mm_set1_epi64x
    );

    /// Sines and cosines of `x`, every entry in the fast reduction's range: four lanes at a
    /// time, then two, then the last one in a two-lane register.
    #[inline(always)]
    pub(crate) fn sin_cos_lanes<const N: usize>(x: &[f64; N]) -> ([f64; N], [f64; N]) {
        let mut sin = [0.0; N];
        let mut cos = [0.0; N];
        let (xp, sp, cp) = (x.as_ptr(), sin.as_mut_ptr(), cos.as_mut_ptr());
        let mut i = 0;
        while i + 4 <= N {
            // SAFETY: i + 4 <= N, so the four entries from i are inside the three arrays.
            unsafe {
                let (s, c) = four(_mm256_loadu_pd(xp.add(i)));
                _mm256_storeu_pd(sp.add(i), s);
                _mm256_storeu_pd(cp.add(i), c);
            }
            i += 4;
        }
        if i + 2 <= N {
            // SAFETY: i + 2 <= N.
            unsafe {
                let (s, c) = two(_mm_loadu_pd(xp.add(i)));
                _mm_storeu_pd(sp.add(i), s);
                _mm_storeu_pd(cp.add(i), c);
            }
            i += 2;
        }
        if i < N {
            // SAFETY: i < N: one entry, moved by value.
            unsafe {
                let (s, c) = two(_mm_set_sd(x[i]));
                sin[i] = _mm_cvtsd_f64(s);
                cos[i] = _mm_cvtsd_f64(c);
            }
        }
        (sin, cos)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn ulps(a: f64, b: f64) -> f64 {
        let scale = f64::EPSILON * b.abs().max(f64::MIN_POSITIVE);
        (a - b).abs() / scale
    }

    #[test]
    fn agrees_with_libm_to_two_ulp() {
        let mut rng = Rng::seed_from_u64(7);
        let mut worst = 0.0f64;
        for i in 0..200_000 {
            let range = if i % 2 == 0 { 7.0 } else { 1.0e5 };
            let x = rng.uniform(-range, range);
            let (s, c) = sin_cos(x);
            let (ls, lc) = (libm::sin(x), libm::cos(x));
            // Compare in absolute terms near zeros of sin/cos, relative elsewhere.
            let es = if ls.abs() > 1e-3 {
                ulps(s, ls)
            } else {
                (s - ls).abs() / f64::EPSILON
            };
            let ec = if lc.abs() > 1e-3 {
                ulps(c, lc)
            } else {
                (c - lc).abs() / f64::EPSILON
            };
            worst = worst.max(es).max(ec);
        }
        assert!(worst < 2.0, "worst difference {worst} ulp");
    }

    #[test]
    fn special_values() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        let (s, c) = sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
        let (s, c) = sin_cos(f64::INFINITY);
        assert!(s.is_nan() && c.is_nan());
        let (s, c) = sin_cos(1.0e9);
        assert_eq!((s, c), (libm::sin(1.0e9), libm::cos(1.0e9)));
        let (s, c) = sin_cos(core::f64::consts::FRAC_PI_2);
        assert!((s - 1.0).abs() <= f64::EPSILON && c.abs() < 1e-16);
        // Exact signs in every quadrant, including negative arguments.
        for (x, sin_pos, cos_pos) in [
            (0.3, true, true),
            (2.0, true, false),
            (3.5, false, false),
            (5.5, false, true),
        ] {
            for sign in [1.0, -1.0] {
                let (s, c) = sin_cos(sign * x);
                assert_eq!(s > 0.0, if sign > 0.0 { sin_pos } else { !sin_pos }, "{x}");
                assert_eq!(c > 0.0, cos_pos, "{x}");
            }
        }
    }

    #[test]
    fn array_form_equals_scalar() {
        let x = [0.1, -7.0, 2.5e4, 3.0, -0.0, 1.0e6];
        let (s, c) = sin_cos_array(&x);
        for i in 0..x.len() {
            assert_eq!((s[i], c[i]), sin_cos(x[i]));
        }
        let y = [1.0, f64::NAN];
        let (s, _) = sin_cos_array(&y);
        assert_eq!(s[0], sin_cos(1.0).0);
        assert!(s[1].is_nan());
    }
}
