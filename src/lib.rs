//! hexamap: workspace maps of Hexa-type parallel robots (6-R(U)S, rotary Stewart family).
//!
//! Units and frames: everything inside is SI (m, rad, N, N·m, s); mm and degrees only at
//! the edges (robot and study files, CSV, reports), see [`units`]. Vectors are in the
//! world frame O-xyz (fixed to the base, z up) unless a name says otherwise; twists are
//! [v_Pc; ω] and wrenches [f; m_Pc], both in world axes. Orientation is roll-pitch-yaw,
//! R = Rz(yaw)·Ry(pitch)·Rx(roll).

pub mod dynamics;
pub mod kinematics;
pub mod linalg;
pub mod metrics;
pub mod optimise;
pub mod robot;
pub mod sampling;
pub mod suggest;
pub mod units;

pub mod input;
pub mod output;
pub mod plot;
pub mod run;
