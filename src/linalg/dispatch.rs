//! The batch type of the per-pose kernels, chosen once per process from what the CPU has.
//!
//! The kernels are written once over a [`Lane`] (eight poses a batch). The release build
//! runs on any x86-64; inside it, the same kernel code is compiled three times:
//! - AVX-512 (where the CPU has AVX-512 F, VL, DQ and BW): [`Zmm`], one 512-bit register,
//!   in a function compiled for AVX-512;
//! - AVX2 (AVX2 and FMA, Intel Haswell 2013 and AMD Zen on): `Twice<Ymm>`, two 256-bit
//!   registers, in a function compiled for AVX2 and FMA;
//! - portable (any x86-64, or another architecture): `Twice<f64x4>` of the `wide` crate,
//!   as the build's target allows (SSE2 on a plain x86-64 build; each fused multiply-add
//!   then a call to libm's correctly rounded `fma`, slow).
//!
//! All three give every lane the same IEEE operations in the same order (a fused
//! multiply-add is one rounding on each), so the results are bitwise the same on every
//! path (the tests compare them); only the speed differs.
//!
//! `HEXAMAP_SIMD` = `avx512`, `avx2` or `portable` forces a path (refused where the CPU
//! lacks it); `auto` (or unset) takes the best the CPU has.

use super::{Lane, Twice};
use std::sync::OnceLock;
use wide::f64x4;

#[cfg(target_arch = "x86_64")]
use super::{ymm::Ymm, zmm::Zmm};

/// The environment variable that chooses the path.
pub const SIMD_VARIABLE: &str = "HEXAMAP_SIMD";

/// A code path of the batch kernels.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Simd {
    /// `wide::f64x4` pairs, as the build's target allows.
    Portable,
    /// Two AVX2 registers a batch.
    Avx2,
    /// One AVX-512 register a batch.
    Avx512,
}

impl Simd {
    /// Every path, fastest first.
    pub const ALL: [Simd; 3] = [Simd::Avx512, Simd::Avx2, Simd::Portable];

    /// What the CPU needs for the path.
    pub fn needs(self) -> &'static str {
        match self {
            Simd::Portable => "nothing",
            Simd::Avx2 => "AVX2 and FMA",
            Simd::Avx512 => "AVX-512 (F, VL, DQ and BW)",
        }
    }

    /// The name `HEXAMAP_SIMD` takes.
    pub fn name(self) -> &'static str {
        match self {
            Simd::Portable => "portable",
            Simd::Avx2 => "avx2",
            Simd::Avx512 => "avx512",
        }
    }

    /// Whether this CPU can run the path.
    pub fn is_supported(self) -> bool {
        match self {
            Simd::Portable => true,
            Simd::Avx2 => avx2_present(),
            Simd::Avx512 => avx512_present(),
        }
    }
}

#[cfg(target_arch = "x86_64")]
fn avx2_present() -> bool {
    static PRESENT: OnceLock<bool> = OnceLock::new();
    *PRESENT.get_or_init(|| {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    })
}

#[cfg(target_arch = "x86_64")]
fn avx512_present() -> bool {
    static PRESENT: OnceLock<bool> = OnceLock::new();
    *PRESENT.get_or_init(|| {
        std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512vl")
            && std::arch::is_x86_feature_detected!("avx512dq")
            && std::arch::is_x86_feature_detected!("avx512bw")
    })
}

#[cfg(not(target_arch = "x86_64"))]
fn avx512_present() -> bool {
    false
}

#[cfg(not(target_arch = "x86_64"))]
fn avx2_present() -> bool {
    false
}

/// Why `HEXAMAP_SIMD` cannot be followed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SimdError {
    #[error(
        "{SIMD_VARIABLE}=`{0}` is not a path: use `auto` (the default), `avx512`, `avx2` or \
         `portable`"
    )]
    Unknown(String),
    #[error("{SIMD_VARIABLE}={}, but this CPU lacks {}: use `auto`", .0.name(), .0.needs())]
    Unsupported(Simd),
}

/// The path `HEXAMAP_SIMD` asks for (`None` for `auto` or unset).
pub fn requested() -> Result<Option<Simd>, SimdError> {
    let Some(value) = std::env::var_os(SIMD_VARIABLE) else {
        return Ok(None);
    };
    let value = value.to_string_lossy();
    let simd = match value.trim().to_ascii_lowercase().as_str() {
        "" | "auto" => return Ok(None),
        "portable" => Simd::Portable,
        "avx2" => Simd::Avx2,
        "avx512" => Simd::Avx512,
        _ => return Err(SimdError::Unknown(value.into_owned())),
    };
    if simd.is_supported() {
        Ok(Some(simd))
    } else {
        Err(SimdError::Unsupported(simd))
    }
}

/// The best path this CPU has.
pub fn best_supported() -> Simd {
    [Simd::Avx512, Simd::Avx2]
        .into_iter()
        .find(|simd| simd.is_supported())
        .unwrap_or(Simd::Portable)
}

/// The path of this process: the one `HEXAMAP_SIMD` asks for, else the best supported
/// (the binary checks the variable at start-up and stops on a bad value, see
/// [`requested`]; here a bad value counts as `auto`).
pub fn chosen() -> Simd {
    static CHOSEN: OnceLock<Simd> = OnceLock::new();
    *CHOSEN.get_or_init(|| requested().ok().flatten().unwrap_or_else(best_supported))
}

/// A computation over batches of eight poses, for any batch type. Implementations mark
/// `run` `#[inline(always)]`: the AVX-512 path compiles it inside a function built for
/// AVX-512, which only holds for the code inlined into that function.
pub trait BatchKernel {
    type Output;
    fn run<B: Lane>(self) -> Self::Output;
}

/// Runs `kernel` on this process's path ([`chosen`]).
#[inline(always)]
pub fn run<K: BatchKernel>(kernel: K) -> K::Output {
    run_on(chosen(), kernel)
}

/// Runs `kernel` on `simd`'s path, or on the portable one where the CPU lacks `simd`.
#[inline(always)]
pub fn run_on<K: BatchKernel>(simd: Simd, kernel: K) -> K::Output {
    #[cfg(target_arch = "x86_64")]
    match simd {
        // SAFETY (both): the CPU has every feature the function is compiled for.
        Simd::Avx512 if avx512_present() => return unsafe { run_avx512(kernel) },
        Simd::Avx2 if avx2_present() => return unsafe { run_avx2(kernel) },
        _ => {}
    }
    let _ = simd;
    kernel.run::<Twice<f64x4>>()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512dq,avx512bw,avx2,fma")]
fn run_avx512<K: BatchKernel>(kernel: K) -> K::Output {
    kernel.run::<Zmm>()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn run_avx2<K: BatchKernel>(kernel: K) -> K::Output {
    kernel.run::<Twice<Ymm>>()
}

/// The paths this CPU has, for the tests that compare paths; says which it lacks.
#[cfg(test)]
pub(crate) fn paths_to_check(paths: &[Simd]) -> Vec<Simd> {
    let (have, lack): (Vec<Simd>, Vec<Simd>) = paths.iter().partition(|s| s.is_supported());
    for simd in lack {
        eprintln!(
            "this CPU lacks {}: the {} path is not checked",
            simd.needs(),
            simd.name()
        );
    }
    have
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every lane operation of a path's batch type on awkward values (±0, ±∞, NaN,
    /// subnormals): the lanes' bits, and where `f64` gives another value.
    struct EveryOperation;

    const VALUES: [f64; 8] = [
        0.0,
        -0.0,
        1.5,
        -3.25,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        5e-324,
    ];

    impl BatchKernel for EveryOperation {
        type Output = (Vec<u64>, Vec<String>);

        #[inline(always)]
        fn run<B: Lane>(self) -> (Vec<u64>, Vec<String>) {
            let (mut bits, mut wrong) = (Vec::new(), Vec::new());
            // The reference values in NaN's place may be other NaNs (a NaN's sign and
            // payload are the compiler's when it folds the f64 operation).
            let mut check = |what: &str, got: B, want: [f64; 8]| {
                let mut lanes = [0.0; 8];
                got.write_lanes(&mut lanes);
                for k in 0..8 {
                    let same = lanes[k].to_bits() == want[k].to_bits()
                        || (lanes[k].is_nan() && want[k].is_nan());
                    if !same || got.lane(k).to_bits() != lanes[k].to_bits() {
                        wrong.push(format!("{what} lane {k}: {} vs {}", lanes[k], want[k]));
                    }
                    bits.push(lanes[k].to_bits());
                }
            };
            for shift in 0..8 {
                let x: [f64; 8] = std::array::from_fn(|k| VALUES[k]);
                let y: [f64; 8] = std::array::from_fn(|k| VALUES[(k + shift) % 8]);
                let z: [f64; 8] = std::array::from_fn(|k| VALUES[(k + 3 * shift + 1) % 8]);
                let (a, b, c) = (B::from_lanes(&x), B::from_lanes(&y), B::from_lanes(&z));
                let each = |f: &dyn Fn(f64, f64, f64) -> f64| -> [f64; 8] {
                    std::array::from_fn(|k| f(x[k], y[k], z[k]))
                };
                let flag = |m: B::Mask| B::select(m, B::splat(1.0), B::splat(0.0));
                let truth = |t: bool| if t { 1.0 } else { 0.0 };
                check("add", a + b, each(&|x, y, _| x + y));
                check("sub", a - b, each(&|x, y, _| x - y));
                check("mul", a * b, each(&|x, y, _| x * y));
                check("div", a / b, each(&|x, y, _| x / y));
                check("neg", -a, each(&|x, _, _| -x));
                check("sqrt", a.sqrt(), each(&|x, _, _| x.sqrt()));
                check("abs", a.abs(), each(&|x, _, _| x.abs()));
                check("copysign", a.copysign(b), each(&|x, y, _| x.copysign(y)));
                let magic = crate::linalg::lane::RSQRT_MAGIC;
                let guess = |x: f64| f64::from_bits(magic.wrapping_sub(x.to_bits() >> 1));
                check("rsqrt_guess", a.rsqrt_guess(), each(&|x, _, _| guess(x)));
                check("mul_add", a.mul_add(b, c), each(&|x, y, z| x.mul_add(y, z)));
                check("max", a.max(b), each(&|x, y, _| if x > y { x } else { y }));
                check("splat", B::splat(y[0]), each(&|_, _, _| y[0]));
                check("less", flag(a.less(b)), each(&|x, y, _| truth(x < y)));
                check("equal", flag(a.equal(b)), each(&|x, y, _| truth(x == y)));
                let (lt, eq) = (a.less(b), a.equal(b));
                let le = |x: f64, y: f64| truth(x <= y);
                check("or", flag(B::or(lt, eq)), each(&|x, y, _| le(x, y)));
                check("and", flag(B::and(lt, eq)), each(&|_, _, _| 0.0));
                check(
                    "not",
                    flag(B::not(lt)),
                    each(&|x, y, _| truth(x.partial_cmp(&y) != Some(std::cmp::Ordering::Less))),
                );
                let pick = |x: f64, y: f64, z: f64| if x < y { x } else { z };
                check("select", B::select(lt, a, c), each(&pick));
                let any = (0..8).any(|k| x[k] < y[k]);
                check("any", B::splat(truth(B::any(lt))), [truth(any); 8]);
            }
            (bits, wrong)
        }
    }

    #[test]
    fn every_lane_operation_of_every_path_is_the_scalar_one_and_the_paths_agree_bitwise() {
        let (portable, wrong) = run_on(Simd::Portable, EveryOperation);
        assert!(wrong.is_empty(), "portable: {wrong:#?}");
        for simd in paths_to_check(&[Simd::Avx512, Simd::Avx2]) {
            let (bits, wrong) = run_on(simd, EveryOperation);
            assert!(wrong.is_empty(), "{}: {wrong:#?}", simd.name());
            assert!(bits == portable, "{} and portable differ", simd.name());
        }
    }

    #[test]
    fn the_portable_path_is_always_supported_and_the_best_is_supported() {
        assert!(Simd::Portable.is_supported());
        assert!(best_supported().is_supported());
        assert!(chosen().is_supported());
    }
}
