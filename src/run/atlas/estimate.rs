//! What an atlas run is expected to take, before anything is written: its nodes, edges
//! and crossings, the size of its files and its run time, scaled up from a sample of
//! stencils (a node and its next neighbour along every axis) spread over the grid.
//!
//! A stencil gives what the run does at its node: one evaluation a pose, and the
//! refinements of the node's edges, which are timed too. When the grid has no more nodes
//! than the sample, every node is a stencil and the counts are exact.

use super::{AtlasJob, band_node, band_rows, csv_text, edge_tasks, node_bits};
use crate::kinematics::Pose;
use crate::metrics::evaluate_batch;
use crate::run::map::sample_block;
use std::time::Instant;

/// Stencils sampled: a few tens of milliseconds on the shipped studies, and the same
/// sample on any machine, so the same estimate of what the run finds. Past the first
/// [`SAMPLE_ALWAYS`], sampling stops early after [`SAMPLE_SECONDS`] (a robot whose
/// refinements are very slow).
const SAMPLE_STENCILS: u64 = 4096;
const SAMPLE_ALWAYS: u64 = 256;
const SAMPLE_SECONDS: f64 = 1.0;
/// Stencils evaluated as one batch.
const STENCIL_BATCH: u64 = 32;
/// Bytes a crossing holds in memory: the struct and its two short strings.
pub(super) const CROSSING_BYTES: u64 = std::mem::size_of::<super::Crossing>() as u64 + 64;
/// Refinements timed at most: they cost tens of evaluations each.
const TIMED_REFINEMENTS: usize = 4096;

/// What an atlas run is expected to take.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AtlasEstimate {
    pub nodes: u64,
    /// Edges between neighbouring nodes.
    pub edges: u64,
    /// Crossings expected (rows of atlas.csv).
    pub crossings: u64,
    /// Near-singular nodes expected (rows of atlas-band.csv).
    pub band_nodes: u64,
    /// Bytes of atlas.csv, atlas-band.csv and atlas.h5 (0 when not written).
    pub csv_bytes: u64,
    pub band_bytes: u64,
    pub hdf5_bytes: u64,
    /// Bytes the run holds at its peak: two slabs of node values, and the crossings,
    /// kept until the files are written.
    pub memory: u64,
    /// Wall-clock seconds on the job's threads.
    pub seconds: f64,
    /// Stencils sampled; the counts are exact when every node was one.
    pub stencils: u64,
    pub exact: bool,
}

impl AtlasEstimate {
    /// The disk space the run needs: every file, written under a temporary name and
    /// renamed.
    pub fn space_needed(&self) -> u64 {
        self.csv_bytes + self.band_bytes + self.hdf5_bytes
    }
}

impl AtlasJob<'_> {
    /// The estimate of this atlas on `threads` threads, with atlas.h5 when `hdf5`.
    /// Evaluates on this thread; writes nothing.
    pub fn estimate(&self, threads: usize, hdf5: bool) -> AtlasEstimate {
        let (_, shape) = self.layout();
        let nodes = self.sampler.len();
        let strides = strides(&shape);
        let edges = edge_count(&shape, nodes);
        let count = SAMPLE_STENCILS.min(nodes);
        let node_at = |k: u64| sample_block(k, count, nodes);
        let th = self.settings.thresholds;
        let mut sample = Sample::default();
        // One untimed evaluation: the first in a process pays for loading the code.
        if nodes > 0 {
            let mut warm = Vec::new();
            let pose = [self.sampler.pose(node_at(0))];
            evaluate_batch(self.robot, &pose, self.mode, &self.settings, &mut warm);
        }
        let started = Instant::now();
        let mut k = 0;
        while k < count && (k < SAMPLE_ALWAYS || started.elapsed().as_secs_f64() < SAMPLE_SECONDS) {
            let batch: Vec<u64> = (k..(k + STENCIL_BATCH).min(count)).map(node_at).collect();
            k += batch.len() as u64;
            let mut poses: Vec<Pose> = Vec::new();
            let mut stencils = Vec::new();
            for &node in &batch {
                let first = poses.len();
                poses.push(self.sampler.pose(node));
                let mut neighbours = Vec::new();
                for (axis, &n) in shape.iter().enumerate() {
                    let position = (node / strides[axis]) % n as u64;
                    if position + 1 < n as u64 {
                        neighbours.push((axis, node + strides[axis]));
                        poses.push(self.sampler.pose(node + strides[axis]));
                    }
                }
                stencils.push((node, first, neighbours));
            }
            let clock = Instant::now();
            let mut results = Vec::new();
            evaluate_batch(self.robot, &poses, self.mode, &self.settings, &mut results);
            sample.evaluating += clock.elapsed().as_secs_f64();
            sample.evaluated += poses.len() as u64;
            for (node, first, neighbours) in stencils {
                sample.stencils += 1;
                let bits = node_bits(&results[first]);
                if let Some(n) = band_node(node, &poses[first], &results[first], &th) {
                    sample.band.push(n);
                }
                for (k, &(axis, neighbour)) in neighbours.iter().enumerate() {
                    sample.edges += 1;
                    let other = node_bits(&results[first + 1 + k]);
                    edge_tasks(bits, other, |task| {
                        sample.tasks += 1;
                        if sample.refined.len() < TIMED_REFINEMENTS {
                            let clock = Instant::now();
                            sample
                                .refined
                                .push(self.refine(node, axis, neighbour, task));
                            sample.refining += clock.elapsed().as_secs_f64();
                        }
                    });
                }
            }
        }
        sample.scale_up(self, nodes, edges, threads, hdf5)
    }
}

/// What the stencils gave.
#[derive(Default)]
struct Sample {
    stencils: u64,
    /// Poses evaluated and the seconds they took.
    evaluated: u64,
    evaluating: f64,
    /// Edges looked at and the refinements they needed.
    edges: u64,
    tasks: u64,
    /// The first refinements, and the seconds they took.
    refined: Vec<super::Crossing>,
    refining: f64,
    band: Vec<super::BandNode>,
}

impl Sample {
    fn scale_up(
        self,
        job: &AtlasJob,
        nodes: u64,
        edges: u64,
        threads: usize,
        hdf5: bool,
    ) -> AtlasEstimate {
        let per = |part: u64, whole: u64, of: u64| {
            if whole == 0 {
                0.0
            } else {
                part as f64 / whole as f64 * of as f64
            }
        };
        let crossings = per(self.tasks, self.edges, edges).round() as u64;
        let band_nodes = per(self.band.len() as u64, self.stencils, nodes).round() as u64;
        let per_pose = if self.evaluated == 0 {
            0.0
        } else {
            self.evaluating / self.evaluated as f64
        };
        let per_refinement = if self.refined.is_empty() {
            0.0
        } else {
            self.refining / self.refined.len() as f64
        };
        let computing =
            (nodes as f64 * per_pose + crossings as f64 * per_refinement) / threads.max(1) as f64;
        // Bytes a row of each file, from the sample's own rows.
        let (_, shape) = job.layout();
        let atlas = super::Atlas {
            axes: job.layout().0,
            shape,
            crossings: self.refined,
            nodes: 0,
            reachable: 0,
            edges: 0,
            band: super::BandCounts::default(),
            seconds_nodes: 0.0,
            seconds_refining: 0.0,
        };
        let header = csv_text(&super::Atlas {
            crossings: Vec::new(),
            ..atlas.clone()
        })
        .len() as u64;
        let clock = Instant::now();
        let rows_bytes = csv_text(&atlas).len() as u64 - header;
        let per_row_written = clock.elapsed().as_secs_f64() / atlas.crossings.len().max(1) as f64;
        let csv_bytes =
            header + per(rows_bytes, atlas.crossings.len() as u64, crossings).round() as u64;
        let band_header = super::BAND_HEADER.len() as u64;
        let band_bytes = band_header
            + per(
                band_rows(&self.band).len() as u64,
                self.band.len() as u64,
                band_nodes,
            )
            .round() as u64;
        // Eight bytes a cell, and a megabyte of metadata and chunk tables.
        let columns = super::table().columns().len() as u64;
        let hdf5_bytes = if hdf5 {
            (1 << 20) + crossings * columns * 8
        } else {
            0
        };
        AtlasEstimate {
            nodes,
            edges,
            crossings,
            band_nodes,
            csv_bytes,
            band_bytes,
            hdf5_bytes,
            memory: job
                .slab_memory()
                .1
                .saturating_add(crossings.saturating_mul(CROSSING_BYTES)),
            // The files are written on one thread.
            seconds: computing + crossings as f64 * per_row_written,
            stencils: self.stencils,
            exact: self.stencils == nodes,
        }
    }
}

/// The index strides of a node array of `shape` (the last axis fastest).
pub(super) fn strides(shape: &[usize]) -> Vec<u64> {
    let mut strides = vec![1u64; shape.len()];
    for k in (0..shape.len().saturating_sub(1)).rev() {
        strides[k] = strides[k + 1] * shape[k + 1] as u64;
    }
    strides
}

/// Edges between neighbouring nodes of an array of `shape` holding `nodes` nodes.
fn edge_count(shape: &[usize], nodes: u64) -> u64 {
    shape
        .iter()
        .filter(|&&n| n > 0)
        .map(|&n| nodes / n as u64 * (n as u64 - 1))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_and_strides_count_every_neighbour_once() {
        assert_eq!(strides(&[4, 3, 2]), vec![6, 2, 1]);
        // 4x3x2: 3*3*2 along the first axis, 4*2*2 along the second, 4*3*1 the third.
        assert_eq!(edge_count(&[4, 3, 2], 24), 18 + 16 + 12);
        assert_eq!(edge_count(&[10], 10), 9);
        assert_eq!(edge_count(&[1, 5], 5), 4);
    }
}
