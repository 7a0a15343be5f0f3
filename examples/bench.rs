//! Speed of the simulation core: `cargo run --release --example bench [CASE] [--speed KMH]`.
//!
//! Prints, for the case (default en50318 at 300 km/h, 0.25 m elements, dt = 0.5 ms): DOFs,
//! steps, CPU and wall time, µs per step, the real-time factor and the peak memory of the
//! process, then the per-step pieces measured on the same K_eff: the twisted band LDLᵀ solve
//! used by the stepper (2 columns: one pantograph; 3 columns: two), the one-sided band LDLᵀ
//! and faer's sparse Cholesky (AMD), the mass product, and the monitor's wire stresses
//! (the sections tracked every step, and the brute force at every node). Best of 3 runs. The per-step
//! figures are the thread's CPU time (`/proc/thread-self/schedstat`): on the shared machine
//! the wall time also counts the other processes.

use pantocat::case::Case;
use pantocat::dynamics::monitor::Monitor;
use pantocat::dynamics::newmark::Coefficients;
use pantocat::dynamics::simulation::{self, Model, NoObserver};
use pantocat::internals::{BandLdlt, Dia, Factor, TwistedLdlt, combine_upper};
use std::time::Instant;

mod common;
use common::{peak_rss_mb, thread_cpu_s};

fn best_of<F: FnMut()>(reps: usize, inner: usize, mut f: F) -> f64 {
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let t = Instant::now();
        for _ in 0..inner {
            f();
        }
        best = best.min(t.elapsed().as_secs_f64() / inner as f64);
    }
    best
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args
        .iter()
        .find(|a| !a.starts_with("--") && a.parse::<f64>().is_err())
        .cloned()
        .unwrap_or_else(|| "en50318".into());
    let (mut case, _) = Case::load(&name).expect("case");
    if let Some(i) = args.iter().position(|a| a == "--speed") {
        case.run.speed_kmh = args[i + 1].parse().expect("speed");
    } else if name == "en50318" {
        case.run.speed_kmh = 300.0;
    }
    case.validate().expect("valid case");
    let model = Model::build(&case).expect("model");
    println!(
        "pantocat bench: {} at {} km/h, h = {} m, dt = {} ms, {}",
        case.name,
        case.run.speed_kmh,
        case.line.element_length_m,
        case.integration.dt_s * 1e3,
        if std::is_x86_feature_detected!("avx2") {
            "AVX2 paths on"
        } else {
            "portable paths"
        }
    );
    let mut best: Option<simulation::RunResult> = None;
    let mut cpu = f64::INFINITY;
    for _ in 0..3 {
        let c0 = thread_cpu_s();
        let r = simulation::run(&model, &mut NoObserver);
        cpu = cpu.min(thread_cpu_s() - c0);
        if best.as_ref().is_none_or(|b| r.wall_time_s < b.wall_time_s) {
            best = Some(r);
        }
    }
    let r = best.expect("ran");
    let us = cpu / r.steps_done as f64 * 1e6;
    println!("| quantity | value |");
    println!("|---|---|");
    println!("| DOFs (catenary + pantograph) | {} |", model.dofs());
    println!("| steps | {} |", r.steps_done);
    println!("| simulated time | {:.3} s |", r.simulated_time_s());
    println!("| CPU time (best of 3) | {cpu:.3} s |");
    println!("| wall time (best of 3) | {:.3} s |", r.wall_time_s);
    println!("| per step (CPU) | {us:.1} µs |");
    println!(
        "| real-time factor (CPU) | {:.2}× |",
        r.simulated_time_s() / cpu
    );
    println!("| peak memory (process) | {:.1} MB |", peak_rss_mb());

    // The pieces, on the same matrices.
    let cat = &model.catenary;
    let c = Coefficients::from_case(&case.integration);
    let (cm, cd, ck) = c.effective_weights(cat.damping_beta_s);
    let d = cat.damping.matrix(&cat.mass);
    let k_eff = combine_upper(&[(cm, &cat.mass), (cd, &d), (ck, &cat.stiffness)]);
    let n = k_eff.nrows();
    let band = BandLdlt::new(&k_eff).expect("SPD");
    let mut sparse = Factor::new(&k_eff, 2, false).expect("SPD");
    let rhs: Vec<f64> = (0..2 * n).map(|i| ((i * 37) % 101) as f64 * 1e-3).collect();
    let mut x = rhs.clone();
    let t_band = best_of(5, 200, || {
        x.copy_from_slice(&rhs);
        band.solve_in_place(&mut x, 2);
    });
    let twisted = TwistedLdlt::new(&k_eff).expect("SPD");
    let mut x3 = rhs.clone();
    let t_twisted = best_of(5, 200, || {
        x3.copy_from_slice(&rhs);
        twisted.solve_in_place(&mut x3, 2);
    });
    let rhs3: Vec<f64> = (0..3 * n).map(|i| ((i * 37) % 101) as f64 * 1e-3).collect();
    let mut x4 = rhs3.clone();
    let t_twisted3 = best_of(5, 200, || {
        x4.copy_from_slice(&rhs3);
        twisted.solve_in_place(&mut x4, 3);
    });
    let mut x1 = rhs[..n].to_vec();
    let t_twisted1 = best_of(5, 200, || {
        x1.copy_from_slice(&rhs[..n]);
        twisted.solve_in_place(&mut x1, 1);
    });
    // a contact load (the Hermite weights of a point in an element) a quarter along the line
    let _ftz = pantocat::dynamics::newmark::flush_denormals();
    let d0 = (n / 4) & !3;
    let load = [(d0, 0.4), (d0 + 1, 0.01), (d0 + 4, 0.6), (d0 + 5, -0.01)];
    let mut z = vec![0.0; n];
    let mut rows = 0;
    let t_local = best_of(5, 200, || {
        z.iter_mut().for_each(|v| *v = 0.0);
        for &(d, v) in &load {
            z[d] = v;
        }
        let (lo, hi) = twisted
            .solve_local(&mut z, d0, d0 + 5)
            .expect("inside a chain");
        rows = hi - lo;
    });
    let mut x2 = rhs.clone();
    let t_faer = best_of(5, 200, || {
        x2.copy_from_slice(&rhs);
        sparse.solve_in_place(&mut x2, 2);
    });
    let err = x
        .iter()
        .zip(&x2)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let err_tw = x
        .iter()
        .zip(&x3)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    let mass = Dia::new(&cat.mass);
    let mut y = vec![0.0; n];
    let t_mass = best_of(5, 500, || mass.mul(&rhs[..n], &mut y));
    // the monitor's wire stresses of one step (a state of the size of a run's, the head
    // moving on by one step's 42 mm each call), tracked and at every node
    let u_dyn: Vec<f64> = (0..n)
        .map(|i| (((i * 37) % 101) as f64 - 50.0) * 1e-5)
        .collect();
    let a_dyn: Vec<f64> = (0..n)
        .map(|i| (((i * 53) % 97) as f64 - 48.0) * 1e-2)
        .collect();
    let step_m = case.speed_mps() * case.integration.dt_s;
    let line = case.line_length_m();
    let stress_time = |every_node: bool| {
        let mut m = Monitor::new(&case, cat, 1);
        if every_node {
            m.stresses_at_every_node();
        }
        let mut x = 0.25 * line;
        best_of(5, 2000, || {
            x = if x + step_m > 0.75 * line {
                0.25 * line
            } else {
                x + step_m
            };
            m.stresses(cat, &u_dyn, &a_dyn, &[(x, true)], |_| [150.0, 0.0]);
        })
    };
    let (t_stress, t_every) = (stress_time(false), stress_time(true));
    println!();
    println!("| per-step piece (n = {n}) | µs |");
    println!("|---|---|");
    println!(
        "| 2-column solve, twisted band LDLᵀ (used: two recurrences side by side) | {:.1} |",
        t_twisted * 1e6
    );
    println!(
        "| 3-column solve, twisted band LDLᵀ (two pantographs) | {:.1} |",
        t_twisted3 * 1e6
    );
    println!(
        "| 1-column solve, twisted band LDLᵀ (x₀ alone) | {:.1} |",
        t_twisted1 * 1e6
    );
    println!(
        "| contact column over its non-zero rows ({rows} of {n}; includes zeroing the column) | {:.1} |",
        t_local * 1e6
    );
    println!(
        "| 2-column solve, one-sided band LDLᵀ (half-bandwidth {}) | {:.1} |",
        band.bandwidth_of_factor(),
        t_band * 1e6
    );
    println!(
        "| 2-column solve, faer sparse Cholesky, AMD (nnz L = {}) | {:.1} |",
        sparse.factor_nnz(),
        t_faer * 1e6
    );
    println!("| mass product M·x (DIA) | {:.1} |", t_mass * 1e6);
    println!(
        "| wire stresses (used): supports and clamps of the whole line, both wires; the head's window and contact point ({:.1} % of the step above) | {:.2} |",
        100.0 * t_stress * 1e6 / us,
        t_stress * 1e6
    );
    println!(
        "| wire stresses at every node of both wires (the brute force of the tests) | {:.2} |",
        t_every * 1e6
    );
    println!(
        "max |band − faer| over the two solutions: {err:.2e}; max |twisted − band|: {err_tw:.2e}"
    );
}
