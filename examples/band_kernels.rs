//! The twisted solve's kernels by half-bandwidth: `cargo run --release --example
//! band_kernels [N] [ROUNDS]`.
//!
//! For b = 5, 7, 9 (two, three, four wires at a station: a simple line, a stitched one, an
//! overlap of two tension sections) and N rows (default 57 600, a three-section line), a
//! diagonally dominant SPD band matrix is factored once and one column solved by three
//! paths: `solve_in_place` (what the step uses: for b = 5 the hand-written AVX2 kernel, for
//! 7 and 9 the generic packed kernel compiled for AVX2 where the CPU has it), the portable
//! packed kernel, and the reference path (`solve_one`, column by column in the formulas'
//! plain order). The three run in turn within every round (`ROUNDS`, default 11); a round's
//! figure is the thread's CPU time per solve over a batch of solves. Printed: the median
//! over the rounds of each path and of the per-round ratios. The paths' results are checked
//! against each other first (bit for bit between the packed kernels).

use pantocat::internals::{Triplets, TwistedLdlt, combine_upper};

mod common;
use common::thread_cpu_s;
use std::time::Instant;

/// A K_eff-like SPD band of half-bandwidth `b`: every entry of the band present (the
/// outermost included), diagonally dominant, mass-dominated diagonal.
fn band_matrix(n: usize, b: usize) -> TwistedLdlt {
    let mut t = Triplets::new(n);
    let mut row_sum = vec![0.0; n];
    for i in 0..n {
        for k in (1..=b).filter(|k| i + k < n) {
            let v = 0.1 + ((i * 31 + k * 17) % 13) as f64 / 13.0;
            let v = if k % 2 == 0 { v } else { -v };
            t.add_sym(i, i + k, v);
            row_sum[i] += v.abs();
            row_sum[i + k] += v.abs();
        }
    }
    for (i, s) in row_sum.iter().enumerate() {
        t.add_sym(i, i, s + 100.0);
    }
    TwistedLdlt::new(&combine_upper(&[(1.0, &t)])).expect("SPD")
}

/// Calls of `f` that take about `secs` (from one timed call).
fn reps_for<F: FnMut()>(secs: f64, mut f: F) -> usize {
    let t = Instant::now();
    f();
    (secs / t.elapsed().as_secs_f64()).ceil() as usize
}

/// CPU seconds per call of `f` over `reps` calls (the thread's CPU time is counted in
/// scheduler ticks here, so a batch must last many ticks).
fn per_call<F: FnMut()>(reps: usize, mut f: F) -> f64 {
    let c0 = thread_cpu_s();
    for _ in 0..reps {
        f();
    }
    (thread_cpu_s() - c0) / reps as f64
}

/// Each path's batch in a round lasts about this long (s).
const BATCH_S: f64 = 0.2;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = args.first().and_then(|s| s.parse().ok()).unwrap_or(57_600);
    let rounds: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(11);
    let _ftz = pantocat::dynamics::newmark::flush_denormals();
    println!(
        "twisted band LDLᵀ, 1-column solve, n = {n}: {rounds} rounds, the three paths in turn \
         in each; thread CPU µs per solve, medians ({})",
        if std::is_x86_feature_detected!("avx2") {
            "AVX2 paths on"
        } else {
            "portable paths"
        }
    );
    println!(
        "| b | solve_in_place µs | portable packed µs | reference µs | reference / fast | portable / fast |"
    );
    println!("|---|---|---|---|---|---|");
    for b in [5, 7, 9] {
        let tw = band_matrix(n, b);
        let rhs: Vec<f64> = (0..n)
            .map(|i| ((i * 37) % 101) as f64 * 1e-3 - 0.05)
            .collect();
        let (mut fast, mut portable, mut reference) = (rhs.clone(), rhs.clone(), rhs.clone());
        tw.solve_in_place(&mut fast, 1);
        tw.solve_in_place_portable(&mut portable, 1);
        tw.solve_in_place_reference(&mut reference, 1);
        let scale = reference.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for i in 0..n {
            assert_eq!(fast[i].to_bits(), portable[i].to_bits(), "b {b} row {i}");
            assert!(
                (fast[i] - reference[i]).abs() <= 1e-12 * scale,
                "b {b} row {i}"
            );
        }
        let mut x = rhs.clone();
        // calibration (a copy of the right-hand side included, as in the rounds)
        let reps = [
            reps_for(BATCH_S, || tw.solve_in_place(&mut rhs.clone(), 1)),
            reps_for(BATCH_S, || tw.solve_in_place_portable(&mut rhs.clone(), 1)),
            reps_for(BATCH_S, || tw.solve_in_place_reference(&mut rhs.clone(), 1)),
        ];
        let (mut t_fast, mut t_port, mut t_ref) = (Vec::new(), Vec::new(), Vec::new());
        for _ in 0..rounds {
            t_fast.push(per_call(reps[0], || {
                x.copy_from_slice(&rhs);
                tw.solve_in_place(&mut x, 1);
            }));
            t_port.push(per_call(reps[1], || {
                x.copy_from_slice(&rhs);
                tw.solve_in_place_portable(&mut x, 1);
            }));
            t_ref.push(per_call(reps[2], || {
                x.copy_from_slice(&rhs);
                tw.solve_in_place_reference(&mut x, 1);
            }));
        }
        let ratio = |a: &[f64], b: &[f64]| median(a.iter().zip(b).map(|(a, b)| a / b).collect());
        println!(
            "| {b} | {:.1} | {:.1} | {:.1} | {:.2}× | {:.2}× |",
            median(t_fast.clone()) * 1e6,
            median(t_port.clone()) * 1e6,
            median(t_ref.clone()) * 1e6,
            ratio(&t_ref, &t_fast),
            ratio(&t_port, &t_fast),
        );
    }
}
