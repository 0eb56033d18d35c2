//! The search on standard test functions with known optima, and its contracts:
//! steps, determinism, resume from JSON, errors. Budgets are stated in each test.

use super::*;

fn free(low: f64, high: f64, n: usize) -> Vec<Variable> {
    vec![
        Variable {
            low,
            high,
            step: None
        };
        n
    ]
}

fn feasible(objectives: Vec<f64>) -> Score {
    Score {
        objectives,
        violation: 0.0,
    }
}

/// Runs `generations` generations of `search` on `f`, returning every asked generation.
fn run(search: &mut Search, generations: usize, f: impl Fn(&[f64]) -> Score) -> Vec<Vec<Vec<f64>>> {
    let mut history = Vec::new();
    for _ in 0..generations {
        let asked = search.ask();
        let scores: Vec<Score> = asked.iter().map(|x| f(x)).collect();
        search.tell(&scores);
        history.push(asked);
    }
    history
}

fn sphere(x: &[f64]) -> Score {
    feasible(vec![x.iter().map(|v| v * v).sum()])
}

fn rosenbrock(x: &[f64]) -> Score {
    let f = x
        .windows(2)
        .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
        .sum();
    feasible(vec![f])
}

fn best(search: &Search) -> (Vec<f64>, f64) {
    let (x, score) = search.best().expect("told");
    (x, score.objectives[0])
}

#[test]
fn evolution_minimises_the_sphere() {
    // 5-D, bounds ±5, 30 members, 100 generations (3000 evaluations). Seeds 0–7 reach
    // 2e-12 to 5e-10.
    let mut search = Search::new(Method::Evolution, free(-5.0, 5.0, 5), 1, 30, 1, None).unwrap();
    run(&mut search, 100, sphere);
    let (_, f) = best(&search);
    assert!(f < 1e-8, "f = {f:e}");
    assert_eq!(search.evaluations(), 3000);
    assert_eq!(search.generation(), 100);
}

#[test]
fn evolution_finds_the_rosenbrock_valley_minimum() {
    // 2-D, bounds ±5, 20 members, 80 generations (1600 evaluations): within 1e-4 of
    // (1, 1) (seeds 0–7: 1e-8 to 5e-7).
    let mut search = Search::new(Method::Evolution, free(-5.0, 5.0, 2), 1, 20, 2, None).unwrap();
    run(&mut search, 80, rosenbrock);
    let (x, _) = best(&search);
    assert!(x.iter().all(|v| (v - 1.0).abs() < 1e-4), "{x:?}");
    // 5-D, 40 members, 200 generations (8000 evaluations): within 1e-3 of (1, …, 1)
    // (seeds 0–7: 2e-7 to 1.3e-5).
    let mut search = Search::new(Method::Evolution, free(-5.0, 5.0, 5), 1, 40, 3, None).unwrap();
    run(&mut search, 200, rosenbrock);
    let (x, f) = best(&search);
    assert!(x.iter().all(|v| (v - 1.0).abs() < 1e-3), "{x:?}, f = {f:e}");
}

/// G06 of the CEC 2006 set: minimise (x1 − 10)³ + (x2 − 20)³ subject to
/// (x1 − 5)² + (x2 − 5)² ≥ 100 and (x1 − 6)² + (x2 − 5)² ≤ 82.81, on [13, 100] × [0, 100].
/// The feasible region is a thin crescent; the optimum sits where both constraints meet.
fn g06(x: &[f64]) -> Score {
    let g1 = 100.0 - (x[0] - 5.0).powi(2) - (x[1] - 5.0).powi(2);
    let g2 = (x[0] - 6.0).powi(2) + (x[1] - 5.0).powi(2) - 82.81;
    Score {
        objectives: vec![(x[0] - 10.0).powi(3) + (x[1] - 20.0).powi(3)],
        violation: g1.max(0.0) + g2.max(0.0),
    }
}

#[test]
fn feasibility_rules_find_the_g06_optimum() {
    // 40 members, 200 generations (8000 evaluations); the optimum is
    // x = (14.095, 0.8429607892), f = −6961.81387558 (seeds 0–7: f within 5e-5, x 2e-7).
    let variables = vec![
        Variable {
            low: 13.0,
            high: 100.0,
            step: None,
        },
        Variable {
            low: 0.0,
            high: 100.0,
            step: None,
        },
    ];
    let mut search = Search::new(Method::Evolution, variables, 1, 40, 4, None).unwrap();
    run(&mut search, 200, g06);
    let (x, score) = search.best().unwrap();
    assert_eq!(score.violation, 0.0);
    assert!(
        (score.objectives[0] + 6961.81387558).abs() < 1e-3,
        "{score:?}"
    );
    assert!(
        (x[0] - 14.095).abs() < 1e-4 && (x[1] - 0.842961).abs() < 1e-4,
        "{x:?}"
    );
}

#[test]
fn both_methods_meet_a_linear_constraint() {
    // min x² + y² subject to x + y ≥ 1: (0.5, 0.5), f = 0.5. 30 members, 150 generations
    // (4500 evaluations). DE gets within 1e-8; NSGA-II with one objective stalls 0.5e-3 to
    // 3.7e-2 away (seeds 0–7): on the line, a one-variable mutation cannot improve, and
    // the (μ+λ) truncation collapses the population. Use DE for one objective.
    let f = |x: &[f64]| Score {
        objectives: vec![x[0] * x[0] + x[1] * x[1]],
        violation: (1.0 - x[0] - x[1]).max(0.0),
    };
    for (method, tolerance) in [(Method::Evolution, 1e-6), (Method::Nsga2, 4e-2)] {
        let mut search = Search::new(method, free(-2.0, 2.0, 2), 1, 30, 5, None).unwrap();
        run(&mut search, 150, f);
        let (x, score) = search.best().unwrap();
        assert_eq!(score.violation, 0.0, "{method}");
        assert!(
            x.iter().all(|v| (v - 0.5).abs() < tolerance),
            "{method}: {x:?}"
        );
    }
}

#[test]
fn step_variables_are_asked_on_their_steps_and_reach_the_integer_optimum() {
    // Integers in [-10, 10] and a 0.25 grid: the optimum of the sum of squares below is
    // (3, -2, 0.25).
    let variables = vec![
        Variable {
            low: -10.0,
            high: 10.0,
            step: Some(1.0),
        },
        Variable {
            low: -10.0,
            high: 10.0,
            step: Some(1.0),
        },
        Variable {
            low: 0.0,
            high: 1.0,
            step: Some(0.25),
        },
    ];
    let f = |x: &[f64]| {
        feasible(vec![
            (x[0] - 3.3).powi(2) + (x[1] + 1.7).powi(2) + (x[2] - 0.3).powi(2),
        ])
    };
    for method in [Method::Evolution, Method::Nsga2] {
        let start = Some(vec![0.4, -9.9, 0.6]);
        let mut search = Search::new(method, variables.clone(), 1, 20, 6, start).unwrap();
        let history = run(&mut search, 60, f);
        for x in history.iter().flatten() {
            for (value, v) in x.iter().zip(&variables) {
                let step = v.step.unwrap();
                let k = ((value - v.low) / step).round();
                assert_eq!(
                    *value,
                    v.low + k * step,
                    "{method}: {value} is off its step"
                );
                assert!(k >= 0.0 && *value <= v.high + 1e-12);
            }
        }
        // The start design, moved to its steps, is the first candidate.
        assert_eq!(history[0][0], vec![0.0, -10.0, 0.5]);
        assert_eq!(search.best().unwrap().0, vec![3.0, -2.0, 0.25], "{method}");
    }
}

/// ZDT1 (Zitzler, Deb and Thiele 2000), 30 variables in [0, 1]: the true front is
/// f2 = 1 − √f1 for f1 in [0, 1].
fn zdt1(x: &[f64]) -> Score {
    let g = 1.0 + 9.0 * x[1..].iter().sum::<f64>() / (x.len() - 1) as f64;
    feasible(vec![x[0], g * (1.0 - (x[0] / g).sqrt())])
}

/// Mean distance of each point of `front` to the true ZDT1 front (sampled every 1e-4
/// in f1): the generational distance with p = 1.
fn generational_distance(front: &[(Vec<f64>, Score)]) -> f64 {
    let truth: Vec<(f64, f64)> = (0..=10_000)
        .map(|k| {
            let f1 = k as f64 / 10_000.0;
            (f1, 1.0 - f1.sqrt())
        })
        .collect();
    let total: f64 = front
        .iter()
        .map(|(_, s)| {
            let (a, b) = (s.objectives[0], s.objectives[1]);
            truth
                .iter()
                .map(|(t1, t2)| ((a - t1).powi(2) + (b - t2).powi(2)).sqrt())
                .fold(f64::INFINITY, f64::min)
        })
        .sum();
    total / front.len() as f64
}

#[test]
fn nsga2_converges_to_the_zdt1_front_and_spreads_over_it() {
    // 100 members, 200 generations (20 000 evaluations). Seeds 0–7: distance 0.0018 to
    // 0.0022, f1 from below 1e-4 to above 0.999, all 100 members on the front.
    let mut search = Search::new(Method::Nsga2, free(0.0, 1.0, 30), 2, 100, 7, None).unwrap();
    run(&mut search, 200, zdt1);
    let front = search.front();
    let gd = generational_distance(&front);
    let f1: Vec<f64> = front.iter().map(|(_, s)| s.objectives[0]).collect();
    let (low, high) = f1
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    assert!(gd < 0.01, "generational distance {gd}");
    assert!(low < 0.1 && high > 0.9, "f1 spans [{low}, {high}]");
    assert!(front.len() >= 50, "{} points on the front", front.len());
}

/// CONSTR (Deb 2001): minimise x1 and (1 + x2)/x1 subject to x2 + 9·x1 ≥ 6 and
/// 9·x1 − x2 ≥ 1, on [0.1, 1] × [0, 5]. The front is f2 = 7/f1 − 9 for f1 in [7/18, 2/3]
/// (the first constraint active) and f2 = 1/f1 for f1 in [2/3, 1] (x2 = 0).
fn constr(x: &[f64]) -> Score {
    let g1 = 6.0 - x[1] - 9.0 * x[0];
    let g2 = 1.0 + x[1] - 9.0 * x[0];
    Score {
        objectives: vec![x[0], (1.0 + x[1]) / x[0]],
        violation: g1.max(0.0) + g2.max(0.0),
    }
}

#[test]
fn nsga2_finds_the_constrained_front_of_constr() {
    // 60 members, 100 generations (6000 evaluations). Seeds 0–7: mean distance to the
    // true front 0.0013 to 0.0027, f1 from 0.390–0.402 (the least feasible is 0.389) to
    // 1.0, every member of the front feasible.
    let variables = vec![
        Variable {
            low: 0.1,
            high: 1.0,
            step: None,
        },
        Variable {
            low: 0.0,
            high: 5.0,
            step: None,
        },
    ];
    let mut search = Search::new(Method::Nsga2, variables, 2, 60, 8, None).unwrap();
    run(&mut search, 100, constr);
    let front = search.front();
    assert!(front.iter().all(|(_, s)| s.violation == 0.0));
    let truth: Vec<(f64, f64)> = (0..=60_000)
        .map(|k| {
            let f1 = 7.0 / 18.0 + (1.0 - 7.0 / 18.0) * k as f64 / 60_000.0;
            (f1, (7.0 / f1 - 9.0).max(1.0 / f1))
        })
        .collect();
    let distance = |s: &Score| {
        let (a, b) = (s.objectives[0], s.objectives[1]);
        truth
            .iter()
            .map(|(t1, t2)| ((a - t1).powi(2) + (b - t2).powi(2)).sqrt())
            .fold(f64::INFINITY, f64::min)
    };
    let mean = front.iter().map(|(_, s)| distance(s)).sum::<f64>() / front.len() as f64;
    let f1 = front.iter().map(|(_, s)| s.objectives[0]);
    let (low, high) = f1.fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
        (l.min(v), h.max(v))
    });
    assert!(mean < 0.01, "mean distance {mean}");
    assert!(low < 0.41 && high > 0.99, "f1 spans [{low}, {high}]");
}

/// A problem whose infeasible candidates carry NaN and ±∞ objectives: the minimum of
/// (x − 1)² + (y − 2)² + z² over the disc x² + y² ≤ 1.
fn awkward(x: &[f64]) -> Score {
    let violation = (x[0] * x[0] + x[1] * x[1] - 1.0).max(0.0);
    let f = (x[0] - 1.0).powi(2) + (x[1] - 2.0).powi(2) + x[2] * x[2];
    if violation > 0.0 {
        let junk = if x[2] > 0.0 {
            f64::NAN
        } else {
            f64::NEG_INFINITY
        };
        Score {
            objectives: vec![junk, f64::INFINITY],
            violation,
        }
    } else {
        Score {
            objectives: vec![f, x[2].abs()],
            violation,
        }
    }
}

fn bits(history: &[Vec<Vec<f64>>]) -> Vec<u64> {
    history
        .iter()
        .flatten()
        .flatten()
        .map(|v| v.to_bits())
        .collect()
}

fn awkward_search(method: Method, seed: u64) -> Search {
    let variables = vec![
        Variable {
            low: -3.0,
            high: 3.0,
            step: None,
        },
        Variable {
            low: -3.0,
            high: 3.0,
            step: None,
        },
        Variable {
            low: -1.0,
            high: 1.0,
            step: Some(0.01),
        },
    ];
    let objectives = if method == Method::Nsga2 { 2 } else { 1 };
    Search::new(
        method,
        variables,
        objectives,
        12,
        seed,
        Some(vec![0.0, 0.0, 0.5]),
    )
    .unwrap()
}

fn awkward_score(method: Method) -> impl Fn(&[f64]) -> Score {
    move |x| {
        let mut s = awkward(x);
        if method == Method::Evolution {
            s.objectives.truncate(1);
        }
        s
    }
}

#[test]
fn a_seed_gives_one_history_and_another_seed_another() {
    for method in [Method::Evolution, Method::Nsga2] {
        let one = bits(&run(
            &mut awkward_search(method, 11),
            30,
            awkward_score(method),
        ));
        let again = bits(&run(
            &mut awkward_search(method, 11),
            30,
            awkward_score(method),
        ));
        let other = bits(&run(
            &mut awkward_search(method, 12),
            30,
            awkward_score(method),
        ));
        assert_eq!(one, again, "{method}");
        assert_ne!(one, other, "{method}");
    }
}

#[test]
fn a_search_read_back_from_json_goes_on_bitwise() {
    for method in [Method::Evolution, Method::Nsga2] {
        let mut straight = awkward_search(method, 13);
        let whole = run(&mut straight, 40, awkward_score(method));

        let mut first = awkward_search(method, 13);
        let mut history = run(&mut first, 17, awkward_score(method));
        // Saved between generations, and once more between an ask and its tell.
        let text = serde_json::to_string(&first).unwrap();
        let mut resumed: Search = serde_json::from_str(&text).unwrap();
        resumed.ask();
        let text = serde_json::to_string(&resumed).unwrap();
        let mut resumed: Search = serde_json::from_str(&text).unwrap();
        history.extend(run(&mut resumed, 23, awkward_score(method)));

        assert_eq!(bits(&history), bits(&whole), "{method}");
        assert_eq!(resumed.best(), straight.best(), "{method}");
        assert_eq!(resumed.evaluations(), straight.evaluations());
        assert_eq!(resumed.generation(), 40);
        assert_eq!(
            (resumed.method(), resumed.variables()),
            (method, straight.variables())
        );
        let (x, score) = straight.best().unwrap();
        assert_eq!(score.violation, 0.0, "{method}: {x:?}");
    }
}

#[test]
fn scores_with_non_finite_values_survive_json() {
    let score = Score {
        objectives: vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -0.0, 0.1 + 0.2],
        violation: f64::INFINITY,
    };
    let text = serde_json::to_string(&score).unwrap();
    assert_eq!(
        text,
        r#"{"objectives":["NaN","inf","-inf",-0.0,0.30000000000000004],"violation":"inf"}"#
    );
    let back: Score = serde_json::from_str(&text).unwrap();
    let bits = |s: &Score| s.objectives.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&back)[1..], bits(&score)[1..]);
    assert!(back.objectives[0].is_nan());
    assert_eq!(back.violation, f64::INFINITY);
    assert!(serde_json::from_str::<Score>(r#"{"objectives":["big"],"violation":0}"#).is_err());
}

#[test]
fn ask_twice_gives_the_same_generation() {
    let mut search = Search::new(Method::Nsga2, free(0.0, 1.0, 3), 2, 8, 0, None).unwrap();
    run(&mut search, 2, |x| feasible(vec![x[0], 1.0 - x[0]]));
    let a = search.ask();
    assert_eq!(search.ask(), a);
    assert_eq!(a.len(), 8);
    assert!(a.iter().flatten().all(|v| (0.0..=1.0).contains(v)));
}

#[test]
#[should_panic(expected = "one score per asked candidate")]
fn tell_with_the_wrong_number_of_scores_panics() {
    let mut search = Search::new(Method::Evolution, free(0.0, 1.0, 2), 1, 4, 0, None).unwrap();
    search.ask();
    search.tell(&[feasible(vec![0.0])]);
}

#[test]
fn new_refuses_what_cannot_be_searched() {
    let ok = free(0.0, 1.0, 2);
    let new = |method, variables: Vec<Variable>, objectives, population, start| {
        Search::new(method, variables, objectives, population, 0, start).unwrap_err()
    };
    use OptimiseError::*;
    assert_eq!(new(Method::Nsga2, ok.clone(), 0, 10, None), NoObjectives);
    assert_eq!(
        new(Method::Evolution, ok.clone(), 2, 10, None),
        SeveralObjectives { objectives: 2 }
    );
    assert_eq!(new(Method::Nsga2, vec![], 1, 10, None), NoVariables);
    let reversed = vec![Variable {
        low: 2.0,
        high: 1.0,
        step: None,
    }];
    assert_eq!(
        new(Method::Nsga2, reversed, 1, 10, None),
        ReversedBounds {
            index: 0,
            low: 2.0,
            high: 1.0
        }
    );
    let infinite = vec![
        ok[0].clone(),
        Variable {
            low: 0.0,
            high: f64::INFINITY,
            step: None,
        },
    ];
    assert!(matches!(
        new(Method::Nsga2, infinite, 1, 10, None),
        NonFiniteBounds { index: 1, .. }
    ));
    let nan = vec![Variable {
        low: f64::NAN,
        high: 1.0,
        step: None,
    }];
    assert!(matches!(
        new(Method::Nsga2, nan, 1, 10, None),
        NonFiniteBounds { index: 0, .. }
    ));
    for step in [0.0, -1.0, f64::NAN] {
        let bad = vec![Variable {
            low: 0.0,
            high: 1.0,
            step: Some(step),
        }];
        assert!(matches!(
            new(Method::Nsga2, bad, 1, 10, None),
            BadStep { index: 0, .. }
        ));
    }
    let small = new(Method::Evolution, ok.clone(), 1, 3, None);
    assert_eq!(
        small,
        SmallPopulation {
            method: Method::Evolution,
            population: 3,
            minimum: 4
        }
    );
    assert_eq!(
        small.to_string(),
        "a population of 3 is too small for evolution: give it at least 4"
    );
    assert_eq!(
        new(Method::Nsga2, ok.clone(), 1, 10, Some(vec![0.5])),
        StartLength {
            found: 1,
            expected: 2
        }
    );
    let outside = new(Method::Nsga2, ok.clone(), 1, 10, Some(vec![0.5, 1.5]));
    assert_eq!(
        outside,
        StartOutside {
            index: 1,
            value: 1.5,
            low: 0.0,
            high: 1.0
        }
    );
    assert!(matches!(
        new(Method::Nsga2, ok, 1, 10, Some(vec![f64::NAN, 0.5])),
        StartOutside { index: 0, .. }
    ));
    // A fixed variable (low = high) is fine.
    let fixed = vec![
        Variable {
            low: 1.0,
            high: 1.0,
            step: None
        };
        2
    ];
    assert!(Search::new(Method::Evolution, fixed, 1, 4, 0, None).is_ok());
}

/// FNV-1a over the bits of every asked value: a fingerprint of a whole run.
fn fingerprint(history: &[Vec<Vec<f64>>]) -> u64 {
    bits(history)
        .iter()
        .flat_map(|b| b.to_le_bytes())
        .fold(0xcbf2_9ce4_8422_2325, |h, byte| {
            (h ^ u64::from(byte)).wrapping_mul(0x0000_0100_0000_01b3)
        })
}

#[test]
fn a_seed_gives_the_same_run_on_later_builds() {
    // Pinned runs: a shipped design study must find the same designs on every later
    // build. A change here changes every study's results: say so in the CHANGELOG.
    let first = awkward_search(Method::Evolution, 42).ask();
    assert_eq!(first[0], vec![0.0, 0.0, 0.5]);
    assert_eq!(
        first[1],
        vec![-1.5994878512355961, -0.12650012757429208, 0.75]
    );
    for (method, expected) in [
        (Method::Evolution, 0x895b_1e8d_b12c_f35f),
        (Method::Nsga2, 0x05db_736d_5c2e_e7f4),
    ] {
        let history = run(&mut awkward_search(method, 42), 20, awkward_score(method));
        assert_eq!(fingerprint(&history), expected, "{method}");
    }
}
