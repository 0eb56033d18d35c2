//! Comparing scores: Deb's feasibility rules (one objective), constrained domination,
//! the fast non-dominated sort and the crowding distance (several objectives).
//!
//! Deb, "An efficient constraint handling method for genetic algorithms" (2000), and
//! Deb, Pratap, Agarwal and Meyarivan, "A fast and elitist multiobjective genetic
//! algorithm: NSGA-II" (2002). A NaN objective counts as +∞ (the worst value) and a NaN
//! violation as an infinite one, so no comparison here ever meets a NaN.

use std::cmp::Ordering;

use super::Score;

/// The violation as compared: 0 for feasible (≤ 0), +∞ for NaN.
fn violation(score: &Score) -> f64 {
    let v = score.violation;
    if v.is_nan() {
        f64::INFINITY
    } else if v <= 0.0 {
        0.0
    } else {
        v
    }
}

/// An objective as compared: NaN is the worst value.
fn objective(value: f64) -> f64 {
    if value.is_nan() { f64::INFINITY } else { value }
}

/// The first objective as compared (an empty objective list counts as worst).
fn first(score: &Score) -> f64 {
    objective(score.objectives.first().copied().unwrap_or(f64::NAN))
}

/// Deb's feasibility rules on the first objective, as a total preorder: feasible before
/// infeasible, infeasible by violation, feasible by objective.
pub(super) fn compare(a: &Score, b: &Score) -> Ordering {
    let (va, vb) = (violation(a), violation(b));
    let key = |v: f64, s: &Score| if v == 0.0 { (0.0, first(s)) } else { (v, 0.0) };
    let (ka, kb) = (key(va, a), key(vb, b));
    // Keys hold no NaN, so partial_cmp always answers.
    ka.partial_cmp(&kb).unwrap_or(Ordering::Equal)
}

/// Whether `a` is better than `b` by Deb's feasibility rules on the first objective:
/// feasible beats infeasible, the lower violation wins among infeasible, the lower
/// objective among feasible. Ties are false. A NaN objective is the worst value, a NaN
/// violation is infinite; a violation ≤ 0 is feasible.
pub fn better(a: &Score, b: &Score) -> bool {
    compare(a, b) == Ordering::Less
}

/// Whether `a` constrained-dominates `b` (Deb 2002): feasible over infeasible, lower
/// violation among infeasible, Pareto dominance (no objective worse, one better) among
/// feasible.
pub(super) fn dominates(a: &Score, b: &Score) -> bool {
    let (va, vb) = (violation(a), violation(b));
    if va == 0.0 && vb == 0.0 {
        let mut strictly = false;
        for (&x, &y) in a.objectives.iter().zip(&b.objectives) {
            let (x, y) = (objective(x), objective(y));
            if x > y {
                return false;
            }
            strictly |= x < y;
        }
        strictly
    } else {
        va < vb
    }
}

/// Indices of the constrained-non-dominated scores (none of the others constrained-
/// dominates them, Deb 2002), ascending. Equal scores are all kept.
pub fn non_dominated(scores: &[Score]) -> Vec<usize> {
    (0..scores.len())
        .filter(|&i| !scores.iter().any(|other| dominates(other, &scores[i])))
        .collect()
}

/// The fronts of the fast non-dominated sort with constrained domination: front 0 is
/// the non-dominated set, front 1 what only front 0 dominates, and so on. Each front's
/// indices are ascending.
pub(super) fn fronts(scores: &[Score]) -> Vec<Vec<usize>> {
    let n = scores.len();
    let mut dominated: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut count = vec![0usize; n];
    for i in 0..n {
        for j in (i + 1)..n {
            if dominates(&scores[i], &scores[j]) {
                dominated[i].push(j);
                count[j] += 1;
            } else if dominates(&scores[j], &scores[i]) {
                dominated[j].push(i);
                count[i] += 1;
            }
        }
    }
    let mut out = Vec::new();
    let mut current: Vec<usize> = (0..n).filter(|&i| count[i] == 0).collect();
    while !current.is_empty() {
        let mut next = Vec::new();
        for &i in &current {
            for &j in &dominated[i] {
                count[j] -= 1;
                if count[j] == 0 {
                    next.push(j);
                }
            }
        }
        next.sort_unstable();
        out.push(std::mem::replace(&mut current, next));
    }
    out
}

/// The crowding distance of each member of one front (same order as `front`): the
/// boundary members of each objective get +∞, the others the sum over objectives of the
/// normalised gap between their neighbours. An objective whose values on the front are
/// not all finite, or all equal, adds nothing but its boundaries.
pub(super) fn crowding(scores: &[Score], front: &[usize]) -> Vec<f64> {
    let n = front.len();
    let mut distance = vec![0.0; n];
    let objectives = front.first().map_or(0, |&i| scores[i].objectives.len());
    for m in 0..objectives {
        let value = |k: usize| objective(scores[front[k]].objectives[m]);
        let mut order: Vec<usize> = (0..n).collect();
        // Stable sort: ties keep the front's (ascending index) order.
        order.sort_by(|&a, &b| value(a).partial_cmp(&value(b)).unwrap_or(Ordering::Equal));
        distance[order[0]] = f64::INFINITY;
        distance[order[n - 1]] = f64::INFINITY;
        let range = value(order[n - 1]) - value(order[0]);
        if !(range.is_finite() && range > 0.0) {
            continue;
        }
        for k in 1..n.saturating_sub(1) {
            distance[order[k]] += (value(order[k + 1]) - value(order[k - 1])) / range;
        }
    }
    distance
}

/// Rank (front number) and crowding distance of every score.
pub(super) fn rank_and_crowding(scores: &[Score]) -> (Vec<usize>, Vec<f64>) {
    let mut rank = vec![0; scores.len()];
    let mut crowd = vec![0.0; scores.len()];
    for (r, front) in fronts(scores).iter().enumerate() {
        for (&i, d) in front.iter().zip(crowding(scores, front)) {
            rank[i] = r;
            crowd[i] = d;
        }
    }
    (rank, crowd)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(objectives: &[f64], violation: f64) -> Score {
        Score {
            objectives: objectives.to_vec(),
            violation,
        }
    }

    #[test]
    fn better_follows_the_feasibility_rules() {
        // Feasible beats infeasible whatever the objectives.
        assert!(better(&s(&[100.0], 0.0), &s(&[-100.0], 0.1)));
        assert!(!better(&s(&[-100.0], 0.1), &s(&[100.0], 0.0)));
        // Among infeasible the violation decides, objectives (even NaN) do not.
        assert!(better(&s(&[f64::NAN], 0.1), &s(&[-1.0], 0.2)));
        assert!(!better(&s(&[-1.0], 0.2), &s(&[f64::NAN], 0.1)));
        // Among feasible the first objective decides.
        assert!(better(&s(&[1.0, 9.0], 0.0), &s(&[2.0, 0.0], 0.0)));
        // Ties are false both ways, -0 and +0 violations alike.
        assert!(!better(&s(&[1.0], 0.0), &s(&[1.0], -0.0)));
        assert!(!better(&s(&[1.0], 0.3), &s(&[5.0], 0.3)));
        // NaN objective is the worst; NaN violation is infinite.
        assert!(better(&s(&[1e300], 0.0), &s(&[f64::NAN], 0.0)));
        assert!(!better(&s(&[f64::NAN], 0.0), &s(&[f64::NAN], 0.0)));
        assert!(better(&s(&[1.0], 1e300), &s(&[1.0], f64::NAN)));
        assert!(better(&s(&[f64::INFINITY], 0.0), &s(&[0.0], f64::NAN)));
    }

    #[test]
    fn non_dominated_keeps_the_constrained_front_in_index_order() {
        let scores = [
            s(&[1.0, 4.0], 0.0),      // 0: front
            s(&[2.0, 2.0], 0.0),      // 1: front
            s(&[2.0, 3.0], 0.0),      // 2: dominated by 1
            s(&[0.0, 0.0], 0.5),      // 3: infeasible, dominated by every feasible
            s(&[4.0, 1.0], 0.0),      // 4: front
            s(&[2.0, 2.0], 0.0),      // 5: equal to 1, kept
            s(&[f64::NAN, 0.5], 0.0), // 6: NaN is worst in f1, best in f2: front
        ];
        assert_eq!(non_dominated(&scores), vec![0, 1, 4, 5, 6]);
        // All infeasible: the least violation alone, ties kept.
        let infeasible = [
            s(&[0.0, 0.0], 2.0),
            s(&[9.0, 9.0], 1.0),
            s(&[5.0, 5.0], 1.0),
        ];
        assert_eq!(non_dominated(&infeasible), vec![1, 2]);
        assert!(non_dominated(&[]).is_empty());
    }

    #[test]
    fn fronts_and_crowding_of_a_small_set() {
        let scores = [
            s(&[0.0, 3.0], 0.0),
            s(&[1.0, 1.0], 0.0),
            s(&[3.0, 0.0], 0.0),
            s(&[2.0, 2.0], 0.0),
            s(&[0.0, 0.0], 1.0),
        ];
        assert_eq!(fronts(&scores), vec![vec![0, 1, 2], vec![3], vec![4]]);
        let d = crowding(&scores, &[0, 1, 2]);
        assert_eq!(d[0], f64::INFINITY);
        assert_eq!(d[2], f64::INFINITY);
        // (3 - 0)/3 in f1 plus (3 - 0)/3 in f2.
        assert_eq!(d[1], 2.0);
        let (rank, _) = rank_and_crowding(&scores);
        assert_eq!(rank, vec![0, 0, 0, 1, 2]);
    }
}
