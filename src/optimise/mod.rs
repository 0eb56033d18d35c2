//! Derivative-free search in a box, ask/tell: the optimiser of `hexamap design`.
//!
//! The module knows nothing of robots or files. A [`Search`] asks for a generation of
//! candidates (points of the box given by the [`Variable`]s), the caller evaluates them
//! however it likes (in parallel, on other machines) and tells one [`Score`] per
//! candidate back, in order. Every objective is minimised; constraints come as one
//! violation (≥ 0, 0 = feasible) and are handled by Deb's feasibility rules, so
//! infeasible candidates need no penalty weight and may carry non-finite objectives.
//!
//! | method | objectives | algorithm |
//! | --- | --- | --- |
//! | [`Method::Evolution`] | one | DE/current-to-pbest/1/bin, dithered F, Deb's rules (evolution.rs) |
//! | [`Method::Nsga2`] | one or more | NSGA-II: constrained domination, crowding, SBX, polynomial mutation (nsga2.rs) |
//!
//! **Determinism.** A run is a pure function of its inputs and seed: the random numbers
//! come from our own xoshiro256** (rng.rs), orders are ties-by-index, no hash maps, and
//! sums run in a fixed order, and the arithmetic is IEEE-exact operations only (+ − × ÷
//! and square roots, no libm), so a seed gives the same run on every platform and build.
//! The whole state is serde, so a search saved between generations (or between ask and
//! tell) and read back continues bitwise as if never stopped.
//!
//! Hand-written rather than a crate: none of cmaes, argmin or moors offers ask/tell with
//! a serde state and a generator whose values are fixed across versions (see
//! ARCHITECTURE.md).

mod evolution;
mod nsga2;
mod ranking;
mod rng;
pub mod serial;
mod space;

use std::fmt;

use serde::{Deserialize, Serialize};

pub use ranking::{better, non_dominated};

/// One design variable: the candidates asked hold values in [low, high], and for a step
/// variable only the values `low + k·step` (k = 0, 1, … with the value ≤ high).
/// An integer variable is `step: Some(1.0)` with an integer `low`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Variable {
    /// The lowest value asked (finite).
    pub low: f64,
    /// The highest value asked (finite, ≥ low).
    pub high: f64,
    /// The grid spacing from `low` (positive), or None for a continuous variable.
    pub step: Option<f64>,
}

/// The evaluation of one candidate: every objective minimised, and the total constraint
/// violation (≥ 0; 0 = feasible). NaN objectives count as the worst value, a NaN
/// violation as infinite. Non-finite values are written "NaN", "inf", "-inf" by serde.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Score {
    /// The objective values, each minimised, as many as the search has objectives.
    #[serde(with = "serial::list")]
    pub objectives: Vec<f64>,
    /// The total constraint violation: 0 when every constraint holds, else how far off.
    #[serde(with = "serial")]
    pub violation: f64,
}

/// The search algorithm (serde: "evolution", "nsga2").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Method {
    /// Differential evolution, one objective.
    Evolution,
    /// NSGA-II, several objectives (also fine for one).
    Nsga2,
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str(match self {
            Method::Evolution => "evolution",
            Method::Nsga2 => "nsga2",
        })
    }
}

/// Why a search cannot start. Variable indices count from 0 in the order given.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OptimiseError {
    #[error("the search has no objective: give it at least one to minimise")]
    NoObjectives,
    #[error(
        "differential evolution minimises one objective and the search has {objectives}: \
         use the nsga2 method for several, or keep one objective"
    )]
    SeveralObjectives { objectives: usize },
    #[error("the search has no variable: give it at least one to vary")]
    NoVariables,
    #[error(
        "variable {index}: the bounds must be finite numbers, found low = {low}, high = {high}"
    )]
    NonFiniteBounds { index: usize, low: f64, high: f64 },
    #[error("variable {index}: low = {low} is above high = {high}: swap them")]
    ReversedBounds { index: usize, low: f64, high: f64 },
    #[error("variable {index}: the step must be a positive finite number, found {step}")]
    BadStep { index: usize, step: f64 },
    #[error("a population of {population} is too small for {method}: give it at least {minimum}")]
    SmallPopulation {
        method: Method,
        population: usize,
        minimum: usize,
    },
    #[error(
        "the start design has {found} values for {expected} variables: give one value a variable, in their order"
    )]
    StartLength { found: usize, expected: usize },
    #[error(
        "variable {index}: the start value {value} is outside [{low}, {high}]: \
         move it inside or widen the bounds"
    )]
    StartOutside {
        index: usize,
        value: f64,
        low: f64,
        high: f64,
    },
}

/// A search's whole state: what `tell` needs to go on, and nothing derived from outside.
/// Serialise it between generations (serde_json with `float_roundtrip`) to resume
/// bitwise. Its field names are a checkpoint format: renaming one breaks older
/// checkpoints.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Search {
    method: Method,
    variables: Vec<Variable>,
    objectives: usize,
    rng: rng::Rng,
    /// Completed generations (tells).
    generation: usize,
    /// Candidates told so far.
    evaluations: usize,
    /// The current population and its scores (empty before the first tell).
    population: Vec<Vec<f64>>,
    scores: Vec<Score>,
    /// The candidates asked and not yet told.
    asked: Option<Vec<Vec<f64>>>,
    /// The best candidate told so far by the feasibility rules, first objective.
    best: Option<(Vec<f64>, Score)>,
}

impl Search {
    /// A search over `variables` minimising `objectives` objectives with `population`
    /// candidates a generation. The first generation is a Latin hypercube over the box;
    /// `start` (the user's design, moved to the nearest step) replaces its first member.
    pub fn new(
        method: Method,
        variables: Vec<Variable>,
        objectives: usize,
        population: usize,
        seed: u64,
        start: Option<Vec<f64>>,
    ) -> Result<Search, OptimiseError> {
        check(method, &variables, objectives, population, start.as_deref())?;
        let mut rng = rng::Rng::new(seed);
        let mut first = space::latin_hypercube(&variables, population, &mut rng);
        if let Some(start) = start {
            first[0] = start
                .iter()
                .zip(&variables)
                .map(|(&x, v)| v.admit(x))
                .collect();
        }
        Ok(Search {
            method,
            variables,
            objectives,
            rng,
            generation: 0,
            evaluations: 0,
            population: Vec::new(),
            scores: Vec::new(),
            asked: Some(first),
            best: None,
        })
    }

    /// The next generation's candidates, within bounds and on steps. Asking again before
    /// [`tell`](Self::tell) returns the same candidates.
    pub fn ask(&mut self) -> Vec<Vec<f64>> {
        if let Some(asked) = &self.asked {
            return asked.clone();
        }
        let (variables, population, scores) = (&self.variables, &self.population, &self.scores);
        let next = match self.method {
            Method::Evolution => evolution::trials(variables, population, scores, &mut self.rng),
            Method::Nsga2 => nsga2::offspring(variables, population, scores, &mut self.rng),
        };
        self.asked = Some(next.clone());
        next
    }

    /// The scores of the candidates of the last [`ask`](Self::ask), one each, same order.
    /// Survival then makes the next population.
    ///
    /// # Panics
    /// On a programming error only: `scores.len()` differs from the number asked, a score
    /// has not `objectives` objectives, or nothing was asked since the last tell.
    pub fn tell(&mut self, scores: &[Score]) {
        let asked = self
            .asked
            .take()
            .expect("Search::tell without a pending ask");
        assert_eq!(
            scores.len(),
            asked.len(),
            "Search::tell: one score per asked candidate"
        );
        for score in scores {
            assert_eq!(
                score.objectives.len(),
                self.objectives,
                "Search::tell: objectives per score"
            );
        }
        for (x, score) in asked.iter().zip(scores) {
            if self.best.as_ref().is_none_or(|(_, b)| better(score, b)) {
                self.best = Some((x.clone(), score.clone()));
            }
        }
        self.generation += 1;
        self.evaluations += scores.len();
        if self.population.is_empty() {
            self.population = asked;
            self.scores = scores.to_vec();
            return;
        }
        match self.method {
            Method::Evolution => {
                evolution::select(&mut self.population, &mut self.scores, asked, scores)
            }
            Method::Nsga2 => {
                let size = self.population.len();
                let mut members = std::mem::take(&mut self.population);
                members.extend(asked);
                let mut all = std::mem::take(&mut self.scores);
                all.extend_from_slice(scores);
                let kept = nsga2::survivors(&members, &all, size);
                self.population = kept.iter().map(|&i| members[i].clone()).collect();
                self.scores = kept.iter().map(|&i| all[i].clone()).collect();
            }
        }
    }

    /// The method, variables and objective count the search was made with: compare them
    /// with the study's before resuming a saved search.
    pub fn method(&self) -> Method {
        self.method
    }

    /// See [`method`](Self::method).
    pub fn variables(&self) -> &[Variable] {
        &self.variables
    }

    /// See [`method`](Self::method).
    pub fn objectives(&self) -> usize {
        self.objectives
    }

    /// Completed generations: the number of tells (the first generation counts).
    pub fn generation(&self) -> usize {
        self.generation
    }

    /// Candidates told so far.
    pub fn evaluations(&self) -> usize {
        self.evaluations
    }

    /// The best candidate told so far by the feasibility rules on the first objective
    /// (the earliest of equals); None before the first tell.
    pub fn best(&self) -> Option<(Vec<f64>, Score)> {
        self.best.clone()
    }

    /// The current population (after the last tell's survival) and its scores.
    pub fn population(&self) -> (&[Vec<f64>], &[Score]) {
        (&self.population, &self.scores)
    }

    /// The constrained-non-dominated members of the current population, in population
    /// order: the Pareto front found so far for NSGA-II.
    pub fn front(&self) -> Vec<(Vec<f64>, Score)> {
        non_dominated(&self.scores)
            .into_iter()
            .map(|i| (self.population[i].clone(), self.scores[i].clone()))
            .collect()
    }
}

/// The checks of [`Search::new`], in the order a user would fix them.
fn check(
    method: Method,
    variables: &[Variable],
    objectives: usize,
    population: usize,
    start: Option<&[f64]>,
) -> Result<(), OptimiseError> {
    if objectives == 0 {
        return Err(OptimiseError::NoObjectives);
    }
    if method == Method::Evolution && objectives > 1 {
        return Err(OptimiseError::SeveralObjectives { objectives });
    }
    if variables.is_empty() {
        return Err(OptimiseError::NoVariables);
    }
    for (index, v) in variables.iter().enumerate() {
        let (low, high) = (v.low, v.high);
        if !(low.is_finite() && high.is_finite()) {
            return Err(OptimiseError::NonFiniteBounds { index, low, high });
        }
        if low > high {
            return Err(OptimiseError::ReversedBounds { index, low, high });
        }
        if let Some(step) = v.step.filter(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(OptimiseError::BadStep { index, step });
        }
    }
    let minimum = match method {
        Method::Evolution => evolution::MIN_POPULATION,
        Method::Nsga2 => nsga2::MIN_POPULATION,
    };
    if population < minimum {
        return Err(OptimiseError::SmallPopulation {
            method,
            population,
            minimum,
        });
    }
    if let Some(start) = start {
        if start.len() != variables.len() {
            return Err(OptimiseError::StartLength {
                found: start.len(),
                expected: variables.len(),
            });
        }
        for (index, (&value, v)) in start.iter().zip(variables).enumerate() {
            if !(v.low..=v.high).contains(&value) {
                let (low, high) = (v.low, v.high);
                return Err(OptimiseError::StartOutside {
                    index,
                    value,
                    low,
                    high,
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
