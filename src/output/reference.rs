//! The map rows as the writers made them before the column table: one hand-written walk
//! per row kind, kept for the tests only, as the frozen oracle the table must reproduce
//! cell for cell (and the CSV writer byte for byte).

use crate::kinematics::Pose;
use crate::metrics::dynamic::{DYNAMIC_COLUMN_COUNT, DynamicMetrics};
use crate::metrics::reduced::Reduced;
use crate::metrics::{Metrics, PoseResult};
use crate::output::Layout;
use crate::output::chunk::Chunk;
use crate::units::to_deg;

/// One cell of a map row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value<'a> {
    Number(f64),
    Flag(bool),
    Text(&'a str),
}

fn for_each_metric(m: &Metrics, mut cell: impl FnMut(Value)) {
    fn numbers<F: FnMut(Value)>(values: &[f64], cell: &mut F) {
        for v in values {
            cell(Value::Number(*v));
        }
    }
    numbers(&m.theta.map(to_deg), &mut cell);
    numbers(&[m.det_jx, m.det_jq, m.det_jx_n], &mut cell);
    numbers(&m.ti, &mut cell);
    numbers(&m.eig, &mut cell);
    cell(Value::Number(m.cond));
    cell(Value::Flag(m.in_band));
    numbers(&m.eigt, &mut cell);
    numbers(&m.eigr, &mut cell);
    cell(Value::Flag(m.in_band_t));
    cell(Value::Flag(m.in_band_r));
    for family in [&m.fcap, &m.vcap, &m.fmax, &m.vmax, &m.stiff] {
        numbers(family, &mut cell);
    }
    numbers(&m.fe, &mut cell);
    for d in &m.fe_dir {
        numbers(&[d.x, d.y, d.z], &mut cell);
    }
    numbers(&m.fe6, &mut cell);
    numbers(&m.ve6, &mut cell);
    cell(Value::Text(m.singularity.name()));
}

fn for_each_dynamic(d: &DynamicMetrics, mut cell: impl FnMut(f64)) {
    cell(d.tau_hold_max);
    cell(d.tau_accel_max);
    for t in d.tau_hold {
        cell(t);
    }
}

fn for_each_reduced(r: &Reduced, mut cell: impl FnMut(f64)) {
    cell(r.orientations as f64);
    for v in [
        r.reachable_fraction,
        r.in_band_fraction,
        r.in_band_t_fraction,
        r.in_band_r_fraction,
        r.cond_min,
        r.cond_mean,
        r.cond_max,
    ] {
        cell(v);
    }
    for family in [
        &r.fcap_min,
        &r.vcap_min,
        &r.fmax_min,
        &r.vmax_min,
        &r.stiff_min,
    ] {
        for v in family {
            cell(*v);
        }
    }
    for v in [r.fe_min_min, r.det_jx_n_min_abs, r.ti_min_abs] {
        cell(v);
    }
    cell(r.tau_hold_max_max);
    cell(r.tau_accel_max_max);
}

/// Every cell of a per-pose row (pose, reachable, status, metrics, dynamic metrics);
/// `None` for every metric of an unreachable pose.
pub fn for_each_cell(pose: &Pose, result: &PoseResult, mut cell: impl FnMut(Option<Value>)) {
    for v in pose.to_mm_deg() {
        cell(Some(Value::Number(v)));
    }
    match result {
        Ok(m) => {
            cell(Some(Value::Flag(true)));
            cell(Some(Value::Text("ok")));
            for_each_metric(m, |v| cell(Some(v)));
            for_each_dynamic(&m.dynamics, |v| cell(Some(Value::Number(v))));
        }
        Err(why) => {
            cell(Some(Value::Flag(false)));
            let status = why.status();
            cell(Some(Value::Text(&status)));
            for _ in 0..crate::output::metric_column_count() - 1 {
                cell(None);
            }
            cell(Some(Value::Text(
                crate::output::columns::UNREACHABLE_SINGULARITY,
            )));
            for _ in 0..DYNAMIC_COLUMN_COUNT {
                cell(None);
            }
        }
    }
}

/// Calls `cell(c, value)` for every written column `c` of row `i` of `chunk`, in order.
pub fn layout_cells(
    layout: &Layout,
    chunk: &Chunk,
    i: usize,
    mut cell: impl FnMut(usize, Option<Value>),
) {
    let canonical = layout.canonical_indices();
    let mut k = 0;
    let mut visit = |value: Option<Value>| {
        if let Some(c) = canonical.iter().position(|&j| j == k) {
            cell(c, value);
        }
        k += 1;
    };
    let pose = &chunk.poses[i];
    if layout.reduced {
        for v in &pose.to_mm_deg()[..3] {
            visit(Some(Value::Number(*v)));
        }
        for_each_reduced(&chunk.reduced[i], |v| visit(Some(Value::Number(v))));
    } else {
        for_each_cell(pose, &chunk.results[i], &mut visit);
    }
}

/// Every cell of `value` as the fast path holds it: flags 0 or 1, text and missing NaN.
pub fn number(value: Option<Value>) -> f64 {
    match value {
        None | Some(Value::Text(_)) => f64::NAN,
        Some(Value::Number(v)) => v,
        Some(Value::Flag(b)) => f64::from(u8::from(b)),
    }
}
