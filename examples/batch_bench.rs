//! Throughput of studies: `cargo run --release --example batch_bench [--lanes K] [--rounds R]`.
//!
//! On one thread, en50318 at 300 km/h (0.25 m elements, dt = 0.5 ms), measured alternately in
//! one process (A, B, A, B, …; best of the rounds, so that the load of a shared machine hits
//! both alike):
//! - A: K pantograph-only variants as K separate runs (`simulation::run`);
//! - B: the same K variants in one lock-step batch (`batch::run_lockstep`);
//! - the largest difference of their statistics (Fm, σ, max) relative to the separate runs;
//! - one pantograph against two pantographs 200 m apart (cost per step, the ratio of the best
//!   times and the median ratio of the rounds' back-to-back pairs).
//!
//! Models are built outside the timings: only the time loops are measured. Times are the
//! thread's CPU time (`/proc/thread-self/schedstat`), since on a loaded machine the wall time
//! counts the other processes too; the wall times are printed beside them.

use pantocat::case::Case;
use pantocat::dynamics::batch;
use pantocat::dynamics::simulation::{self, Model, NoObserver};
use pantocat::report;
use std::time::Instant;

mod common;
use common::thread_cpu_s as cpu_s;

/// Runs `f` and returns its result with its wall and CPU time (s).
fn timed<T>(f: impl FnOnce() -> T) -> (T, f64, f64) {
    let (t, c) = (Instant::now(), cpu_s());
    let r = f();
    (r, t.elapsed().as_secs_f64(), cpu_s() - c)
}

fn arg(args: &[String], name: &str, default: usize) -> usize {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(|v| v.parse().expect("a number"))
        .unwrap_or(default)
}

/// K variants of the leading pantograph: static force, head mass and stiffness, frame
/// damping, each stepped around the case value.
fn variants(base: &Case, k: usize) -> Vec<Case> {
    (0..k)
        .map(|i| {
            let mut c = base.clone();
            let f = 1.0 + 0.05 * (i as f64 - k as f64 / 2.0);
            let p = &mut c.pantographs[0];
            p.static_force_n *= f;
            p.stages[0].mass_kg *= 2.0 - f;
            p.stages[0].stiffness_n_per_m *= f;
            let last = p.stages.len() - 1;
            p.stages[last].damping_ns_per_m *= f * f;
            c
        })
        .collect()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let k = arg(&args, "--lanes", 8);
    let rounds = arg(&args, "--rounds", 2);
    let (mut base, _) = Case::load("en50318").expect("case");
    base.run.speed_kmh = 300.0;
    base.validate().expect("valid");
    let cases = variants(&base, k);
    let models: Vec<Model> = cases
        .iter()
        .map(|c| Model::build(c).expect("model"))
        .collect();
    let lanes: Vec<_> = cases
        .iter()
        .map(|c| Model::pantographs_of(c).expect("pantographs"))
        .collect();
    let steps = models[0].steps();
    println!(
        "pantocat batch bench: en50318 at 300 km/h, h = {} m, dt = {} ms, {steps} steps, {k} variants, one thread, {rounds} rounds A/B alternately (best of each)",
        base.line.element_length_m,
        base.integration.dt_s * 1e3
    );

    if args.iter().any(|a| a == "--peak") {
        // the core's arithmetic ceiling for the kernels' kind of work (separate multiplies and
        // adds on 4-wide vectors), to set the measured steps against
        for _ in 0..3 {
            println!("{}", peak_line());
        }
        return;
    }
    if args.iter().any(|a| a == "--only-two") {
        // for a profiler: the two-pantograph run alone
        let mut two = base.clone();
        let mut p = two.pantographs[0].clone();
        p.offset_m = 200.0;
        two.pantographs.push(p);
        two.run.analysis_window_m = Some([210.0, 330.0]);
        let m = Model::build(&two).expect("two pantographs");
        let (_, wall, cpu) = timed(|| simulation::run(&m, &mut NoObserver));
        println!("two pantographs: {wall:.2} s wall, {cpu:.2} s CPU");
        return;
    }
    if args.iter().any(|a| a == "--only-batch") {
        // for a profiler: B alone
        let t = Instant::now();
        batch::run_lockstep(&models[0], &lanes, &|| false).expect("batch");
        println!("B: {:.2} s", t.elapsed().as_secs_f64());
        return;
    }
    let (mut best_a, mut best_b) = (f64::INFINITY, f64::INFINITY);
    let (mut cpu_a, mut cpu_b) = (f64::INFINITY, f64::INFINITY);
    let mut separate = Vec::new();
    let mut batched = Vec::new();
    for _ in 0..rounds {
        let (r, wall, cpu) = timed(|| {
            models
                .iter()
                .map(|m| simulation::run(m, &mut NoObserver))
                .collect::<Vec<_>>()
        });
        separate = r;
        best_a = best_a.min(wall);
        cpu_a = cpu_a.min(cpu);
        let (r, wall, cpu) =
            timed(|| batch::run_lockstep(&models[0], &lanes, &|| false).expect("batch"));
        batched = r;
        best_b = best_b.min(wall);
        cpu_b = cpu_b.min(cpu);
    }
    let mut worst: f64 = 0.0;
    let mut bitwise = 0;
    for ((m, a), b) in models.iter().zip(&separate).zip(&batched) {
        let (sa, sb) = (report::analyse(m, a).summary, report::analyse(m, b).summary);
        let (fa, fb) = (
            &sa.pantographs[0].contact_force,
            &sb.pantographs[0].contact_force,
        );
        for (x, y) in [
            (fa.mean_n, fb.mean_n),
            (fa.std_n, fb.std_n),
            (fa.max_n, fb.max_n),
        ] {
            worst = worst.max((x - y).abs() / x.abs().max(1e-300));
        }
        if a.pantographs[0]
            .contact_force_n
            .iter()
            .zip(&b.pantographs[0].contact_force_n)
            .all(|(x, y)| x.to_bits() == y.to_bits())
        {
            bitwise += 1;
        }
    }
    let vsteps = (k as u64 * steps) as f64;
    println!("| what | wall | CPU | CPU µs per variant-step | variant-steps per CPU s |");
    println!("|---|---|---|---|---|");
    println!(
        "| A: {k} separate runs | {best_a:.2} s | {cpu_a:.2} s | {:.1} | {:.0} |",
        cpu_a / vsteps * 1e6,
        vsteps / cpu_a
    );
    println!(
        "| B: {k} variants in lock-step | {best_b:.2} s | {cpu_b:.2} s | {:.1} | {:.0} |",
        cpu_b / vsteps * 1e6,
        vsteps / cpu_b
    );
    println!(
        "throughput B/A = {:.2}× (CPU time; {:.2}× wall); statistics (Fm, σ, max) agree to {worst:.1e} relative; {bitwise} of {k} force histories bit-identical",
        cpu_a / cpu_b,
        best_a / best_b
    );

    // one pantograph against two 200 m apart
    let mut two = base.clone();
    let mut p = two.pantographs[0].clone();
    p.name = "trailing".into();
    p.offset_m = 200.0;
    two.pantographs.push(p);
    // the pantographs both cover [200, 340] m of the default run
    two.run.analysis_window_m = Some([210.0, 330.0]);
    let one_m = &models[0];
    let two_m = Model::build(&two).expect("two pantographs");
    let (mut t1, mut t2) = (f64::INFINITY, f64::INFINITY);
    // the ratio of each round's pair too (one, then two, back to back): a host whose speed
    // drifts between rounds moves both of a pair alike, less so the best of each
    let mut paired = Vec::new();
    for _ in 0..rounds.max(2) {
        let (r, _, cpu) = timed(|| simulation::run(one_m, &mut NoObserver));
        let one = cpu / r.steps_done as f64;
        let (r, _, cpu) = timed(|| simulation::run(&two_m, &mut NoObserver));
        let two = cpu / r.steps_done as f64;
        (t1, t2) = (t1.min(one), t2.min(two));
        paired.push(two / one);
    }
    paired.sort_by(f64::total_cmp);
    let sim_per_step = base.integration.dt_s;
    println!();
    println!("| run (CPU time) | µs per step | real-time factor |");
    println!("|---|---|---|");
    println!(
        "| one pantograph | {:.1} | {:.2}× |",
        t1 * 1e6,
        sim_per_step / t1
    );
    println!(
        "| two pantographs 200 m apart | {:.1} | {:.2}× |",
        t2 * 1e6,
        sim_per_step / t2
    );
    println!(
        "two pantographs / one = {:.2}× (best of each); per round, back to back: median {:.2}×, {:.2}–{:.2}× over {} rounds",
        t2 / t1,
        paired[paired.len() / 2],
        paired[0],
        paired[paired.len() - 1],
        paired.len()
    );
}

/// One line with the measured peak of this core: 6 independent chains of 4-wide multiplies
/// and 6 of 4-wide adds (the latency of each hidden by the others), no fused multiply–add
/// (the kernels use none, so that every kernel keeps one order of IEEE operations).
fn peak_line() -> String {
    let iterations: u64 = 100_000_000;
    let (t, c) = (Instant::now(), cpu_s());
    let check = peak_kernel(iterations);
    let (wall, cpu) = (t.elapsed().as_secs_f64(), cpu_s() - c);
    let flops = iterations as f64 * 6.0 * 2.0 * 4.0;
    format!(
        "peak of one core (4-wide mul + add, no FMA): {:.1} Gflop/s (CPU time; {:.1} wall) [{check:.3}]",
        flops / cpu / 1e9,
        flops / wall / 1e9
    )
}

#[cfg(target_arch = "x86_64")]
fn peak_kernel(iterations: u64) -> f64 {
    if !std::is_x86_feature_detected!("avx") {
        return f64::NAN;
    }
    // SAFETY: the CPU supports AVX (checked above).
    unsafe { peak_avx(iterations) }
}

#[cfg(not(target_arch = "x86_64"))]
fn peak_kernel(_iterations: u64) -> f64 {
    f64::NAN
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn peak_avx(iterations: u64) -> f64 {
    use std::arch::x86_64::*;
    let f = _mm256_set1_pd(std::hint::black_box(0.999_999_9));
    let g = _mm256_set1_pd(std::hint::black_box(1e-9));
    let mut m = [_mm256_set1_pd(1.0); 6];
    let mut a = [_mm256_set1_pd(2.0); 6];
    for _ in 0..iterations {
        for i in 0..6 {
            m[i] = _mm256_mul_pd(m[i], f);
            a[i] = _mm256_add_pd(a[i], g);
        }
    }
    let mut out = [0.0; 4];
    let mut s = _mm256_setzero_pd();
    for i in 0..6 {
        s = _mm256_add_pd(s, _mm256_add_pd(m[i], a[i]));
    }
    // SAFETY: `out` holds 4 f64, the width of the store.
    unsafe { _mm256_storeu_pd(out.as_mut_ptr(), s) };
    out[0]
}
