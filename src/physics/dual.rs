//! Forward-mode automatic differentiation: the force path is generic over a [`Scalar`], so
//! the same code evaluates the loads on `f64` (the FMU's outputs) and on [`Dual`] numbers
//! (the outputs and their derivative along one input direction: the tangent stiffness and
//! damping of the directional derivatives).
//!
//! Rules that keep the two evaluations consistent:
//! - every `Dual` operation computes its `re` part with exactly the `f64` operation the `f64`
//!   path performs, so a `Dual` evaluation's `re` parts equal the `f64` results bit for bit;
//! - every branch (`abs`, `max`, `min`, `clamp`, comparisons in the force laws) is decided on
//!   `re()`, so the derivative is the one of the branch the value takes (one-sided on a kink);
//! - the `f64` implementation is the plain `f64` operation, `#[inline]`: monomorphised, it is
//!   the code the force laws had before they were generic.
//!
//! nalgebra's `Vector3<S>` works for any `S: Scalar` for +, -, negation, scaling and `cross`
//! (these need only the `Closed*Assign` operator traits). `dot`, matrix products, `norm` and
//! `Rotation3` need num-traits' `Zero`/`One` or `RealField`, so the core uses [`dot`],
//! [`mat_vec`] and [`mat_t_vec`] from here instead, written to perform the same floating-point
//! operations in the same order as nalgebra's for `f64`.

use nalgebra::{Matrix3, Vector3};
use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// A real number the force laws can be evaluated on: `f64`, or a [`Dual`] number.
///
/// Arithmetic with `Self` and with `f64` on the right. A constant on the left of `-` or `/`
/// is written `S::from_f64(c) - x`.
pub trait Scalar:
    Copy
    + Debug
    + PartialEq
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// The value (the real part).
    fn re(self) -> f64;
    /// A constant (zero derivative).
    fn from_f64(x: f64) -> Self;
    fn sqrt(self) -> Self;
    fn sin_cos(self) -> (Self, Self);
    /// atan2(self, x), self being y.
    fn atan2(self, x: Self) -> Self;
    /// |self|, the sign decided on `re()`.
    fn abs(self) -> Self;
    /// `f64::max` on the values; the derivative is the chosen argument's.
    fn max(self, other: Self) -> Self;
    /// `f64::min` on the values; the derivative is the chosen argument's.
    fn min(self, other: Self) -> Self;
    /// `f64::clamp` on the value; a clamped result is a constant.
    fn clamp(self, lo: f64, hi: f64) -> Self;
    /// g(self) from its value g and slope dg/dx at self's value (the chain rule on a dual).
    fn along(self, value: f64, slope: f64) -> Self;

    #[inline]
    fn zero() -> Self {
        Self::from_f64(0.0)
    }
}

impl Scalar for f64 {
    #[inline]
    fn re(self) -> f64 {
        self
    }
    #[inline]
    fn from_f64(x: f64) -> Self {
        x
    }
    #[inline]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    // Trigonometry from the pure-Rust libm, not the platform's (glibc and the Windows C
    // runtime differ in the last place): the same bits on every platform.
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        libm::sincos(self)
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        libm::atan2(self, x)
    }
    #[inline]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline]
    fn max(self, other: Self) -> Self {
        f64::max(self, other)
    }
    #[inline]
    fn min(self, other: Self) -> Self {
        f64::min(self, other)
    }
    #[inline]
    fn clamp(self, lo: f64, hi: f64) -> Self {
        f64::clamp(self, lo, hi)
    }
    #[inline]
    fn along(self, value: f64, _slope: f64) -> Self {
        value
    }
}

/// A dual number re + eps ε (ε² = 0): a value and its derivative along one direction.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Dual {
    pub re: f64,
    pub eps: f64,
}

impl Dual {
    #[inline]
    pub const fn new(re: f64, eps: f64) -> Dual {
        Dual { re, eps }
    }

    /// The derivative part.
    #[inline]
    pub fn eps(self) -> f64 {
        self.eps
    }
}

impl Scalar for Dual {
    #[inline]
    fn re(self) -> f64 {
        self.re
    }
    #[inline]
    fn from_f64(x: f64) -> Self {
        Dual { re: x, eps: 0.0 }
    }
    #[inline]
    fn sqrt(self) -> Self {
        let r = self.re.sqrt();
        Dual { re: r, eps: self.eps / (2.0 * r) }
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = Scalar::sin_cos(self.re);
        (Dual { re: s, eps: c * self.eps }, Dual { re: c, eps: -s * self.eps })
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        let y = self;
        Dual { re: Scalar::atan2(y.re, x.re), eps: (x.re * y.eps - y.re * x.eps) / (x.re * x.re + y.re * y.re) }
    }
    #[inline]
    fn abs(self) -> Self {
        // Like f64::abs, which clears the sign bit (so -0.0 gives +0.0).
        if self.re.is_sign_negative() {
            -self
        } else {
            self
        }
    }
    #[inline]
    fn max(self, other: Self) -> Self {
        // f64::max: the larger value; a NaN argument yields the other one.
        if other.re > self.re || self.re.is_nan() {
            other
        } else {
            self
        }
    }
    #[inline]
    fn min(self, other: Self) -> Self {
        if other.re < self.re || self.re.is_nan() {
            other
        } else {
            self
        }
    }
    #[inline]
    fn along(self, value: f64, slope: f64) -> Self {
        Dual::new(value, self.eps * slope)
    }
    #[inline]
    fn clamp(self, lo: f64, hi: f64) -> Self {
        debug_assert!(lo <= hi, "clamp: lo > hi");
        if self.re < lo {
            Dual::from_f64(lo)
        } else if self.re > hi {
            Dual::from_f64(hi)
        } else {
            self
        }
    }
}

impl Add for Dual {
    type Output = Dual;
    #[inline]
    fn add(self, o: Dual) -> Dual {
        Dual { re: self.re + o.re, eps: self.eps + o.eps }
    }
}

impl Sub for Dual {
    type Output = Dual;
    #[inline]
    fn sub(self, o: Dual) -> Dual {
        Dual { re: self.re - o.re, eps: self.eps - o.eps }
    }
}

impl Mul for Dual {
    type Output = Dual;
    #[inline]
    fn mul(self, o: Dual) -> Dual {
        Dual { re: self.re * o.re, eps: self.re * o.eps + self.eps * o.re }
    }
}

impl Div for Dual {
    type Output = Dual;
    #[inline]
    fn div(self, o: Dual) -> Dual {
        let q = self.re / o.re;
        Dual { re: q, eps: (self.eps - q * o.eps) / o.re }
    }
}

impl Neg for Dual {
    type Output = Dual;
    #[inline]
    fn neg(self) -> Dual {
        Dual { re: -self.re, eps: -self.eps }
    }
}

impl Add<f64> for Dual {
    type Output = Dual;
    #[inline]
    fn add(self, c: f64) -> Dual {
        Dual { re: self.re + c, eps: self.eps }
    }
}

impl Sub<f64> for Dual {
    type Output = Dual;
    #[inline]
    fn sub(self, c: f64) -> Dual {
        Dual { re: self.re - c, eps: self.eps }
    }
}

impl Mul<f64> for Dual {
    type Output = Dual;
    #[inline]
    fn mul(self, c: f64) -> Dual {
        Dual { re: self.re * c, eps: self.eps * c }
    }
}

impl Div<f64> for Dual {
    type Output = Dual;
    #[inline]
    fn div(self, c: f64) -> Dual {
        Dual { re: self.re / c, eps: self.eps / c }
    }
}

macro_rules! assign_ops {
    ($($trait:ident $method:ident $op:tt),*) => {$(
        impl $trait for Dual {
            #[inline]
            fn $method(&mut self, o: Dual) {
                *self = *self $op o;
            }
        }
    )*};
}
assign_ops!(AddAssign add_assign +, SubAssign sub_assign -, MulAssign mul_assign *, DivAssign div_assign /);

/// a . b, as nalgebra computes it for 3-vectors: (a_x b_x + a_y b_y) + a_z b_z.
#[inline]
pub fn dot<S: Scalar>(a: &Vector3<S>, b: &Vector3<S>) -> S {
    a.x * b.x + a.y * b.y + a.z * b.z
}

/// The zero vector.
#[inline]
pub fn zeros<S: Scalar>() -> Vector3<S> {
    Vector3::new(S::zero(), S::zero(), S::zero())
}

/// A constant vector.
#[inline]
pub fn lift_vector<S: Scalar>(v: &Vector3<f64>) -> Vector3<S> {
    Vector3::new(S::from_f64(v.x), S::from_f64(v.y), S::from_f64(v.z))
}

/// m v for a constant vector v, in nalgebra's order: row i = (m_i0 v_0 + m_i1 v_1) + m_i2 v_2.
#[inline]
pub fn mat_vec<S: Scalar>(m: &Matrix3<S>, v: &Vector3<f64>) -> Vector3<S> {
    let row = |i: usize| m[(i, 0)] * v.x + m[(i, 1)] * v.y + m[(i, 2)] * v.z;
    Vector3::new(row(0), row(1), row(2))
}

/// m^T v, in nalgebra's order for `m.transpose() * v`: (m_0i v_0 + m_1i v_1) + m_2i v_2.
#[inline]
pub fn mat_t_vec<S: Scalar>(m: &Matrix3<S>, v: &Vector3<S>) -> Vector3<S> {
    let col = |i: usize| m[(0, i)] * v.x + m[(1, i)] * v.y + m[(2, i)] * v.z;
    Vector3::new(col(0), col(1), col(2))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// d/dt f(x + t) by central differences.
    fn fd(f: impl Fn(f64) -> f64, x: f64) -> f64 {
        let h = 1e-6 * x.abs().max(1.0);
        (f(x + h) - f(x - h)) / (2.0 * h)
    }

    #[test]
    fn elementary_derivatives() {
        let x = Dual::new(0.7, 1.0);
        let y = Dual::new(-1.3, 0.0);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-8 * b.abs().max(1.0);
        assert!(close((x * x).eps, 1.4));
        assert!(close((y / x).eps, fd(|t| -1.3 / t, 0.7)));
        assert!(close((x / 3.0).eps, 1.0 / 3.0));
        assert!(close(x.sqrt().eps, fd(f64::sqrt, 0.7)));
        let (s, c) = x.sin_cos();
        assert!(close(s.eps, 0.7f64.cos()) && close(c.eps, -(0.7f64.sin())));
        assert!(close(Scalar::atan2(y, x).eps, fd(|t| (-1.3f64).atan2(t), 0.7)));
        assert!(close(Scalar::atan2(x, y).eps, fd(|t| t.atan2(-1.3), 0.7)));
        assert_eq!((-x).abs(), x);
        assert_eq!(Scalar::abs(Dual::new(-0.0, 1.0)).re.to_bits(), 0.0f64.to_bits());
        assert_eq!(x.max(y), x);
        assert_eq!(x.min(y), y);
        assert_eq!(Scalar::clamp(x, -0.5, 0.5), Dual::new(0.5, 0.0));
        assert_eq!(Scalar::clamp(x, -1.0, 1.0), x);
    }

    #[test]
    fn vector_helpers_match_nalgebra_bit_for_bit() {
        let mut rng = crate::physics::test_rng::Rng::new(3);
        for _ in 0..1000 {
            let m = Matrix3::from_fn(|_, _| rng.uniform(-20.0, 20.0));
            let v = Vector3::new(rng.uniform(-20.0, 20.0), rng.uniform(-20.0, 20.0), rng.uniform(-1.0, 1.0));
            let w = Vector3::new(rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0), rng.uniform(-2.0, 2.0));
            assert_eq!(mat_vec(&m, &v), m * v);
            assert_eq!(mat_t_vec(&m, &v), m.transpose() * v);
            assert_eq!(dot(&v, &w), v.dot(&w));
            assert_eq!(dot(&v, &v).sqrt(), v.norm());
        }
    }
}
