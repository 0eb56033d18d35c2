//! One value per chain, stored by component (a structure of arrays), so that the six
//! chains' arithmetic in [`super::newton_euler`] runs in SIMD lanes (two AVX2 registers,
//! the last two lanes padding) instead of six rounds of scalar code. Each operation is
//! lane by lane, in the order of the nalgebra operation it stands for, so each lane gives
//! bitwise what one chain's scalar code gives.

use crate::linalg::lane::{Lane, Twice};
use crate::robot::{CHAINS, Vec3};
use std::ops::{Add, Div, Mul, Sub};
use wide::f64x4;

type Pack = Twice<f64x4>;
const WIDTH: usize = 8;

/// A scalar per chain.
#[derive(Debug, Clone, Copy)]
pub struct Scalars(Pack);

/// A vector per chain, by component.
#[derive(Debug, Clone, Copy)]
pub struct Vectors {
    pub x: Scalars,
    pub y: Scalars,
    pub z: Scalars,
}

impl Scalars {
    /// Chain j's value from `f(j)`; the padding lanes repeat chain 1's, so they stay
    /// finite wherever it does.
    #[inline(always)]
    pub fn from_fn(mut f: impl FnMut(usize) -> f64) -> Scalars {
        let mut values = [0.0; WIDTH];
        for (j, v) in values.iter_mut().enumerate().take(CHAINS) {
            *v = f(j);
        }
        for j in CHAINS..WIDTH {
            values[j] = values[0];
        }
        Scalars(Pack::from_lanes(&values))
    }

    #[inline(always)]
    pub fn splat(v: f64) -> Scalars {
        Scalars(Pack::splat(v))
    }

    /// The chains' values.
    #[inline(always)]
    pub fn to_array(self) -> [f64; CHAINS] {
        let mut values = [0.0; WIDTH];
        self.0.write_lanes(&mut values);
        std::array::from_fn(|j| values[j])
    }

    #[inline(always)]
    pub fn sqrt(self) -> Scalars {
        Scalars(self.0.sqrt())
    }

    #[inline(always)]
    pub fn recip(self) -> Scalars {
        Scalars(Pack::splat(1.0) / self.0)
    }
}

macro_rules! lane_ops {
    ($($trait:ident $method:ident $op:tt),*) => {$(
        impl $trait for Scalars {
            type Output = Scalars;
            #[inline(always)]
            fn $method(self, other: Scalars) -> Scalars {
                Scalars(self.0 $op other.0)
            }
        }
        impl $trait<f64> for Scalars {
            type Output = Scalars;
            #[inline(always)]
            fn $method(self, other: f64) -> Scalars {
                Scalars(self.0 $op Pack::splat(other))
            }
        }
    )*};
}
lane_ops!(Add add +, Sub sub -, Mul mul *, Div div /);

impl Vectors {
    /// The same vector in every lane.
    #[inline(always)]
    pub fn splat(v: Vec3) -> Vectors {
        Vectors {
            x: Scalars::splat(v.x),
            y: Scalars::splat(v.y),
            z: Scalars::splat(v.z),
        }
    }

    #[inline(always)]
    pub fn from_fn(f: impl Fn(usize) -> Vec3) -> Vectors {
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
    pub fn cross(&self, b: &Vectors) -> Vectors {
        Vectors {
            x: self.y * b.z - self.z * b.y,
            y: self.z * b.x - self.x * b.z,
            z: self.x * b.y - self.y * b.x,
        }
    }

    #[inline(always)]
    pub fn dot(&self, b: &Vectors) -> Scalars {
        self.x * b.x + self.y * b.y + self.z * b.z
    }

    #[inline(always)]
    pub fn norm_squared(&self) -> Scalars {
        self.dot(self)
    }
}

impl Add for Vectors {
    type Output = Vectors;
    #[inline(always)]
    fn add(self, b: Vectors) -> Vectors {
        Vectors {
            x: self.x + b.x,
            y: self.y + b.y,
            z: self.z + b.z,
        }
    }
}

impl Sub for Vectors {
    type Output = Vectors;
    #[inline(always)]
    fn sub(self, b: Vectors) -> Vectors {
        Vectors {
            x: self.x - b.x,
            y: self.y - b.y,
            z: self.z - b.z,
        }
    }
}

/// Each lane's vector over its lane's scalar.
impl Div<Scalars> for Vectors {
    type Output = Vectors;
    #[inline(always)]
    fn div(self, s: Scalars) -> Vectors {
        Vectors {
            x: self.x / s,
            y: self.y / s,
            z: self.z / s,
        }
    }
}

/// Each lane's vector times its lane's scalar.
impl Mul<Scalars> for Vectors {
    type Output = Vectors;
    #[inline(always)]
    fn mul(self, s: Scalars) -> Vectors {
        Vectors {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
}

impl Mul<f64> for Vectors {
    type Output = Vectors;
    #[inline(always)]
    fn mul(self, s: f64) -> Vectors {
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

    /// Every operation equals nalgebra's on each lane, bit for bit.
    #[test]
    fn lanes_equal_nalgebra_lane_by_lane() {
        let a: [Vec3; CHAINS] =
            std::array::from_fn(|j| Vec3::new(0.3 * j as f64 - 0.7, 1.1 / (j + 1) as f64, -2.5));
        let b: [Vec3; CHAINS] =
            std::array::from_fn(|j| Vec3::new(1.9, -0.2 * j as f64, 0.01 * (j * j) as f64 + 0.3));
        let s: [f64; CHAINS] = std::array::from_fn(|j| 0.5 + j as f64 / 7.0);
        let (va, vb, vs) = (
            Vectors::from_fn(|j| a[j]),
            Vectors::from_fn(|j| b[j]),
            Scalars::from_fn(|j| s[j]),
        );
        let each = |v: Vectors, f: &dyn Fn(usize) -> Vec3| {
            let lanes = v.to_array();
            (0..CHAINS).for_each(|j| assert_eq!(lanes[j], f(j), "chain {}", j + 1));
        };
        let each_scalar = |v: Scalars, f: &dyn Fn(usize) -> f64| {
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
        each_scalar(va.dot(&vb), &|j| a[j].dot(&b[j]));
        each_scalar(va.norm_squared(), &|j| a[j].norm_squared());
        each_scalar(vs / vs.sqrt(), &|j| s[j] / s[j].sqrt());
        each_scalar(vs.recip(), &|j| 1.0 / s[j]);
        each_scalar(vs * vs - 2.0, &|j| s[j] * s[j] - 2.0);
    }
}
