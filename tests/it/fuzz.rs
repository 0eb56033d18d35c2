//! A mutation fuzz of the input readers: every shipped study (map, dynamics, design), a
//! robot file and a trajectory CSV, mutated a few thousand times by a seeded generator
//! (characters and lines deleted, repeated or swapped, numbers replaced by extremes,
//! keys and tables misspelt), must be read or refused with an error, never a panic, and
//! each read must end at once. A failure prints the mutated text, so it becomes a bad
//! input of its own.

use crate::common::{Rng, fresh_dir, repo};
use hexamap::input::design_study::DesignStudy;
use hexamap::input::dynamics_study::DynamicsStudy;
use hexamap::input::study::Study;
use hexamap::input::{robot_file, trajectory_csv};

/// Mutations a source text gets.
const MUTATIONS: usize = 800;

/// Values a number in a file is replaced by.
const EXTREMES: [&str; 14] = [
    "0",
    "-0",
    "-1",
    "1e308",
    "-1e308",
    "1e-320",
    "nan",
    "inf",
    "-inf",
    "9223372036854775807",
    "99999999999999999999",
    "0.5",
    "\"x\"",
    "[]",
];

fn mutate(text: &str, rng: &mut Rng) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let pick = |rng: &mut Rng, n: usize| (rng.next_u64() % n.max(1) as u64) as usize;
    let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    for _ in 0..1 + pick(rng, 3) {
        let k = pick(rng, out.len());
        match pick(rng, 8) {
            0 if !out.is_empty() => {
                out.remove(k);
            }
            1 if !out.is_empty() => {
                let line = out[k].clone();
                out.insert(k, line);
            }
            2 if out.len() > 1 => {
                let j = pick(rng, out.len());
                out.swap(k, j);
            }
            3 | 4 if !out.is_empty() => {
                // A number replaced by an extreme value.
                let line = out[k].clone();
                let digits: Vec<usize> = line
                    .char_indices()
                    .filter(|(_, c)| c.is_ascii_digit())
                    .map(|(i, _)| i)
                    .collect();
                if let Some(&at) = digits.get(pick(rng, digits.len())) {
                    let end = line[at..]
                        .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e'))
                        .map_or(line.len(), |e| at + e);
                    let value = EXTREMES[pick(rng, EXTREMES.len())];
                    out[k] = format!("{}{value}{}", &line[..at], &line[end..]);
                }
            }
            5 if !out.is_empty() => {
                // A character dropped or doubled.
                let line = out[k].clone();
                if !line.is_empty() {
                    let at = line
                        .char_indices()
                        .map(|(i, _)| i)
                        .nth(pick(rng, line.chars().count()))
                        .unwrap_or(0);
                    let c = line[at..].chars().next().unwrap();
                    out[k] = if rng.next_u64().is_multiple_of(2) {
                        format!("{}{}", &line[..at], &line[at + c.len_utf8()..])
                    } else {
                        format!("{}{c}{}", &line[..at], &line[at..])
                    };
                }
            }
            6 => out.insert(k.min(out.len()), "[[sampler.axis]]".to_string()),
            _ => {
                let j = pick(rng, lines.len());
                out.insert(k.min(out.len()), lines.get(j).unwrap_or(&"").to_string());
            }
        }
    }
    out.join("\n")
}

/// Reads `text` with `read` (true when it accepts it), `MUTATIONS` times mutated; returns
/// the texts that panicked and how many were accepted.
fn fuzz(name: &str, text: &str, seed: u64, read: impl Fn(&str) -> bool) -> (Vec<String>, usize) {
    let mut rng = Rng::new(seed);
    let mut panicked = Vec::new();
    let mut accepted = 0;
    for _ in 0..MUTATIONS {
        let mutated = mutate(text, &mut rng);
        let started = std::time::Instant::now();
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| read(&mutated))) {
            Ok(true) => accepted += 1,
            Ok(false) => {}
            Err(_) => panicked.push(format!("{name}:\n{mutated}")),
        }
        // Generous: a read takes microseconds; this catches a hang, not a slow machine.
        assert!(
            started.elapsed().as_secs() < 20,
            "{name}: a read took {:?}:\n{mutated}",
            started.elapsed()
        );
    }
    (panicked, accepted)
}

#[test]
fn mutated_inputs_are_read_or_refused_never_a_panic() {
    let dir = fresh_dir("fuzz", "inputs");
    // Files the studies name (a robot file, a trajectory CSV) are found beside them.
    for f in ["good/paper.toml", "good/dynamics-trajectory.csv"] {
        let from = repo("tests/data").join(f);
        std::fs::copy(&from, dir.join(from.file_name().unwrap())).unwrap();
    }
    let mut runs = Vec::new();
    let studies = std::fs::read_dir(repo("studies")).unwrap();
    let mut paths: Vec<_> = studies
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    paths.push(repo("tests/data/good/dynamics-csv.toml"));
    paths.sort();
    for (seed, path) in paths.iter().enumerate() {
        let text = std::fs::read_to_string(path).unwrap();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let file = dir.join(&name);
        let read = |mutated: &str| {
            if text.contains("kind = \"design\"") {
                std::fs::write(&file, mutated).unwrap();
                DesignStudy::load(&file).is_ok()
            } else if text.contains("kind = \"dynamics\"") {
                std::fs::write(&file, mutated).unwrap();
                DynamicsStudy::load(&file).is_ok()
            } else {
                Study::from_text(&file, mutated.to_string()).is_ok()
            }
        };
        runs.push((name.clone(), fuzz(&name, &text, seed as u64 + 1, read)));
    }
    let robot = std::fs::read_to_string(repo("tests/data/good/paper.toml")).unwrap();
    runs.push((
        "paper.toml (robot)".into(),
        fuzz("robot", &robot, 100, |t| {
            robot_file::parse_str(t, "fuzzed.toml").is_ok()
        }),
    ));
    let csv = std::fs::read_to_string(repo("tests/data/good/dynamics-trajectory.csv")).unwrap();
    runs.push((
        "dynamics-trajectory.csv".into(),
        fuzz("trajectory", &csv, 200, |t| {
            trajectory_csv::parse_str(t, "fuzzed.csv", Default::default()).is_ok()
        }),
    ));
    let mut panicked = Vec::new();
    for (name, (p, accepted)) in runs {
        // Both kinds of outcome, or the mutations do not reach past the first check.
        assert!(
            accepted > MUTATIONS / 50 && accepted < MUTATIONS * 49 / 50,
            "{name}: {accepted} of {MUTATIONS} mutations accepted"
        );
        panicked.extend(p);
    }
    assert!(
        panicked.is_empty(),
        "{} mutated inputs panicked; the first:\n{}",
        panicked.len(),
        panicked[0]
    );
}
