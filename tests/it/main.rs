//! The integration tests, in one binary: one module per subject, the shared helpers in
//! `common`. (`tests/memory.rs` stays its own binary: it reads the peak resident memory of
//! its process's children, which other tests' children would raise.)

mod common;

mod atlas;
mod cli;
mod design;
mod dynamic_maps;
mod dynamics;
mod dynamics_study;
mod dynamics_trajectory;
mod folders;
mod fuzz;
mod hdf5;
mod kinematics;
mod map;
mod map_errors;
mod metrics;
mod plot;
mod plot_design;
mod plot_dynamics;
mod plot_figure3;
mod reduce;
mod robot_files;
mod sampling;
mod study;
