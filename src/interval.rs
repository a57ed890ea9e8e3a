//! Closed intervals of reals with outward rounding: the arithmetic of the certified
//! workspace ([`crate::certify`]).
//!
//! An [`Interval`] `[lo, hi]` stands for every real between its ends. Each operation
//! returns an interval that contains the exact result of the operation applied to every
//! pair of reals of its operands (the *enclosure property*). IEEE 754 rounds the four
//! operations and the square root to nearest, so the computed end is within half an
//! ulp of the exact one; moving it one ulp outwards (towards -inf for `lo`, +inf for
//! `hi`) makes the enclosure hold in floating point, at the cost of at most one ulp per
//! operation. This is the directed rounding of interval analysis (Moore, Kearfott and
//! Cloud, *Introduction to Interval Analysis*, SIAM 2009) without switching the FPU's
//! rounding mode.
//!
//! An expression evaluated in intervals encloses the range of the expression over the
//! boxes of its variables (the fundamental theorem of interval arithmetic), but a
//! variable that occurs twice is treated as two independent variables: the enclosure
//! can be wider than the range (the dependency effect), never narrower.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// The next float towards +inf (`f64::next_up`, which needs Rust 1.86).
fn up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        return x;
    }
    if x == 0.0 {
        return f64::from_bits(1);
    }
    let b = x.to_bits();
    f64::from_bits(if x > 0.0 { b + 1 } else { b - 1 })
}

/// The next float towards -inf.
fn down(x: f64) -> f64 {
    -up(-x)
}

/// A closed interval `[lo, hi]` of reals, `lo <= hi`, both finite or infinite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    /// The lower end.
    pub lo: f64,
    /// The upper end.
    pub hi: f64,
}

impl Interval {
    /// The interval `[lo, hi]`. NB: the ends are taken as given (no rounding): they
    /// are the reals they denote.
    pub fn new(lo: f64, hi: f64) -> Self {
        debug_assert!(lo <= hi, "[{lo}, {hi}]");
        Interval { lo, hi }
    }

    /// The degenerate interval `[x, x]`.
    pub fn point(x: f64) -> Self {
        Interval { lo: x, hi: x }
    }

    /// The rounded result `[lo, hi]` moved one ulp outwards.
    fn outward(lo: f64, hi: f64) -> Self {
        Interval {
            lo: down(lo),
            hi: up(hi),
        }
    }

    /// Whether both ends are finite (no overflow, no NaN).
    pub fn is_finite(self) -> bool {
        self.lo.is_finite() && self.hi.is_finite()
    }

    /// Whether `x` lies in the interval.
    pub fn contains(self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// The midpoint (rounded; inside the interval).
    pub fn mid(self) -> f64 {
        (0.5 * self.lo + 0.5 * self.hi).clamp(self.lo, self.hi)
    }

    /// The width `hi - lo` (rounded up).
    pub fn width(self) -> f64 {
        up(self.hi - self.lo)
    }

    /// The magnitude `max |x|` over the interval.
    pub fn mag(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }

    /// The interval cut to `[lo, hi]`, for a quantity known to lie there (a component
    /// of a unit vector in `[-1, 1]`): both contain the quantity, so their intersection
    /// does. NB: an empty intersection (which only a wrong premise gives) is returned
    /// as the point nearest to it.
    pub fn clamp_to(self, lo: f64, hi: f64) -> Interval {
        let (a, b) = (self.lo.max(lo), self.hi.min(hi));
        if a <= b {
            Interval { lo: a, hi: b }
        } else {
            Interval::point(if self.hi < lo { lo } else { hi })
        }
    }

    /// The smallest interval holding both.
    pub fn hull(self, other: Interval) -> Interval {
        Interval {
            lo: self.lo.min(other.lo),
            hi: self.hi.max(other.hi),
        }
    }

    /// `{x^2}`: tighter than `self * self`, which treats the two factors as independent
    /// (and could give a negative lower end).
    pub fn sqr(self) -> Interval {
        let (a, b) = (self.lo.abs(), self.hi.abs());
        if self.lo <= 0.0 && self.hi >= 0.0 {
            Interval::new(0.0, up(a.max(b) * a.max(b)))
        } else {
            let (m, n) = (a.min(b), a.max(b));
            Interval::new(down(m * m).max(0.0), up(n * n))
        }
    }

    /// `{sqrt x}` when every element is >= 0; `None` when the interval reaches below 0
    /// (where the root is undefined).
    pub fn sqrt(self) -> Option<Interval> {
        if self.lo < 0.0 {
            return None;
        }
        Some(Interval::new(
            down(self.lo.sqrt()).max(0.0),
            up(self.hi.sqrt()),
        ))
    }

    /// `{|x|}`.
    pub fn abs(self) -> Interval {
        if self.lo >= 0.0 {
            self
        } else if self.hi <= 0.0 {
            -self
        } else {
            Interval::new(0.0, self.mag())
        }
    }

    /// `{1 / x}` when 0 is outside the interval; `None` otherwise.
    pub fn recip(self) -> Option<Interval> {
        if self.lo > 0.0 || self.hi < 0.0 {
            Some(Interval::outward(1.0 / self.hi, 1.0 / self.lo))
        } else {
            None
        }
    }

    /// `{x / y}` when 0 is outside `y`; `None` otherwise.
    pub fn checked_div(self, y: Interval) -> Option<Interval> {
        if !(y.lo > 0.0 || y.hi < 0.0) {
            return None;
        }
        let q = [
            self.lo / y.lo,
            self.lo / y.hi,
            self.hi / y.lo,
            self.hi / y.hi,
        ];
        Some(Interval::outward(
            q.iter().copied().fold(f64::INFINITY, f64::min),
            q.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ))
    }

    /// `{max(a x, b x)}` for reals `a <= b`: the support of `[a, b] x` (a convex,
    /// piecewise-linear function of `x` with its kink at 0), exactly up to rounding.
    pub fn max_scaled(self, a: f64, b: f64) -> Interval {
        debug_assert!(a <= b);
        let f = |x: f64| (a * x).max(b * x);
        let (fl, fh) = (f(self.lo), f(self.hi));
        let mut lo = fl.min(fh);
        if self.contains(0.0) {
            lo = lo.min(0.0);
        }
        Interval::outward(lo, fl.max(fh))
    }
}

impl Neg for Interval {
    type Output = Interval;
    fn neg(self) -> Interval {
        Interval {
            lo: -self.hi,
            hi: -self.lo,
        }
    }
}

impl Add for Interval {
    type Output = Interval;
    fn add(self, y: Interval) -> Interval {
        Interval::outward(self.lo + y.lo, self.hi + y.hi)
    }
}

impl Sub for Interval {
    type Output = Interval;
    fn sub(self, y: Interval) -> Interval {
        Interval::outward(self.lo - y.hi, self.hi - y.lo)
    }
}

impl Mul for Interval {
    type Output = Interval;
    fn mul(self, y: Interval) -> Interval {
        let p = [
            self.lo * y.lo,
            self.lo * y.hi,
            self.hi * y.lo,
            self.hi * y.hi,
        ];
        // NB: 0 * inf is NaN; min/max skip a NaN, and is_finite catches what is left.
        Interval::outward(
            p.iter().copied().fold(f64::INFINITY, f64::min),
            p.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        )
    }
}

impl Add<f64> for Interval {
    type Output = Interval;
    fn add(self, y: f64) -> Interval {
        self + Interval::point(y)
    }
}

impl Sub<f64> for Interval {
    type Output = Interval;
    fn sub(self, y: f64) -> Interval {
        self - Interval::point(y)
    }
}

impl Mul<f64> for Interval {
    type Output = Interval;
    fn mul(self, y: f64) -> Interval {
        self * Interval::point(y)
    }
}

impl Div<f64> for Interval {
    type Output = Option<Interval>;
    fn div(self, y: f64) -> Option<Interval> {
        self.checked_div(Interval::point(y))
    }
}

/// What [`crate::certify`]'s kinematics needs of a number: the ring operations,
/// with reals too, and the partial operations of intervals. [`Interval`] encloses
/// values; [`Dual`] encloses values and their gradients.
pub trait Enclosure:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
{
    /// `{x^2}`.
    fn sqr(self) -> Self;
    /// `{sqrt x}`, `None` where undefined (or, for a gradient, not differentiable).
    fn sqrt(self) -> Option<Self>;
    /// `{x / y}`, `None` when `y` may be 0.
    fn checked_div(self, y: Self) -> Option<Self>;
    /// The value cut to `[lo, hi]`, for a quantity known to lie there.
    fn clamp_to(self, lo: f64, hi: f64) -> Self;
    /// The enclosure of the value.
    fn value(self) -> Interval;
}

impl Enclosure for Interval {
    fn sqr(self) -> Self {
        Interval::sqr(self)
    }
    fn sqrt(self) -> Option<Self> {
        Interval::sqrt(self)
    }
    fn checked_div(self, y: Self) -> Option<Self> {
        Interval::checked_div(self, y)
    }
    fn clamp_to(self, lo: f64, hi: f64) -> Self {
        Interval::clamp_to(self, lo, hi)
    }
    fn value(self) -> Interval {
        self
    }
}

/// A function of a 3-vector over a box, enclosed with its gradient (forward-mode
/// automatic differentiation in interval arithmetic): `v` holds `f(x)` and `g[a]`
/// holds `df/dx_a` for every `x` of the box where `f` is differentiable. Every
/// operation refuses (`None`) where the derivative may not exist, so a finished
/// [`Dual`] encloses the gradient over the whole box; the mean-value theorem then
/// gives `f(x) in f(x0) + sum_a g[a] (x_a - x0_a)` for `x`, `x0` in the box (the
/// centred form; Moore, Kearfott and Cloud 2009, 6.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dual {
    /// The value.
    pub v: Interval,
    /// The partial derivatives.
    pub g: [Interval; 3],
}

impl Dual {
    /// The coordinate `a` of the box `x`: the value `x[a]` and the gradient `e_a`.
    pub fn coordinate(x: &IVec3, a: usize) -> Dual {
        let mut g = [Interval::point(0.0); 3];
        g[a] = Interval::point(1.0);
        Dual { v: x[a], g }
    }
}

impl Neg for Dual {
    type Output = Dual;
    fn neg(self) -> Dual {
        Dual {
            v: -self.v,
            g: self.g.map(|g| -g),
        }
    }
}

impl Add for Dual {
    type Output = Dual;
    fn add(self, y: Dual) -> Dual {
        Dual {
            v: self.v + y.v,
            g: [0, 1, 2].map(|a| self.g[a] + y.g[a]),
        }
    }
}

impl Sub for Dual {
    type Output = Dual;
    fn sub(self, y: Dual) -> Dual {
        Dual {
            v: self.v - y.v,
            g: [0, 1, 2].map(|a| self.g[a] - y.g[a]),
        }
    }
}

impl Mul for Dual {
    type Output = Dual;
    // NB: the product rule adds two products.
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn mul(self, y: Dual) -> Dual {
        Dual {
            v: self.v * y.v,
            g: [0, 1, 2].map(|a| self.g[a] * y.v + self.v * y.g[a]),
        }
    }
}

impl Add<f64> for Dual {
    type Output = Dual;
    fn add(self, y: f64) -> Dual {
        Dual {
            v: self.v + y,
            g: self.g,
        }
    }
}

impl Sub<f64> for Dual {
    type Output = Dual;
    fn sub(self, y: f64) -> Dual {
        Dual {
            v: self.v - y,
            g: self.g,
        }
    }
}

impl Mul<f64> for Dual {
    type Output = Dual;
    fn mul(self, y: f64) -> Dual {
        Dual {
            v: self.v * y,
            g: self.g.map(|g| g * y),
        }
    }
}

impl Enclosure for Dual {
    fn sqr(self) -> Self {
        let twice = self.v * 2.0;
        Dual {
            v: self.v.sqr(),
            g: self.g.map(|g| g * twice),
        }
    }
    fn sqrt(self) -> Option<Self> {
        let v = self.v.sqrt()?;
        // NB: the root is not differentiable at 0.
        let twice = v * 2.0;
        let mut g = self.g;
        for x in &mut g {
            *x = x.checked_div(twice)?;
        }
        Some(Dual { v, g })
    }
    fn checked_div(self, y: Self) -> Option<Self> {
        let v = self.v.checked_div(y.v)?;
        let mut g = [Interval::point(0.0); 3];
        for (ga, (sa, ya)) in g.iter_mut().zip(self.g.iter().zip(&y.g)) {
            *ga = (*sa - v * *ya).checked_div(y.v)?;
        }
        Some(Dual { v, g })
    }
    fn clamp_to(self, lo: f64, hi: f64) -> Self {
        // NB: the quantity is the same function; only its value's enclosure narrows.
        Dual {
            v: self.v.clamp_to(lo, hi),
            g: self.g,
        }
    }
    fn value(self) -> Interval {
        self.v
    }
}

/// A 3-vector of intervals.
pub type IVec3 = [Interval; 3];

/// `a . b` of an interval vector and a real one.
pub fn dot_real(a: &IVec3, b: &[f64; 3]) -> Interval {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a x b` of a real vector and an interval one.
pub fn cross_real(a: &[f64; 3], b: &IVec3) -> IVec3 {
    [
        b[2] * a[1] - b[1] * a[2],
        b[0] * a[2] - b[2] * a[0],
        b[1] * a[0] - b[0] * a[1],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::SplitMix64;

    /// A random interval of ends in [-s, s], and a random point of it.
    fn draw(rng: &mut SplitMix64, s: f64) -> (Interval, f64) {
        let a = s * (2.0 * rng.uniform() - 1.0);
        let b = s * (2.0 * rng.uniform() - 1.0);
        let x = Interval::new(a.min(b), a.max(b));
        let t = rng.uniform();
        let p = (x.lo + t * (x.hi - x.lo)).clamp(x.lo, x.hi);
        (x, p)
    }

    #[test]
    fn next_floats_step_one_ulp() {
        assert_eq!(up(1.0), 1.0 + f64::EPSILON);
        assert_eq!(down(1.0), 1.0 - f64::EPSILON / 2.0);
        assert!(up(0.0) > 0.0 && down(0.0) < 0.0);
        assert_eq!(up(-1.0), -(1.0 - f64::EPSILON / 2.0));
        assert_eq!(up(f64::MAX), f64::INFINITY);
    }

    #[test]
    fn operations_enclose_every_pair_of_points() {
        let mut rng = SplitMix64::new(7);
        for k in 0..20_000 {
            let s = [1e-3, 1.0, 1e3][k % 3];
            let (x, p) = draw(&mut rng, s);
            let (y, q) = draw(&mut rng, s);
            assert!((x + y).contains(p + q), "{x:?} + {y:?}");
            assert!((x - y).contains(p - q), "{x:?} - {y:?}");
            assert!((x * y).contains(p * q), "{x:?} * {y:?}");
            assert!((-x).contains(-p));
            assert!(x.sqr().contains(p * p), "{x:?}^2");
            assert!(x.abs().contains(p.abs()));
            if let Some(d) = x.checked_div(y) {
                assert!(d.contains(p / q), "{x:?} / {y:?}");
            } else {
                assert!(y.contains(0.0));
            }
            if let Some(r) = x.recip() {
                assert!(r.contains(1.0 / p));
            }
            match x.sqrt() {
                Some(r) => assert!(r.contains(p.sqrt()), "sqrt {x:?}"),
                None => assert!(x.lo < 0.0),
            }
            let (a, b) = (-rng.uniform(), 2.0 * rng.uniform());
            assert!(x.max_scaled(a, b).contains((a * p).max(b * p)));
            let (a, b) = (0.5 * rng.uniform(), 0.5 + rng.uniform());
            assert!(x.max_scaled(a, b).contains((a * p).max(b * p)));
        }
    }

    /// The ends a single operation gives are sharp up to the ulps of outward rounding:
    /// the range of `x * y` over its operands' ends.
    #[test]
    fn products_are_sharp() {
        let x = Interval::new(-2.0, 3.0);
        let y = Interval::new(-5.0, 4.0);
        let p = x * y;
        assert!(p.lo <= -15.0 && p.lo > -15.0 - 1e-13);
        assert!(p.hi >= 12.0 && p.hi < 12.0 + 1e-13);
        let q = Interval::new(-3.0, 2.0).sqr();
        assert_eq!(q.lo, 0.0);
        assert!(q.hi >= 9.0 && q.hi < 9.0 + 1e-13);
    }

    /// Exact results move outwards: `0.1 + 0.2` in floating point is not the real sum
    /// of the reals 0.1 and 0.2 denote, and the interval holds both neighbours.
    #[test]
    fn rounding_is_outward() {
        let s = Interval::point(0.1) + Interval::point(0.2);
        assert!(s.lo < 0.1 + 0.2 && s.hi >= 0.1 + 0.2);
        let third = Interval::point(1.0)
            .checked_div(Interval::point(3.0))
            .unwrap();
        assert!(third.lo < 1.0 / 3.0 && third.hi > 1.0 / 3.0);
        assert!((third * 3.0).contains(1.0));
    }

    #[test]
    fn undefined_operations_are_refused() {
        assert!(Interval::new(-1.0, 1.0).recip().is_none());
        assert!(Interval::new(-1e-30, 1.0).sqrt().is_none());
        assert!(Interval::new(1.0, 2.0)
            .checked_div(Interval::new(0.0, 1.0))
            .is_none());
    }

    #[test]
    fn vector_products_enclose_points() {
        let mut rng = SplitMix64::new(11);
        for _ in 0..5_000 {
            let mut v = [Interval::point(0.0); 3];
            let mut p = [0.0; 3];
            for a in 0..3 {
                (v[a], p[a]) = draw(&mut rng, 2.0);
            }
            let r = [
                rng.uniform() - 0.5,
                rng.uniform() - 0.5,
                rng.uniform() - 0.5,
            ];
            let d = dot_real(&v, &r);
            assert!(d.contains(p[0] * r[0] + p[1] * r[1] + p[2] * r[2]));
            let c = cross_real(&r, &v);
            let exact = nalgebra::Vector3::from(r).cross(&nalgebra::Vector3::from(p));
            for a in 0..3 {
                assert!(c[a].contains(exact[a]), "{a}: {c:?} {exact:?}");
            }
        }
    }
}
