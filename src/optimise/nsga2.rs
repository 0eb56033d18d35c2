//! NSGA-II (Deb, Pratap, Agarwal and Meyarivan, 2002) with constrained domination:
//! binary tournaments on (rank, crowding), simulated binary crossover and polynomial
//! mutation in their bounded forms (Deb and Agrawal 1995; Deb and Goyal 1996), and the
//! elitist survival of the best half of parents plus offspring.
//!
//! Both distribution indices are 15 (η + 1 = 16), so the operators' powers x¹⁶ and x^(1/16)
//! are four squarings and four square roots: only IEEE-exact operations, no libm `pow`,
//! whose last bit may vary across platforms and Rust versions. A seed thus gives the same
//! run everywhere. (η_m = 15 rather than the usual 20 spreads mutations a little wider.)

use std::cmp::Ordering;
use std::collections::BTreeSet;

use super::Score;
use super::Variable;
use super::ranking::{crowding, fronts, rank_and_crowding};
use super::rng::Rng;

/// Probability that a pair of parents is crossed at all.
const P_CROSSOVER: f64 = 0.9;
/// Probability that a crossed pair exchanges a given variable.
const P_VARIABLE: f64 = 0.5;
/// Parents closer than this along a variable are copied, not crossed (the SBX spread
/// formula divides by their distance).
const TOO_CLOSE: f64 = 1e-14;

/// The smallest population NSGA-II works with (two tournaments of two).
pub(super) const MIN_POPULATION: usize = 4;

/// `population.len()` children of `population`: pairs of tournament winners crossed,
/// each child mutated and admitted (bounds, steps).
pub(super) fn offspring(
    variables: &[Variable],
    population: &[Vec<f64>],
    scores: &[Score],
    rng: &mut Rng,
) -> Vec<Vec<f64>> {
    let n = population.len();
    let (rank, crowd) = rank_and_crowding(scores);
    let tournament = |rng: &mut Rng| {
        let (a, b) = (rng.below(n), rng.below(n));
        let a_wins = rank[a] < rank[b] || (rank[a] == rank[b] && crowd[a] >= crowd[b]);
        if a_wins { a } else { b }
    };
    let mut children = Vec::with_capacity(n + 1);
    while children.len() < n {
        let (p1, p2) = (tournament(rng), tournament(rng));
        let (mut c1, mut c2) = (population[p1].clone(), population[p2].clone());
        if rng.unit() < P_CROSSOVER {
            for (j, v) in variables.iter().enumerate() {
                crossover(v, &mut c1[j], &mut c2[j], rng);
            }
        }
        for mut child in [c1, c2] {
            let rate = 1.0 / variables.len() as f64;
            for (j, v) in variables.iter().enumerate() {
                if rng.unit() < rate {
                    child[j] = mutate(v, child[j], rng);
                }
                child[j] = v.admit(child[j]);
            }
            children.push(child);
        }
    }
    children.truncate(n);
    children
}

/// x^(η + 1) = x¹⁶ for the distribution index η = 15 of both operators.
fn power(x: f64) -> f64 {
    let x2 = x * x;
    let x4 = x2 * x2;
    let x8 = x4 * x4;
    x8 * x8
}

/// x^(1/(η + 1)) = x^(1/16), for x ≥ 0.
fn root(x: f64) -> f64 {
    x.sqrt().sqrt().sqrt().sqrt()
}

/// The spread factor β_q of bounded SBX for a uniform draw `u`, where `beta` measures
/// the room between the nearer parent and its bound in units of half the parents' gap.
fn spread(beta: f64, u: f64) -> f64 {
    let alpha = 2.0 - 1.0 / power(beta);
    if u <= 1.0 / alpha {
        root(u * alpha)
    } else {
        root(1.0 / (2.0 - u * alpha))
    }
}

/// Bounded simulated binary crossover of one variable, in place. The spread is scaled
/// so that children never pass the bounds; which child gets which side is random.
fn crossover(v: &Variable, x1: &mut f64, x2: &mut f64, rng: &mut Rng) {
    if rng.unit() >= P_VARIABLE || (*x1 - *x2).abs() <= TOO_CLOSE || v.width() <= 0.0 {
        return;
    }
    let (low, high) = (x1.min(*x2), x1.max(*x2));
    let gap = high - low;
    let u = rng.unit();
    let below = spread(1.0 + 2.0 * (low - v.low) / gap, u);
    let above = spread(1.0 + 2.0 * (v.high - high) / gap, u);
    let c1 = (0.5 * ((low + high) - below * gap)).clamp(v.low, v.high);
    let c2 = (0.5 * ((low + high) + above * gap)).clamp(v.low, v.high);
    if rng.unit() < 0.5 {
        (*x1, *x2) = (c2, c1);
    } else {
        (*x1, *x2) = (c1, c2);
    }
}

/// Bounded polynomial mutation of one value: the perturbation's distribution shrinks
/// towards a bound as the value nears it, so the result stays inside.
fn mutate(v: &Variable, x: f64, rng: &mut Rng) -> f64 {
    let width = v.width();
    if width <= 0.0 {
        return x;
    }
    let u = rng.unit();
    let delta = if u < 0.5 {
        let room = 1.0 - (x - v.low) / width;
        root(2.0 * u + (1.0 - 2.0 * u) * power(room)) - 1.0
    } else {
        let room = 1.0 - (v.high - x) / width;
        1.0 - root(2.0 * (1.0 - u) + 2.0 * (u - 0.5) * power(room))
    };
    (x + delta * width).clamp(v.low, v.high)
}

/// Elitist survival: the indices of the `size` members kept out of `members` (parents
/// then offspring) and their `scores`, front by front; the front that does not fit whole
/// gives its least crowded members (ties by index). A member equal to an earlier one is
/// kept only when the distinct ones do not fill the population: copies (common with
/// step variables, where children round back onto a parent) would otherwise crowd out
/// the diversity the search lives on. Ascending within each front.
pub(super) fn survivors(members: &[Vec<f64>], scores: &[Score], size: usize) -> Vec<usize> {
    let mut seen = BTreeSet::new();
    let (distinct, copies): (Vec<usize>, Vec<usize>) = (0..members.len())
        .partition(|&i| seen.insert(members[i].iter().map(|v| v.to_bits()).collect::<Vec<u64>>()));
    let chosen: Vec<Score> = distinct.iter().map(|&i| scores[i].clone()).collect();
    let mut kept = Vec::with_capacity(size);
    for front in fronts(&chosen) {
        if kept.len() + front.len() <= size {
            kept.extend(front.iter().map(|&k| distinct[k]));
            continue;
        }
        let distance = crowding(&chosen, &front);
        let mut order: Vec<usize> = (0..front.len()).collect();
        order.sort_by(|&a, &b| {
            distance[b]
                .partial_cmp(&distance[a])
                .unwrap_or(Ordering::Equal)
        });
        let mut rest: Vec<usize> = order[..size - kept.len()]
            .iter()
            .map(|&k| distinct[front[k]])
            .collect();
        rest.sort_unstable();
        kept.extend(rest);
        break;
    }
    let missing = size - kept.len();
    kept.extend(copies.into_iter().take(missing));
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(f1: f64, f2: f64) -> Score {
        Score {
            objectives: vec![f1, f2],
            violation: 0.0,
        }
    }

    #[test]
    fn survival_keeps_fronts_then_the_least_crowded_and_drops_copies_first() {
        let members: Vec<Vec<f64>> = [0.0, 0.0, 1.0, 2.0, 3.0, 4.0]
            .iter()
            .map(|&x| vec![x])
            .collect();
        // 0 and 1 are the same point; 0, 2, 3, 4 a front where 2 and 3 sit close together
        // (crowding 1.05 and 1.0); 5 dominated.
        let scores = [
            s(0.0, 4.0),
            s(0.0, 4.0),
            s(2.0, 2.0),
            s(2.1, 1.9),
            s(4.0, 0.0),
            s(5.0, 5.0),
        ];
        assert_eq!(survivors(&members, &scores, 4), vec![0, 2, 3, 4]);
        // The front 0, 2, 3, 4 does not fit in 3: 3 is the most crowded.
        assert_eq!(survivors(&members, &scores, 3), vec![0, 2, 4]);
        // Not enough distinct members: the copy comes last.
        assert_eq!(survivors(&members, &scores, 6), vec![0, 2, 3, 4, 5, 1]);
    }

    #[test]
    fn powers_are_the_sixteenth() {
        assert_eq!(power(2.0), 65536.0);
        assert_eq!(root(65536.0), 2.0);
        assert!((root(0.3) - 0.3f64.powf(1.0 / 16.0)).abs() < 1e-15);
        assert_eq!(1.0 / power(1e300), 0.0);
    }

    #[test]
    fn variation_stays_inside_the_bounds() {
        let v = Variable {
            low: -1.0,
            high: 2.0,
            step: None,
        };
        let mut rng = Rng::new(9);
        for _ in 0..10_000 {
            let (mut a, mut b) = (rng.between(-1.0, 2.0), rng.between(-1.0, 2.0));
            crossover(&v, &mut a, &mut b, &mut rng);
            let m = mutate(&v, a, &mut rng);
            assert!(
                [a, b, m].iter().all(|x| (-1.0..=2.0).contains(x)),
                "{a} {b} {m}"
            );
        }
    }
}
