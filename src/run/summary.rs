//! The summary of a map, accumulated chunk by chunk in sampler order: counts, the global
//! conditioning index, the extremes of every per-DOF index (and of the dynamic torques,
//! when computed) and where they occur, the workspace measure of position grids and the
//! grid edges across which det Jx changes sign.

use crate::kinematics::Pose;
use crate::metrics::Metrics;
use crate::metrics::reduced::Reduced;
use crate::output::chunk::{Chunk, ChunkSink};
use crate::output::columns::map_table;
use crate::sampling::GridShape;
use serde_json::{Map, Value, json};
use std::collections::VecDeque;

#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
struct Extreme {
    value: f64,
    index: u64,
    /// The pose in SI coordinates (x, y, z, roll, pitch, yaw).
    pose: [f64; 6],
}

/// Running summary; feed it every chunk in order, then call [`Summary::to_json`]. It is
/// serialisable so a checkpoint can carry it across a stop and `--resume`.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
#[serde(from = "SummaryFile", into = "SummaryFile")]
pub struct Summary {
    grid: Option<GridShape>,
    poses: u64,
    reachable: u64,
    in_band: [u64; 3],
    /// Σ 1/cond in fixed point (units of 2⁻⁶⁴): an exact integer sum, so the index is
    /// the same whatever order the poses are added in (shards, resumes).
    inverse_cond_sum: u128,
    /// (min, max) of every column the map's table gives extremes of
    /// ([`Column::extremes`](crate::output::columns::Column::extremes)), in table order.
    extremes: Vec<Option<(Extreme, Extreme)>>,
    /// Signs of det_jx for the last `stride of the first axis` poses (0: unreachable).
    recent_signs: VecDeque<i8>,
    sign_changes: u64,
    /// A reduced map: counts are of positions, and these of fully reachable ones.
    reduced: bool,
    fully_reachable: u64,
    /// Strides of the grid axes, kept so the per-pose path does not recompute them.
    strides: Vec<u64>,
}

/// [`Summary`] as checkpoints and shard files hold it, in the layout they have always
/// had (so a run stopped or sharded by an earlier build resumes and merges): the
/// extremes as five per-DOF families of six, then the two torques, then (`more`) any
/// column added to the table since.
#[derive(serde::Serialize, serde::Deserialize)]
struct SummaryFile {
    grid: Option<GridShape>,
    poses: u64,
    reachable: u64,
    in_band: [u64; 3],
    inverse_cond_sum: u128,
    extremes: Vec<[Option<(Extreme, Extreme)>; 6]>,
    #[serde(default)]
    torques: [Option<(Extreme, Extreme)>; 2],
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    more: Vec<Option<(Extreme, Extreme)>>,
    recent_signs: VecDeque<i8>,
    sign_changes: u64,
    reduced: bool,
    fully_reachable: u64,
    strides: Vec<u64>,
}

/// Extremes the file layout keeps as families ([`SummaryFile::extremes`]).
const FAMILY_EXTREMES: usize = 5 * 6;

impl From<Summary> for SummaryFile {
    fn from(s: Summary) -> Self {
        let mut flat = s.extremes;
        flat.resize(flat.len().max(FAMILY_EXTREMES + 2), None);
        let more = flat.split_off(FAMILY_EXTREMES + 2);
        let torques = [flat[FAMILY_EXTREMES], flat[FAMILY_EXTREMES + 1]];
        let families = flat[..FAMILY_EXTREMES].chunks(6);
        SummaryFile {
            grid: s.grid,
            poses: s.poses,
            reachable: s.reachable,
            in_band: s.in_band,
            inverse_cond_sum: s.inverse_cond_sum,
            extremes: families.map(|f| f.try_into().expect("six")).collect(),
            torques,
            more,
            recent_signs: s.recent_signs,
            sign_changes: s.sign_changes,
            reduced: s.reduced,
            fully_reachable: s.fully_reachable,
            strides: s.strides,
        }
    }
}

impl From<SummaryFile> for Summary {
    fn from(f: SummaryFile) -> Self {
        let mut extremes: Vec<_> = f.extremes.into_iter().flatten().collect();
        extremes.resize(FAMILY_EXTREMES, None);
        extremes.extend(f.torques);
        extremes.extend(f.more);
        extremes.resize(extreme_count().max(extremes.len()), None);
        Summary {
            grid: f.grid,
            poses: f.poses,
            reachable: f.reachable,
            in_band: f.in_band,
            inverse_cond_sum: f.inverse_cond_sum,
            extremes,
            recent_signs: f.recent_signs,
            sign_changes: f.sign_changes,
            reduced: f.reduced,
            fully_reachable: f.fully_reachable,
            strides: f.strides,
        }
    }
}

/// 1.0 in the fixed point of [`Summary::inverse_cond_sum`].
const FIXED_ONE: f64 = 18_446_744_073_709_551_616.0;

/// The `summary.json` keys of the extremes, from the map's column table, in its order.
fn extreme_keys(reduced: bool) -> Vec<String> {
    let columns = map_table(reduced).columns().iter();
    columns.filter_map(|c| c.extremes.clone()).collect()
}

/// How many extremes a summary keeps: as many per pose as reduced (a test holds them
/// together).
fn extreme_count() -> usize {
    map_table(false).extremes_len()
}

/// The side of det Jx = 0 a pose is on: −0 and +0 are the same side (a robot whose Jx is
/// exactly singular everywhere has no sign change), NaN none (0).
fn det_sign(det_jx: f64) -> i8 {
    (det_jx + 0.0).signum() as i8
}

/// Notes `value` at `index` in the (min, max) of `slot`; non-finite values (a metric
/// that does not exist there) are left out.
fn note(slot: &mut Option<(Extreme, Extreme)>, value: f64, index: u64, pose: &Pose) {
    if !value.is_finite() {
        return;
    }
    let here = Extreme {
        value,
        index,
        pose: pose.coordinates(),
    };
    match slot {
        None => *slot = Some((here, here)),
        Some((lo, hi)) => {
            if value < lo.value {
                *lo = here;
            }
            if value > hi.value {
                *hi = here;
            }
        }
    }
}

/// [`note`] of each value of `row` in its column's slot of `extremes`, whose values
/// `bounds` holds (and is kept holding).
fn note_row(
    extremes: &mut [Option<(Extreme, Extreme)>],
    bounds: &mut Bounds,
    row: &[f64],
    index: u64,
    pose: &Pose,
) {
    if !bounds.any_beaten(row) {
        return;
    }
    for (c, (slot, &value)) in extremes.iter_mut().zip(row).enumerate() {
        if bounds.beaten(c, value) {
            note(slot, value, index, pose);
            bounds.set(c, slot);
        }
    }
}

/// The values of the extremes so far, side by side (+∞ and −∞ where a column has none):
/// most poses beat none of them, and one branch-free pass over a row says so.
struct Bounds {
    lo: Vec<f64>,
    hi: Vec<f64>,
}

impl Bounds {
    fn of(extremes: &[Option<(Extreme, Extreme)>]) -> Bounds {
        let mut bounds = Bounds {
            lo: vec![f64::INFINITY; extremes.len()],
            hi: vec![f64::NEG_INFINITY; extremes.len()],
        };
        for (c, slot) in extremes.iter().enumerate() {
            bounds.set(c, slot);
        }
        bounds
    }

    fn set(&mut self, c: usize, slot: &Option<(Extreme, Extreme)>) {
        if let Some((lo, hi)) = slot {
            (self.lo[c], self.hi[c]) = (lo.value, hi.value);
        }
    }

    /// Whether [`note`] would change column `c`'s slot.
    #[inline]
    fn beaten(&self, c: usize, value: f64) -> bool {
        beats(value, self.lo[c], self.hi[c])
    }

    /// Whether any value of `row` beats its column's extremes, with no branch in the loop
    /// (the compiler takes it in SIMD lanes).
    fn any_beaten(&self, row: &[f64]) -> bool {
        let mut any = false;
        for ((&value, &lo), &hi) in row.iter().zip(&self.lo).zip(&self.hi) {
            any |= beats(value, lo, hi);
        }
        any
    }
}

/// `value` finite and strictly beyond `lo` or `hi` (so ties keep the earlier pose); by
/// bitwise `&` and `|`, which need no branch.
#[inline(always)]
fn beats(value: f64, lo: f64, hi: f64) -> bool {
    (value.abs() < f64::INFINITY) & ((value < lo) | (value > hi))
}

/// Joins the (min, max) of a later part of the sweep into `slot`. Strict comparisons: on
/// a tie the earlier pose stays, as in one run.
fn merge_extremes(slot: &mut Option<(Extreme, Extreme)>, later: &Option<(Extreme, Extreme)>) {
    match (slot.as_mut(), later) {
        (_, None) => {}
        (None, Some(o)) => *slot = Some(*o),
        (Some((lo, hi)), Some((olo, ohi))) => {
            if olo.value < lo.value {
                *lo = *olo;
            }
            if ohi.value > hi.value {
                *hi = *ohi;
            }
        }
    }
}

impl Summary {
    pub fn new(grid: Option<GridShape>) -> Self {
        Summary {
            grid: grid.clone(),
            poses: 0,
            reachable: 0,
            in_band: [0; 3],
            inverse_cond_sum: 0,
            extremes: vec![None; extreme_count()],
            recent_signs: VecDeque::new(),
            sign_changes: 0,
            reduced: false,
            fully_reachable: 0,
            strides: grid
                .as_ref()
                .map(|g| Self::strides(&g.lengths))
                .unwrap_or_default(),
        }
    }

    /// Strides of the grid axes (elements between neighbours along each axis).
    fn strides(lengths: &[usize]) -> Vec<u64> {
        let mut strides = vec![1u64; lengths.len()];
        for k in (0..lengths.len().saturating_sub(1)).rev() {
            strides[k] = strides[k + 1] * lengths[k + 1] as u64;
        }
        strides
    }

    /// Notes the extremes of row `k` of `chunk` (`cells`: scratch of
    /// [`extreme_count`] values; `bounds`: the values of the extremes so far).
    fn add_extremes(&mut self, chunk: &Chunk, k: usize, cells: &mut [f64], bounds: &mut Bounds) {
        map_table(self.reduced).fill_extremes(chunk, k, cells);
        let (index, pose) = (chunk.first + k as u64, &chunk.poses[k]);
        note_row(&mut self.extremes, bounds, cells, index, pose);
    }

    /// `place`: the pose's position on each grid axis ([`Summary::place_of`]; empty
    /// without a grid).
    fn add(&mut self, place: &[u64], metrics: Option<&Metrics>) {
        self.poses += 1;
        let sign = match metrics {
            Some(m) => {
                self.reachable += 1;
                self.in_band[0] += u64::from(m.in_band);
                self.in_band[1] += u64::from(m.in_band_t);
                self.in_band[2] += u64::from(m.in_band_r);
                self.add_inverse_cond(m.cond);
                det_sign(m.det_jx)
            }
            None => 0,
        };
        if self.grid.is_some() {
            let window = self.strides[0] as usize;
            // The neighbour one step back along each axis, unless the pose is first on it.
            for (&position_on_axis, &stride) in place.iter().zip(&self.strides) {
                if position_on_axis == 0 || sign == 0 {
                    continue;
                }
                let back = self.recent_signs.len() - stride as usize;
                let neighbour = self.recent_signs[back];
                if neighbour != 0 && neighbour != sign {
                    self.sign_changes += 1;
                }
            }
            self.recent_signs.push_back(sign);
            if self.recent_signs.len() > window {
                self.recent_signs.pop_front();
            }
        }
    }

    /// The position of pose `index` on each grid axis (empty without a grid).
    fn place_of(&self, index: u64) -> Vec<u64> {
        let lengths = self.grid.as_ref().map_or(&[][..], |g| &g.lengths[..]);
        let strides = self.strides.iter().zip(lengths);
        strides.map(|(&s, &n)| (index / s) % n as u64).collect()
    }

    /// `place` moved on to the next pose's, as [`Summary::place_of`] would give it: the
    /// last axis runs fastest. Two divisions per axis and pose were 2 % of a map.
    fn advance(&self, place: &mut [u64]) {
        let lengths = self.grid.as_ref().map_or(&[][..], |g| &g.lengths[..]);
        for (at, &n) in place.iter_mut().zip(lengths).rev() {
            *at += 1;
            if *at < n as u64 {
                return;
            }
            *at = 0;
        }
    }

    /// Adds 1/cond (in (0, 1] for a finite cond ≥ 1) to the conditioning sum.
    fn add_inverse_cond(&mut self, cond: f64) {
        if cond.is_finite() && cond > 0.0 {
            self.inverse_cond_sum += ((1.0 / cond).min(1.0) * FIXED_ONE).round() as u128;
        }
    }

    /// Poses before its first whose det Jx signs a part of a grid sweep that does not
    /// start at pose 0 needs, to count the sign changes on the edges reaching back
    /// across its start ([`Summary::prime`]); 0 when there are none to count.
    pub fn lookback(&self) -> u64 {
        match &self.grid {
            Some(_) if !self.reduced => self.strides.first().copied().unwrap_or(0),
            _ => 0,
        }
    }

    /// Gives a part of a sweep that starts at pose `first` the det Jx signs of the poses
    /// just before it (at most [`Summary::lookback`] of them, from `first - signs.len()`;
    /// 0 for an unreachable pose), so that it counts the edges across its start.
    pub fn prime(&mut self, signs: impl IntoIterator<Item = i8>) {
        self.recent_signs = signs.into_iter().collect();
    }

    /// The det Jx sign a summary keeps for a pose (0 when unreachable).
    pub fn sign_of(result: &crate::metrics::PoseResult) -> i8 {
        result.as_ref().map_or(0, |m| det_sign(m.det_jx))
    }

    /// Appends the summary of the poses that follow this one's (the next part of the
    /// same sweep, primed with [`Summary::prime`]): the result is the summary of both
    /// parts as one run would have made it.
    pub fn merge(&mut self, later: &Summary) {
        self.poses += later.poses;
        self.reachable += later.reachable;
        for k in 0..3 {
            self.in_band[k] += later.in_band[k];
        }
        self.inverse_cond_sum += later.inverse_cond_sum;
        self.sign_changes += later.sign_changes;
        self.reduced |= later.reduced;
        self.fully_reachable += later.fully_reachable;
        for (slot, other) in self.extremes.iter_mut().zip(&later.extremes) {
            merge_extremes(slot, other);
        }
        self.recent_signs = later.recent_signs.clone();
    }

    /// One position of a reduced map: counted when any orientation is reachable, in a
    /// band when every orientation is in it; the conditioning index averages
    /// 1/cond_mean. (Its extremes are those of the reduced table's columns: the worst
    /// cases over orientations.)
    fn add_reduced(&mut self, row: &Reduced) {
        self.reduced = true;
        self.poses += 1;
        if row.reachable_fraction > 0.0 {
            self.reachable += 1;
            self.add_inverse_cond(row.cond_mean);
        }
        if row.reachable_fraction == 1.0 {
            self.fully_reachable += 1;
        }
        for (k, fraction) in [
            row.in_band_fraction,
            row.in_band_t_fraction,
            row.in_band_r_fraction,
        ]
        .iter()
        .enumerate()
        {
            self.in_band[k] += u64::from(*fraction == 1.0);
        }
    }

    /// Rows seen (poses, or positions of a reduced map).
    pub fn rows(&self) -> u64 {
        self.poses
    }

    /// Rows reachable throughout: reachable poses, or positions reachable at every
    /// orientation.
    pub fn fully_reachable_rows(&self) -> u64 {
        if self.reduced {
            self.fully_reachable
        } else {
            self.reachable
        }
    }

    /// Rows inside the band (0), the translational (1) or the rotational one (2): poses,
    /// or positions inside it at every orientation.
    pub fn in_band_rows(&self, band: usize) -> u64 {
        self.in_band[band]
    }

    /// The mean of 1/cond over the reachable poses (of 1/cond_mean over the reachable
    /// positions of a reduced map); NaN when none is reachable.
    pub fn global_conditioning_index(&self) -> f64 {
        if self.reachable > 0 {
            self.inverse_cond_sum as f64 / FIXED_ONE / self.reachable as f64
        } else {
            f64::NAN
        }
    }

    /// The summary as `summary.json` holds it.
    pub fn to_json(&self) -> Value {
        let mut object = Map::new();
        if self.reduced {
            object.insert("reduced".into(), json!(true));
            object.insert(
                "positions_fully_reachable".into(),
                json!(self.fully_reachable),
            );
        }
        object.insert(
            if self.reduced { "positions" } else { "poses" }.into(),
            json!(self.poses),
        );
        object.insert("reachable".into(), json!(self.reachable));
        object.insert("in_band".into(), json!(self.in_band[0]));
        object.insert("in_band_t".into(), json!(self.in_band[1]));
        object.insert("in_band_r".into(), json!(self.in_band[2]));
        object.insert(
            "global_conditioning_index".into(),
            json!(self.global_conditioning_index()),
        );
        if let Some(grid) = &self.grid {
            object.insert("grid_shape".into(), json!(grid.lengths));
            object.insert("grid_axes".into(), json!(grid.axes));
            let values: Map<String, Value> = grid
                .axes
                .iter()
                .zip(&grid.values)
                .map(|(axis, v)| {
                    let unit = if ["x", "y", "z"].contains(&axis.as_str()) {
                        "mm"
                    } else {
                        "deg"
                    };
                    (format!("{axis}_{unit}"), json!(v))
                })
                .collect();
            object.insert("grid_axis_values".into(), Value::Object(values));
            if !self.reduced {
                object.insert("det_jx_sign_change_edges".into(), json!(self.sign_changes));
            }
            if let Some(spacing) = &grid.position_spacing {
                let cell: f64 = spacing.iter().product();
                let key = match spacing.len() {
                    1 => "workspace_length_m",
                    2 => "workspace_area_m2",
                    _ => "workspace_volume_m3",
                };
                object.insert(key.into(), json!(cell * self.reachable as f64));
                if self.reduced {
                    let key = key.replacen("workspace", "dexterous_workspace", 1);
                    object.insert(key, json!(cell * self.fully_reachable as f64));
                }
            }
        }
        let extreme = |e: &Extreme| json!({ "value": e.value, "index": e.index, "pose_mm_deg": Pose::from_coordinates(e.pose).to_mm_deg() });
        for (slot, name) in self.extremes.iter().zip(extreme_keys(self.reduced)) {
            if let Some((lo, hi)) = slot {
                object.insert(name, json!({ "min": extreme(lo), "max": extreme(hi) }));
            }
        }
        Value::Object(object)
    }
}

impl ChunkSink for Summary {
    fn write(&mut self, chunk: &Chunk, _encoded: Vec<u8>) -> std::io::Result<()> {
        let mut cells = vec![0.0; extreme_count()];
        let mut bounds = Bounds::of(&self.extremes);
        let mut place = self.place_of(chunk.first);
        for (k, result) in chunk.results.iter().enumerate() {
            self.add(&place, result.as_ref().ok());
            self.advance(&mut place);
            if result.is_ok() {
                self.add_extremes(chunk, k, &mut cells, &mut bounds);
            }
        }
        for (k, row) in chunk.reduced.iter().enumerate() {
            self.add_reduced(row);
            self.add_extremes(chunk, k, &mut cells, &mut bounds);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::{MetricSettings, evaluate};
    use crate::robot::presets::preset;

    /// A summary of a few poses, half of them unreachable.
    fn some_summary() -> Summary {
        let robot = preset("paper").unwrap();
        let settings = MetricSettings::for_robot(&robot);
        let poses: Vec<Pose> = (0..8)
            .map(|k| Pose::from_mm_deg([k as f64 * 20.0, 0.0, -430.0, 0.0, 0.0, 0.0]))
            .collect();
        let mut far = poses[0];
        far.position.x = 5.0;
        let mut all = poses.clone();
        all.push(far);
        let results = all
            .iter()
            .map(|p| evaluate(&robot, p, robot.mode, &settings))
            .collect();
        let chunk = Chunk {
            first: 0,
            poses: all,
            results,
            reduced: Vec::new(),
        };
        let mut summary = Summary::new(None);
        summary.write(&chunk, Vec::new()).unwrap();
        summary
    }

    /// Checkpoints and shard files keep the layout of earlier builds (five families of
    /// six extremes, then the torques), and read back to the same summary.
    #[test]
    fn a_saved_summary_keeps_its_layout_and_reads_back_the_same() {
        let summary = some_summary();
        let json = summary.to_json();
        assert_eq!(json["reachable"], 8);
        assert!(json["fcap_x"]["min"]["value"].as_f64().unwrap() > 0.0);
        let saved = serde_json::to_value(&summary).unwrap();
        let families = saved["extremes"].as_array().unwrap();
        assert_eq!(families.len(), 5);
        assert!(families.iter().all(|f| f.as_array().unwrap().len() == 6));
        assert_eq!(saved["torques"].as_array().unwrap().len(), 2);
        assert!(saved.get("more").is_none());
        let back: Summary = serde_json::from_value(saved.clone()).unwrap();
        assert_eq!(back.to_json(), json);
        // Files from before the torques were kept still read.
        let mut older = saved;
        older.as_object_mut().unwrap().remove("torques");
        let back: Summary = serde_json::from_value(older).unwrap();
        assert_eq!(back.to_json(), json);
    }

    /// −0 and +0 are one side of det Jx = 0: a grid of both counts no sign change; −1
    /// and +1 count one.
    #[test]
    fn minus_and_plus_zero_are_not_a_sign_change() {
        let robot = preset("paper").unwrap();
        let settings = MetricSettings::for_robot(&robot);
        let pose = Pose::from_mm_deg([0.0, 0.0, -430.0, 0.0, 0.0, 0.0]);
        let m = evaluate(&robot, &pose, robot.mode, &settings).unwrap();
        // (Struct update syntax in this closure makes rustc 1.95 panic: set the field.)
        let with_det = |det_jx: f64| {
            let mut one = m;
            one.det_jx = det_jx;
            one
        };
        let changes = |dets: &[f64]| -> u64 {
            let results = dets.iter().map(|&det| Ok(with_det(det))).collect();
            let chunk = Chunk {
                first: 0,
                poses: vec![pose; dets.len()],
                results,
                reduced: Vec::new(),
            };
            let grid = GridShape {
                axes: vec!["x".into()],
                lengths: vec![dets.len()],
                position_spacing: None,
                values: Vec::new(),
            };
            let mut summary = Summary::new(Some(grid));
            summary.write(&chunk, Vec::new()).unwrap();
            summary.to_json()["det_jx_sign_change_edges"]
                .as_u64()
                .unwrap()
        };
        assert_eq!(changes(&[-0.0, 0.0, -0.0, 0.0]), 0);
        assert_eq!(changes(&[-1.0, 1.0]), 1);
        assert_eq!(changes(&[-1.0, f64::NAN, 1.0]), 0);
        assert_eq!(Summary::sign_of(&Ok(with_det(-0.0))), 1);
    }

    /// Advancing a grid place pose by pose gives the place computed from the index, on
    /// grids with axes of length 1 and chunks starting anywhere.
    #[test]
    fn advancing_a_grid_place_is_computing_it_from_the_index() {
        for lengths in [vec![7], vec![3, 1, 4, 2], vec![1, 5], vec![2, 3, 1]] {
            let grid = GridShape {
                axes: vec!["x".into(); lengths.len()],
                lengths: lengths.clone(),
                position_spacing: None,
                values: Vec::new(),
            };
            let summary = Summary::new(Some(grid));
            let total: usize = lengths.iter().product();
            for first in 0..total as u64 {
                let mut place = summary.place_of(first);
                for index in first..total as u64 {
                    assert_eq!(place, summary.place_of(index), "{lengths:?} at {index}");
                    summary.advance(&mut place);
                }
            }
        }
        assert!(Summary::new(None).place_of(5).is_empty());
    }

    /// Rows noted through [`Bounds`] give the slots [`note`] of every value gives, bit for
    /// bit: ties (the earlier pose stays), ±0, NaN and ±∞ (left out), and bounds made
    /// afresh from the slots every few rows (one per chunk).
    #[test]
    fn noting_rows_through_bounds_is_noting_every_value() {
        let specials = [
            0.0,
            -0.0,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1.5,
            -1.5,
        ];
        let columns = 5;
        let (mut fast, mut plain) = (vec![None; columns], vec![None; columns]);
        let mut bounds = Bounds::of(&fast);
        let mut seed = 7u64;
        for index in 0..2000u64 {
            if index % 37 == 0 {
                bounds = Bounds::of(&fast);
            }
            let row: Vec<f64> = (0..columns)
                .map(|c| {
                    seed = seed
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    let pick = (seed >> 33) as usize;
                    match c {
                        // Few distinct values: ties all the time.
                        0 => (pick % 5) as f64 - 2.0,
                        1 => specials[pick % specials.len()],
                        // A column that keeps beating its maximum.
                        2 => index as f64 * 0.25,
                        _ => (pick % 100_000) as f64 * 1e-3 - 50.0,
                    }
                })
                .collect();
            let pose = Pose::from_mm_deg([index as f64, 0.0, -430.0, 0.0, 0.0, 0.0]);
            note_row(&mut fast, &mut bounds, &row, index, &pose);
            for (slot, &value) in plain.iter_mut().zip(&row) {
                note(slot, value, index, &pose);
            }
        }
        let bits = |s: &[Option<(Extreme, Extreme)>]| -> Vec<_> {
            let bits = |e: &Extreme| (e.value.to_bits(), e.index, e.pose.map(f64::to_bits));
            s.iter()
                .map(|s| s.as_ref().map(|(lo, hi)| (bits(lo), bits(hi))))
                .collect()
        };
        assert_eq!(bits(&fast), bits(&plain));
        assert!(fast.iter().all(Option::is_some));
    }

    /// The extremes come from the column table: one per keyed column, at its pose.
    #[test]
    fn the_extremes_are_those_of_the_tables_keyed_columns() {
        let json = some_summary().to_json();
        for key in extreme_keys(false).iter().take(FAMILY_EXTREMES) {
            let min = json[key]["min"]["value"].as_f64().unwrap();
            let max = json[key]["max"]["value"].as_f64().unwrap();
            assert!(min <= max, "{key}");
        }
        assert!(
            json.get("tau_hold_max_nm").is_none(),
            "no dynamics computed"
        );
        assert_eq!(extreme_keys(true).len(), extreme_count());
    }
}
