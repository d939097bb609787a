//! The number type of the model's equations and of the metrics stream:
//! `f64` for one run, or [`Lanes<N>`] for N runs of one structure stepped
//! together.
//!
//! The equations of [`crate::model::Model`] and the filters of
//! [`crate::metrics::MetricsStream`] are written once, generic over
//! [`Real`]. A branch that depends on the state becomes a lane [`Mask`] and
//! a [`Real::select`] (with `f64`, a mask is a `bool` and a select an `if`,
//! so the scalar instantiation is the published arithmetic). Every
//! operation of [`Lanes<N>`] is the scalar operation applied lane by lane —
//! the same IEEE additions, products, quotients, square roots, `f64::max`,
//! `f64::min`, `f64::clamp` and `f64::sin_cos` — so each lane's numbers are
//! bit-identical to its scalar run: no fused multiply-add, no vector
//! approximation of a transcendental, no reordered sum. A lane mask holds
//! all ones or all zeros per lane, as a vector comparison leaves it, and a
//! select blends the bits. The compiler turns the lane loops into vector
//! instructions inside the target-feature entry points of
//! [`crate::model::batch`] (AVX-512: 8 doubles a register, AVX2: 4).

use std::fmt::Debug;
use std::ops::{Add, AddAssign, BitAnd, BitOr, Div, Mul, Neg, Not, Sub, SubAssign};

/// A lane mask: which lanes a branch takes.
pub trait Mask: Copy + Debug + PartialEq + BitAnd<Output = Self> + BitOr<Output = Self> + Not<Output = Self> {
    fn splat(b: bool) -> Self;
    /// Whether any lane is set.
    fn any(self) -> bool;
    /// Lane `l`.
    fn lane(self, l: usize) -> bool;
    /// Bit `l` set for each set lane `l`.
    fn bits(self) -> u64;
}

/// The number type of the equations (see the module doc).
pub trait Real:
    Copy
    + Debug
    + PartialEq
    + Default
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    type Mask: Mask;
    /// Runs stepped together.
    const LANES: usize;
    fn splat(x: f64) -> Self;
    /// Lane `l` is `f(l)`.
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self;
    /// Lane `l`.
    fn lane(self, l: usize) -> f64;
    fn gt(self, o: Self) -> Self::Mask;
    fn ge(self, o: Self) -> Self::Mask;
    fn lt(self, o: Self) -> Self::Mask;
    fn le(self, o: Self) -> Self::Mask;
    fn ne(self, o: Self) -> Self::Mask;
    /// `a` where `m` is set, else `b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    fn max(self, o: Self) -> Self;
    fn min(self, o: Self) -> Self;
    fn abs(self) -> Self;
    fn sqrt(self) -> Self;
    fn clamp(self, lo: Self, hi: Self) -> Self;
    /// `f64::sin_cos` on the lanes of `m` (0 elsewhere).
    fn sin_cos_where(self, m: Self::Mask) -> (Self, Self);
    /// Whether each lane is finite and at most `limit` in magnitude.
    fn within(self, limit: f64) -> Self::Mask;

    #[inline(always)]
    fn zero() -> Self {
        Self::splat(0.0)
    }
}

impl Mask for bool {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        b
    }
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn lane(self, _: usize) -> bool {
        self
    }
    #[inline(always)]
    fn bits(self) -> u64 {
        self as u64
    }
}

impl Real for f64 {
    type Mask = bool;
    const LANES: usize = 1;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> f64) -> Self {
        f(0)
    }
    #[inline(always)]
    fn lane(self, _: usize) -> f64 {
        self
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn ge(self, o: Self) -> bool {
        self >= o
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn ne(self, o: Self) -> bool {
        self != o
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        f64::max(self, o)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        f64::min(self, o)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        f64::clamp(self, lo, hi)
    }
    #[inline(always)]
    fn sin_cos_where(self, m: bool) -> (Self, Self) {
        if m {
            f64::sin_cos(self)
        } else {
            (0.0, 0.0)
        }
    }
    #[inline(always)]
    fn within(self, limit: f64) -> bool {
        self.is_finite() && self.abs() <= limit
    }
}

/// N doubles, one per run (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct Lanes<const N: usize>(pub [f64; N]);

/// N lane flags, each all ones (set) or all zeros, as vector units keep
/// a comparison's result: a select is then a bitwise blend, and no flag
/// is packed into or out of bytes. The lanes are private, so that no
/// other pattern can be built ([`LaneMask::from_bools`], the comparisons
/// and the mask operations make only these two).
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C, align(64))]
pub struct LaneMask<const N: usize>([u64; N]);

impl<const N: usize> LaneMask<N> {
    /// The mask of these flags.
    pub fn from_bools(b: [bool; N]) -> Self {
        Self(each(|l| flag(b[l])))
    }
}

/// A lane flag: all ones for `true`.
#[inline(always)]
fn flag(b: bool) -> u64 {
    (b as u64).wrapping_neg()
}

impl<const N: usize> Default for Lanes<N> {
    #[inline(always)]
    fn default() -> Self {
        Self([0.0; N])
    }
}

impl<const N: usize> Default for LaneMask<N> {
    #[inline(always)]
    fn default() -> Self {
        Self([0; N])
    }
}

/// `out[l] = f(l)` for every lane.
#[inline(always)]
fn each<T: Copy + Default, const N: usize>(mut f: impl FnMut(usize) -> T) -> [T; N] {
    let mut out = [T::default(); N];
    for (l, o) in out.iter_mut().enumerate() {
        *o = f(l);
    }
    out
}

macro_rules! lane_binary {
    ($($tr:ident $f:ident $op:tt),*) => {$(
        impl<const N: usize> $tr for Lanes<N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                Self(each(|l| self.0[l] $op o.0[l]))
            }
        }
        impl<const N: usize> $tr<f64> for Lanes<N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: f64) -> Self {
                Self(each(|l| self.0[l] $op o))
            }
        }
    )*};
}
lane_binary!(Add add +, Sub sub -, Mul mul *, Div div /);

impl<const N: usize> Neg for Lanes<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self(each(|l| -self.0[l]))
    }
}

impl<const N: usize> AddAssign for Lanes<N> {
    #[inline(always)]
    fn add_assign(&mut self, o: Self) {
        *self = *self + o;
    }
}

impl<const N: usize> SubAssign for Lanes<N> {
    #[inline(always)]
    fn sub_assign(&mut self, o: Self) {
        *self = *self - o;
    }
}

macro_rules! mask_binary {
    ($($tr:ident $f:ident $op:tt),*) => {$(
        impl<const N: usize> $tr for LaneMask<N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                Self(each(|l| self.0[l] $op o.0[l]))
            }
        }
    )*};
}
mask_binary!(BitAnd bitand &, BitOr bitor |);

impl<const N: usize> Not for LaneMask<N> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        Self(each(|l| !self.0[l]))
    }
}

impl<const N: usize> Mask for LaneMask<N> {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        Self([flag(b); N])
    }
    #[inline(always)]
    fn any(self) -> bool {
        self.0.iter().fold(0, |a, b| a | b) != 0
    }
    #[inline(always)]
    fn lane(self, l: usize) -> bool {
        self.0[l] != 0
    }
    #[inline(always)]
    fn bits(self) -> u64 {
        const { assert!(N <= 64, "a lane's bit in a u64: at most 64 lanes") };
        let mut b = 0;
        for l in 0..N {
            b |= (self.0[l] & 1) << l;
        }
        b
    }
}

impl<const N: usize> Real for Lanes<N> {
    type Mask = LaneMask<N>;
    const LANES: usize = N;
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Self([x; N])
    }
    #[inline(always)]
    fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        Self(each(f))
    }
    #[inline(always)]
    fn lane(self, l: usize) -> f64 {
        self.0[l]
    }
    #[inline(always)]
    fn gt(self, o: Self) -> LaneMask<N> {
        LaneMask(each(|l| flag(self.0[l] > o.0[l])))
    }
    #[inline(always)]
    fn ge(self, o: Self) -> LaneMask<N> {
        LaneMask(each(|l| flag(self.0[l] >= o.0[l])))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> LaneMask<N> {
        LaneMask(each(|l| flag(self.0[l] < o.0[l])))
    }
    #[inline(always)]
    fn le(self, o: Self) -> LaneMask<N> {
        LaneMask(each(|l| flag(self.0[l] <= o.0[l])))
    }
    #[inline(always)]
    fn ne(self, o: Self) -> LaneMask<N> {
        LaneMask(each(|l| flag(self.0[l] != o.0[l])))
    }
    #[inline(always)]
    fn select(m: LaneMask<N>, a: Self, b: Self) -> Self {
        // the bits of `a` where the flag is set, of `b` elsewhere
        Self(each(|l| {
            f64::from_bits((a.0[l].to_bits() & m.0[l]) | (b.0[l].to_bits() & !m.0[l]))
        }))
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        Self(each(|l| self.0[l].max(o.0[l])))
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        Self(each(|l| self.0[l].min(o.0[l])))
    }
    #[inline(always)]
    fn abs(self) -> Self {
        Self(each(|l| self.0[l].abs()))
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        Self(each(|l| self.0[l].sqrt()))
    }
    #[inline(always)]
    fn clamp(self, lo: Self, hi: Self) -> Self {
        Self(each(|l| self.0[l].clamp(lo.0[l], hi.0[l])))
    }
    #[inline(always)]
    fn sin_cos_where(self, m: LaneMask<N>) -> (Self, Self) {
        let (mut s, mut c) = ([0.0; N], [0.0; N]);
        for l in 0..N {
            if m.0[l] != 0 {
                (s[l], c[l]) = self.0[l].sin_cos();
            }
        }
        (Self(s), Self(c))
    }
    #[inline(always)]
    fn within(self, limit: f64) -> LaneMask<N> {
        LaneMask(each(|l| flag(self.0[l].is_finite() && self.0[l].abs() <= limit)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each lane of every operation is the scalar operation, bit for bit,
    /// including NaN, infinities and signed zeros.
    #[test]
    fn lanes_are_the_scalar_operations() {
        let xs = [1.5, -0.0, f64::NAN, f64::INFINITY, -3.25e-300, 7.0];
        let ys = [0.1, 0.0, 2.0, -1.0, f64::NAN, -7.0];
        let (a, b) = (Lanes(xs), Lanes(ys));
        let same = |v: Lanes<6>, f: &dyn Fn(f64, f64) -> f64| {
            for l in 0..6 {
                assert_eq!(v.0[l].to_bits(), f(xs[l], ys[l]).to_bits(), "lane {l}");
            }
        };
        same(a + b, &|x, y| x + y);
        same(a - b, &|x, y| x - y);
        same(a * b, &|x, y| x * y);
        same(a / b, &|x, y| x / y);
        same(a * 0.3, &|x, _| x * 0.3);
        same(-a, &|x, _| -x);
        same(a.max(b), &|x, y| x.max(y));
        same(a.min(b), &|x, y| x.min(y));
        same(a.abs(), &|x, _| x.abs());
        same(a.sqrt(), &|x, _| x.sqrt());
        same(a.clamp(Lanes::splat(-1.0), Lanes::splat(2.0)), &|x, _| {
            x.clamp(-1.0, 2.0)
        });
        let m = a.gt(b);
        for l in 0..6 {
            assert_eq!(m.lane(l), xs[l] > ys[l]);
            assert_eq!(m.0[l], if xs[l] > ys[l] { u64::MAX } else { 0 });
            assert_eq!(a.within(1e6).lane(l), xs[l].within(1e6));
        }
        same(Lanes::select(m, a, b), &|x, y| if x > y { x } else { y });
        let (s, c) = a.sin_cos_where(LaneMask::from_bools([true, true, true, false, true, true]));
        for l in 0..6 {
            let (s0, c0) = if l == 3 { (0.0, 0.0) } else { xs[l].sin_cos() };
            assert_eq!((s.0[l].to_bits(), c.0[l].to_bits()), (s0.to_bits(), c0.to_bits()));
        }
        assert!(LaneMask::from_bools([false, true]).any() && !LaneMask::from_bools([false, false]).any());
        let (p, q) = (
            LaneMask::from_bools([true, true, false]),
            LaneMask::from_bools([true, false, false]),
        );
        assert_eq!(p & q, q);
        assert_eq!(p | q, p);
        assert_eq!(!p, LaneMask::from_bools([false, false, true]));
        assert_eq!((p.bits(), q.bits(), (!p).bits()), (0b011, 0b001, 0b100));
        assert_eq!((true.bits(), false.bits()), (1, 0));
    }
}
