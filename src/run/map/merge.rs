//! `hexamap merge`: the finished shards in `shard-i-of-N/` folders of a study's output
//! folder joined into the outputs one unsharded run writes (identical CSV bytes, identical
//! HDF5 datasets, the same summary). The shard folders are left as they are.

use crate::output::csv::CsvMap;
use crate::output::folder::{Job, OutputFolder};
use crate::output::hdf5::AttributeValue;
use crate::run::map::error::{MapError, io_error};
use crate::run::map::job::{MapJob, MapOutcome};
use crate::run::map::shard::{SHARD_RECORD, Shard, ShardRecord};
use crate::run::sweep::SweepEnd;
use std::ops::Range;
use std::path::{Path, PathBuf};

impl MapJob<'_> {
    /// Joins the finished shards of this job's folder into the outputs of one unsharded
    /// run.
    pub fn merge(&self) -> Result<MapOutcome, MapError> {
        let folder = self.folder.clone();
        let records = self.shard_records(&folder)?;
        let unsharded = self.unsharded();
        OutputFolder::refuse_existing(&unsharded.outputs(), self.force)?;
        // Locked as a run is; forced, what an earlier map left in the folder (its own
        // files, not the shards' folders) goes first.
        let mut out = OutputFolder::new(&folder);
        out.lock()?;
        if self.force {
            OutputFolder::remove_files(&out.replaced_by(Job::Map, true))?;
        }
        let merged = self.merge_records(&folder, &records, &unsharded);
        out.remove_lock_file();
        merged
    }

    /// Joins the shards of `records` into `folder`.
    fn merge_records(
        &self,
        folder: &Path,
        records: &[(Shard, ShardRecord)],
        unsharded: &MapJob,
    ) -> Result<MapOutcome, MapError> {
        let folder = folder.to_path_buf();
        let mut summary = records[0].1.summary.clone();
        for (_, record) in &records[1..] {
            summary.merge(&record.summary);
        }
        let summary_json = summary.to_json();
        let reachable = summary_json["reachable"].as_u64().unwrap_or(0);
        let mut files = Vec::new();
        if self.hdf5.is_some() {
            let start = records
                .iter()
                .map(|(_, r)| r.start_time_unix_s)
                .fold(f64::INFINITY, f64::min);
            let parts: Vec<(PathBuf, Range<u64>)> = records
                .iter()
                .map(|(shard, record)| {
                    let part = folder.join(shard.folder_name()).join("map.h5");
                    (part, record.chunks.clone())
                })
                .collect();
            let finals = [
                ("reachable_count", AttributeValue::Integer(reachable)),
                (
                    "merged_from_shards",
                    AttributeValue::Integer(records.len() as u64),
                ),
            ];
            // A merge is not stopped halfway (it has no checkpoint): it joins to the end.
            let never = std::sync::atomic::AtomicBool::new(false);
            let joined = unsharded.join_into_map(
                &folder,
                &parts,
                self.source.len(),
                &finals,
                start,
                &never,
            )?;
            files.push(joined.expect("a join that is never stopped ends with the map"));
        }
        if self.csv {
            let mut csv = CsvMap::create(&folder, self.layout.clone(), self.csv_part_rows)
                .map_err(io_error(&folder.join("map.csv")))?;
            for (shard, _) in records {
                let part = folder.join(shard.folder_name()).join("map.csv");
                append_csv_body(&part, &mut csv).map_err(io_error(&part))?;
            }
            files.extend(csv.finish().map_err(io_error(&folder.join("map.csv")))?);
        }
        files.extend(unsharded.write_summary_and_study(&folder, &summary_json)?);
        Ok(MapOutcome {
            end: SweepEnd::Complete,
            warnings: unsharded.warnings(&summary_json),
            summary: summary_json,
            files,
            rows_evaluated: 0,
            unchanged: false,
        })
    }

    /// The record of every shard in `folder`, in order: all of one split, finished, and of
    /// this very study, robot and settings.
    fn shard_records(&self, folder: &Path) -> Result<Vec<(Shard, ShardRecord)>, MapError> {
        let fail = |message: String| MapError::Merge {
            folder: folder.to_path_buf(),
            message,
        };
        let count = shard_count(folder)?;
        let now = self.identity();
        let digest = now.digests.combined();
        let chunks = self.source.len().div_ceil(self.chunk_size as u64);
        let record_path = |index| {
            let shard = Shard { index, count };
            folder.join(shard.folder_name()).join(SHARD_RECORD)
        };
        let missing: Vec<u64> = (1..=count)
            .filter(|&index| !record_path(index).is_file())
            .collect();
        if !missing.is_empty() {
            let (noun, verb) = if missing.len() == 1 {
                ("shard", "is")
            } else {
                ("shards", "are")
            };
            let first = missing[0];
            return Err(fail(format!(
                "{noun} {} of {count} {verb} missing or unfinished (no {SHARD_RECORD} in their shard-i-of-{count} folder): run or resume each with `hexamap map <study> --shard i/{count}`, e.g. --shard {first}/{count}",
                index_ranges(&missing)
            )));
        }
        let mut records = Vec::new();
        for index in 1..=count {
            let shard = Shard { index, count };
            let path = record_path(index);
            let text = std::fs::read_to_string(&path)
                .map_err(|e| fail(format!("{} cannot be read ({e})", path.display())))?;
            let record: ShardRecord = serde_json::from_str(&text)
                .map_err(|e| fail(format!("{} cannot be read ({e})", path.display())))?;
            if record.digest != digest
                || record.pose_count != now.pose_count
                || record.chunk_size != now.chunk_size
            {
                if let Some(formats) = self.formats_of(&record) {
                    return Err(fail(format!(
                        "the shards were written with `--formats {formats}`, not this merge's formats: merge with `hexamap merge <study> --formats {formats}`"
                    )));
                }
                return Err(fail(format!(
                    "shard {index} of {count} ({}) was run with another study, robot or settings than this merge's: if this is the wrong study file, merge with the one the shards ran; if that shard is stale, rerun it with `hexamap map <study> --shard {index}/{count} --force` (it overwrites that shard)",
                    folder.join(shard.folder_name()).display()
                )));
            }
            let expected = shard.chunks(chunks);
            if record.chunks != expected {
                return Err(fail(format!(
                    "shard {index} of {count} holds chunks {:?}, not {expected:?}",
                    record.chunks
                )));
            }
            records.push((shard, record));
        }
        Ok(records)
    }

    /// The formats the shard of `record` was written with, when this job's other
    /// formats are all that differ from it (`csv`, `hdf5` or `csv,hdf5`).
    fn formats_of(&self, record: &ShardRecord) -> Option<&'static str> {
        if record.pose_count != self.source.len() || record.chunk_size != self.chunk_size {
            return None;
        }
        let hdf5 = Some(self.hdf5_of_study);
        [
            ("csv", true, None),
            ("hdf5", false, hdf5),
            ("csv,hdf5", true, hdf5),
        ]
        .into_iter()
        .find(|(_, csv, hdf5)| self.digests_with(*csv, *hdf5).combined() == record.digest)
        .map(|(name, _, _)| name)
    }
}

/// Shard numbers written compactly: `2, 5-7`.
fn index_ranges(indices: &[u64]) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut k = 0;
    while k < indices.len() {
        let start = indices[k];
        let mut end = start;
        while k + 1 < indices.len() && indices[k + 1] == end + 1 {
            k += 1;
            end = indices[k];
        }
        parts.push(if end == start {
            start.to_string()
        } else {
            format!("{start}-{end}")
        });
        k += 1;
    }
    parts.join(", ")
}

/// The number of shards of the one split whose `shard-i-of-N` folders are in `folder`.
fn shard_count(folder: &Path) -> Result<u64, MapError> {
    let fail = |message: String| MapError::Merge {
        folder: folder.to_path_buf(),
        message,
    };
    if !folder.is_dir() {
        return Err(fail(
            "the folder does not exist: run `hexamap map <study> --shard i/N` for every i first, or give the folder the shards were written into with --output".into(),
        ));
    }
    let mut counts: Vec<u64> = std::fs::read_dir(folder)
        .map_err(io_error(folder))?
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            let rest = name.strip_prefix("shard-")?;
            rest.split_once("-of-")?.1.parse().ok()
        })
        .collect();
    counts.sort_unstable();
    counts.dedup();
    match counts.as_slice() {
        [n] => Ok(*n),
        [] => Err(fail(
            "no shard folders (shard-i-of-N): run `hexamap map <study> --shard i/N` for every i first".into(),
        )),
        many => Err(fail(format!(
            "shard folders of different splits ({many:?} shards): keep the folders of one split only"
        ))),
    }
}

/// Appends the data rows of the CSV map at `path` (everything after its header line).
fn append_csv_body(path: &Path, csv: &mut CsvMap) -> std::io::Result<()> {
    use std::io::Read;
    let mut file = std::io::BufReader::with_capacity(1 << 20, std::fs::File::open(path)?);
    let mut header = Vec::new();
    std::io::BufRead::read_until(&mut file, b'\n', &mut header)?;
    let mut block = vec![0u8; 8 << 20];
    let mut carry: Vec<u8> = Vec::new();
    loop {
        let n = file.read(&mut block)?;
        if n == 0 {
            break;
        }
        carry.extend_from_slice(&block[..n]);
        // Whole rows only; the rest waits for the next block.
        if let Some(last) = carry.iter().rposition(|&b| b == b'\n') {
            let rows = carry[..=last].iter().filter(|&&b| b == b'\n').count() as u64;
            csv.write_rows(&carry[..=last], rows)?;
            carry.drain(..=last);
        }
    }
    if !carry.is_empty() {
        return Err(std::io::Error::other(format!(
            "'{}' ends in the middle of a row: rerun that shard",
            path.display()
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    #[test]
    fn shard_numbers_are_written_as_ranges() {
        assert_eq!(super::index_ranges(&[2]), "2");
        assert_eq!(super::index_ranges(&[2, 5, 6, 7]), "2, 5-7");
        assert_eq!(super::index_ranges(&[1, 2, 4, 6, 7]), "1-2, 4, 6-7");
    }
}
