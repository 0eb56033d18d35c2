//! The atlas's column tables (`atlas.csv`, `atlas.h5`, `atlas-band.csv`) and
//! `atlas-summary.json`.

use super::job::{Atlas, AtlasJob, BandNode, CrossingType, ti_min_abs};
use crate::metrics::Metrics;
use crate::output::columns::{Kind, Role, Table};
use crate::output::hdf5::AttributeValue;
use crate::robot::CHAINS;
use crate::units::to_deg;
use serde_json::{Map, Value, json};
use std::borrow::Cow;
use std::path::Path;

/// The columns of `atlas.csv` and `atlas.h5`: one row a crossing.
pub fn table() -> Table<Atlas> {
    use crate::output::columns::{named, numbered};
    let mut t: Table<Atlas> = Table::default();
    let (float, count, key) = (Kind::Float, Kind::Count, Role::Key);
    let text = |t: &mut Table<Atlas>, name: &str, value: fn(&Atlas, usize) -> &str| {
        t.text_column(name, "text", TEXT_WIDTH, key, move |a, i| {
            Cow::Borrowed(value(a, i))
        });
    };
    t.poses(key, 6, |a, i| a.crossings[i].pose);
    text(&mut t, "type", |a, i| a.crossings[i].kind.name());
    t.numbers(count, key, named(&["chain"], "1"), |a, i, o| {
        let c = &a.crossings[i];
        o[0] = match c.kind {
            CrossingType::Boundary => f64::NAN,
            _ => c.chain.map_or(f64::NAN, |j| j as f64),
        }
    });
    text(&mut t, "limit", |a, i| {
        a.crossings[i].limit.as_deref().unwrap_or("")
    });
    text(&mut t, "quantity", |a, i| &a.crossings[i].quantity);
    let value = vec![("value".to_string(), "mm, deg or 1, as `quantity` says")];
    t.numbers(float, key, value, |a, i, o| o[0] = a.crossings[i].value);
    t.numbers(count, key, named(&["node"], "1"), |a, i, o| {
        o[0] = a.crossings[i].node as f64
    });
    text(&mut t, "axis", |a, i| &a.axes[a.crossings[i].axis]);
    t.numbers(
        count,
        key,
        named(&["neighbour", "converged"], "1"),
        |a, i, o| {
            let c = &a.crossings[i];
            o.copy_from_slice(&[c.neighbour as f64, f64::from(u8::from(c.converged))])
        },
    );
    // The metrics at the refined point, where it has them.
    let metrics = |t: &mut Table<Atlas>, kind, columns, value: fn(&Metrics, &mut [f64])| {
        t.numbers(
            kind,
            key,
            columns,
            move |a: &Atlas, i, o: &mut [f64]| match &a.crossings[i].metrics {
                Some(m) => value(m, o),
                None => o.fill(f64::NAN),
            },
        );
    };
    let singular = vec![
        ("det_jx".to_string(), "m^9"),
        ("det_jx_n".to_string(), "1"),
        ("ti_min_abs".to_string(), "1"),
        ("cond".to_string(), "1"),
        ("fe_min".to_string(), "N per N·m"),
    ];
    metrics(&mut t, float, singular, |m, o| {
        o.copy_from_slice(&[m.det_jx, m.det_jx_n, ti_min_abs(&m.ti), m.cond, m.fe[0]])
    });
    metrics(&mut t, count, named(&["in_band"], "1"), |m, o| {
        o[0] = f64::from(u8::from(m.in_band))
    });
    metrics(
        &mut t,
        float,
        numbered("theta", CHAINS, "_deg", "deg"),
        |m, o| o.copy_from_slice(&m.theta.map(to_deg)),
    );
    metrics(&mut t, float, numbered("ti", CHAINS, "", "1"), |m, o| {
        o.copy_from_slice(&m.ti)
    });
    t
}

/// Bytes of the atlas's text cells in HDF5.
const TEXT_WIDTH: usize = 24;

/// `atlas.csv`: a header of the [`table`]'s columns, one row a crossing, empty cells
/// where a value does not exist, floats in their shortest round-trip form.
pub fn csv_text(atlas: &Atlas) -> String {
    let mut bytes = Vec::new();
    crate::output::csv::write_table(&mut bytes, &table(), atlas, atlas.crossings.len())
        .expect("writing to memory");
    String::from_utf8(bytes).expect("the CSV writer writes UTF-8")
}

/// The columns of `atlas-band.csv`: one row a near-singular node.
pub fn band_table() -> Table<[BandNode]> {
    use crate::output::columns::named;
    let mut t: Table<[BandNode]> = Table::default();
    let key = Role::Key;
    t.numbers(Kind::Count, key, named(&["node"], "1"), |n, i, o| {
        o[0] = n[i].node as f64
    });
    t.poses(key, 6, |n, i| n[i].pose);
    let values = named(&["det_jx_n", "ti_min_abs", "cond"], "1");
    t.numbers(Kind::Float, key, values, |n, i, o| {
        o.copy_from_slice(&[n[i].det_jx_n, n[i].ti_min_abs, n[i].cond])
    });
    let flags = named(&["near_det", "near_ti", "near_cond"], "1");
    t.numbers(Kind::Flag, key, flags, |n, i, o| {
        o.copy_from_slice(&n[i].flags.map(|f| f64::from(u8::from(f))))
    });
    t
}

/// The header of `atlas-band.csv` (the [`band_table`]'s names: tested).
pub const BAND_HEADER: &str = "node,x_mm,y_mm,z_mm,roll_deg,pitch_deg,yaw_deg,det_jx_n,ti_min_abs,cond,near_det,near_ti,near_cond\n";

/// The header of `atlas-band.csv`, from the [`band_table`].
pub fn band_header() -> String {
    let table = band_table();
    crate::output::csv::header(&table, &crate::output::csv::all_columns(&table))
}

/// Rows of `atlas-band.csv` for `nodes`.
pub fn band_rows(nodes: &[BandNode]) -> String {
    let table = band_table();
    let mut bytes = Vec::new();
    let columns = crate::output::csv::all_columns(&table);
    crate::output::csv::push_rows(&mut bytes, &table, nodes, nodes.len(), &columns);
    String::from_utf8(bytes).expect("the CSV writer writes UTF-8")
}

/// Writes `atlas.h5`: one dataset per column of the [`table`] (f64 with NaN for an empty
/// cell; u64 for `chain`, `node`, `neighbour`, `converged`, `in_band`, with 0 for an
/// empty cell; 24-byte ASCII text), each with `units`.
pub fn write_hdf5(
    atlas: &Atlas,
    path: &Path,
    attributes: &[(&str, AttributeValue)],
) -> hdf5::Result<()> {
    let rows = atlas.crossings.len();
    crate::output::hdf5::write_table(path, &table(), atlas, rows, attributes)
}

/// `atlas-summary.json`.
pub fn summary_json(atlas: &Atlas, job: &AtlasJob, study_name: &str) -> Value {
    let mut per_type = Map::new();
    for t in ["II", "I", "III", "boundary"] {
        per_type.insert(t.into(), json!(0u64));
    }
    let mut per_chain = Map::new();
    let mut per_limit: std::collections::BTreeMap<String, u64> = Default::default();
    let mut per_status: std::collections::BTreeMap<String, u64> = Default::default();
    let mut det_edges = 0u64;
    let mut not_converged = 0u64;
    for c in &atlas.crossings {
        let entry = per_type.get_mut(c.kind.name()).expect("a type");
        *entry = json!(entry.as_u64().unwrap_or(0) + 1);
        if c.quantity == "det_jx_n" {
            det_edges += 1;
        }
        not_converged += u64::from(!c.converged);
        if c.kind == CrossingType::Serial
            && let Some(j) = c.chain
        {
            let e = per_chain.entry(j.to_string()).or_insert(json!(0u64));
            *e = json!(e.as_u64().unwrap_or(0) + 1);
        }
        if let Some(limit) = &c.limit {
            let family = limit.rsplit_once("_chain").map_or_else(
                || limit.split("_").take(2).collect::<Vec<_>>().join("_"),
                |(f, _)| f.to_string(),
            );
            *per_limit.entry(family).or_default() += 1;
            *per_status.entry(limit.clone()).or_default() += 1;
        }
    }
    let th = job.settings.thresholds;
    json!({
        "study": study_name,
        "robot": job.robot.name,
        "working_mode": job.mode.name(),
        "sampler": job.sampler.kind(),
        "axes": atlas.axes,
        "shape": atlas.shape,
        "nodes": atlas.nodes,
        "reachable_nodes": atlas.reachable,
        "edges_examined": atlas.edges,
        "crossings": atlas.crossings.len(),
        "per_type": per_type,
        "det_jx_sign_change_edges": det_edges,
        "type_I_per_chain": per_chain,
        "boundary_per_limit": per_limit,
        "boundary_per_status": per_status,
        "not_converged": not_converged,
        "tolerance_mm": job.tolerances.mm,
        "tolerance_deg": job.tolerances.deg,
        "near_singular": {
            "det_jx_n_below": th.det_jx_n,
            "ti_min_abs_below": th.ti,
            "cond_above": th.cond,
            "nodes_det": atlas.band.det,
            "nodes_ti": atlas.band.ti,
            "nodes_cond": atlas.band.cond,
            "nodes_any": atlas.band.any,
        },
        "hexamap_version": env!("CARGO_PKG_VERSION"),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The band file's header constant is the band table's names.
    #[test]
    fn the_band_header_is_the_band_table() {
        assert_eq!(band_header(), BAND_HEADER);
    }
}
