//! The per-pose kernel: inverse kinematics, Jacobians, one LU of Jx, the QR and Jacobi
//! spectra and every metric of [`Metrics`], for one pose or eight lanes at a time; and the
//! dynamic metrics filled in after a batch.

use crate::kinematics::inverse::{ChainVectors, solve_chains_in, solve_chains_into};
use crate::kinematics::jacobian::jacobian_rows;
use crate::kinematics::lanes::Vectors;
use crate::kinematics::limits::check_limits;
use crate::kinematics::pose::LastRotation;
use crate::kinematics::{IkSolution, Pose, Unreachable};
use crate::linalg::jacobi::{orthogonalize, squared_norms};
use crate::linalg::lu::Lu6;
use crate::linalg::qr::r_transposed;
use crate::linalg::{Lane, build_array, map_array};
use crate::metrics::band_check::BandCheck;
use crate::metrics::dynamic::{DynamicMetrics, DynamicSettings, DynamicsEvaluator};
use crate::metrics::{Band, MetricSettings, Metrics, PoseResult, ReductionMetrics, Singularity};
use crate::robot::{CHAINS, Robot, Vec3, WorkingMode};

/// The scalar part of a pose's evaluation: inverse kinematics and the Jacobians.
#[derive(Debug, Clone, Copy)]
pub(super) struct Prepared {
    theta: [f64; CHAINS],
    /// Jx by rows.
    jx: [[f64; 6]; CHAINS],
    jq: [f64; CHAINS],
    /// Π |h_j|.
    pub(super) rod_lengths: f64,
    pub(super) ti: [f64; CHAINS],
}

impl Prepared {
    pub(super) const ZERO: Prepared = Prepared {
        theta: [0.0; CHAINS],
        jx: [[0.0; 6]; CHAINS],
        jq: [0.0; CHAINS],
        rod_lengths: 0.0,
        ti: [0.0; CHAINS],
    };
}

/// `scratch` holds the inverse kinematics (moving it in and out of `Result`s was a tenth
/// of the time).
#[inline(always)]
fn prepare(
    robot: &Robot,
    pose: &Pose,
    mode: WorkingMode,
    scratch: &mut IkSolution,
) -> Result<Prepared, Unreachable> {
    let mut out = Prepared::ZERO;
    solve_chains_into(robot, pose, mode, scratch)?;
    prepared_into(robot, scratch, &mut out)?;
    Ok(out)
}

/// [`prepare`] into `out` (a batch's slot: moving 440 bytes a pose cost 2–4 % of a
/// sweep), R from `rotations`; on error `out` is left partly written.
#[inline(always)]
pub(super) fn prepare_into<L: Lane>(
    robot: &Robot,
    pose: &Pose,
    mode: WorkingMode,
    rotations: &mut LastRotation,
    scratch: &mut IkSolution,
    out: &mut Prepared,
) -> Result<(), Unreachable> {
    // inverse_kinematics, in place, the chains in the lanes of the batch type `L`.
    let rotation = rotations.of(pose.rpy);
    let vectors = solve_chains_in::<L>(robot, pose.position, &rotation, mode, true, scratch)?;
    prepared_from_lanes(robot, scratch, &vectors, out)
}

/// [`prepared_into`] from the chains' vectors still in lanes (the batch paths):
/// `jacobian_rows`' and the norms' operations lane by lane (the same bits; the
/// batch-equals-scalar tests compare them).
#[inline(always)]
pub(super) fn prepared_from_lanes<L: Lane>(
    robot: &Robot,
    ik: &IkSolution,
    vectors: &ChainVectors<L>,
    out: &mut Prepared,
) -> Result<(), Unreachable> {
    check_limits(robot, ik)?;
    let ChainVectors { b, l, h } = vectors;
    let e = Vectors::<L>::from_fn(|j| robot.chains[j].e);
    let (m, jq) = (b.cross(h), e.dot(&l.cross(h)));
    let h_len = h.norm_squared().sqrt();
    let ti = jq / (l.norm_squared().sqrt() * h_len);
    let (h, m) = (h.to_array(), m.to_array());
    for j in 0..CHAINS {
        out.jx[j] = [h[j].x, h[j].y, h[j].z, m[j].x, m[j].y, m[j].z];
    }
    (out.jq, out.ti) = (jq.to_array(), ti.to_array());
    out.theta = ik.theta;
    out.rod_lengths = h_len.to_array().into_iter().product();
    Ok(())
}

/// The limits, the Jacobians and `ti` of a pose whose chains are solved in `ik`, into
/// `out`; on error `out` is left as it was.
#[inline(always)]
pub(super) fn prepared_into(
    robot: &Robot,
    ik: &IkSolution,
    out: &mut Prepared,
) -> Result<(), Unreachable> {
    check_limits(robot, ik)?;
    (out.jx, out.jq) = jacobian_rows(robot, ik);
    out.theta = ik.theta;
    let mut rod_lengths = 1.0;
    for k in 0..CHAINS {
        let h_len = ik.h[k].norm();
        rod_lengths *= h_len;
        out.ti[k] = out.jq[k] / (ik.l[k].norm() * h_len);
    }
    out.rod_lengths = rod_lengths;
    Ok(())
}

/// Compare-exchange networks: sorting lanes side by side, by compare and select (a NaN
/// stays a NaN instead of being duplicated, as min/max would do).
#[rustfmt::skip]
pub(super) const SORT6: [(usize, usize); 12] = [
    (0, 5), (1, 3), (2, 4), (1, 2), (3, 4), (0, 3),
    (2, 5), (0, 1), (2, 3), (4, 5), (1, 2), (3, 4),
];
pub(super) const SORT3: [(usize, usize); 3] = [(0, 1), (1, 2), (0, 1)];

/// Sorts ascending, lane by lane.
#[inline(always)]
pub(super) fn sort_lanes<L: Lane, const N: usize>(
    mut values: [L; N],
    network: &[(usize, usize)],
) -> [L; N] {
    for &(a, b) in network {
        let swap = values[b].less(values[a]);
        let (x, y) = (values[a], values[b]);
        values[a] = L::select(swap, y, x);
        values[b] = L::select(swap, x, y);
    }
    values
}

pub(super) fn all_in(band: &Band, values: &[f64]) -> bool {
    values.iter().all(|v| band.contains(*v))
}

/// Widest lane type used: eight poses (`Twice<f64x4>` or `Zmm`).
pub(super) const MAX_WIDTH: usize = 8;

/// One value per lane, from `lanes[k]` in lane k.
#[inline(always)]
fn gather<L: Lane>(lanes: &[&Prepared], value: impl Fn(&Prepared) -> f64) -> L {
    let mut values = [0.0; MAX_WIDTH];
    for (v, p) in values.iter_mut().zip(lanes) {
        *v = value(p);
    }
    L::from_lanes(&values)
}

/// J and its inverse in lanes, for [`finish`] and [`finish_reduced`]. J_n =
/// J·diag(L, L, L, 1, 1, 1) is not kept: each QR takes its own copy of the columns it
/// reduces, made by [`Inverse::jn`] (keeping a third 6×6 array of lanes and moving it
/// was measurably slower).
pub(super) struct Inverse<L: Lane> {
    pub(super) det_jx: L,
    /// J⁻ᵀ by columns = the rows of J⁻¹.
    pub(super) j_inv_t: [[L; 6]; 6],
    /// J = Jq⁻¹·Jx by columns.
    pub(super) j: [[L; 6]; 6],
    /// The characteristic length L.
    length: L,
}

impl<L: Lane> Inverse<L> {
    /// Column `c` of J_n.
    #[inline(always)]
    pub(super) fn jn(&self, c: usize) -> [L; 6] {
        let mut column = self.j[c];
        if c < 3 {
            for x in &mut column {
                *x = *x * self.length;
            }
        }
        column
    }

    /// J_n by columns.
    #[inline(always)]
    pub(super) fn jn_all(&self) -> [[L; 6]; 6] {
        let mut jn = self.j;
        for column in &mut jn[..3] {
            for x in column {
                *x = *x * self.length;
            }
        }
        jn
    }
}

#[inline(always)]
pub(super) fn inverse<L: Lane>(settings: &MetricSettings, lanes: &[&Prepared]) -> Inverse<L> {
    let one = L::splat(1.0);
    let mut jx = [[one; 6]; 6];
    let mut jq = [one; 6];
    for r in 0..6 {
        for c in 0..6 {
            jx[r][c] = gather(
                lanes,
                #[inline(always)]
                |p| p.jx[r][c],
            );
        }
        jq[r] = gather(
            lanes,
            #[inline(always)]
            |p| p.jq[r],
        );
    }
    // One LU of Jx gives det(Jx) and J⁻¹ = Jx⁻¹·Jq (NaN where Jx is exactly singular).
    let lu = Lu6::new(jx);
    // Built in place (no arrays moved into the result).
    let mut inv = Inverse {
        det_jx: lu.determinant(),
        j_inv_t: lu.inverse(),
        j: [[one; 6]; 6],
        length: L::splat(settings.length),
    };
    for row in &mut inv.j_inv_t {
        for k in 0..6 {
            row[k] = row[k] * jq[k];
        }
    }
    let inv_jq = map_array(
        jq,
        #[inline(always)]
        |q| one / q,
    );
    for (c, column) in inv.j.iter_mut().enumerate() {
        for r in 0..6 {
            column[r] = jx[r][c] * inv_jq[r];
        }
    }
    inv
}

/// L·J_t, J_r and Aᵀ, A = the force rows of J⁻¹ (M = A·Aᵀ is the top-left block of
/// (JᵀJ)⁻¹), each reduced to 3×3 by QR and orthogonalized together. For Aᵀ = Q·R, Jacobi
/// on Rᵀ ends with columns σ_k·v_k, v_k the right singular vectors of R, which are those
/// of Aᵀ: the force directions.
#[inline(always)]
pub(super) fn three_by_three<L: Lane>(inv: &Inverse<L>) -> [[[L; 3]; 3]; 3] {
    let (rt_t, _) = r_transposed::<L, 6, 3, false>([inv.jn(0), inv.jn(1), inv.jn(2)]);
    let (rt_r, _) = r_transposed::<L, 6, 3, false>([inv.jn(3), inv.jn(4), inv.jn(5)]);
    let mut three = [rt_t, rt_r, force_rt(inv)];
    orthogonalize(&mut three, None);
    three
}

/// The force block alone: Rᵀ of Aᵀ = Q·R (A the force rows of J⁻¹), as in
/// [`three_by_three`]; orthogonalized, alone or with others (the kernel leaves each
/// matrix as it would be alone: the same bits), column k is σ_k·v_k.
#[inline(always)]
pub(super) fn force_rt<L: Lane>(inv: &Inverse<L>) -> [[L; 3]; 3] {
    let j_inv_t = &inv.j_inv_t;
    r_transposed::<L, 6, 3, false>([j_inv_t[0], j_inv_t[1], j_inv_t[2]]).0
}

/// `in_band_t` and `in_band_r` per lane ([`block_in_band`] of L·J_t and of J_r).
#[inline(always)]
pub(super) fn blocks_in_band<L: Lane>(
    band: &Band,
    inv: &Inverse<L>,
) -> ([bool; MAX_WIDTH], [bool; MAX_WIDTH]) {
    let check = BandCheck::new(band);
    (
        block_in_band(band, check.as_ref(), [inv.jn(0), inv.jn(1), inv.jn(2)]),
        block_in_band(band, check.as_ref(), [inv.jn(3), inv.jn(4), inv.jn(5)]),
    )
}

/// Per lane, whether every eigenvalue of AᵀA (A by its columns, L·J_t or J_r) is in the
/// band: by [`BandCheck`] when it decides every lane, else from the SVD as [`finish`]
/// computes it (the same answer where the check decides, see [`super::band_check`]).
#[inline(always)]
fn block_in_band<L: Lane>(
    band: &Band,
    check: Option<&BandCheck>,
    a: [[L; 6]; 3],
) -> [bool; MAX_WIDTH] {
    if let Some(check) = check {
        let verdict = check.check(&a);
        if !L::any(L::not(verdict.decided)) {
            let [inside] = by_lane(&[L::select(verdict.inside, L::splat(1.0), L::splat(0.0))]);
            return inside.map(|x| x == 1.0);
        }
    }
    let (rt, _) = r_transposed::<L, 6, 3, false>(a);
    let mut three = [rt];
    orthogonalize(&mut three, None);
    let [e0, e1, e2] = by_lane(&squared_norms(&three[0]));
    std::array::from_fn(|lane| all_in(band, &[e0[lane], e1[lane], e2[lane]]))
}

/// The denominators of DOF `i`'s capabilities: Σ t², max |t| and Σ t²/k_k over row i of
/// J⁻¹ (`fcap` = 1/√, `fmax` = 1/·, `stiff` = 1/·), then Σ q² and max |q| over column i
/// of J (`vcap` = 1/√, `vmax` = 1/·).
#[inline(always)]
pub(super) fn capability_sums<L: Lane>(
    inv: &Inverse<L>,
    compliance_of: &[L; CHAINS],
    i: usize,
) -> [L; 5] {
    let zero = L::splat(0.0);
    let (mut sum2, mut inf, mut compliance) = (zero, zero, zero);
    for k in 0..CHAINS {
        let t = inv.j_inv_t[i][k];
        let t2 = t * t;
        sum2 = sum2 + t2;
        // |t| first: a NaN is skipped, as f64::max would.
        inf = t.abs().max(inf);
        compliance = t2.mul_add(compliance_of[k], compliance);
    }
    let (mut v_sum2, mut v_inf) = (zero, zero);
    for k in 0..CHAINS {
        let q = inv.j[i][k];
        v_sum2 = q.mul_add(q, v_sum2);
        v_inf = q.abs().max(v_inf);
    }
    [sum2, inf, compliance, v_sum2, v_inf]
}

/// The per-DOF capabilities in lanes (as in `finish`).
struct Capabilities<L: Lane> {
    fcap: [L; 6],
    vcap: [L; 6],
    fmax: [L; 6],
    vmax: [L; 6],
    stiff: [L; 6],
}

#[inline(always)]
fn capabilities<L: Lane>(robot: &Robot, inv: &Inverse<L>) -> Capabilities<L> {
    // Row i of J⁻¹ is J⁻ᵀ e_i, the torques that make a unit wrench along i; column i of J
    // the joint rates of a unit twist along i.
    let zero = L::splat(0.0);
    let one = L::splat(1.0);
    let compliance_of = compliances(robot);
    // Built in place (no arrays moved into the result).
    let mut caps = Capabilities {
        fcap: [zero; 6],
        vcap: [zero; 6],
        fmax: [zero; 6],
        vmax: [zero; 6],
        stiff: [zero; 6],
    };
    for i in 0..6 {
        let [sum2, inf, compliance, v_sum2, v_inf] = capability_sums(inv, &compliance_of, i);
        caps.fcap[i] = one / sum2.sqrt();
        caps.fmax[i] = one / inf;
        caps.stiff[i] = one / compliance;
        caps.vcap[i] = one / v_sum2.sqrt();
        caps.vmax[i] = one / v_inf;
    }
    caps
}

/// 1/k of each actuator, in lanes.
#[inline(always)]
pub(super) fn compliances<L: Lane>(robot: &Robot) -> [L; CHAINS] {
    map_array(
        robot.actuator_stiffness,
        #[inline(always)]
        |k| L::splat(1.0 / k),
    )
}

/// det of Jx with rows [ĥ_j, (b_j × ĥ_j)/L] = diag(1/|h_j|)·Jx·diag(1, 1, 1, 1/L, 1/L, 1/L).
#[inline(always)]
pub(super) fn det_jx_n(det_jx: f64, prepared: &Prepared, length: f64) -> f64 {
    det_jx / (prepared.rod_lengths * length * length * length)
}

/// The spectra of the full record, in lanes, sorted ascending: the eigenvalues of
/// J_nᵀJ_n, (L·J_t)ᵀ(L·J_t) and J_rᵀJ_r, the singular values of J (`fe6`) and the
/// zero-torque force ellipsoid's semi-axes with their directions.
struct Spectra<L: Lane> {
    eig: [L; 6],
    fe6: [L; 6],
    eigt: [L; 3],
    eigr: [L; 3],
    fe: [L; 3],
    fe_dir: [[L; 3]; 3],
}

/// Spectra by one-sided Jacobi on Rᵀ after Householder QR (see linalg::qr): fewer sweeps,
/// and 3×3 instead of 6×3 problems.
#[inline(always)]
fn spectra<L: Lane>(settings: &MetricSettings, inv: &Inverse<L>) -> Spectra<L> {
    let one = L::splat(1.0);
    // J_n·P = Q·R with column pivoting; then J·P = J_n·D⁻¹·P = Q·R·D', D' = Pᵀ·D⁻¹·P
    // diagonal (1/L for the translation columns), so one QR serves J_n and J.
    let (rt_n, perm) = r_transposed::<L, 6, 6, true>(inv.jn_all());
    let inv_length = L::splat(1.0 / settings.length);
    let three_f = L::splat(3.0);
    let d: [L; 6] = map_array(
        perm,
        #[inline(always)]
        |p| L::select(p.less(three_f), inv_length, one),
    );
    let mut rt_j = rt_n;
    for col in &mut rt_j {
        for i in 0..6 {
            col[i] = col[i] * d[i];
        }
    }
    let mut six = [rt_n, rt_j];
    orthogonalize(&mut six, None);
    let three = three_by_three(inv);

    // Zero-torque ellipsoid: semi-axis 1/σ along the matching right vector, sorted below.
    let fe = map_array(
        squared_norms(&three[2]),
        #[inline(always)]
        |s2| one / s2.sqrt(),
    );
    // Built in place (no arrays moved into the result).
    let mut s = Spectra {
        eig: sort_lanes(squared_norms(&six[0]), &SORT6),
        fe6: sort_lanes(map_array(squared_norms(&six[1]), L::sqrt), &SORT6),
        eigt: sort_lanes(squared_norms(&three[0]), &SORT3),
        eigr: sort_lanes(squared_norms(&three[1]), &SORT3),
        fe,
        fe_dir: three[2],
    };
    let (fe, fe_dir) = (&mut s.fe, &mut s.fe_dir);
    for k in 0..3 {
        for x in &mut fe_dir[k] {
            *x = *x * fe[k];
        }
    }
    for &(a, b) in &SORT3 {
        let swap = fe[b].less(fe[a]);
        let (x, y) = (fe[a], fe[b]);
        fe[a] = L::select(swap, y, x);
        fe[b] = L::select(swap, x, y);
        for i in 0..3 {
            let (x, y) = (fe_dir[a][i], fe_dir[b][i]);
            fe_dir[a][i] = L::select(swap, y, x);
            fe_dir[b][i] = L::select(swap, x, y);
        }
    }
    s
}

/// The singularity label of a pose from its `ti`, `det_jx_n` and `cond`.
#[inline(always)]
fn singularity(
    settings: &MetricSettings,
    ti: &[f64; CHAINS],
    det_jx_n: f64,
    cond: f64,
) -> Singularity {
    let th = &settings.thresholds;
    let serial = ti.iter().any(|t| t.abs() < th.ti);
    let parallel = det_jx_n.abs() < th.det_jx_n || cond > th.cond || cond.is_nan();
    match (serial, parallel) {
        (false, false) => Singularity::None,
        (true, false) => Singularity::Serial,
        (false, true) => Singularity::Parallel,
        (true, true) => Singularity::Both,
    }
}

/// Finishes `count` ≤ `L::WIDTH` prepared poses, `lanes[k]` in lane k (`L::WIDTH` of
/// them; those past `count` repeat a pose and are dropped), and writes lane k's metrics
/// to `out[index[k]]`.
#[inline(always)]
pub(super) fn finish<L: Lane>(
    robot: &Robot,
    settings: &MetricSettings,
    lanes: &[&Prepared],
    count: usize,
    out: &mut [PoseResult],
    index: &[usize],
) {
    let one = L::splat(1.0);
    let inv = inverse::<L>(settings, lanes);
    let s = spectra(settings, &inv);
    let caps = capabilities(robot, &inv);
    // In lanes too: ve6 = 1/σ reversed, cond = √(eig6/eig1).
    let ve6: [L; 6] = build_array(
        #[inline(always)]
        |k| one / s.fe6[5 - k],
    );
    let cond = (s.eig[5] / s.eig[0]).sqrt();

    // Transpose lanes to poses once, then assemble each pose's record.
    let eig = by_lane(&s.eig);
    let eigt = by_lane(&s.eigt);
    let eigr = by_lane(&s.eigr);
    let fe6 = by_lane(&s.fe6);
    let ve6 = by_lane(&ve6);
    let [cond, det_jx] = by_lane(&[cond, inv.det_jx]);
    let fcap = by_lane(&caps.fcap);
    let vcap = by_lane(&caps.vcap);
    let fmax = by_lane(&caps.fmax);
    let vmax = by_lane(&caps.vmax);
    let stiff = by_lane(&caps.stiff);
    let fe = by_lane(&s.fe);
    let fe_dir = [
        by_lane(&s.fe_dir[0]),
        by_lane(&s.fe_dir[1]),
        by_lane(&s.fe_dir[2]),
    ];
    for (lane, prepared) in lanes.iter().enumerate().take(count) {
        let pick = |v: &[[f64; MAX_WIDTH]; 6]| v.map(|x| x[lane]);
        let pick3 = |v: &[[f64; MAX_WIDTH]; 3]| v.map(|x| x[lane]);
        let (eig, eigt, eigr) = (pick(&eig), pick3(&eigt), pick3(&eigr));
        let (cond, det_jx) = (cond[lane], det_jx[lane]);
        let det_jx_n = det_jx_n(det_jx, prepared, settings.length);
        out[index[lane]] = Ok(Metrics {
            theta: prepared.theta,
            det_jx,
            det_jq: prepared.jq.iter().product(),
            det_jx_n,
            ti: prepared.ti,
            eig,
            cond,
            in_band: all_in(&settings.band, &eig),
            eigt,
            eigr,
            in_band_t: all_in(&settings.band, &eigt),
            in_band_r: all_in(&settings.band, &eigr),
            fcap: pick(&fcap),
            vcap: pick(&vcap),
            fmax: pick(&fmax),
            vmax: pick(&vmax),
            stiff: pick(&stiff),
            fe: pick3(&fe),
            fe_dir: fe_dir.map(|d| Vec3::new(d[0][lane], d[1][lane], d[2][lane])),
            fe6: pick(&fe6),
            ve6: pick(&ve6),
            singularity: singularity(settings, &prepared.ti, det_jx_n, cond),
            dynamics: DynamicMetrics::NONE,
        });
    }
}

/// [`finish`] for an orientation reduction, on a batch of eight: only what
/// [`ReductionMetrics`] holds, by the same operations (so the same bits); calls `each` with
/// lanes 0 … `count` − 1 in order. It skips the Jacobi of J (`fe6`, `ve6`), the force
/// directions, θ, det Jq and the singularity label.
#[inline(always)]
pub(super) fn finish_reduced<B: Lane>(
    robot: &Robot,
    settings: &MetricSettings,
    lanes: &[&Prepared],
    count: usize,
    each: &mut impl FnMut(&ReductionMetrics),
) {
    let one = B::splat(1.0);
    let inv = inverse::<B>(settings, lanes);
    // The spectrum of J_n alone: the Jacobi kernel leaves each matrix as it would be
    // without its neighbours, so dropping J changes no bit of J_n's.
    let (rt_n, _) = r_transposed::<B, 6, 6, true>(inv.jn_all());
    let mut six = [rt_n];
    orthogonalize(&mut six, None);
    let band = &settings.band;
    let (in_band_t, in_band_r) = blocks_in_band(band, &inv);
    let mut force = [force_rt(&inv)];
    orthogonalize(&mut force, None);
    let force = force[0];

    let eig = sort_lanes(squared_norms(&six[0]), &SORT6);
    // The same compare-exchanges as `finish`, without the directions riding along.
    let fe = map_array(
        squared_norms(&force),
        #[inline(always)]
        |s2| one / s2.sqrt(),
    );
    let fe = sort_lanes(fe, &SORT3);
    let caps = capabilities(robot, &inv);
    let cond = (eig[5] / eig[0]).sqrt();

    let eig = by_lane(&eig);
    let [cond, det_jx, fe_min] = by_lane(&[cond, inv.det_jx, fe[0]]);
    let fcap = by_lane(&caps.fcap);
    let vcap = by_lane(&caps.vcap);
    let fmax = by_lane(&caps.fmax);
    let vmax = by_lane(&caps.vmax);
    let stiff = by_lane(&caps.stiff);
    for (lane, prepared) in lanes.iter().enumerate().take(count) {
        let pick = |v: &[[f64; MAX_WIDTH]; 6]| v.map(|x| x[lane]);
        each(&ReductionMetrics {
            cond: cond[lane],
            in_band: all_in(band, &pick(&eig)),
            in_band_t: in_band_t[lane],
            in_band_r: in_band_r[lane],
            fcap: pick(&fcap),
            vcap: pick(&vcap),
            fmax: pick(&fmax),
            vmax: pick(&vmax),
            stiff: pick(&stiff),
            fe_min: fe_min[lane],
            det_jx_n: det_jx_n(det_jx[lane], prepared, settings.length),
            ti: prepared.ti,
        });
    }
}

/// `values[k]`, lane by lane: `out[k][lane]`.
#[inline(always)]
pub(super) fn by_lane<L: Lane, const N: usize>(values: &[L; N]) -> [[f64; MAX_WIDTH]; N] {
    let mut out = [[0.0; MAX_WIDTH]; N];
    for (o, v) in out.iter_mut().zip(values) {
        v.write_lanes(o);
    }
    out
}

/// The poses of a batch: eight, in two AVX2 registers operated on together (latency
/// hiding, see [`crate::linalg::Twice`]) or in one AVX-512 register (see
/// [`crate::linalg::dispatch`]).
pub(super) const BATCH: usize = 8;

/// Every metric of one pose, or why it is unreachable.
pub fn evaluate(
    robot: &Robot,
    pose: &Pose,
    mode: WorkingMode,
    settings: &MetricSettings,
) -> PoseResult {
    let mut scratch = ik_scratch();
    let prepared = prepare(robot, pose, mode, &mut scratch)?;
    let mut out = [Err(Unreachable::NoSolution {
        chain: 0,
        excess: f64::NAN,
    })];
    finish::<f64>(robot, settings, &[&prepared], 1, &mut out, &[0]);
    if let Some(dynamics) = &settings.dynamics {
        fill_dynamics(robot, std::slice::from_ref(pose), mode, dynamics, &mut out);
    }
    let [result] = out;
    result
}

pub(super) fn ik_scratch() -> IkSolution {
    let zero = Vec3::zeros();
    IkSolution {
        theta: [0.0; CHAINS],
        rotation: nalgebra::Matrix3::zeros(),
        b: [zero; CHAINS],
        pa: [zero; CHAINS],
        pi: [zero; CHAINS],
        l: [zero; CHAINS],
        h: [zero; CHAINS],
    }
}

/// Fills the dynamic metrics of every reachable pose of `results` (`results[i]` the
/// result of `poses[i]`), after the kinematic metrics are done.
pub fn fill_dynamics(
    robot: &Robot,
    poses: &[Pose],
    mode: WorkingMode,
    settings: &DynamicSettings,
    results: &mut [PoseResult],
) {
    let mut evaluator = DynamicsEvaluator::new(robot, mode, *settings);
    for (pose, result) in poses.iter().zip(results) {
        if let Ok(m) = result {
            m.dynamics = evaluator.at(pose).unwrap_or(DynamicMetrics::NONE);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinematics::jacobian::jacobians;
    use crate::kinematics::solve_chains;
    use crate::linalg::jacobi::{singular_values, singular_values_and_right_vectors};
    use crate::metrics::batch::evaluate_batch;
    use crate::robot::presets::preset;

    fn poses(robot: &Robot) -> Vec<Pose> {
        let mut poses = vec![Pose::from_mm_deg([0.0, 0.0, -450.0, 0.0, 0.0, 0.0])];
        for k in 0..400u64 {
            let f = |m: u64, span: f64| ((k * m) % 997) as f64 / 997.0 * 2.0 * span - span;
            let pose = Pose::from_mm_deg([
                f(7919, 180.0),
                f(104729, 180.0),
                -430.0 + f(1299709, 120.0),
                f(15485863, 20.0),
                f(32452843, 20.0),
                f(49979687, 20.0),
            ]);
            if solve_chains(robot, &pose, robot.mode).is_ok() {
                poses.push(pose);
            }
        }
        poses
    }

    fn sorted<const N: usize>(mut v: [f64; N]) -> [f64; N] {
        v.sort_by(f64::total_cmp);
        v
    }

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * a.abs().max(b.abs())
    }

    /// The QR-preconditioned spectra against plain one-sided Jacobi on the matrices of
    /// docs/model.md#metrics themselves.
    #[test]
    fn spectra_match_plain_jacobi_on_the_unpreconditioned_matrices() {
        let robot = preset("paper").unwrap();
        let settings = MetricSettings::for_robot(&robot);
        let length = settings.length;
        for pose in poses(&robot) {
            let m = evaluate(&robot, &pose, robot.mode, &settings).unwrap();
            let ik = solve_chains(&robot, &pose, robot.mode).unwrap();
            let jac = jacobians(&robot, &ik);
            let j = jac.j();
            let j_inv = j.try_inverse().unwrap();
            let col =
                |c: usize, scale: f64| -> [f64; 6] { std::array::from_fn(|i| j[(i, c)] * scale) };
            let jn: [[f64; 6]; 6] =
                std::array::from_fn(|c| col(c, if c < 3 { length } else { 1.0 }));
            let eig = sorted(singular_values(jn).map(|s| s * s));
            let fe6 = sorted(singular_values::<f64, 6, 6>(std::array::from_fn(|c| {
                col(c, 1.0)
            })));
            let eigt = sorted(singular_values([jn[0], jn[1], jn[2]]).map(|s| s * s));
            let eigr = sorted(singular_values([jn[3], jn[4], jn[5]]).map(|s| s * s));
            let force: [[f64; 6]; 3] =
                std::array::from_fn(|r| std::array::from_fn(|k| j_inv[(r, k)]));
            let (sv, dirs) = singular_values_and_right_vectors(force);
            for k in 0..6 {
                assert!(
                    close(m.eig[k], eig[k], 1e-11),
                    "eig{k}: {:?} vs {eig:?}",
                    m.eig
                );
                assert!(
                    close(m.fe6[k], fe6[k], 1e-11),
                    "fe6{k}: {:?} vs {fe6:?}",
                    m.fe6
                );
            }
            for k in 0..3 {
                assert!(close(m.eigt[k], eigt[k], 1e-11) && close(m.eigr[k], eigr[k], 1e-11));
                // Each axis: its length and (up to sign) its direction.
                let plain = (0..3)
                    .min_by(|a, b| {
                        (1.0 / sv[*a] - m.fe[k])
                            .abs()
                            .total_cmp(&(1.0 / sv[*b] - m.fe[k]).abs())
                    })
                    .unwrap();
                assert!(close(m.fe[k], 1.0 / sv[plain], 1e-11), "fe{k}");
                let dir = Vec3::new(dirs[plain][0], dirs[plain][1], dirs[plain][2]);
                // (Equal axes, as at the symmetric home pose, leave the direction free.)
                let distinct = (0..3).all(|o| o == k || !close(m.fe[k], m.fe[o], 1e-6));
                assert!(
                    !distinct || (m.fe_dir[k].dot(&dir).abs() - 1.0).abs() < 1e-9,
                    "fe_dir{k}"
                );
                assert!((m.fe_dir[k].norm() - 1.0).abs() < 1e-13);
            }
        }
    }

    /// Eight-lane batches (with a short tail) against the scalar path, bitwise, including
    /// the symmetric home pose whose matrices have exact zeros.
    #[test]
    fn batches_are_bitwise_the_scalar_path() {
        let robot = preset("paper").unwrap();
        let settings = MetricSettings::for_robot(&robot);
        let mut poses = poses(&robot);
        poses.truncate(8 * 5 + 3);
        let mut batch = Vec::new();
        evaluate_batch(&robot, &poses, robot.mode, &settings, &mut batch);
        for (pose, got) in poses.iter().zip(&batch) {
            let want = evaluate(&robot, pose, robot.mode, &settings);
            assert_eq!(format!("{got:?}"), format!("{want:?}"));
        }
    }
}
