//! Eight f32 lanes: the value type of the batched checker ([`super::batch`]).
//!
//! `F8<false>` (the default) is a plain `[f32; 8]` whose operations are
//! lane-wise loops, the portable kernel's type. `F8<true>` holds the same
//! array, but its operations are AVX intrinsics (`std::arch`); it is used
//! only inside the kernel compiled with `#[target_feature(enable = "avx2")]`,
//! which runs only where the CPU reports AVX2. (Loops over `[f32; 8]` in
//! that kernel were vectorised by LLVM too, but half-width and with
//! shuffles for every mask, no faster than the portable build.) No fused
//! multiply-add is used, so both kinds round identically and give the same
//! answers on every machine.
//!
//! Comparisons give a lane mask as the low 8 bits of a `u8` (bit i: lane i).

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;
use std::ops::{Add, Mul, Neg, Sub};

/// `[e(0), e(1), e(2)]` for `v3!(|k| e(k))`, written out: a closure
/// would be a function of its own, without the kernel's target features.
macro_rules! v3 {
    (|$k:ident| $e:expr) => {
        [
            {
                let $k = 0usize;
                $e
            },
            {
                let $k = 1usize;
                $e
            },
            {
                let $k = 2usize;
                $e
            },
        ]
    };
}
pub(super) use v3;

/// Lanes per batch.
pub const LANES: usize = 8;

/// Eight f32 values, one per configuration of a batch; `AVX`: operations
/// by AVX intrinsics (only inside the AVX2 kernel).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(32))]
pub struct F8<const AVX: bool = false>(pub [f32; LANES]);

#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn load(v: &[f32; LANES]) -> __m256 {
    // SAFETY: 8 floats, 32-byte aligned by F8's repr; reached only from
    // the AVX2 kernel.
    unsafe { _mm256_load_ps(v.as_ptr()) }
}

#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn store<const A: bool>(v: __m256) -> F8<A> {
    let mut out = F8([0.0; LANES]);
    // SAFETY: as in `load`.
    unsafe { _mm256_store_ps(out.0.as_mut_ptr(), v) };
    out
}

macro_rules! lanewise {
    ($trait:ident, $method:ident, $op:tt, $intrinsic:ident) => {
        impl<const A: bool> $trait for F8<A> {
            type Output = F8<A>;
            #[inline(always)]
            fn $method(self, o: F8<A>) -> F8<A> {
                #[cfg(target_arch = "x86_64")]
                if A {
                    // SAFETY: `A` is only set inside the AVX2 kernel.
                    return store(unsafe { $intrinsic(load(&self.0), load(&o.0)) });
                }
                let mut out = [0.0; LANES];
                for i in 0..LANES {
                    out[i] = self.0[i] $op o.0[i];
                }
                F8(out)
            }
        }
    };
}
lanewise!(Add, add, +, _mm256_add_ps);
lanewise!(Sub, sub, -, _mm256_sub_ps);
lanewise!(Mul, mul, *, _mm256_mul_ps);

impl<const A: bool> Neg for F8<A> {
    type Output = F8<A>;
    #[inline(always)]
    fn neg(self) -> F8<A> {
        F8::ZERO - self
    }
}

impl<const A: bool> F8<A> {
    pub const ZERO: F8<A> = F8([0.0; LANES]);

    #[inline(always)]
    pub fn splat(v: f32) -> F8<A> {
        F8([v; LANES])
    }

    #[inline(always)]
    fn map(self, f: impl Fn(f32) -> f32) -> F8<A> {
        let mut out = [0.0; LANES];
        for i in 0..LANES {
            out[i] = f(self.0[i]);
        }
        F8(out)
    }

    /// Lane-wise maximum (`maxps` semantics: the second operand on NaN).
    #[inline(always)]
    pub fn max(self, o: F8<A>) -> F8<A> {
        #[cfg(target_arch = "x86_64")]
        if A {
            // SAFETY: `A` is only set inside the AVX2 kernel.
            return store(unsafe { _mm256_max_ps(load(&self.0), load(&o.0)) });
        }
        let mut out = [0.0; LANES];
        for i in 0..LANES {
            out[i] = if self.0[i] > o.0[i] {
                self.0[i]
            } else {
                o.0[i]
            };
        }
        F8(out)
    }

    #[inline(always)]
    pub fn abs(self) -> F8<A> {
        self.max(-self)
    }

    #[inline(always)]
    pub fn sqrt(self) -> F8<A> {
        #[cfg(target_arch = "x86_64")]
        if A {
            // SAFETY: `A` is only set inside the AVX2 kernel.
            return store(unsafe { _mm256_sqrt_ps(load(&self.0)) });
        }
        self.map(f32::sqrt)
    }

    /// Lanes where `self < o` (false where either is NaN).
    #[inline(always)]
    pub fn lt(self, o: F8<A>) -> u8 {
        #[cfg(target_arch = "x86_64")]
        if A {
            // SAFETY: `A` is only set inside the AVX2 kernel.
            return unsafe {
                _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(load(&self.0), load(&o.0))) as u8
            };
        }
        let mut m = 0u8;
        for i in 0..LANES {
            m |= ((self.0[i] < o.0[i]) as u8) << i;
        }
        m
    }

    /// `(sin, cos)` per lane, for |x| < 10⁴. Cody–Waite reduction by π/2
    /// and the minimax polynomials of Cephes' `sinf`/`cosf` on [−π/4, π/4]:
    /// within 3·10⁻⁷ of the true values (tested).
    #[inline(always)]
    pub fn sin_cos(self) -> (F8<A>, F8<A>) {
        const DP1: f32 = 1.570_312_5;
        const DP2: f32 = 4.837_513e-4;
        const DP3: f32 = 7.549_79e-8;
        const OFFSET: f32 = 8192.0;
        let mut s = [0.0f32; LANES];
        let mut c = [0.0f32; LANES];
        for i in 0..LANES {
            let x = self.0[i];
            // round(x·2/π) by truncating a positive number (no SSE4.1 needed).
            let k = (x * std::f32::consts::FRAC_2_PI + (OFFSET + 0.5)) as i32 - OFFSET as i32;
            let kf = k as f32;
            let y = ((x - kf * DP1) - kf * DP2) - kf * DP3;
            let z = y * y;
            let sy = y + y * z * (-1.666_665_5e-1 + z * (8.332_161e-3 + z * -1.951_529_6e-4));
            let cy = 1.0 - 0.5 * z
                + z * z * (4.166_664_6e-2 + z * (-1.388_731_6e-3 + z * 2.443_315_7e-5));
            let q = k & 3;
            let (sv, cv) = if q & 1 == 0 { (sy, cy) } else { (cy, sy) };
            s[i] = if q & 2 == 0 { sv } else { -sv };
            c[i] = if (q + 1) & 2 == 0 { cv } else { -cv };
        }
        (F8(s), F8(c))
    }
}

/// `a + b · s` for three-vectors of lanes.
#[inline(always)]
pub fn axpy3<const A: bool>(a: [F8<A>; 3], b: [F8<A>; 3], s: F8<A>) -> [F8<A>; 3] {
    [a[0] + b[0] * s, a[1] + b[1] * s, a[2] + b[2] * s]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sin_cos_is_within_3e_7_of_f64() {
        let mut worst = 0.0f64;
        for i in 0..200_000 {
            let x = -7.0 + 14.0 * i as f64 / 200_000.0;
            let lanes = F8::<false>::splat(x as f32);
            let (s, c) = lanes.sin_cos();
            let xf = x as f32 as f64;
            worst = worst
                .max((s.0[3] as f64 - xf.sin()).abs())
                .max((c.0[5] as f64 - xf.cos()).abs());
        }
        assert!(worst < 3e-7, "worst error {worst}");
    }

    #[test]
    fn masks_name_the_lanes() {
        let a = F8::<false>([0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
        assert_eq!(a.lt(F8::splat(3.0)), 0b0000_0111);
        assert_eq!((-a).abs(), a);
        assert_eq!(a.max(F8::splat(2.5)).0[0], 2.5);
    }
}
