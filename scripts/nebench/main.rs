//! `newton_euler_in` over 1024 reachable states of the `paper` preset (the states of
//! `benches/dynamics.rs`), timed in this thread's CPU time: built by
//! `scripts/bench-dynamics.sh` against two revisions of hexamap.
use hexamap::dynamics::{DynamicsData, Twist, newton_euler_in};
use hexamap::kinematics::{Pose, solve_chains};
use hexamap::robot::presets::preset;
use std::hint::black_box;

fn states(count: usize) -> Vec<(Pose, Twist, Twist)> {
    let robot = preset("paper").unwrap();
    let mut out = Vec::with_capacity(count);
    let mut k = 0u64;
    while out.len() < count {
        k += 1;
        let f = |m: u64, span: f64| ((k * m) % 1000) as f64 / 1000.0 * 2.0 * span - span;
        let pose = Pose::from_mm_deg([
            f(7919, 150.0),
            f(104729, 150.0),
            -425.0 + f(1299709, 100.0),
            f(15485863, 15.0),
            f(32452843, 15.0),
            f(49979687, 15.0),
        ]);
        let twist = Twist::new(f(3, 2.0), f(5, 2.0), f(7, 1.0), f(11, 2.0), f(13, 2.0), f(17, 2.0));
        let rate = Twist::new(
            f(19, 30.0),
            f(23, 30.0),
            f(29, 20.0),
            f(31, 40.0),
            f(37, 40.0),
            f(41, 40.0),
        );
        if solve_chains(&robot, &pose, robot.mode).is_ok() {
            out.push((pose, twist, rate));
        }
    }
    out
}

#[repr(C)]
struct Timespec {
    seconds: i64,
    nanoseconds: i64,
}

unsafe extern "C" {
    fn clock_gettime(clock: i32, time: *mut Timespec) -> i32;
}

/// This thread's CPU time (s): the host's steal time does not count in it.
fn cpu_time() -> f64 {
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut t = Timespec {
        seconds: 0,
        nanoseconds: 0,
    };
    // SAFETY: clock_gettime writes one Timespec, which `t` is.
    unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
    t.seconds as f64 + t.nanoseconds as f64 * 1e-9
}

fn main() {
    let repeats: usize = std::env::args().nth(1).map_or(200, |a| a.parse().unwrap());
    let robot = preset("paper").unwrap();
    let mass = robot.mass.clone().unwrap();
    let states = states(1024);
    let mut data = DynamicsData::default();
    let mut checksum = 0.0;
    let start = cpu_time();
    for _ in 0..repeats {
        for (pose, twist, rate) in &states {
            let ok = newton_euler_in(&robot, &mass, black_box(pose), robot.mode, twist, rate, &mut data);
            black_box((ok.is_ok(), &data));
        }
        checksum += data.dynamics.chains[0].tau;
    }
    let per_round = (cpu_time() - start) / repeats as f64;
    // The checksum (a torque's bits) shows that both builds compute the same.
    println!("{:.1} {:e}", per_round * 1e6, checksum);
}
