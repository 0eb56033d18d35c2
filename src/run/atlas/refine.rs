//! The bracketing numerics of an edge: the probe of det Jx and ti_j without limits,
//! reachability, the pose along an edge, the parameter tolerance, the Illinois
//! regula falsi, the vanishing test and a limit's excess at the boundary.

use super::job::not_negative;
use crate::input::study::Tolerances;
use crate::kinematics::jacobian::jacobian_rows;
use crate::kinematics::limits::check_limits;
use crate::kinematics::{Pose, Unreachable, solve_chains};
use crate::linalg::lu::Lu6;
use crate::robot::{CHAINS, Robot, WorkingMode};
use crate::units::{to_deg, to_mm};

/// The quantities of the det/ti brackets, from the IK without limits (the determinant
/// and the transmission indices exist wherever the IK does).
pub(super) fn probe(
    robot: &Robot,
    pose: &Pose,
    mode: WorkingMode,
    length: f64,
) -> Option<(f64, [f64; 6])> {
    let ik = solve_chains(robot, pose, mode).ok()?;
    let (rows, jq) = jacobian_rows(robot, &ik);
    let det = Lu6::<f64>::new(rows).determinant();
    let mut rods = 1.0;
    let mut ti = [0.0; CHAINS];
    for k in 0..CHAINS {
        let h = ik.h[k].norm();
        rods *= h;
        ti[k] = jq[k] / (ik.l[k].norm() * h);
    }
    Some((det / (rods * length * length * length), ti))
}

pub(super) fn reachability(
    robot: &Robot,
    pose: &Pose,
    mode: WorkingMode,
) -> Result<(), Unreachable> {
    let ik = solve_chains(robot, pose, mode)?;
    check_limits(robot, &ik)
}

/// The edge from `a` to `b` (SI coordinates) at parameter t.
pub(super) fn along(a: &[f64; 6], b: &[f64; 6], t: f64) -> Pose {
    if t <= 0.0 {
        return Pose::from_coordinates(*a);
    }
    if t >= 1.0 {
        return Pose::from_coordinates(*b);
    }
    Pose::from_coordinates(std::array::from_fn(|k| a[k] + t * (b[k] - a[k])))
}

/// The largest bracket width in t that keeps every coordinate within its tolerance.
pub(super) fn parameter_tolerance(a: &[f64; 6], b: &[f64; 6], tol: Tolerances) -> f64 {
    let mut dt = 1.0f64;
    for k in 0..6 {
        let span = if k < 3 {
            to_mm((b[k] - a[k]).abs())
        } else {
            to_deg((b[k] - a[k]).abs())
        };
        let tolerance = if k < 3 { tol.mm } else { tol.deg };
        if span > 0.0 {
            dt = dt.min(tolerance / span);
        }
    }
    dt
}

/// Illinois regula falsi on f over [0, 1] with f(0) = fa and f(1) = fb on opposite
/// sides of zero (negative, or not: [`not_negative`], so −0 is +0's side). Returns the
/// root estimate and whether it converged: every probe existed and the bracket reached
/// `dt`. A bracket that no longer shrinks in floating
/// point (a `dt` finer than the spacing of the floats near the root) stops there, not
/// converged, instead of probing the same two ends again.
pub(super) fn illinois(f: impl Fn(f64) -> Option<f64>, fa: f64, fb: f64, dt: f64) -> (f64, bool) {
    let (mut a, mut b, mut fa, mut fb) = (0.0f64, 1.0f64, fa, fb);
    let positive_a = not_negative(fa);
    let mut side = 0i8;
    let mut widths = [1.0f64; 3];
    let mut step = 0usize;
    let estimate = |a: f64, b: f64, fa: f64, fb: f64| {
        let t = (a * fb - b * fa) / (fb - fa);
        if t.is_finite() && t > a && t < b {
            t
        } else {
            0.5 * (a + b)
        }
    };
    while b - a > dt && step < 400 {
        let bisect = step >= 3 && (b - a) > 0.5 * widths[step % 3];
        widths[step % 3] = b - a;
        step += 1;
        let mut t = if bisect {
            0.5 * (a + b)
        } else {
            estimate(a, b, fa, fb)
        };
        // Keep the probe at least dt/2 inside: a root next to an end then closes the
        // bracket to dt in one step instead of creeping towards it.
        let margin = 0.5 * dt;
        t = t.clamp(a + margin, b - margin);
        if !(t > a && t < b) {
            return (estimate(a, b, fa, fb), false);
        }
        let Some(ft) = f(t) else {
            return (t, false);
        };
        if ft == 0.0 {
            return (t, true);
        }
        if not_negative(ft) == positive_a {
            a = t;
            fa = ft;
            if side == -1 {
                fb *= 0.5;
            }
            side = -1;
        } else {
            b = t;
            fb = ft;
            if side == 1 {
                fa *= 0.5;
            }
            side = 1;
        }
    }
    (estimate(a, b, fa, fb), b - a <= dt)
}

/// Bisection on reachability between `inside` (reachable) and `outside` (not, for the
/// reason `why`) until the bracket is within `dt`. Returns the last reachable t, the
/// reason at the last unreachable one and whether it converged: a bracket whose
/// midpoint is one of its ends in floating point stops there, not converged.
pub(super) fn bisect(
    reachable: impl Fn(f64) -> Result<(), Unreachable>,
    mut inside: f64,
    mut outside: f64,
    mut why: Unreachable,
    dt: f64,
) -> (f64, Unreachable, bool) {
    while (outside - inside).abs() > dt {
        let t = 0.5 * (inside + outside);
        if t == inside || t == outside {
            return (inside, why, false);
        }
        match reachable(t) {
            Ok(()) => inside = t,
            Err(w) => {
                outside = t;
                why = w;
            }
        }
    }
    (inside, why, true)
}

/// |q| ≤ |dq/dt|·dt at t, by a central difference: q vanishes within the tolerance.
pub(super) fn vanishes(q: impl Fn(f64) -> Option<f64>, t: f64, dt: f64) -> bool {
    let (Some(q0), Some(lo), Some(hi)) = (q(t), q((t - dt).max(0.0)), q((t + dt).min(1.0))) else {
        return false;
    };
    let span = (t + dt).min(1.0) - (t - dt).max(0.0);
    q0.abs() <= ((hi - lo) / span).abs() * dt
}

/// The excess of a limit on its unreachable side, named, in edge units.
pub(super) fn excess(why: &Unreachable) -> (&'static str, f64) {
    match *why {
        Unreachable::NoSolution { excess, .. } => ("ik_excess_mm", to_mm(excess)),
        Unreachable::ActuatorLimit {
            theta, min, max, ..
        } => (
            "theta_excess_deg",
            to_deg(if theta < min {
                min - theta
            } else {
                theta - max
            }),
        ),
        Unreachable::ConeAtArm { angle, max, .. }
        | Unreachable::ConeAtPlatform { angle, max, .. } => {
            ("cone_excess_deg", to_deg(angle - max))
        }
        Unreachable::RodInterference {
            distance, diameter, ..
        } => ("rod_clearance_deficit_mm", to_mm(diameter - distance)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The root estimate lies within `dt` of the true root, whatever the shape: smooth,
    /// flat on one side (regula falsi's slow case), a root next to an end, a jump.
    #[test]
    fn illinois_keeps_the_bracket_and_reaches_the_tolerance() {
        let dt = 1e-9;
        type Case = (f64, fn(f64) -> f64);
        let cases: [Case; 5] = [
            (0.3, |t| t - 0.3),
            (0.7, |t| (t - 0.7).powi(3) * 1e6),
            (1e-12, |t| (t - 1e-12).exp_m1()),
            (0.999_999_999_9, |t| {
                (t - 0.999_999_999_9) * (1.0 + 1e8 * t * t)
            }),
            (0.25, |t| if t < 0.25 { -1.0 } else { 2.0 }),
        ];
        for (root, f) in cases {
            let calls = std::cell::Cell::new(0);
            let (t, ok) = illinois(
                |t| {
                    calls.set(calls.get() + 1);
                    Some(f(t))
                },
                f(0.0),
                f(1.0),
                dt,
            );
            assert!(ok);
            assert!((t - root).abs() <= dt, "root {root}: got {t}");
            assert!(calls.get() <= 100, "root {root}: {} probes", calls.get());
        }
        // A probe without a value stops it, reported as not converged.
        let (_, ok) = illinois(|t| (t < 0.4).then_some(t - 0.5), -0.5, 0.5, dt);
        assert!(!ok);
    }

    /// A tolerance finer than the floats near the root: both brackets stop after a
    /// bounded number of probes, not converged (they looped for ever before).
    #[test]
    fn a_bracket_that_no_longer_shrinks_stops_not_converged() {
        for dt in [1e-25, 1e-310, 0.0] {
            let calls = std::cell::Cell::new(0);
            let (t, ok) = illinois(
                |t| {
                    calls.set(calls.get() + 1);
                    Some(if t < 0.3 { -1.0 } else { 1.0 })
                },
                -1.0,
                1.0,
                dt,
            );
            assert!(!ok, "dt {dt}");
            assert!((t - 0.3).abs() < 1e-15, "dt {dt}: {t}");
            assert!(calls.get() <= 400, "dt {dt}: {} probes", calls.get());
            let why = Unreachable::NoSolution {
                chain: 1,
                excess: 1.0,
            };
            let calls = std::cell::Cell::new(0);
            let (t, _, ok) = bisect(
                |t| {
                    calls.set(calls.get() + 1);
                    if t < 0.3 { Ok(()) } else { Err(why) }
                },
                0.0,
                1.0,
                why,
                dt,
            );
            assert!(!ok, "dt {dt}");
            assert!((t - 0.3).abs() < 1e-15, "dt {dt}: {t}");
            assert!(calls.get() <= 1100, "dt {dt}: {} probes", calls.get());
        }
        // A tolerance the floats can honour still converges, to within it.
        let why = Unreachable::NoSolution {
            chain: 1,
            excess: 1.0,
        };
        let (t, _, ok) = bisect(
            |t| if t > 0.6 { Ok(()) } else { Err(why) },
            1.0,
            0.0,
            why,
            1e-9,
        );
        assert!(ok && t > 0.6 && t - 0.6 <= 1e-9, "{t}");
    }

    #[test]
    fn the_parameter_tolerance_holds_in_every_coordinate() {
        let tol = Tolerances {
            mm: 1e-6,
            deg: 1e-3,
        };
        let a = [0.0; 6];
        // 30 mm along x: 1e-6 / 30 of the edge.
        let b = [0.03, 0.0, 0.0, 0.0, 0.0, 0.0];
        assert!((parameter_tolerance(&a, &b, tol) - 1e-6 / 30.0).abs() < 1e-18);
        // 2 deg of roll and 1 mm of z: the tighter one wins.
        let b = [0.0, 0.0, 0.001, 2f64.to_radians(), 0.0, 0.0];
        assert!((parameter_tolerance(&a, &b, tol) - 1e-6).abs() < 1e-15);
    }

    #[test]
    fn a_quantity_vanishes_within_its_slope_times_the_step() {
        assert!(vanishes(|t| Some(t - 0.5), 0.5 + 1e-10, 1e-9));
        assert!(!vanishes(|t| Some(t - 0.5), 0.5 + 1e-8, 1e-9));
        assert!(!vanishes(|t| Some(1.0 + t), 0.5, 1e-9));
    }
}
