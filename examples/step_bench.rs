//! A hand-stepped run against the driver: `cargo run --release --example step_bench [CASE]
//! [ROUNDS]`.
//!
//! The same model (default en50318) run to its end by [`simulation::run`] and by a loop over
//! [`Simulation::step`] that sets nothing itself, alternately, `ROUNDS` times each (default 3);
//! prints each round's wall time and the median ratio hand/driver. The step flushes
//! subnormals to zero itself, so the ratio is about 1 (without that guard, a hand-called
//! step ran 2–4× slower on x86-64). The two runs' contact forces are compared bit for bit.

use pantocat::case::Case;
use pantocat::dynamics::simulation::{self, Model, NoObserver, Simulation, StepStatus};
use std::time::Instant;

fn by_hand(model: &Model) -> (f64, Vec<f64>) {
    let t = Instant::now();
    let mut sim = Simulation::new(model).expect("simulation");
    while !sim.is_finished() {
        if let StepStatus::Failed(why) = sim.step() {
            panic!("{why}");
        }
    }
    let secs = t.elapsed().as_secs_f64();
    let result = sim.into_result(simulation::RunEnd::Completed, secs);
    (secs, result.pantographs[0].contact_force_n.clone())
}

fn by_driver(model: &Model) -> (f64, Vec<f64>) {
    let t = Instant::now();
    let result = simulation::run(model, &mut NoObserver);
    let secs = t.elapsed().as_secs_f64();
    assert!(result.end.is_completed(), "{:?}", result.end);
    (secs, result.pantographs[0].contact_force_n.clone())
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("en50318", String::as_str);
    let rounds: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(3);
    let case = Case::builtin(name).unwrap_or_else(|e| panic!("{e}"));
    let model = Model::build(&case).unwrap_or_else(|e| panic!("{e}"));
    println!(
        "{name}: {} steps, {} DOFs; {rounds} rounds, alternately",
        model.steps(),
        model.dofs()
    );
    println!("round   run() s   step() s   step/run");
    let (mut ratios, mut runs, mut hands) = (Vec::new(), Vec::new(), Vec::new());
    for r in 0..rounds {
        let (a, fa) = by_driver(&model);
        let (b, fb) = by_hand(&model);
        assert!(
            fa.iter().zip(&fb).all(|(x, y)| x.to_bits() == y.to_bits()),
            "the two runs' contact forces differ"
        );
        println!("{:>5} {:>9.3} {:>10.3} {:>10.3}", r + 1, a, b, b / a);
        ratios.push(b / a);
        runs.push(a);
        hands.push(b);
    }
    println!(
        "median {:>8.3} {:>10.3} {:>10.3}",
        median(runs),
        median(hands),
        median(ratios)
    );
}
