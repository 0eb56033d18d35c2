//! Jobs: each reads its validated input, evaluates on the rayon pool and writes through
//! [`crate::output`]. `sweep` streams chunks in order; `map`, `atlas` and `dynamics` are the
//! jobs of the commands of the same names; `summary` accumulates a map's summary.json.

pub mod atlas;
pub mod design;
pub mod dynamics;
pub mod map;
pub mod motion;
pub mod report;
pub mod state;
pub mod summary;
pub mod sweep;
