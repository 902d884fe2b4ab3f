//! 3-vector arithmetic for the frame kernels, with `x, y` in one SSE2 register and `z` alone.
//!
//! Left to itself, the compiler vectorises the 3-vector code of the kinematic kernels by
//! packing components of different vectors into registers, and spends about as many
//! instructions again on shuffles and register copies. Fixing the `(x, y)` pair of every
//! operation removes most of them: a six-joint frame propagation (two elementary rotations and
//! two translations per joint) modelled alone takes about a quarter fewer instructions and
//! cycles with these (`llvm-mca`, Zen 3).
//!
//! Each function performs the same IEEE operations, in the same order, as the plain expression
//! in its documentation, so the results are the same to the bit on every target (tested against
//! [`plain`]). Other targets (32-bit x86 included) use [`plain`].
//!
//! Builds with AVX2 and FMA enabled (`-C target-cpu=x86-64-v3`, or `native` on a current
//! x86-64; the build script then sets `cfg(calib_fused)`) use the `avx2` module instead: the same operations with each `a * b + c` fused into
//! one multiply-add (one rounding instead of two, so results can differ from the baseline
//! build's in the last bits; tested to the bit against `libm::fma` forms of the same
//! expressions), and [`Fast3`], one 4-lane register per 3-vector for the identification
//! Jacobians (the vector `sin_cos` of these builds is [`crate::trig`]'s). Rust never fuses on its own, so
//! without this module such a build gains little: with it, the ZU18's tool position and
//! Jacobians take about half the instructions (the README's Performance section, and
//! `calib/RESULTS.md`).

use nalgebra::{SMatrix, Vector3};

#[cfg(all(target_arch = "x86_64", target_feature = "sse2", not(calib_fused)))]
pub(crate) use sse2::{lin2, lin2_sub, scaled};

#[cfg(calib_fused)]
pub(crate) use avx2::{affine, lin2, lin2_sub, scaled};

#[cfg(not(all(target_arch = "x86_64", target_feature = "sse2")))]
pub(crate) use plain::{lin2, lin2_sub, scaled};

#[cfg(not(calib_fused))]
pub(crate) use plain::affine;

/// A 3-vector as the frame kernels of `chain` hold it: the operations they need, on
/// nalgebra's `Vector3` (through the functions of this module) or, in AVX2 builds, on one
/// 4-lane register (`Lanes4`, the fourth lane unused).
pub(crate) trait Vec3: Copy {
    /// [`set_lin_over`](Vec3::set_lin_over) is one store of four lanes, not
    /// [`set_lin`](Vec3::set_lin): worth writing a matrix's columns in ascending order for.
    const WIDE_STORE: bool = false;
    /// The vector held this way.
    fn from_vector(v: &Vector3<f64>) -> Self;
    /// Back to a `Vector3`.
    fn to_vector(&self) -> Vector3<f64>;
    /// [`lin2`]: `a * s + b * t`.
    fn lin2(a: &Self, s: f64, b: &Self, t: f64) -> Self;
    /// [`lin2_sub`]: `a * s - b * t`.
    fn lin2_sub(a: &Self, s: f64, b: &Self, t: f64) -> Self;
    /// [`scaled`]: `a + b * t`.
    fn scaled(a: &Self, b: &Self, t: f64) -> Self;
    /// [`affine`]: the point `v` of the frame `(x, y, z, o)` in its parent frame.
    fn affine(o: &Self, x: &Self, y: &Self, z: &Self, v: &Vector3<f64>) -> Self;
    /// `w x (p - o)`: the velocity of the point `p` for a unit rotation about the axis `w`
    /// through `o`.
    fn cross_sub(w: &Self, p: &Self, o: &Self) -> Self;
    /// Writes `v` into rows 0-2 of column `c` of `m`.
    fn set_lin<const R: usize, const P: usize>(m: &mut SMatrix<f64, R, P>, c: usize, v: &Self);
    /// Writes `v` into rows 0-2 of column `c` of `m` like [`set_lin`](Vec3::set_lin), and may
    /// also overwrite the entry that follows them in memory (row 3 of the column when `R` is
    /// 6, else the first row of column `c + 1`): the caller writes that entry afterwards.
    fn set_lin_over<const R: usize, const P: usize>(
        m: &mut SMatrix<f64, R, P>,
        c: usize,
        v: &Self,
    ) {
        Self::set_lin(m, c, v);
    }
}

impl Vec3 for Vector3<f64> {
    #[inline(always)]
    fn from_vector(v: &Vector3<f64>) -> Self {
        *v
    }
    #[inline(always)]
    fn to_vector(&self) -> Vector3<f64> {
        *self
    }
    #[inline(always)]
    fn lin2(a: &Self, s: f64, b: &Self, t: f64) -> Self {
        lin2(a, s, b, t)
    }
    #[inline(always)]
    fn lin2_sub(a: &Self, s: f64, b: &Self, t: f64) -> Self {
        lin2_sub(a, s, b, t)
    }
    #[inline(always)]
    fn scaled(a: &Self, b: &Self, t: f64) -> Self {
        scaled(a, b, t)
    }
    #[inline(always)]
    fn affine(o: &Self, x: &Self, y: &Self, z: &Self, v: &Vector3<f64>) -> Self {
        affine(o, x, y, z, v)
    }
    #[inline(always)]
    fn cross_sub(w: &Self, p: &Self, o: &Self) -> Self {
        w.cross(&(p - o))
    }
    #[inline(always)]
    fn set_lin<const R: usize, const P: usize>(m: &mut SMatrix<f64, R, P>, c: usize, v: &Self) {
        m[(0, c)] = v.x;
        m[(1, c)] = v.y;
        m[(2, c)] = v.z;
    }
}

/// How the identification Jacobians hold their 3-vectors: one 4-lane register in AVX2 builds
/// (it spares the shuffles of `(x, y) + z` there), `Vector3` elsewhere.
#[cfg(calib_fused)]
pub(crate) type Fast3 = avx2::Lanes4;

/// How the identification Jacobians hold their 3-vectors: one 4-lane register in AVX2
/// builds, `Vector3` elsewhere.
#[cfg(not(calib_fused))]
pub(crate) type Fast3 = Vector3<f64>;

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

    /// `(o + x v.x) + (y v.y + z v.z)`: the point `v` of the frame `(x, y, z, o)` in its
    /// parent frame. Two independent halves, a shorter dependency chain than a left-to-right
    /// sum; left to the compiler (on the position kernel's chain of these, splitting `v` into
    /// its `(x, y)` pair and `z` costs a shuffle per link: 154 instead of 126 cycles per call
    /// in `llvm-mca`).
    #[inline(always)]
    pub(crate) fn affine(
        o: &Vector3<f64>,
        x: &Vector3<f64>,
        y: &Vector3<f64>,
        z: &Vector3<f64>,
        v: &Vector3<f64>,
    ) -> Vector3<f64> {
        (o + x * v.x) + (y * v.y + z * v.z)
    }
}

/// The fused forms of the [`plain`] expressions, the reference of the AVX2 build's tests:
/// each `a * b + c` there is one `libm::fma` (one rounding) here.
#[cfg(all(test, calib_fused))]
pub(crate) mod fused {
    use nalgebra::Vector3;

    fn map3(f: impl Fn(usize) -> f64) -> Vector3<f64> {
        Vector3::new(f(0), f(1), f(2))
    }

    /// `fma(a, s, b * t)`.
    pub(crate) fn lin2(a: &Vector3<f64>, s: f64, b: &Vector3<f64>, t: f64) -> Vector3<f64> {
        map3(|i| libm::fma(a[i], s, b[i] * t))
    }

    /// `fma(a, s, -(b * t))`.
    pub(crate) fn lin2_sub(a: &Vector3<f64>, s: f64, b: &Vector3<f64>, t: f64) -> Vector3<f64> {
        map3(|i| libm::fma(a[i], s, -(b[i] * t)))
    }

    /// `fma(b, t, a)`.
    pub(crate) fn scaled(a: &Vector3<f64>, b: &Vector3<f64>, t: f64) -> Vector3<f64> {
        map3(|i| libm::fma(b[i], t, a[i]))
    }

    /// `w x (p - o)`, each component `fma(a, b, -(c * d))`.
    pub(crate) fn cross_sub(w: &Vector3<f64>, p: &Vector3<f64>, o: &Vector3<f64>) -> Vector3<f64> {
        let d = p - o;
        map3(|i| {
            let (j, k) = ((i + 1) % 3, (i + 2) % 3);
            libm::fma(w[j], d[k], -(w[k] * d[j]))
        })
    }

    /// `fma(x, v.x, o) + fma(y, v.y, z * v.z)`.
    pub(crate) fn affine(
        o: &Vector3<f64>,
        x: &Vector3<f64>,
        y: &Vector3<f64>,
        z: &Vector3<f64>,
        v: &Vector3<f64>,
    ) -> Vector3<f64> {
        map3(|i| libm::fma(x[i], v.x, o[i]) + libm::fma(y[i], v.y, z[i] * v.z))
    }
}

#[cfg(all(target_arch = "x86_64", target_feature = "sse2"))]
#[cfg_attr(calib_fused, allow(dead_code))]
#[allow(unsafe_code)]
mod sse2 {
    //! Every `unsafe` block here calls SSE2 intrinsics, which this module's `cfg` guarantees
    //! are enabled at compile time; they take and return register values only (no memory
    //! access), so they have no other precondition.

    use core::arch::x86_64::{
        __m128d, _mm_add_pd, _mm_cvtsd_f64, _mm_mul_pd, _mm_set1_pd, _mm_set_pd, _mm_sub_pd,
        _mm_unpackhi_pd,
    };
    use nalgebra::Vector3;

    /// `(v.x, v.y)` in one register.
    #[inline(always)]
    pub(super) fn xy(v: &Vector3<f64>) -> __m128d {
        // SAFETY: SSE2 is enabled (module cfg); values only.
        unsafe { _mm_set_pd(v.y, v.x) }
    }

    /// `(s, s)`.
    #[inline(always)]
    pub(super) fn splat(s: f64) -> __m128d {
        // SAFETY: as above.
        unsafe { _mm_set1_pd(s) }
    }

    /// The 3-vector `(p.0, p.1, z)`.
    #[inline(always)]
    pub(super) fn join(p: __m128d, z: f64) -> Vector3<f64> {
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

    /// `a + b * t`.
    #[inline(always)]
    pub(crate) fn scaled(a: &Vector3<f64>, b: &Vector3<f64>, t: f64) -> Vector3<f64> {
        // SAFETY: as above.
        let p = unsafe { _mm_add_pd(xy(a), _mm_mul_pd(xy(b), splat(t))) };
        join(p, a.z + b.z * t)
    }
}

#[cfg(calib_fused)]
#[allow(unsafe_code)]
mod avx2 {
    //! The AVX2 build's kernels, with fused multiply-adds: the `Vector3` operations of the
    //! SSE2 module and [`Lanes4`] (a 3-vector in one `__m256d`). Every `unsafe` block calls
    //! AVX2 / FMA intrinsics, which this module's `cfg` guarantees are enabled at compile
    //! time; the 4-lane column store of `Lanes4::set_lin_over` stays inside its matrix
    //! (checked against its size); the rest takes and returns register values only.

    use core::arch::x86_64::*;
    // The (x, y) pair and scalar z of a `Vector3`, as in the SSE2 module.
    use super::sse2::{join, splat, xy};
    use nalgebra::{SMatrix, Vector3};

    /// `a * b + c` with one rounding.
    #[inline(always)]
    fn fma1(a: f64, b: f64, c: f64) -> f64 {
        // SAFETY: register values only.
        unsafe { _mm_cvtsd_f64(_mm_fmadd_sd(_mm_set_sd(a), _mm_set_sd(b), _mm_set_sd(c))) }
    }

    /// `a * s + b * t`, as `fma(a, s, b * t)`.
    #[inline(always)]
    pub(crate) fn lin2(a: &Vector3<f64>, s: f64, b: &Vector3<f64>, t: f64) -> Vector3<f64> {
        // SAFETY: as above.
        let p = unsafe { _mm_fmadd_pd(xy(a), splat(s), _mm_mul_pd(xy(b), splat(t))) };
        join(p, fma1(a.z, s, b.z * t))
    }

    /// `a * s - b * t`, as `fma(a, s, -(b * t))`.
    #[inline(always)]
    pub(crate) fn lin2_sub(a: &Vector3<f64>, s: f64, b: &Vector3<f64>, t: f64) -> Vector3<f64> {
        // SAFETY: as above.
        let p = unsafe { _mm_fmsub_pd(xy(a), splat(s), _mm_mul_pd(xy(b), splat(t))) };
        join(p, fma1(a.z, s, -(b.z * t)))
    }

    /// `a + b * t`, as `fma(b, t, a)`.
    #[inline(always)]
    pub(crate) fn scaled(a: &Vector3<f64>, b: &Vector3<f64>, t: f64) -> Vector3<f64> {
        // SAFETY: as above.
        let p = unsafe { _mm_fmadd_pd(xy(b), splat(t), xy(a)) };
        join(p, fma1(b.z, t, a.z))
    }

    /// `(o + x v.x) + (y v.y + z v.z)`, as `fma(x, v.x, o) + fma(y, v.y, z * v.z)`.
    #[inline(always)]
    pub(crate) fn affine(
        o: &Vector3<f64>,
        x: &Vector3<f64>,
        y: &Vector3<f64>,
        z: &Vector3<f64>,
        v: &Vector3<f64>,
    ) -> Vector3<f64> {
        // SAFETY: as above.
        let p = unsafe {
            _mm_add_pd(
                _mm_fmadd_pd(xy(x), splat(v.x), xy(o)),
                _mm_fmadd_pd(xy(y), splat(v.y), _mm_mul_pd(xy(z), splat(v.z))),
            )
        };
        join(p, fma1(x.z, v.x, o.z) + fma1(y.z, v.y, z.z * v.z))
    }

    /// A 3-vector in one register, `(x, y, z, 0)`: the frame kernels' [`super::Vec3`] in the
    /// AVX2 build's identification Jacobians. Every operation is one instruction per term (the
    /// fused forms of the plain expressions, like this module's functions on `Vector3`).
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Lanes4(__m256d);

    impl Lanes4 {
        /// `(s, s, s, s)`.
        #[inline(always)]
        fn splat(s: f64) -> __m256d {
            // SAFETY: register values only.
            unsafe { _mm256_set1_pd(s) }
        }

        /// `(v.y, v.z, v.x, _)`.
        #[inline(always)]
        fn yzx(v: __m256d) -> __m256d {
            // SAFETY: as above.
            unsafe { _mm256_permute4x64_pd::<0b11_00_10_01>(v) }
        }
    }

    impl super::Vec3 for Lanes4 {
        const WIDE_STORE: bool = true;
        #[inline(always)]
        fn from_vector(v: &Vector3<f64>) -> Self {
            // SAFETY: as above.
            Lanes4(unsafe { _mm256_set_pd(0.0, v.z, v.y, v.x) })
        }
        #[inline(always)]
        fn to_vector(&self) -> Vector3<f64> {
            // SAFETY: as above.
            unsafe {
                let lo = _mm256_castpd256_pd128(self.0);
                let hi = _mm256_extractf128_pd::<1>(self.0);
                Vector3::new(
                    _mm_cvtsd_f64(lo),
                    _mm_cvtsd_f64(_mm_unpackhi_pd(lo, lo)),
                    _mm_cvtsd_f64(hi),
                )
            }
        }
        #[inline(always)]
        fn lin2(a: &Self, s: f64, b: &Self, t: f64) -> Self {
            // SAFETY: as above.
            Lanes4(unsafe {
                _mm256_fmadd_pd(a.0, Self::splat(s), _mm256_mul_pd(b.0, Self::splat(t)))
            })
        }
        #[inline(always)]
        fn lin2_sub(a: &Self, s: f64, b: &Self, t: f64) -> Self {
            // SAFETY: as above.
            Lanes4(unsafe {
                _mm256_fmsub_pd(a.0, Self::splat(s), _mm256_mul_pd(b.0, Self::splat(t)))
            })
        }
        #[inline(always)]
        fn scaled(a: &Self, b: &Self, t: f64) -> Self {
            // SAFETY: as above.
            Lanes4(unsafe { _mm256_fmadd_pd(b.0, Self::splat(t), a.0) })
        }
        #[inline(always)]
        fn affine(o: &Self, x: &Self, y: &Self, z: &Self, v: &Vector3<f64>) -> Self {
            // SAFETY: as above.
            Lanes4(unsafe {
                _mm256_add_pd(
                    _mm256_fmadd_pd(x.0, Self::splat(v.x), o.0),
                    _mm256_fmadd_pd(y.0, Self::splat(v.y), _mm256_mul_pd(z.0, Self::splat(v.z))),
                )
            })
        }
        #[inline(always)]
        fn cross_sub(w: &Self, p: &Self, o: &Self) -> Self {
            // w x d = (w * d.yzx - w.yzx * d).yzx, d = p - o: three permutes, not four.
            // SAFETY: as above.
            Lanes4(unsafe {
                let d = _mm256_sub_pd(p.0, o.0);
                Self::yzx(_mm256_fmsub_pd(
                    w.0,
                    Self::yzx(d),
                    _mm256_mul_pd(Self::yzx(w.0), d),
                ))
            })
        }
        #[inline(always)]
        fn set_lin<const R: usize, const P: usize>(m: &mut SMatrix<f64, R, P>, c: usize, v: &Self) {
            let v = v.to_vector();
            m[(0, c)] = v.x;
            m[(1, c)] = v.y;
            m[(2, c)] = v.z;
        }
        #[inline(always)]
        fn set_lin_over<const R: usize, const P: usize>(
            m: &mut SMatrix<f64, R, P>,
            c: usize,
            v: &Self,
        ) {
            let start = c * R;
            if R >= 3 && start + 4 <= R * P {
                // SAFETY: entries `start .. start + 4` are inside the matrix's `R * P`
                // contiguous (column-major) entries, checked just above.
                unsafe { _mm256_storeu_pd(m.as_mut_slice().as_mut_ptr().add(start), v.0) }
            } else {
                Self::set_lin(m, c, v);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    // The reference: the plain expressions, or their fused forms in AVX2 builds.
    #[cfg(calib_fused)]
    use super::fused as reference;
    #[cfg(not(calib_fused))]
    use super::plain as reference;

    /// Every operation of [`Fast3`], the identification Jacobians' 3-vector, gives the bits of
    /// its reference: `Vector3`'s own in baseline builds (where it is `Vector3`), the fused
    /// forms in AVX2 builds (one 4-lane register); and columns go in and out of a matrix
    /// unchanged.
    #[test]
    fn fast3_matches_its_reference() {
        let mut rng = Rng::seed_from_u64(12);
        let mut v = || {
            Vector3::new(
                rng.uniform(-1e3, 1e3),
                rng.uniform(-1.0, 1.0),
                rng.uniform(-1e3, 1e3),
            )
        };
        let f = |v: &Vector3<f64>| Fast3::from_vector(v);
        let mut m = SMatrix::<f64, 6, 4>::zeros();
        for _ in 0..10_000 {
            let (a, b, c, d, e) = (v(), v(), v(), v(), v());
            let (s, t) = (e.x, e.y);
            assert!(same(&f(&a).to_vector(), &a));
            assert!(same(
                &Fast3::lin2(&f(&a), s, &f(&b), t).to_vector(),
                &reference::lin2(&a, s, &b, t)
            ));
            assert!(same(
                &Fast3::lin2_sub(&f(&a), s, &f(&b), t).to_vector(),
                &reference::lin2_sub(&a, s, &b, t)
            ));
            assert!(same(
                &Fast3::scaled(&f(&a), &f(&b), t).to_vector(),
                &reference::scaled(&a, &b, t)
            ));
            assert!(same(
                &Fast3::affine(&f(&a), &f(&b), &f(&c), &f(&d), &e).to_vector(),
                &reference::affine(&a, &b, &c, &d, &e)
            ));
            #[cfg(calib_fused)]
            let cross = fused::cross_sub(&a, &b, &c);
            #[cfg(not(calib_fused))]
            let cross = a.cross(&(b - c));
            assert!(same(
                &Fast3::cross_sub(&f(&a), &f(&b), &f(&c)).to_vector(),
                &cross
            ));
            // Rows 0-2 of column 2 of a 6-row matrix; the other rows stay as they were.
            m[(3, 2)] = s;
            Fast3::set_lin(&mut m, 2, &f(&a));
            assert!(same(&m.fixed_view::<3, 1>(0, 2).into(), &a));
            assert_eq!(m[(3, 2)], s);
            assert_eq!(
                m.column(1)
                    .iter()
                    .chain(m.column(3).iter())
                    .filter(|x| **x != 0.0)
                    .count(),
                0
            );
        }
    }

    /// [`Vec3::set_lin_over`] writes rows 0-2 of its column and touches at most the entry
    /// after them (row 3 of a 6-row column, the next column's first row of a 3-row matrix),
    /// never past the matrix: the last column of a 3-row matrix is written entry by entry.
    #[test]
    fn set_lin_over_touches_only_the_next_entry() {
        let v = Vector3::new(1.5, -2.5, 3.5);
        let fresh = |r: usize, c: usize| (10 * r + c) as f64 + 0.25;
        let mut m3 = SMatrix::<f64, 3, 4>::from_fn(fresh);
        for c in 0..4 {
            Fast3::set_lin_over(&mut m3, c, &Fast3::from_vector(&v));
            assert!(same(&m3.fixed_view::<3, 1>(0, c).into(), &v));
            // Entries before the column are as the earlier writes left them, and everything
            // after the next entry is untouched.
            for k in (3 * c + 4)..12 {
                assert_eq!(m3.as_slice()[k], fresh(k % 3, k / 3), "entry {k}");
            }
            // What the caller writes next puts the clobbered entry back.
            if c < 3 {
                m3[(0, c + 1)] = fresh(0, c + 1);
            }
        }
        let mut m6 = SMatrix::<f64, 6, 2>::from_fn(fresh);
        for c in 0..2 {
            Fast3::set_lin_over(&mut m6, c, &Fast3::from_vector(&v));
            assert!(same(&m6.fixed_view::<3, 1>(0, c).into(), &v));
            for r in 4..6 {
                assert_eq!(m6[(r, c)], fresh(r, c));
            }
        }
        assert_eq!(m6[(0, 1)], v.x);
    }

    fn same(a: &Vector3<f64>, b: &Vector3<f64>) -> bool {
        a.iter()
            .zip(b.iter())
            .all(|(x, y)| x.to_bits() == y.to_bits())
    }

    #[test]
    fn bit_identical_to_the_reference_expressions() {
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
            assert!(same(&lin2(&a, s, &b, t), &reference::lin2(&a, s, &b, t)));
            assert!(same(
                &lin2_sub(&a, s, &b, t),
                &reference::lin2_sub(&a, s, &b, t)
            ));
            assert!(same(&scaled(&a, &b, t), &reference::scaled(&a, &b, t)));
            let (o, w) = (v(), v());
            assert!(same(
                &affine(&o, &a, &b, &st, &w),
                &reference::affine(&o, &a, &b, &st, &w)
            ));
        }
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
                class(reference::lin2(&odd, s, &one, t))
            );
            assert_eq!(
                class(lin2_sub(&one, s, &odd, t)),
                class(reference::lin2_sub(&one, s, &odd, t))
            );
            assert_eq!(
                class(scaled(&odd, &one, t)),
                class(reference::scaled(&odd, &one, t))
            );
        }
    }
}
