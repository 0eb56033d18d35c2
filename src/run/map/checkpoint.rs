//! What a stopped run leaves in its folder to be resumed (the checkpoint), and the
//! digests that tell an edited study, pose list, robot or settings on resume and merge.

use crate::output::csv::CsvPosition;
use crate::output::folder::OutputFolder;
use crate::run::map::error::MapError;
use crate::run::summary::Summary;
use crate::run::sweep::PoseSource;
use std::ops::Range;
use std::path::Path;

/// Name of the checkpoint file in the output folder.
pub const CHECKPOINT: &str = ".hexamap-checkpoint.json";

/// A closed HDF5 file holding chunks `from..to` of the map.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub(super) struct Segment {
    pub file: String,
    pub from: u64,
    pub to: u64,
}

/// What a stopped run leaves in its folder to be resumed: where it got to, the state of
/// the summary and the outputs, and a digest of what it was running so an edited study
/// is noticed.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub(super) struct Checkpoint {
    pub digest: String,
    pub pose_count: u64,
    pub chunk_size: usize,
    pub chunks: Range<u64>,
    pub next_chunk: u64,
    pub csv: Option<CsvPosition>,
    pub hdf5_segments: Vec<Segment>,
    pub summary: Summary,
    /// Set once every chunk is written, before the outputs get their final names: a run
    /// killed from then on resumes by finishing the names, not by writing again.
    #[serde(default)]
    pub finishing: Option<Finishing>,
    /// The digest's parts, to name what changed.
    #[serde(default)]
    pub digests: Option<Digests>,
}

/// The last step of a run, from its checkpoint.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(super) struct Finishing {
    /// The HDF5 segment that already is the whole, finished map, to be renamed `map.h5`
    /// (a run that never closed a segment); without it the segments are joined.
    pub finished_segment: Option<String>,
}

/// What a run is, as far as resuming it goes: a checkpoint of another run is refused.
#[derive(Debug, Clone)]
pub(super) struct RunIdentity {
    pub digests: Digests,
    pub pose_count: u64,
    pub chunk_size: usize,
    pub chunks: Range<u64>,
}

impl Checkpoint {
    /// The state of the run `run` with every chunk before `next_chunk` written.
    pub(super) fn new(
        run: &RunIdentity,
        next_chunk: u64,
        csv: Option<CsvPosition>,
        hdf5_segments: Vec<Segment>,
        summary: Summary,
        finishing: Option<Finishing>,
    ) -> Checkpoint {
        Checkpoint {
            digest: run.digests.combined(),
            pose_count: run.pose_count,
            chunk_size: run.chunk_size,
            chunks: run.chunks.clone(),
            next_chunk,
            csv,
            hdf5_segments,
            summary,
            finishing,
            digests: Some(run.digests.clone()),
        }
    }

    /// Whether every chunk was written and only the final names are left to give.
    pub(super) fn is_finishing(&self) -> bool {
        self.finishing.is_some() && self.next_chunk == self.chunks.end
    }

    /// Saves it in `folder`, replacing the one before in a single rename.
    pub(super) fn save(&self, folder: &Path) -> Result<(), MapError> {
        let text = serde_json::to_string(self).expect("a checkpoint serialises");
        Ok(OutputFolder::write_atomically(
            &folder.join(CHECKPOINT),
            text,
        )?)
    }

    /// The checkpoint in `folder`, if it is one of the run `now`: read, parsed and
    /// checked against what is being run.
    pub(super) fn load(folder: &Path, now: &RunIdentity) -> Result<Checkpoint, MapError> {
        let path = folder.join(CHECKPOINT);
        let text = std::fs::read_to_string(&path).map_err(|_| MapError::NoCheckpoint {
            folder: folder.to_path_buf(),
        })?;
        let saved: Checkpoint =
            serde_json::from_str(&text).map_err(|e| MapError::BadCheckpoint {
                path: path.clone(),
                message: e.to_string(),
            })?;
        let digest = now.digests.combined();
        if saved.digest != digest
            || saved.pose_count != now.pose_count
            || saved.chunk_size != now.chunk_size
            || saved.chunks != now.chunks
        {
            let what = if saved.digest != digest {
                Digests::changed(saved.digests.as_ref(), &now.digests)
            } else {
                "number of poses".into()
            };
            return Err(MapError::Changed {
                folder: folder.to_path_buf(),
                what,
            });
        }
        let chunks = &now.chunks;
        if !(chunks.start..=chunks.end).contains(&saved.next_chunk) {
            return Err(MapError::BadCheckpoint {
                path,
                message: format!(
                    "next_chunk {} lies outside this run's chunks {}..{}",
                    saved.next_chunk, chunks.start, chunks.end
                ),
            });
        }
        Ok(saved)
    }
}

/// The digests of a run's inputs, part by part.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub(super) struct Digests {
    pub study: String,
    pub pose_list: String,
    pub robot: String,
    pub settings: String,
}

impl Digests {
    /// One digest of all the parts.
    pub(super) fn combined(&self) -> String {
        digest(&[&self.study, &self.pose_list, &self.robot, &self.settings])
    }

    /// What differs from `now`, in words: the first part that changed.
    fn changed(saved: Option<&Digests>, now: &Digests) -> String {
        let Some(saved) = saved else {
            return "study (or its pose list), robot or settings".into();
        };
        if saved.study != now.study {
            "study file (its text, comments included)".into()
        } else if saved.pose_list != now.pose_list {
            "pose list file".into()
        } else if saved.robot != now.robot {
            "robot (its file, or the working mode)".into()
        } else {
            "settings (metrics, columns, formats or chunk size)".into()
        }
    }
}

/// FNV-1a, 64 bits: enough to notice that a study or robot changed between run and resume.
pub(super) fn digest(parts: &[&str]) -> String {
    let bytes = parts.iter().flat_map(|part| part.bytes().chain([0xff]));
    format!("{:016x}", fnv1a(bytes))
}

fn fnv1a(bytes: impl IntoIterator<Item = u8>) -> u64 {
    bytes.into_iter().fold(0xcbf2_9ce4_8422_2325, |hash, byte| {
        (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// [`digest`] of every pose of `source`, bit for bit.
pub(super) fn poses_digest(source: &dyn PoseSource) -> String {
    let bytes = (0..source.len()).flat_map(|i| {
        source
            .pose(i)
            .coordinates()
            .into_iter()
            .flat_map(|v| v.to_bits().to_le_bytes())
    });
    format!("{:016x}", fnv1a(bytes))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parts(study: &str, robot: &str) -> Digests {
        Digests {
            study: digest(&[study]),
            pose_list: String::new(),
            robot: digest(&[robot]),
            settings: digest(&["s"]),
        }
    }

    #[test]
    fn the_digest_separates_its_parts_and_names_the_first_that_changed() {
        // The separator keeps "ab" + "c" apart from "a" + "bc".
        assert_ne!(digest(&["ab", "c"]), digest(&["a", "bc"]));
        // The FNV-1a offset basis: the digest of nothing.
        assert_eq!(format!("{:016x}", fnv1a([])), "cbf29ce484222325");
        let saved = parts("study", "robot");
        assert_eq!(
            Digests::changed(Some(&saved), &parts("study", "other robot")),
            "robot (its file, or the working mode)"
        );
        assert_eq!(
            Digests::changed(Some(&saved), &parts("edited", "other robot")),
            "study file (its text, comments included)"
        );
        assert!(Digests::changed(None, &saved).starts_with("study (or its pose list)"));
    }
}
