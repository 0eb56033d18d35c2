//! The robot at a pose as points and segments to draw, the zero-torque force ellipsoid at
//! Pc (docs/model.md#metrics), and an orthographic view that projects both onto a picture plane.
//!
//! Everything here is geometry, no drawing: world frame, SI (m) for positions, N per N·m
//! for the ellipsoid's semi-axes. A picture turns force lengths into drawn lengths with a
//! stated scale ([`ForceEllipsoid::drawn`]).

use crate::kinematics::{IkSolution, Pose, Unreachable, inverse_kinematics};
use crate::metrics::{MetricSettings, evaluate};
use crate::robot::{CHAINS, Robot, Vec3, WorkingMode};
use nalgebra::{Matrix2, Matrix3, SymmetricEigen, Vector2};

/// Which part of the robot a segment belongs to (pictures colour them apart).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Part {
    /// The base outline through the actuated joints Ps.
    Base,
    /// A short stroke along an actuated joint's axis e_j, centred on Ps.
    MotorAxis,
    /// Ps → Pa.
    Arm,
    /// Pa → Pi.
    Rod,
    /// The platform outline through the platform joints Pi.
    Platform,
    /// From the platform's centre (the mean of the Pi) to the tool point Pc.
    Tool,
}

/// One straight stroke of a robot drawing, world frame (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    pub part: Part,
    /// The chain (1..6) for arms, rods and motor axes; 0 for the shared parts.
    pub chain: usize,
    pub from: Vec3,
    pub to: Vec3,
}

/// The robot's points at one pose, from the library's inverse kinematics (limits checked,
/// as in a map), world frame (m).
#[derive(Debug, Clone, PartialEq)]
pub struct RobotPoints {
    /// Actuated joints Ps_j.
    pub ps: [Vec3; CHAINS],
    /// Unit axes e_j of the actuated joints.
    pub axes: [Vec3; CHAINS],
    /// Elbows Pa_j (arm tips).
    pub pa: [Vec3; CHAINS],
    /// Platform joints Pi_j.
    pub pi: [Vec3; CHAINS],
    /// The tool point Pc.
    pub pc: Vec3,
    /// Actuator angles θ_j (rad).
    pub theta: [f64; CHAINS],
    /// Chains in angular order around the base centre, for the base outline.
    base_order: [usize; CHAINS],
    /// Chains in angular order around the platform centre, for the platform outline.
    platform_order: [usize; CHAINS],
}

/// Indices 0..6 sorted by the angle of `points[j] − centroid` in the xy plane.
fn angular_order(points: &[Vec3; CHAINS]) -> [usize; CHAINS] {
    let centre = points.iter().sum::<Vec3>() / CHAINS as f64;
    let mut order: [usize; CHAINS] = std::array::from_fn(|j| j);
    let angle = |j: usize| {
        let d = points[j] - centre;
        d.y.atan2(d.x)
    };
    order.sort_by(|&a, &b| angle(a).total_cmp(&angle(b)));
    order
}

impl RobotPoints {
    /// The robot at `pose`, or why the pose cannot be taken.
    pub fn at(robot: &Robot, pose: &Pose, mode: WorkingMode) -> Result<Self, Unreachable> {
        let ik = inverse_kinematics(robot, pose, mode)?;
        Ok(Self::from_ik(robot, pose, &ik))
    }

    /// The points of a solved pose.
    pub fn from_ik(robot: &Robot, pose: &Pose, ik: &IkSolution) -> Self {
        let ps = robot.chains.clone().map(|c| c.ps);
        let bp = robot.chains.clone().map(|c| c.bp);
        RobotPoints {
            ps,
            axes: robot.chains.clone().map(|c| c.e),
            pa: ik.pa,
            pi: ik.pi,
            pc: pose.position,
            theta: ik.theta,
            base_order: angular_order(&ps),
            platform_order: angular_order(&bp),
        }
    }

    /// The platform's centre: the mean of the platform joints.
    pub fn platform_centre(&self) -> Vec3 {
        self.pi.iter().sum::<Vec3>() / CHAINS as f64
    }

    /// Every stroke of the drawing: base and platform outlines (closed), a motor-axis
    /// stroke of `axis_length` (m) per actuated joint, arms, rods and the tool.
    pub fn segments(&self, axis_length: f64) -> Vec<Segment> {
        let mut out = Vec::with_capacity(5 * CHAINS + 1);
        let outline = |out: &mut Vec<Segment>, part, points: &[Vec3; CHAINS], order: &[usize]| {
            for k in 0..CHAINS {
                let (a, b) = (order[k], order[(k + 1) % CHAINS]);
                out.push(Segment {
                    part,
                    chain: 0,
                    from: points[a],
                    to: points[b],
                });
            }
        };
        outline(&mut out, Part::Base, &self.ps, &self.base_order);
        outline(&mut out, Part::Platform, &self.pi, &self.platform_order);
        for j in 0..CHAINS {
            let half = self.axes[j] * (axis_length / 2.0);
            let chain = j + 1;
            out.push(Segment {
                part: Part::MotorAxis,
                chain,
                from: self.ps[j] - half,
                to: self.ps[j] + half,
            });
            out.push(Segment {
                part: Part::Arm,
                chain,
                from: self.ps[j],
                to: self.pa[j],
            });
            out.push(Segment {
                part: Part::Rod,
                chain,
                from: self.pa[j],
                to: self.pi[j],
            });
        }
        out.push(Segment {
            part: Part::Tool,
            chain: 0,
            from: self.platform_centre(),
            to: self.pc,
        });
        out
    }
}

/// The zero-torque force ellipsoid fᵀ M f = 1 at Pc, M the top-left 3×3 block of
/// (JᵀJ)⁻¹ with J in SI: the forces f (N) the platform can exert with ‖τ‖₂ = 1 N·m and
/// zero torque about Pc.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceEllipsoid {
    /// Where it is drawn: the tool point Pc (m).
    pub centre: Vec3,
    /// `fe_min`, `fe_mid`, `fe_max` (N per N·m), ascending: 1/sqrt of M's eigenvalues.
    pub semi_axes: [f64; 3],
    /// Unit direction (world axes) of each semi-axis: M's eigenvectors.
    pub directions: [Vec3; 3],
}

impl ForceEllipsoid {
    /// The ellipsoid at `pose` from the library's metrics (the same numbers a map writes
    /// as `fe_min` … `fe_max_dir_z`), or why the pose cannot be taken.
    pub fn at(
        robot: &Robot,
        pose: &Pose,
        mode: WorkingMode,
        settings: &MetricSettings,
    ) -> Result<Self, Unreachable> {
        let m = evaluate(robot, pose, mode, settings)?;
        Ok(ForceEllipsoid {
            centre: pose.position,
            semi_axes: m.fe,
            directions: m.fe_dir,
        })
    }

    /// M rebuilt from the axes: Σ d_k d_kᵀ / fe_k².
    pub fn shape_matrix(&self) -> Matrix3<f64> {
        (0..3)
            .map(|k| {
                self.directions[k] * self.directions[k].transpose() / self.semi_axes[k].powi(2)
            })
            .sum()
    }

    /// The force (N per N·m, relative to the centre) at `u` on the unit sphere, expressed
    /// in the principal axes: f = Σ u_k · fe_k · d_k, so fᵀ M f = |u|² = 1.
    pub fn force(&self, u: Vec3) -> Vec3 {
        (0..3)
            .map(|k| self.directions[k] * (u[k] * self.semi_axes[k]))
            .sum()
    }

    /// The three principal ellipses (in the planes of axes (min, mid), (min, max),
    /// (mid, max)) as `n` forces each, relative to the centre.
    pub fn principal_ellipses(&self, n: usize) -> [Vec<Vec3>; 3] {
        [(0, 1), (0, 2), (1, 2)].map(|(a, b)| {
            (0..n)
                .map(|i| {
                    let t = std::f64::consts::TAU * i as f64 / n as f64;
                    let mut u = Vec3::zeros();
                    u[a] = t.cos();
                    u[b] = t.sin();
                    self.force(u)
                })
                .collect()
        })
    }

    /// A force `f` relative to the centre drawn at `scale` metres per N/(N·m): the point
    /// Pc + scale·f in world coordinates (m).
    pub fn drawn(&self, f: Vec3, scale: f64) -> Vec3 {
        self.centre + f * scale
    }

    /// The outline (silhouette) of the ellipsoid drawn at `scale` in `view`: `n` points of
    /// the projected ellipse that bounds every projected surface point, picture plane (m).
    /// With A = scale·[fe_k d_k] and P the view's 2×3 projection, the projected body is
    /// {P·c + P·A·u : |u| ≤ 1}, whose boundary is P·c + S^½·w, |w| = 1, S = (PA)(PA)ᵀ.
    pub fn outline(&self, view: &View, scale: f64, n: usize) -> Vec<(f64, f64)> {
        let pa: [Vector2<f64>; 3] = std::array::from_fn(|k| {
            let axis = self.directions[k] * (self.semi_axes[k] * scale);
            let (x, y) = view.project(axis);
            Vector2::new(x, y)
        });
        let s: Matrix2<f64> = pa.iter().map(|v| v * v.transpose()).sum();
        let eig = SymmetricEigen::new(s);
        let root = eig.eigenvectors
            * Matrix2::from_diagonal(&eig.eigenvalues.map(|l| l.max(0.0).sqrt()))
            * eig.eigenvectors.transpose();
        let (cx, cy) = view.project(self.centre);
        let c = Vector2::new(cx, cy);
        (0..n)
            .map(|i| {
                let t = std::f64::consts::TAU * i as f64 / n as f64;
                let p = c + root * Vector2::new(t.cos(), t.sin());
                (p.x, p.y)
            })
            .collect()
    }
}

/// An orthographic view: the picture plane seen from azimuth `azimuth` (about z, from
/// +x) and elevation `elevation` (above the xy plane), both in rad. Picture x runs along
/// the horizontal direction to the viewer's right, picture y upwards on the page.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    pub azimuth: f64,
    pub elevation: f64,
}

impl Default for View {
    /// Seen from the front-right and slightly above: azimuth −75°, elevation 22° (no base
    /// edge of the `paper` preset lies along the line of sight).
    fn default() -> Self {
        View {
            azimuth: (-75f64).to_radians(),
            elevation: 22f64.to_radians(),
        }
    }
}

impl View {
    /// Unit vectors of the picture's x (right) and y (up) axes, and the direction towards
    /// the viewer, world frame.
    pub fn basis(&self) -> (Vec3, Vec3, Vec3) {
        let (sa, ca) = self.azimuth.sin_cos();
        let (se, ce) = self.elevation.sin_cos();
        let towards = Vec3::new(ce * ca, ce * sa, se);
        let right = Vec3::new(-sa, ca, 0.0);
        let up = towards.cross(&right);
        (right, up, towards)
    }

    /// A world point (m) on the picture plane (m).
    pub fn project(&self, p: Vec3) -> (f64, f64) {
        let (right, up, _) = self.basis();
        (p.dot(&right), p.dot(&up))
    }

    /// How far a point is towards the viewer (m): larger is nearer, for drawing order.
    pub fn depth(&self, p: Vec3) -> f64 {
        p.dot(&self.basis().2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::robot::presets::preset;

    #[test]
    fn view_basis_is_orthonormal_and_right_handed() {
        for (az, el) in [(0.3, 0.2), (-1.0, 0.7), (2.5, -0.4)] {
            let (r, u, t) = View {
                azimuth: az,
                elevation: el,
            }
            .basis();
            for v in [r, u, t] {
                assert!((v.norm() - 1.0).abs() < 1e-14);
            }
            assert!(r.dot(&u).abs() < 1e-14 && r.dot(&t).abs() < 1e-14);
            assert!((r.cross(&u) - t).norm() < 1e-14);
            assert!(u.z >= 0.0, "up points up");
        }
    }

    #[test]
    fn outline_of_a_sphere_is_a_circle() {
        let e = ForceEllipsoid {
            centre: Vec3::new(0.1, -0.2, 0.3),
            semi_axes: [2.0, 2.0, 2.0],
            directions: [Vec3::x(), Vec3::y(), Vec3::z()],
        };
        let view = View::default();
        let c = view.project(e.centre);
        for (x, y) in e.outline(&view, 0.01, 64) {
            assert!(((x - c.0).hypot(y - c.1) - 0.02).abs() < 1e-14);
        }
    }

    #[test]
    fn segments_cover_the_robot() {
        let robot = preset("paper").unwrap();
        let pose = Pose::from_mm_deg([0.0, 0.0, -450.0, 0.0, 0.0, 0.0]);
        let points = RobotPoints::at(&robot, &pose, robot.mode).unwrap();
        let segments = points.segments(0.05);
        let count = |p| segments.iter().filter(|s| s.part == p).count();
        assert_eq!(
            [
                Part::Base,
                Part::Platform,
                Part::MotorAxis,
                Part::Arm,
                Part::Rod,
                Part::Tool
            ]
            .map(count),
            [6, 6, 6, 6, 6, 1]
        );
        // The base outline is a closed loop visiting every Ps once.
        let base: Vec<_> = segments.iter().filter(|s| s.part == Part::Base).collect();
        for (k, s) in base.iter().enumerate() {
            assert_eq!(s.to, base[(k + 1) % base.len()].from);
        }
        let tool = segments.iter().find(|s| s.part == Part::Tool).unwrap();
        // The paper's platform plane lies 100 mm above Pc.
        assert!((tool.from - tool.to - Vec3::new(0.0, 0.0, 0.1)).norm() < 1e-12);
    }
}
