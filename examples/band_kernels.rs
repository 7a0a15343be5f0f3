//! The twisted solve's kernels by half-bandwidth: `cargo run --release --example
//! band_kernels [N] [ROUNDS]`.
//!
//! For b = 5, 7, 9 (two, three, four wires at a station: a simple line, a stitched one, an
//! overlap of two tension sections) and N rows (default 57 600, a three-section line), a
//! diagonally dominant SPD band matrix is factored once and its columns solved by the
//! paths: `solve_in_place` (what the step uses: for b = 5 the hand-written AVX2 kernel, for
//! 7 and 9 the generic packed kernel compiled for AVX2 where the CPU has it), the portable
//! packed kernel, and (1 column) the reference path (`solve_one`: column by column, in the
//! formulas' plain order). The paths run in turn within every round (`ROUNDS`, default
//! 11); a round's figure is the thread's CPU time per solve over a batch of ≈ 0.2 s.
//! Printed: the median over the rounds of each path and of its per-round ratio to
//! `solve_in_place`, for 1 column, then 2 and 3. The paths' results are checked against
//! each other first (bit for bit between the packed kernels). Last, a matrix banded 9 on
//! 12 % of its rows (two stretches of 6 %, one in each half: two overlaps of a
//! three-section line) and 5 elsewhere: `solve_in_place` (by regions of bandwidth) against
//! the uniform b = 9 path (`solve_in_place_uniform`, bit for bit the same results).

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

/// As `band_matrix` for b = 9 on the rows of `wide` and b = 5 elsewhere (row i's entries
/// towards its lower neighbours reach 9 or 5): a line of tension sections, whose overlaps'
/// stations carry 8 DOFs among simple stations of 4.
fn profile_matrix(n: usize, wide: &[std::ops::Range<usize>]) -> TwistedLdlt {
    let mut t = Triplets::new(n);
    let mut row_sum = vec![0.0; n];
    for i in 0..n {
        let b = if wide.iter().any(|w| w.contains(&i)) {
            9
        } else {
            5
        };
        for k in (1..=b).filter(|&k| k <= i) {
            let v = 0.1 + ((i * 31 + k * 17) % 13) as f64 / 13.0;
            let v = if k % 2 == 0 { v } else { -v };
            t.add_sym(i, i - k, v);
            row_sum[i] += v.abs();
            row_sum[i - k] += v.abs();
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

/// One way of solving `k` columns in place, and whether it must give the first path's
/// bits (else its values to round-off).
type Path = (fn(&TwistedLdlt, &mut [f64], usize), bool);

const FAST: Path = (|t, x, k| t.solve_in_place(x, k), true);
const PORTABLE: Path = (|t, x, k| t.solve_in_place_portable(x, k), true);
const REFERENCE: Path = (|t, x, k| t.solve_in_place_reference(x, k), false);
const UNIFORM: Path = (|t, x, k| t.solve_in_place_uniform(x, k), true);

/// `k` columns solved by every path, which must agree (the packed kernels bit for bit, the
/// reference to round-off); then `rounds` rounds with the paths in turn in each. Returns
/// per path the median CPU seconds per solve and the median of its per-round ratio to the
/// first path.
fn measure(tw: &TwistedLdlt, n: usize, k: usize, paths: &[Path], rounds: usize) -> Vec<(f64, f64)> {
    let rhs: Vec<f64> = (0..k * n)
        .map(|i| ((i * 37) % 101) as f64 * 1e-3 - 0.05)
        .collect();
    let solved: Vec<Vec<f64>> = paths
        .iter()
        .map(|(path, _)| {
            let mut x = rhs.clone();
            path(tw, &mut x, k);
            x
        })
        .collect();
    let scale = solved[0].iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for ((_, bitwise), x) in paths.iter().zip(&solved) {
        for (i, (a, b)) in solved[0].iter().zip(x).enumerate() {
            if *bitwise {
                assert_eq!(a.to_bits(), b.to_bits(), "k {k} entry {i}");
            } else {
                assert!((a - b).abs() <= 1e-12 * scale, "k {k} entry {i}");
            }
        }
    }
    let mut x = rhs.clone();
    // calibration (a copy of the right-hand side included, as in the rounds)
    let reps: Vec<usize> = paths
        .iter()
        .map(|(path, _)| reps_for(BATCH_S, || path(tw, &mut rhs.clone(), k)))
        .collect();
    let mut times = vec![Vec::new(); paths.len()];
    for _ in 0..rounds {
        for (((path, _), reps), t) in paths.iter().zip(&reps).zip(&mut times) {
            t.push(per_call(*reps, || {
                x.copy_from_slice(&rhs);
                path(tw, &mut x, k);
            }));
        }
    }
    times
        .iter()
        .map(|t| {
            let ratios = t.iter().zip(&times[0]).map(|(a, b)| a / b).collect();
            (median(t.clone()), median(ratios))
        })
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let n: usize = args.first().and_then(|s| s.parse().ok()).unwrap_or(57_600);
    let rounds: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(11);
    let _ftz = pantocat::dynamics::newmark::flush_denormals();
    println!(
        "twisted band LDLᵀ, n = {n}: {rounds} rounds, the paths in turn in each; thread CPU µs \
         per solve, medians over the rounds; ratios: medians of the per-round ratios ({})",
        if std::is_x86_feature_detected!("avx2") {
            "AVX2 paths on"
        } else {
            "portable paths"
        }
    );
    let factors: Vec<(usize, TwistedLdlt)> = [5, 7, 9].map(|b| (b, band_matrix(n, b))).into();
    println!("\n1 column:");
    println!(
        "| b | solve_in_place µs | portable packed µs | reference µs | reference / fast | portable / fast |"
    );
    println!("|---|---|---|---|---|---|");
    for (b, tw) in &factors {
        let m = measure(tw, n, 1, &[FAST, PORTABLE, REFERENCE], rounds);
        println!(
            "| {b} | {:.1} | {:.1} | {:.1} | {:.2}× | {:.2}× |",
            m[0].0 * 1e6,
            m[1].0 * 1e6,
            m[2].0 * 1e6,
            m[2].1,
            m[1].1,
        );
    }
    println!("\n2 and 3 columns (the packed kernels only):");
    println!("| b | columns | solve_in_place µs | portable packed µs | portable / fast |");
    println!("|---|---|---|---|---|");
    for (b, tw) in &factors {
        for k in [2, 3] {
            let m = measure(tw, n, k, &[FAST, PORTABLE], rounds);
            println!(
                "| {b} | {k} | {:.1} | {:.1} | {:.2}× |",
                m[0].0 * 1e6,
                m[1].0 * 1e6,
                m[1].1,
            );
        }
    }
    let wide = [
        n / 5..n / 5 + 6 * n / 100,
        3 * n / 4..3 * n / 4 + 6 * n / 100,
    ];
    let mixed = profile_matrix(n, &wide);
    let steps = |w: usize| -> usize {
        mixed.chain_regions()[0]
            .iter()
            .filter(|r| r.2 == w)
            .map(|r| r.1)
            .sum()
    };
    println!(
        "\nbanded 9 on 12 % of the rows, 5 elsewhere (forward chain steps of width 5 / 9: {} / {}):",
        steps(5),
        steps(9)
    );
    println!("| columns | by regions (solve_in_place) µs | uniform b = 9 µs | uniform / regions |");
    println!("|---|---|---|---|");
    for k in [1, 2, 3] {
        let m = measure(&mixed, n, k, &[FAST, UNIFORM], rounds);
        println!(
            "| {k} | {:.1} | {:.1} | {:.2}× |",
            m[0].0 * 1e6,
            m[1].0 * 1e6,
            m[1].1,
        );
    }
}
