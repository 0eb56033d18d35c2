//! One value per chain, stored by component (a structure of arrays), so that the six
//! chains' arithmetic in the inverse kinematics ([`super::inverse`]) and in Newton-Euler
//! ([`crate::dynamics::newton_euler`]) runs in SIMD lanes (an eight-lane batch type `P` of
//! [`crate::linalg::dispatch`], the last two lanes padding) instead of six rounds of scalar
//! code. Each operation is lane by lane, in the order of the nalgebra
//! operation it stands for, so each lane gives bitwise what one chain's scalar code gives.

use crate::linalg::lane::{Lane, lane_indices};
use crate::linalg::trig;
use crate::robot::{CHAINS, Vec3};
use nalgebra::Matrix3;
use std::ops::{Add, Div, Mul, Sub};

const WIDTH: usize = 8;

/// A scalar per chain.
#[derive(Debug, Clone, Copy)]
pub struct Scalars<P>(P);

/// A vector per chain, by component.
#[derive(Debug, Clone, Copy)]
pub struct Vectors<P> {
    pub x: Scalars<P>,
    pub y: Scalars<P>,
    pub z: Scalars<P>,
}

impl<P: Lane> Scalars<P> {
    /// Chain j's value from `f(j)`; the padding lanes repeat chain 1's, so they stay
    /// finite wherever it does.
    #[inline(always)]
    pub fn from_fn(mut f: impl FnMut(usize) -> f64) -> Scalars<P> {
        debug_assert_eq!(P::WIDTH, WIDTH);
        let mut values = [0.0; WIDTH];
        for (j, v) in values.iter_mut().enumerate().take(CHAINS) {
            *v = f(j);
        }
        for j in CHAINS..WIDTH {
            values[j] = values[0];
        }
        Scalars(P::from_lanes(&values))
    }

    #[inline(always)]
    pub fn splat(v: f64) -> Scalars<P> {
        Scalars(P::splat(v))
    }

    /// Every lane, the padding too.
    #[inline(always)]
    pub fn lanes(self) -> [f64; WIDTH] {
        let mut values = [0.0; WIDTH];
        self.0.write_lanes(&mut values);
        values
    }

    /// The chains' values in one batch value, the padding lanes zero: built in a
    /// register, so that it is stored whole (a load of a row stored in parts waits).
    #[inline(always)]
    pub fn chains_then_zeros(self) -> P {
        let is_chain = lane_indices::<P>().less(P::splat(CHAINS as f64));
        P::select(is_chain, self.0, P::splat(0.0))
    }

    /// The chains' values.
    #[inline(always)]
    pub fn to_array(self) -> [f64; CHAINS] {
        let values = self.lanes();
        std::array::from_fn(|j| values[j])
    }

    #[inline(always)]
    pub fn sqrt(self) -> Scalars<P> {
        Scalars(self.0.sqrt())
    }

    #[inline(always)]
    pub fn recip(self) -> Scalars<P> {
        Scalars(P::splat(1.0) / self.0)
    }

    /// atan2(self, x) ([`trig::atan2`]).
    #[inline(always)]
    pub fn atan2(self, x: Scalars<P>) -> Scalars<P> {
        Scalars(trig::atan2(self.0, x.0))
    }
}

macro_rules! lane_ops {
    ($($trait:ident $method:ident $op:tt),*) => {$(
        impl<P: Lane> $trait for Scalars<P> {
            type Output = Scalars<P>;
            #[inline(always)]
            fn $method(self, other: Scalars<P>) -> Scalars<P> {
                Scalars(self.0 $op other.0)
            }
        }
        impl<P: Lane> $trait<f64> for Scalars<P> {
            type Output = Scalars<P>;
            #[inline(always)]
            fn $method(self, other: f64) -> Scalars<P> {
                Scalars(self.0 $op P::splat(other))
            }
        }
    )*};
}
lane_ops!(Add add +, Sub sub -, Mul mul *, Div div /);

impl<P: Lane> Vectors<P> {
    /// The same vector in every lane.
    #[inline(always)]
    pub fn splat(v: Vec3) -> Vectors<P> {
        Vectors {
            x: Scalars::splat(v.x),
            y: Scalars::splat(v.y),
            z: Scalars::splat(v.z),
        }
    }

    #[inline(always)]
    pub fn from_fn(f: impl Fn(usize) -> Vec3) -> Vectors<P> {
        Vectors {
            x: Scalars::from_fn(|j| f(j).x),
            y: Scalars::from_fn(|j| f(j).y),
            z: Scalars::from_fn(|j| f(j).z),
        }
    }

    /// The chains' vectors.
    #[inline(always)]
    pub fn to_array(self) -> [Vec3; CHAINS] {
        let (x, y, z) = (self.x.to_array(), self.y.to_array(), self.z.to_array());
        std::array::from_fn(|j| Vec3::new(x[j], y[j], z[j]))
    }

    #[inline(always)]
    pub fn cross(&self, b: &Vectors<P>) -> Vectors<P> {
        Vectors {
            x: self.y * b.z - self.z * b.y,
            y: self.z * b.x - self.x * b.z,
            z: self.x * b.y - self.y * b.x,
        }
    }

    #[inline(always)]
    pub fn dot(&self, b: &Vectors<P>) -> Scalars<P> {
        self.x * b.x + self.y * b.y + self.z * b.z
    }

    #[inline(always)]
    pub fn norm_squared(&self) -> Scalars<P> {
        self.dot(self)
    }

    /// `m` times each lane's vector, rounded as nalgebra's `Matrix3 * Vector3` is (row by
    /// row, left to right).
    #[inline(always)]
    pub fn rotated(&self, m: &Matrix3<f64>) -> Vectors<P> {
        Vectors {
            x: self.x * m[(0, 0)] + self.y * m[(0, 1)] + self.z * m[(0, 2)],
            y: self.x * m[(1, 0)] + self.y * m[(1, 1)] + self.z * m[(1, 2)],
            z: self.x * m[(2, 0)] + self.y * m[(2, 1)] + self.z * m[(2, 2)],
        }
    }
}

impl<P: Lane> Add for Vectors<P> {
    type Output = Vectors<P>;
    #[inline(always)]
    fn add(self, b: Vectors<P>) -> Vectors<P> {
        Vectors {
            x: self.x + b.x,
            y: self.y + b.y,
            z: self.z + b.z,
        }
    }
}

impl<P: Lane> Sub for Vectors<P> {
    type Output = Vectors<P>;
    #[inline(always)]
    fn sub(self, b: Vectors<P>) -> Vectors<P> {
        Vectors {
            x: self.x - b.x,
            y: self.y - b.y,
            z: self.z - b.z,
        }
    }
}

/// Each lane's vector over its lane's scalar.
impl<P: Lane> Div<Scalars<P>> for Vectors<P> {
    type Output = Vectors<P>;
    #[inline(always)]
    fn div(self, s: Scalars<P>) -> Vectors<P> {
        Vectors {
            x: self.x / s,
            y: self.y / s,
            z: self.z / s,
        }
    }
}

/// Each lane's vector times its lane's scalar.
impl<P: Lane> Mul<Scalars<P>> for Vectors<P> {
    type Output = Vectors<P>;
    #[inline(always)]
    fn mul(self, s: Scalars<P>) -> Vectors<P> {
        Vectors {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
}

impl<P: Lane> Mul<f64> for Vectors<P> {
    type Output = Vectors<P>;
    #[inline(always)]
    fn mul(self, s: f64) -> Vectors<P> {
        Vectors {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::Twice;
    use wide::f64x4;

    type Pack = Twice<f64x4>;

    /// Every operation equals nalgebra's on each lane, bit for bit.
    #[test]
    fn lanes_equal_nalgebra_lane_by_lane() {
        let a: [Vec3; CHAINS] =
            std::array::from_fn(|j| Vec3::new(0.3 * j as f64 - 0.7, 1.1 / (j + 1) as f64, -2.5));
        let b: [Vec3; CHAINS] =
            std::array::from_fn(|j| Vec3::new(1.9, -0.2 * j as f64, 0.01 * (j * j) as f64 + 0.3));
        let s: [f64; CHAINS] = std::array::from_fn(|j| 0.5 + j as f64 / 7.0);
        let (va, vb, vs) = (
            Vectors::<Pack>::from_fn(|j| a[j]),
            Vectors::<Pack>::from_fn(|j| b[j]),
            Scalars::<Pack>::from_fn(|j| s[j]),
        );
        let each = |v: Vectors<Pack>, f: &dyn Fn(usize) -> Vec3| {
            let lanes = v.to_array();
            (0..CHAINS).for_each(|j| assert_eq!(lanes[j], f(j), "chain {}", j + 1));
        };
        let each_scalar = |v: Scalars<Pack>, f: &dyn Fn(usize) -> f64| {
            let lanes = v.to_array();
            (0..CHAINS).for_each(|j| assert_eq!(lanes[j], f(j), "chain {}", j + 1));
        };
        each(va.cross(&vb), &|j| a[j].cross(&b[j]));
        each(va + vb, &|j| a[j] + b[j]);
        each(va - vb, &|j| a[j] - b[j]);
        each(va * vs, &|j| a[j] * s[j]);
        each(va * 1.5, &|j| a[j] * 1.5);
        each(va / vs, &|j| a[j] / s[j]);
        each(Vectors::splat(b[2]), &|_| b[2]);
        let m = nalgebra::Matrix3::new(0.3, -1.7, 2.9, 1e-3, 0.77, -0.41, 5.5, 0.123, -3.3);
        each(va.rotated(&m), &|j| m * a[j]);
        each_scalar(vb.x.atan2(va.x), &|j| trig::atan2(b[j].x, a[j].x));
        each_scalar(va.dot(&vb), &|j| a[j].dot(&b[j]));
        each_scalar(va.norm_squared(), &|j| a[j].norm_squared());
        each_scalar(vs / vs.sqrt(), &|j| s[j] / s[j].sqrt());
        each_scalar(vs.recip(), &|j| 1.0 / s[j]);
        each_scalar(vs * vs - 2.0, &|j| s[j] * s[j] - 2.0);
    }
}
