//! Pictures. (Placeholder until the plotting infrastructure lands from part 1.)

pub mod robot;
