//! The HDF5 files of a map run. libhdf5 does not promise a consistent file after a crash,
//! so a run closes its HDF5 file at every checkpoint and starts a new one (a *segment*,
//! `.map.h5.segment-<first chunk>`); a complete run with one segment renames it, and with
//! several joins them into `map.h5` by copying their chunks as stored. Shards are joined
//! the same way.

use crate::output::chunk::{Chunk, ChunkSink};
use crate::output::folder::OutputFolder;
use crate::output::hdf5::{AttributeValue, Hdf5Map, Hdf5Options};
use crate::run::map::checkpoint::{Checkpoint, Segment};
use crate::run::map::error::{MapError, io_error};
use crate::run::map::job::MapJob;
use crate::run::summary::Summary;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};

/// Prefix of the HDF5 segment files of a running map.
const SEGMENT_PREFIX: &str = ".map.h5.segment-";

/// Chunks a join copies between two looks at the stop request: a few MB.
pub(super) const JOIN_BLOCK: u64 = 8;

/// The file name of the segment that starts at chunk `from`.
pub(super) fn segment_name(from: u64) -> String {
    format!("{SEGMENT_PREFIX}{from:012}")
}

/// Whether `name` is a segment file's.
pub(super) fn is_segment(name: &str) -> bool {
    name.starts_with(SEGMENT_PREFIX)
}

/// Removes the segment files in `folder` that `keep` does not name (left by a crash, or
/// by an earlier run).
pub(super) fn remove_stray_segments(folder: &Path, keep: &[Segment]) {
    let Ok(entries) = std::fs::read_dir(folder) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if is_segment(&name) && !keep.iter().any(|s| s.file == name) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// The segment being written: an open HDF5 file from chunk `from` on.
pub(super) struct OpenSegment {
    map: Hdf5Map,
    path: PathBuf,
    from: u64,
}

impl OpenSegment {
    /// A new segment in `folder` starting at chunk `from`.
    pub(super) fn create(
        job: &MapJob,
        folder: &Path,
        from: u64,
        options: Hdf5Options,
        start_time: f64,
    ) -> Result<OpenSegment, MapError> {
        let path = folder.join(segment_name(from));
        let map = job.create_hdf5(&path, options, start_time)?;
        Ok(OpenSegment { map, path, from })
    }

    /// Writes one chunk, encoded on a worker.
    pub(super) fn write(&mut self, chunk: &Chunk, encoded: Vec<u8>) -> Result<(), MapError> {
        self.map.write(chunk, encoded).map_err(io_error(&self.path))
    }

    /// Closes it as the segment of chunks `from..to`, safe from then on.
    pub(super) fn close(self, to: u64) -> Result<Segment, MapError> {
        self.map.close()?;
        Ok(Segment {
            file: segment_name(self.from),
            from: self.from,
            to,
        })
    }

    /// Whether it holds every chunk from `first` on (no segment was closed before it).
    pub(super) fn starts_at(&self, first: u64) -> bool {
        self.from == first
    }

    /// Finishes it as the whole map of `rows` rows: returns its file name, which becomes
    /// `map.h5` with no join.
    pub(super) fn finish_whole(
        self,
        rows: u64,
        finals: &[(&'static str, AttributeValue)],
    ) -> Result<String, MapError> {
        self.map.finish(rows, finals)?;
        Ok(segment_name(self.from))
    }
}

impl MapJob<'_> {
    /// The root attributes of `map.h5`: the robot, the study, the settings, provenance.
    fn hdf5_attributes(&self, start_time: f64) -> Vec<(&'static str, AttributeValue)> {
        use AttributeValue::{Integer, Integers, Number, Numbers, Text, Texts};
        let chains: Vec<f64> = self
            .robot
            .chains
            .iter()
            .flat_map(|c| {
                [c.ps, c.e, c.r, c.bp]
                    .into_iter()
                    .flat_map(|v| [v.x, v.y, v.z])
                    .chain([c.l, c.h])
            })
            .collect();
        let mut attributes = vec![
            ("study_toml", Text(self.study_text.clone())),
            ("robot_name", Text(self.robot.name.clone())),
            ("robot_toml", Text(crate::output::robot_show::to_toml(self.robot))),
            ("robot_chains_si", Numbers(chains)),
            ("robot_chains_layout", Text("per chain: ps(3), e(3), r(3), bp(3), l, h; m and unit vectors, world frame except bp (platform frame)".into())),
            ("working_mode", Text(self.mode.name().into())),
            ("characteristic_length_m", Number(self.settings.length)),
            ("band", Numbers(vec![self.settings.band.low, self.settings.band.high])),
            ("git_revision", Text(env!("HEXAMAP_GIT_REVISION").into())),
            ("start_time_unix_s", Number(start_time)),
            ("reduced", Integer(u64::from(self.orientations.is_some()))),
        ];
        if let Some(set) = self.orientations {
            attributes.push(("orientation_count", Integer(set.len() as u64)));
        }
        if let Some(dynamics) = &self.settings.dynamics {
            attributes.push(("dynamics_accel_mps2", Number(dynamics.accel)));
            attributes.push((
                "dynamics_angular_accel_degps2",
                Number(crate::units::to_deg(dynamics.angular_accel)),
            ));
        }
        if let Some(grid) = &self.grid {
            attributes.push((
                "grid_shape",
                Integers(grid.lengths.iter().map(|&n| n as u64).collect()),
            ));
            attributes.push(("grid_axes", Texts(grid.axes.clone())));
            for (axis, values) in grid.axes.iter().zip(&grid.values) {
                let name = match axis.as_str() {
                    "x" => "grid_axis_x_mm",
                    "y" => "grid_axis_y_mm",
                    "z" => "grid_axis_z_mm",
                    "roll" => "grid_axis_roll_deg",
                    "pitch" => "grid_axis_pitch_deg",
                    _ => "grid_axis_yaw_deg",
                };
                attributes.push((name, Numbers(values.clone())));
            }
        }
        if let Some(shard) = self.shard {
            let rows = self.row_range();
            attributes.push(("shard", Text(format!("{}/{}", shard.index, shard.count))));
            attributes.push(("shard_rows", Integers(vec![rows.start, rows.end])));
        }
        attributes
    }

    /// A new HDF5 file of this map's layout and attributes (a segment, or the joined map).
    fn create_hdf5(
        &self,
        path: &Path,
        options: Hdf5Options,
        start_time: f64,
    ) -> Result<Hdf5Map, MapError> {
        Ok(Hdf5Map::create(
            path,
            &self.layout,
            self.source.len(),
            self.chunk_size,
            options,
            &self.hdf5_attributes(start_time),
        )?)
    }

    /// The attributes only a complete map has.
    pub(super) fn hdf5_finals(&self, summary: &Summary) -> Vec<(&'static str, AttributeValue)> {
        let reachable = summary.to_json()["reachable"].as_u64().unwrap_or(0);
        vec![("reachable_count", AttributeValue::Integer(reachable))]
    }

    /// Joins `parts` (HDF5 files, each with the chunks of its range) into `map.h5` in
    /// `folder`, a complete map of `rows` rows: written under its temporary name, renamed
    /// when whole. A stop request (`stop`) is honoured between blocks of
    /// [`JOIN_BLOCK`] chunks: the temporary file is removed and None returned, the parts
    /// are left as they were, so the join can be done again.
    pub(super) fn join_into_map(
        &self,
        folder: &Path,
        parts: &[(PathBuf, Range<u64>)],
        rows: u64,
        finals: &[(&'static str, AttributeValue)],
        start_time: f64,
        stop: &AtomicBool,
    ) -> Result<Option<PathBuf>, MapError> {
        let options = self.hdf5.expect("a job that writes HDF5");
        let h5_path = folder.join("map.h5");
        let temporary = OutputFolder::temporary(&h5_path);
        let mut joined = self.create_hdf5(&temporary, options, start_time)?;
        for (part, chunks) in parts {
            for from in chunks.clone().step_by(JOIN_BLOCK as usize) {
                if stop.load(Ordering::Relaxed) {
                    drop(joined);
                    let _ = std::fs::remove_file(&temporary);
                    return Ok(None);
                }
                joined.copy_chunks(part, from..(from + JOIN_BLOCK).min(chunks.end))?;
            }
        }
        joined.finish(rows, finals)?;
        OutputFolder::put_in_place(&h5_path)?;
        Ok(Some(h5_path))
    }

    /// Gives the finished run's HDF5 map its final name, from its finishing checkpoint:
    /// the one whole segment renamed, or the segments joined, then removed. Safe to repeat
    /// after a crash at any step: segments are removed only once `map.h5` holds them.
    ///
    /// None when a stop request ended the join: the segments and the finishing checkpoint
    /// are kept, and `--resume` joins them again.
    pub(super) fn finish_hdf5(
        &self,
        folder: &Path,
        saved: &Checkpoint,
        start_time: f64,
        stop: &AtomicBool,
    ) -> Result<Option<PathBuf>, MapError> {
        let rows = self.row_range();
        let h5_path = folder.join("map.h5");
        let finished = saved
            .finishing
            .as_ref()
            .and_then(|f| f.finished_segment.as_ref());
        match finished {
            Some(file) => {
                let segment = folder.join(file);
                if segment.exists() {
                    std::fs::rename(&segment, &h5_path).map_err(io_error(&h5_path))?;
                }
            }
            // A missing segment was removed after the join was renamed: done.
            None if saved
                .hdf5_segments
                .iter()
                .all(|s| folder.join(&s.file).exists()) =>
            {
                let parts: Vec<(PathBuf, Range<u64>)> = saved
                    .hdf5_segments
                    .iter()
                    .map(|s| (folder.join(&s.file), s.from..s.to))
                    .collect();
                let finals = self.hdf5_finals(&saved.summary);
                let rows = rows.end - rows.start;
                if self
                    .join_into_map(folder, &parts, rows, &finals, start_time, stop)?
                    .is_none()
                {
                    return Ok(None);
                }
            }
            None => {}
        }
        for segment in &saved.hdf5_segments {
            let _ = std::fs::remove_file(folder.join(&segment.file));
        }
        if !h5_path.exists() {
            return Err(MapError::Io {
                path: h5_path,
                cause: std::io::Error::new(
                    std::io::ErrorKind::NotFound,
                    "neither the map nor the segments it is joined from are there",
                ),
            });
        }
        Ok(Some(h5_path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_names_sort_by_their_first_chunk_and_are_recognised() {
        assert_eq!(segment_name(42), ".map.h5.segment-000000000042");
        assert!(segment_name(9) < segment_name(10));
        assert!(is_segment(&segment_name(0)));
        assert!(!is_segment("map.h5") && !is_segment(".map.h5.partial"));
        // A forced run removes them, and they are temporary files of a map run.
        use crate::output::folder::Job;
        assert!(Job::Map.is_temporary(&segment_name(7)));
        assert!(Job::Map.is_temporary(crate::run::map::CHECKPOINT));
        assert!(Job::Map.writes(crate::run::map::SHARD_RECORD));
    }

    #[test]
    fn only_the_segments_not_kept_are_removed() {
        let folder = std::env::temp_dir().join(format!("hexamap-segments-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&folder);
        std::fs::create_dir_all(&folder).unwrap();
        for name in [segment_name(0), segment_name(5), "map.csv".into()] {
            std::fs::write(folder.join(name), "").unwrap();
        }
        let keep = [Segment {
            file: segment_name(0),
            from: 0,
            to: 5,
        }];
        remove_stray_segments(&folder, &keep);
        assert!(folder.join(segment_name(0)).exists());
        assert!(!folder.join(segment_name(5)).exists());
        assert!(folder.join("map.csv").exists());
        std::fs::remove_dir_all(&folder).unwrap();
    }
}
