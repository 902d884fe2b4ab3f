//! 3-vector arithmetic for the frame kernels, with `x, y` in one SSE2 register and `z` alone;
//! and the crate's square root ([`sqrt`]), which must not mix instruction encodings.
//!
//! Left to itself, the compiler vectorises the 3-vector code of the kinematic kernels by
//! packing components of different vectors into registers, and spends about as many
//! instructions again on shuffles and register copies. Fixing the `(x, y)` pair of every
//! operation removes most of them: a six-joint frame propagation (two elementary rotations and
//! two translations per joint) modelled alone takes 464 instructions and 101 cycles as the
//! compiler writes it, 353 and 76 with these (`llvm-mca`, Zen 3). The counts of the kernels
//! themselves are in `robots/benches/kinematics.rs`.
//!
//! Each function performs the same IEEE operations, in the same order, as the plain expression
//! in its documentation, so the results are the same to the bit on every target (tested against
//! [`plain`]). Other targets (32-bit x86 included) use [`plain`].

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
pub(crate) use sse2::{lin2, lin2_sub, scaled};

#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
pub(crate) use plain::{lin2, lin2_sub, scaled};

/// The correctly rounded square root (IEEE 754), the one the crate uses everywhere:
/// `libm::sqrt`, except in builds with AVX enabled (for example `-C target-cpu=native` on a
/// current x86-64), where it is the compiler's `vsqrtpd`.
///
/// On x86-64, `libm::sqrt` is an inline-assembly `sqrtsd`, which keeps its legacy SSE encoding
/// in a build whose other vector instructions are AVX (VEX) encoded. Mixing the two encodings
/// is slow on the machine of the benches: with that `sqrtsd`, a `target-cpu=native` build of
/// the ZU18 position compensation took 1.7-2.0 us against 0.63-0.72 us for the baseline build
/// in the same runs; with `vsqrtpd`, 0.68-0.92 us (a contended host; see
/// `robots/benches/kinematics.rs`). The result is the same to the bit (both are the IEEE
/// square root; tested against `libm`).
#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
pub(crate) use sse2::sqrt;

#[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
pub(crate) use libm::sqrt;

/// The plain expressions: the reference of the tests, and the code on targets without SSE2.
#[cfg_attr(all(target_arch = "x86_64", target_feature = "sse2"), allow(dead_code))]
pub(crate) mod plain {
    use nalgebra::Vector3;

    /// `a * s + b * t`.
    #[inline(always)]
    pub(crate) fn lin2(a: &Vector3<f64>, s: f64, b: &Vector3<f64>, t: f64) -> Vector3<f64> {
        a * s + b * t
    }

    /// `a * s - b * t`.
    #[inline(always)]
    pub(crate) fn lin2_sub(a: &Vector3<f64>, s: f64, b: &Vector3<f64>, t: f64) -> Vector3<f64> {
        a * s - b * t
    }

    /// `a + b * t`.
    #[inline(always)]
    pub(crate) fn scaled(a: &Vector3<f64>, b: &Vector3<f64>, t: f64) -> Vector3<f64> {
        a + b * t
    }
}

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
#[allow(unsafe_code)]
mod sse2 {
    //! Every `unsafe` block here calls SSE2 intrinsics, which this module's `cfg` guarantees
    //! are enabled at compile time; they take and return register values only (no memory
    //! access), so they have no other precondition.

    use core::arch::x86_64::{
        __m128d, _mm_add_pd, _mm_cvtsd_f64, _mm_mul_pd, _mm_set1_pd, _mm_set_pd, _mm_sub_pd,
        _mm_unpackhi_pd,
    };
    #[cfg(target_feature = "avx")]
    use core::arch::x86_64::{_mm_set_sd, _mm_sqrt_pd};
    use nalgebra::Vector3;

    /// `(v.x, v.y)` in one register.
    #[inline(always)]
    fn xy(v: &Vector3<f64>) -> __m128d {
        // SAFETY: SSE2 is enabled (module cfg); values only.
        unsafe { _mm_set_pd(v.y, v.x) }
    }

    /// `(s, s)`.
    #[inline(always)]
    fn splat(s: f64) -> __m128d {
        // SAFETY: as above.
        unsafe { _mm_set1_pd(s) }
    }

    /// The 3-vector `(p.0, p.1, z)`.
    #[inline(always)]
    fn join(p: __m128d, z: f64) -> Vector3<f64> {
        // SAFETY: as above.
        unsafe { Vector3::new(_mm_cvtsd_f64(p), _mm_cvtsd_f64(_mm_unpackhi_pd(p, p)), z) }
    }

    /// `a * s + b * t`.
    #[inline(always)]
    pub(crate) fn lin2(a: &Vector3<f64>, s: f64, b: &Vector3<f64>, t: f64) -> Vector3<f64> {
        // SAFETY: as above.
        let p = unsafe { _mm_add_pd(_mm_mul_pd(xy(a), splat(s)), _mm_mul_pd(xy(b), splat(t))) };
        join(p, a.z * s + b.z * t)
    }

    /// `a * s - b * t`.
    #[inline(always)]
    pub(crate) fn lin2_sub(a: &Vector3<f64>, s: f64, b: &Vector3<f64>, t: f64) -> Vector3<f64> {
        // SAFETY: as above.
        let p = unsafe { _mm_sub_pd(_mm_mul_pd(xy(a), splat(s)), _mm_mul_pd(xy(b), splat(t))) };
        join(p, a.z * s - b.z * t)
    }

    /// `sqrt(x)`, through the compiler's square root instruction (see [`super::sqrt`]).
    #[cfg(target_feature = "avx")]
    #[inline(always)]
    pub(crate) fn sqrt(x: f64) -> f64 {
        // SAFETY: as above.
        unsafe { _mm_cvtsd_f64(_mm_sqrt_pd(_mm_set_sd(x))) }
    }

    /// `a + b * t`.
    #[inline(always)]
    pub(crate) fn scaled(a: &Vector3<f64>, b: &Vector3<f64>, t: f64) -> Vector3<f64> {
        // SAFETY: as above.
        let p = unsafe { _mm_add_pd(xy(a), _mm_mul_pd(xy(b), splat(t))) };
        join(p, a.z + b.z * t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    use nalgebra::Vector3;

    fn same(a: &Vector3<f64>, b: &Vector3<f64>) -> bool {
        a.iter()
            .zip(b.iter())
            .all(|(x, y)| x.to_bits() == y.to_bits())
    }

    #[test]
    fn bit_identical_to_the_plain_expressions() {
        let mut rng = Rng::seed_from_u64(11);
        let mut v = || {
            Vector3::new(
                rng.uniform(-1e3, 1e3),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1e3, 1e-3),
            )
        };
        for _ in 0..10_000 {
            let (a, b, st) = (v(), v(), v());
            let (s, t) = (st.x, st.y);
            assert!(same(&lin2(&a, s, &b, t), &plain::lin2(&a, s, &b, t)));
            assert!(same(
                &lin2_sub(&a, s, &b, t),
                &plain::lin2_sub(&a, s, &b, t)
            ));
            assert!(same(&scaled(&a, &b, t), &plain::scaled(&a, &b, t)));
            // Over many binades (about 1e-304 to 1e304; a subnormal in the list below).
            let x = libm::exp(st.x * 0.7);
            assert_eq!(sqrt(x).to_bits(), libm::sqrt(x).to_bits(), "{x:e}");
        }
        for x in [0.0, -0.0, -1.0, f64::INFINITY, f64::MIN_POSITIVE / 8.0] {
            assert_eq!(sqrt(x).to_bits(), libm::sqrt(x).to_bits(), "{x:e}");
        }
        assert!(sqrt(f64::NAN).is_nan() && sqrt(-f64::INFINITY).is_nan());
        // Non-finite inputs: the same infinities, zeros and NaNs come out.
        let odd = Vector3::new(f64::INFINITY, f64::NAN, -0.0);
        let one = Vector3::new(1.0, -1.0, 0.0);
        let class = |v: Vector3<f64>| {
            v.map(|x| {
                if x.is_nan() {
                    f64::NAN.to_bits()
                } else {
                    x.to_bits()
                }
            })
        };
        for (s, t) in [(2.0, -0.0), (-0.0, f64::INFINITY), (f64::NAN, 1.0)] {
            assert_eq!(
                class(lin2(&odd, s, &one, t)),
                class(plain::lin2(&odd, s, &one, t))
            );
            assert_eq!(
                class(lin2_sub(&one, s, &odd, t)),
                class(plain::lin2_sub(&one, s, &odd, t))
            );
            assert_eq!(
                class(scaled(&odd, &one, t)),
                class(plain::scaled(&odd, &one, t))
            );
        }
    }
}
