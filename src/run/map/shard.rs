//! Shards (`--shard i/N`): runs over a contiguous range of a sweep's chunks, each written
//! into `shard-i-of-N/` with the record its merge needs.

use crate::run::summary::Summary;
use std::ops::Range;

/// Part `index` (1-based) of `count` of a sweep: a contiguous range of its chunks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl std::str::FromStr for Shard {
    type Err = String;
    fn from_str(text: &str) -> Result<Shard, String> {
        let bad = || format!("--shard {text}: write i/N with 1 <= i <= N, e.g. --shard 2/8");
        let (i, n) = text.split_once('/').ok_or_else(bad)?;
        let index: u64 = i.trim().parse().map_err(|_| bad())?;
        let count: u64 = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl Shard {
    /// The folder of this shard's outputs inside the study's output folder.
    pub fn folder_name(&self) -> String {
        format!("shard-{}-of-{}", self.index, self.count)
    }

    /// Its chunks among `chunks`: shard k of N gets [k-1, k)·chunks/N.
    pub fn chunks(&self, chunks: u64) -> Range<u64> {
        let at = |k: u64| ((k as u128 * chunks as u128) / self.count as u128) as u64;
        at(self.index - 1)..at(self.index)
    }
}

/// Name of the record a finished shard leaves in its folder.
pub const SHARD_RECORD: &str = "shard.json";

/// What a finished shard leaves for `hexamap merge`.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub(super) struct ShardRecord {
    pub digest: String,
    pub shard: Shard,
    pub pose_count: u64,
    pub chunk_size: usize,
    pub chunks: Range<u64>,
    pub rows: Range<u64>,
    pub start_time_unix_s: f64,
    pub summary: Summary,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_split_the_chunks_without_gap_or_overlap() {
        for count in 1..=7 {
            let mut next = 0;
            for index in 1..=count {
                let range = Shard { index, count }.chunks(10);
                assert_eq!(range.start, next);
                next = range.end;
            }
            assert_eq!(next, 10);
        }
        assert_eq!("2/8".parse(), Ok(Shard { index: 2, count: 8 }));
        assert!("0/8".parse::<Shard>().is_err() && "9/8".parse::<Shard>().is_err());
        assert_eq!(Shard { index: 2, count: 8 }.folder_name(), "shard-2-of-8");
    }
}
