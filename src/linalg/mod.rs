//! Small dense kernels for the per-pose hot path, written once over a [`Lane`] so the
//! same code runs on one pose (`f64`) or on several poses at once (`f64x4`, and
//! `Twice<f64x4>`, `Twice<Ymm>` or `Zmm` for eight, as the CPU allows; see [`dispatch`]),
//! lane by lane bitwise the same.

pub mod dispatch;
pub mod jacobi;
pub mod lane;
pub mod lu;
pub mod qr;
pub mod roots;
pub mod trig;
#[cfg(target_arch = "x86_64")]
pub mod ymm;
#[cfg(target_arch = "x86_64")]
pub mod zmm;

pub use lane::{Lane, Twice, build_array, map_array, uniform_index};

/// A seeded uniform number in [−1, 1) for the unit tests (a 64-bit LCG).
#[cfg(test)]
pub(crate) fn pseudo_random(seed: &mut u64) -> f64 {
    *seed = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

/// A = Q1·diag(σ)·Q2 with two fixed products of plane rotations: a 6×6 test matrix with
/// known singular values σ, as a DMatrix.
#[cfg(test)]
pub(crate) fn matrix_with_singular_values(sigma: &[f64; 6]) -> nalgebra::DMatrix<f64> {
    use nalgebra::DMatrix;
    let rotations = |angle: f64| {
        let mut m = DMatrix::<f64>::identity(6, 6);
        for k in 0..5 {
            let (s, c) = (angle * (k + 1) as f64).sin_cos();
            let mut g = DMatrix::<f64>::identity(6, 6);
            g[(k, k)] = c;
            g[(k, k + 1)] = -s;
            g[(k + 1, k)] = s;
            g[(k + 1, k + 1)] = c;
            m = g * m;
        }
        m
    };
    rotations(0.3)
        * DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(sigma))
        * rotations(0.7)
}
