//! Numbers the loss graph is evaluated over: plain `f64` for values, and
//! [`Dual`], a 6-wide forward-mode dual number, for exact first derivatives
//! with respect to the pose twist `(ω, v)` (rotation first, then translation).
//!
//! A moving point `p = c + t + q` (with `q = R·offset` its position relative
//! to the current pivot `c + t`) has `∂p/∂ω_i = e_i × q` and `∂p/∂v_i = e_i`;
//! a moving direction `d = R·d₀` has `∂d/∂ω_i = e_i × d` and no translation
//! part. This is the left perturbation `R ← exp(ω)·R, t ← t + v`, a twist
//! about the moved pivot, not the world origin.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Number of pose parameters: a twist (ω, v).
pub const DOF: usize = 6;

/// The arithmetic the evaluator needs; implemented by `f64` and [`Dual`].
pub trait Num:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    fn constant(v: f64) -> Self;
    fn value(self) -> f64;
    fn sqrt(self) -> Self;
    fn atan2(self, x: Self) -> Self;
    /// A moving point: `q` relative to the pivot, `p` in the world.
    fn point_leaf(p: [f64; 3], q: [f64; 3]) -> [Self; 3];
    /// A moving direction `d`.
    fn dir_leaf(d: [f64; 3]) -> [Self; 3];

    fn abs(self) -> Self {
        if self.value() < 0.0 {
            -self
        } else {
            self
        }
    }
    fn min(self, o: Self) -> Self {
        if o.value() < self.value() {
            o
        } else {
            self
        }
    }
    fn max(self, o: Self) -> Self {
        if o.value() > self.value() {
            o
        } else {
            self
        }
    }
}

impl Num for f64 {
    fn constant(v: f64) -> Self {
        v
    }
    fn value(self) -> f64 {
        self
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    fn atan2(self, x: Self) -> Self {
        f64::atan2(self, x)
    }
    fn point_leaf(p: [f64; 3], _q: [f64; 3]) -> [Self; 3] {
        p
    }
    fn dir_leaf(d: [f64; 3]) -> [Self; 3] {
        d
    }
}

/// A value and its gradient with respect to the six twist parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual {
    pub v: f64,
    pub d: [f64; DOF],
}

impl Dual {
    fn map(self, v: f64, scale: f64) -> Dual {
        let mut d = self.d;
        for x in &mut d {
            *x *= scale;
        }
        Dual { v, d }
    }
}

impl Add for Dual {
    type Output = Dual;
    fn add(self, o: Dual) -> Dual {
        let mut d = self.d;
        for (x, y) in d.iter_mut().zip(o.d) {
            *x += y;
        }
        Dual { v: self.v + o.v, d }
    }
}

impl Sub for Dual {
    type Output = Dual;
    fn sub(self, o: Dual) -> Dual {
        let mut d = self.d;
        for (x, y) in d.iter_mut().zip(o.d) {
            *x -= y;
        }
        Dual { v: self.v - o.v, d }
    }
}

impl Mul for Dual {
    type Output = Dual;
    fn mul(self, o: Dual) -> Dual {
        let mut d = [0.0; DOF];
        for (i, x) in d.iter_mut().enumerate() {
            *x = self.d[i] * o.v + self.v * o.d[i];
        }
        Dual { v: self.v * o.v, d }
    }
}

impl Div for Dual {
    type Output = Dual;
    fn div(self, o: Dual) -> Dual {
        let v = self.v / o.v;
        let mut d = [0.0; DOF];
        for (i, x) in d.iter_mut().enumerate() {
            *x = (self.d[i] - v * o.d[i]) / o.v;
        }
        Dual { v, d }
    }
}

impl Neg for Dual {
    type Output = Dual;
    fn neg(self) -> Dual {
        self.map(-self.v, -1.0)
    }
}

impl Num for Dual {
    fn constant(v: f64) -> Self {
        Dual { v, d: [0.0; DOF] }
    }
    fn value(self) -> f64 {
        self.v
    }
    fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        // The derivative of √x at 0 is unbounded; a zero gradient there keeps
        // the Jacobian finite (the norm of a zero vector has no direction).
        let scale = if s > 0.0 { 0.5 / s } else { 0.0 };
        self.map(s, scale)
    }
    fn atan2(self, x: Self) -> Self {
        let r2 = self.v * self.v + x.v * x.v;
        let v = self.v.atan2(x.v);
        if r2 == 0.0 {
            return Dual::constant(v);
        }
        let mut d = [0.0; DOF];
        for (i, g) in d.iter_mut().enumerate() {
            *g = (x.v * self.d[i] - self.v * x.d[i]) / r2;
        }
        Dual { v, d }
    }
    fn point_leaf(p: [f64; 3], q: [f64; 3]) -> [Self; 3] {
        let mut out = p.map(Dual::constant);
        // ∂p/∂ω_i = e_i × q
        let cross = [[0.0, -q[2], q[1]], [q[2], 0.0, -q[0]], [-q[1], q[0], 0.0]];
        for (k, o) in out.iter_mut().enumerate() {
            for (slot, row) in o.d.iter_mut().zip(&cross) {
                *slot = row[k];
            }
            o.d[3 + k] = 1.0;
        }
        out
    }
    fn dir_leaf(d: [f64; 3]) -> [Self; 3] {
        let mut out = d.map(Dual::constant);
        let cross = [[0.0, -d[2], d[1]], [d[2], 0.0, -d[0]], [-d[1], d[0], 0.0]];
        for (k, o) in out.iter_mut().enumerate() {
            for (slot, row) in o.d.iter_mut().zip(&cross) {
                *slot = row[k];
            }
        }
        out
    }
}

/// 3-vector helpers over any [`Num`].
pub fn dot<T: Num>(a: [T; 3], b: [T; 3]) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn cross<T: Num>(a: [T; 3], b: [T; 3]) -> [T; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub fn norm<T: Num>(a: [T; 3]) -> T {
    dot(a, a).sqrt()
}

/// Unsigned angle in [0, π], as `atan2(|a×b|, a·b)` (accurate near 0 and π).
pub fn angle<T: Num>(a: [T; 3], b: [T; 3]) -> T {
    norm(cross(a, b)).atan2(dot(a, b))
}
