//! Input: study files, robot files (with their `set` overrides) and recorded trajectories,
//! read into validated values of the core. Errors name the file, the field and the fix.

pub mod design_study;
pub mod dynamics_study;
pub mod error;
pub mod robot_file;
pub mod robot_overrides;
pub mod study;
pub mod trajectory_csv;
pub mod values;
