//! Differential evolution for one objective: DE/current-to-pbest/1/bin (Zhang and
//! Sanderson's JADE mutation, without its archive and parameter adaptation), with a
//! dithered scale factor, bounce-back to the target and Deb's rules in the selection.
//!
//! The greedy pull towards one of the best members converges far faster than
//! DE/rand/1 on smooth design problems; drawing F afresh for every trial (dither) and the
//! random difference vector keep the spread that makes it robust.

use super::Score;
use super::Variable;
use super::ranking::{better, compare};
use super::rng::Rng;

/// Share of the population that the pbest member is drawn from (at least two members).
const P_BEST: f64 = 0.1;
/// Scale factor range: F is drawn uniformly in [F_LOW, F_HIGH) for each trial.
const F_LOW: f64 = 0.5;
const F_HIGH: f64 = 1.0;
/// Crossover rate of the binomial crossover.
const CR: f64 = 0.9;

/// The smallest population DE works with: target, pbest and two distinct others.
pub(super) const MIN_POPULATION: usize = 4;

/// One trial vector per member of `population`, in member order.
pub(super) fn trials(
    variables: &[Variable],
    population: &[Vec<f64>],
    scores: &[Score],
    rng: &mut Rng,
) -> Vec<Vec<f64>> {
    let n = population.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| compare(&scores[a], &scores[b]));
    let top = ((P_BEST * n as f64).ceil() as usize).clamp(2, n);
    (0..n)
        .map(|i| {
            let best = order[rng.below(top)];
            let r1 = other(rng, n, &[i]);
            let r2 = other(rng, n, &[i, r1]);
            let f = rng.between(F_LOW, F_HIGH);
            let forced = rng.below(variables.len());
            let (x, b, a, c) = (
                &population[i],
                &population[best],
                &population[r1],
                &population[r2],
            );
            variables
                .iter()
                .enumerate()
                .map(|(j, v)| {
                    let cross = rng.unit() < CR;
                    if !(cross || j == forced) {
                        return x[j];
                    }
                    let mut y = x[j] + f * (b[j] - x[j]) + f * (a[j] - c[j]);
                    // Bounce back: halfway between the target and the bound it crossed.
                    if y < v.low {
                        y = 0.5 * (v.low + x[j]);
                    } else if y > v.high {
                        y = 0.5 * (v.high + x[j]);
                    }
                    v.admit(y)
                })
                .collect()
        })
        .collect()
}

/// A uniform index in 0..n outside `not` (n > not.len()).
fn other(rng: &mut Rng, n: usize, not: &[usize]) -> usize {
    loop {
        let k = rng.below(n);
        if !not.contains(&k) {
            return k;
        }
    }
}

/// One-to-one survival: each trial replaces its target unless the target is better
/// (ties go to the trial, which lets the population move along plateaus).
pub(super) fn select(
    population: &mut [Vec<f64>],
    scores: &mut [Score],
    trials: Vec<Vec<f64>>,
    trial_scores: &[Score],
) {
    for (i, (trial, score)) in trials.into_iter().zip(trial_scores).enumerate() {
        if !better(&scores[i], score) {
            population[i] = trial;
            scores[i] = score.clone();
        }
    }
}
