//! The crate's square root and norm: one function each, at the bottom of the module tree.
//!
//! [`sqrt`] is the correctly rounded square root (IEEE 754), the one the crate uses
//! everywhere: `libm::sqrt`, except in builds with AVX enabled (for example
//! `-C target-cpu=native` on a current x86-64), where it is the compiler's `vsqrtpd`. On x86-64,
//! `libm::sqrt` is an inline-assembly `sqrtsd`, which keeps its legacy SSE encoding in a build
//! whose other vector instructions are AVX (VEX) encoded, and mixing the two encodings is slow on
//! some CPUs (position compensation took more than twice as long on the machine of the
//! benches). The result is the same to the bit (both are the IEEE square root; tested against
//! `libm`). CI checks that the AVX build's kernels hold no legacy SSE instruction.

/// The correctly rounded square root of `x` (see the module docs).
#[cfg(all(target_arch = "x86_64", target_feature = "avx"))]
#[allow(unsafe_code)]
#[inline(always)]
pub(crate) fn sqrt(x: f64) -> f64 {
    use core::arch::x86_64::{_mm_cvtsd_f64, _mm_set_sd, _mm_sqrt_pd};
    // SAFETY: AVX (so SSE2) is enabled at compile time (cfg); register values only.
    unsafe { _mm_cvtsd_f64(_mm_sqrt_pd(_mm_set_sd(x))) }
}

#[cfg(not(all(target_arch = "x86_64", target_feature = "avx")))]
pub(crate) use libm::sqrt;

/// The Euclidean norm of `v` through [`sqrt`] (nalgebra's `norm()` takes `libm::sqrt`).
#[inline(always)]
pub(crate) fn norm<const D: usize>(v: &nalgebra::SVector<f64, D>) -> f64 {
    sqrt(v.norm_squared())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sqrt_is_libms_to_the_bit() {
        let mut rng = crate::rng::Rng::seed_from_u64(5);
        for _ in 0..10_000 {
            // Over many binades (about 1e-304 to 1e304; a subnormal in the list below).
            let x = libm::exp(rng.uniform(-700.0, 700.0));
            assert_eq!(sqrt(x).to_bits(), libm::sqrt(x).to_bits(), "{x:e}");
        }
        for x in [0.0, -0.0, -1.0, f64::INFINITY, f64::MIN_POSITIVE / 8.0] {
            assert_eq!(sqrt(x).to_bits(), libm::sqrt(x).to_bits(), "{x:e}");
        }
        assert!(sqrt(f64::NAN).is_nan() && sqrt(-f64::INFINITY).is_nan());
        let v = nalgebra::Vector3::new(3.0, 4.0, 12.0);
        assert_eq!(norm(&v), 13.0);
    }
}
