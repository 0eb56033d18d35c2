//! The search box: steps, clamping and the spread-out first generation.

use super::Variable;
use super::rng::Rng;

impl Variable {
    /// The largest k with low + k·step inside the bounds (a hair of tolerance, so that
    /// high = low + k·step counts although k·step rounds just above it).
    fn last_step(&self, step: f64) -> f64 {
        ((self.high - self.low) / step * (1.0 + 1e-12)).floor()
    }

    /// `x` clamped to the bounds and, for a step variable, moved to the nearest
    /// low + k·step (k an integer in 0..=last). Every value the search asks goes through
    /// here, so on-step values are exactly `low + k as f64 * step`.
    pub(super) fn admit(&self, x: f64) -> f64 {
        // A NaN never leaves variation from finite parents; the guard keeps asks in bounds.
        let x = if x.is_nan() {
            self.low
        } else {
            x.clamp(self.low, self.high)
        };
        match self.step {
            None => x,
            Some(step) => {
                let k = ((x - self.low) / step)
                    .round()
                    .clamp(0.0, self.last_step(step));
                self.low + k * step
            }
        }
    }

    /// The width of the box along this variable.
    pub(super) fn width(&self) -> f64 {
        self.high - self.low
    }
}

/// A Latin hypercube of `count` points: each variable's range cut into `count` equal
/// strata, one point in each, the strata paired across variables by random
/// permutations. Then admitted (steps).
pub(super) fn latin_hypercube(
    variables: &[Variable],
    count: usize,
    rng: &mut Rng,
) -> Vec<Vec<f64>> {
    let mut points = vec![vec![0.0; variables.len()]; count];
    for (j, v) in variables.iter().enumerate() {
        let strata = rng.permutation(count);
        for (point, &stratum) in points.iter_mut().zip(&strata) {
            let u = (stratum as f64 + rng.unit()) / count as f64;
            point[j] = v.admit(v.low + u * v.width());
        }
    }
    points
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn admit_rounds_to_steps_and_clamps() {
        let v = Variable {
            low: 0.0,
            high: 0.3,
            step: Some(0.1),
        };
        assert_eq!(v.admit(0.26), 0.0 + 3.0 * 0.1);
        assert_eq!(v.admit(0.04), 0.0);
        assert_eq!(v.admit(9.0), 3.0 * 0.1);
        assert_eq!(v.admit(-9.0), 0.0);
        let odd = Variable {
            low: 1.0,
            high: 2.0,
            step: Some(0.3),
        };
        // 1.9 + 0.3 would pass high: the last step is 1.9.
        assert_eq!(odd.admit(2.0), 1.0 + 3.0 * 0.3);
        let free = Variable {
            low: -1.0,
            high: 1.0,
            step: None,
        };
        assert_eq!(free.admit(0.123), 0.123);
        assert_eq!(free.admit(f64::INFINITY), 1.0);
    }

    #[test]
    fn latin_hypercube_puts_one_point_in_each_stratum() {
        let v = Variable {
            low: -5.0,
            high: 5.0,
            step: None,
        };
        let points = latin_hypercube(&[v.clone(), v], 10, &mut Rng::new(3));
        for j in 0..2 {
            let mut strata: Vec<usize> = points
                .iter()
                .map(|p| ((p[j] + 5.0) as usize).min(9))
                .collect();
            strata.sort();
            assert_eq!(strata, (0..10).collect::<Vec<_>>());
        }
    }
}
