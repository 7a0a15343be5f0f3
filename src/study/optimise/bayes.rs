//! Bayesian optimisation (`--method bayes`, the default): efficient global optimisation
//! (Jones, Schonlau & Welch 1998) with constraints (Schonlau, Welch & Jones 1998).
//!
//! 1. A space-filling start: the baseline, if it lies inside the bounds (its runs are the
//!    baseline's, not repeated), and a Latin hypercube whose levels include both bounds of
//!    every parameter ([`initial_points`] in all).
//! 2. Then, until the budget is spent, [`BATCH_POINTS`] points an iteration, run as one study:
//!    a Gaussian process of the objective (`gp`) and one of each constraint's margin
//!    (worst over the speeds, negative when met) are fitted to every point so far; the next
//!    point maximises `ln EI(x) + Σ ln P(margin_c(x) < 0)`, the expected improvement on the
//!    best feasible objective times the probability that every constraint is met (before any
//!    point is feasible, that probability alone); the batch's later points are chosen with
//!    the earlier ones believed to give the processes' mean (the kriging believer, Ginsbourger
//!    et al. 2010). The criterion is maximised over random points, the corners of the cube and
//!    perturbations and face projections of the best points, the best few polished by a
//!    compass search clamped to the cube, so that a bound is reached exactly.
//!
//! A point that failed outright (a run gave no summary, stopped early or lost contact in the
//! window) has no usable objective: the process sees it at the worst objective seen, so the
//! search moves away from it. Every random number comes from a Xoshiro256++ generator seeded
//! with [`super::Problem::seed`], and nothing depends on the number of threads: the same problem and
//! seed give the same points. Nor do the points depend on the budget once it is at least twice
//! [`initial_points`]'s `2k + 2`: a longer run repeats a shorter one's points first.

use super::Point;
use super::design::{latin_hypercube, normal, uniform_point};
use super::gp::{Gp, ln_expected_improvement, ln_normal_cdf};
use super::track::Tracker;
use crate::Result;
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::SeedableRng;

/// Points proposed per iteration (each iteration is one parallel study): two, the cores of
/// the machine it was measured on. Fixed, not the thread count, so that the history does not
/// depend on the machine.
pub const BATCH_POINTS: usize = 2;

/// Points of the space-filling start for k parameters and a budget: 2k + 2, fewer if the
/// budget would not leave as many for the search, at least k + 1.
pub fn initial_points(k: usize, budget: usize) -> usize {
    (2 * k + 2).min(budget / 2).max(k + 1).min(budget)
}

/// Runs the search, recording every evaluation in the tracker; `baseline` is the baseline's
/// unit-cube position and result when it lies inside the bounds.
pub(super) fn search(tracker: &mut Tracker<'_>, baseline: Option<(Vec<f64>, Point)>) -> Result<()> {
    let problem = tracker.problem;
    let k = problem.bounds.len();
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(problem.seed);
    let n0 = initial_points(k, problem.budget);
    let mut given = Vec::new();
    if let Some((x, p)) = baseline {
        given.push(x.clone());
        tracker.record(x, p);
    }
    let start = latin_hypercube(&mut rng, n0 - given.len(), k, &given, 200);
    tracker.evaluate(start)?;
    let mut warm = Warm::default();
    while tracker.len() < problem.budget {
        let q = BATCH_POINTS.min(problem.budget - tracker.len());
        let xs = propose(tracker, q, &mut rng, &mut warm);
        tracker.evaluate(xs)?;
    }
    Ok(())
}

/// The previous fits' hyperparameters, the warm start of the next.
#[derive(Default)]
struct Warm {
    objective: Option<Vec<f64>>,
    constraints: Vec<Option<Vec<f64>>>,
}

/// What the processes are fitted to.
struct Data {
    x: Vec<Vec<f64>>,
    /// The objective of each point (the worst seen for a point that failed).
    y: Vec<f64>,
    /// Per constraint: the points whose margin is known, and the margins.
    margins: Vec<(Vec<Vec<f64>>, Vec<f64>)>,
    /// The best feasible objective.
    best: Option<f64>,
}

fn data(tracker: &Tracker<'_>) -> Data {
    let problem = tracker.problem;
    let seen: Vec<f64> = tracker
        .points
        .iter()
        .filter(|(_, p)| !p.failed)
        .filter_map(|(_, p)| p.objective)
        .collect();
    let worst = seen.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut x = Vec::new();
    let mut y = Vec::new();
    let mut margins = vec![(Vec::new(), Vec::new()); problem.constraints.len()];
    for (u, p) in &tracker.points {
        let value = match (p.failed, p.objective) {
            (false, Some(o)) => Some(o),
            _ if worst.is_finite() => Some(worst),
            _ => None,
        };
        if let Some(v) = value {
            x.push(u.clone());
            y.push(v);
        }
        if p.per_speed.len() == problem.speeds_kmh.len() {
            for (c, m) in problem.constraints.iter().zip(margins.iter_mut()) {
                let g = p
                    .per_speed
                    .iter()
                    .map(|s| c.margin(s))
                    .fold(f64::NEG_INFINITY, f64::max);
                if g.is_finite() {
                    m.0.push(u.clone());
                    m.1.push(g);
                }
            }
        }
    }
    Data {
        x,
        y,
        margins,
        best: tracker.best_objective(),
    }
}

/// The batch of the next iteration.
fn propose(
    tracker: &Tracker<'_>,
    q: usize,
    rng: &mut Xoshiro256PlusPlus,
    warm: &mut Warm,
) -> Vec<Vec<f64>> {
    let k = tracker.problem.bounds.len();
    let d = data(tracker);
    let mut objective = Gp::fit(&d.x, &d.y, warm.objective.as_deref());
    warm.objective = objective.as_ref().map(|g| g.hyper().to_vec());
    warm.constraints.resize(d.margins.len(), None);
    let mut constraints: Vec<Gp> = Vec::new();
    for ((x, g), w) in d.margins.iter().zip(warm.constraints.iter_mut()) {
        if let Some(gp) = Gp::fit(x, g, w.as_deref()) {
            *w = Some(gp.hyper().to_vec());
            constraints.push(gp);
        }
    }
    // the incumbent EI improves on: the best feasible objective; with none feasible and no
    // constraint to steer by, the lowest objective seen
    let target = d.best.or_else(|| {
        constraints
            .is_empty()
            .then(|| d.y.iter().copied().fold(f64::INFINITY, f64::min))
            .filter(|v| v.is_finite())
    });
    // where to look closely: the best points so far (lowest objective, feasible first)
    let mut ranked: Vec<&(Vec<f64>, Point)> = tracker.points.iter().collect();
    ranked.sort_by(|a, b| {
        let key = |p: &Point| (!p.feasible, p.objective.unwrap_or(f64::INFINITY));
        key(&a.1)
            .partial_cmp(&key(&b.1))
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let anchors: Vec<Vec<f64>> = ranked.iter().take(3).map(|p| p.0.clone()).collect();
    let mut taken: Vec<Vec<f64>> = tracker.points.iter().map(|p| p.0.clone()).collect();
    let mut batch = Vec::with_capacity(q);
    for _ in 0..q {
        let criterion = |x: &[f64]| -> f64 {
            let mut a = 0.0;
            if let (Some(gp), Some(t)) = (&objective, target) {
                let (m, s) = gp.predict(x);
                a += ln_expected_improvement(t, m, s);
            }
            for c in &constraints {
                let (m, s) = c.predict(x);
                a += ln_normal_cdf(-m / s);
            }
            a
        };
        let x = maximise(&criterion, &anchors, &taken, rng, k);
        // believe the processes' mean at the proposed point for the rest of the batch
        if let Some(gp) = &objective {
            let believed = gp.with(&x, gp.predict(&x).0);
            if believed.is_some() {
                objective = believed;
            }
        }
        for c in constraints.iter_mut() {
            if let Some(b) = c.with(&x, c.predict(&x).0) {
                *c = b;
            }
        }
        taken.push(x.clone());
        batch.push(x);
    }
    batch
}

/// Whether `x` is (all but) a point already taken.
fn is_taken(x: &[f64], taken: &[Vec<f64>]) -> bool {
    taken.iter().any(|t| {
        t.iter()
            .zip(x)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
            < 1e-6
    })
}

/// The point of the unit cube where the criterion is largest, among points not taken.
fn maximise(
    criterion: &dyn Fn(&[f64]) -> f64,
    anchors: &[Vec<f64>],
    taken: &[Vec<f64>],
    rng: &mut Xoshiro256PlusPlus,
    k: usize,
) -> Vec<f64> {
    let mut candidates: Vec<Vec<f64>> = (0..300 * k).map(|_| uniform_point(rng, k)).collect();
    for c in 0..(1usize << k) {
        candidates.push((0..k).map(|i| ((c >> i) & 1) as f64).collect());
    }
    for a in anchors {
        for sd in [0.1, 0.02] {
            for _ in 0..10 * k {
                candidates.push(
                    a.iter()
                        .map(|v| (v + sd * normal(rng)).clamp(0.0, 1.0))
                        .collect(),
                );
            }
        }
        for i in 0..k {
            for end in [0.0, 1.0] {
                let mut p = a.clone();
                p[i] = end;
                candidates.push(p);
            }
        }
    }
    let mut scored: Vec<(f64, Vec<f64>)> = candidates
        .into_iter()
        .filter(|x| !is_taken(x, taken))
        .map(|x| (criterion(&x), x))
        .filter(|(c, _)| !c.is_nan())
        .collect();
    scored.sort_by(|a, b| b.0.partial_cmp(&a.0).unwrap_or(std::cmp::Ordering::Equal));
    let mut best: Option<(f64, Vec<f64>)> = None;
    for (c, x) in scored.into_iter().take(5) {
        let (x, c) = compass(criterion, x, c, taken);
        if best.as_ref().is_none_or(|b| c > b.0) {
            best = Some((c, x));
        }
    }
    best.map(|b| b.1).unwrap_or_else(|| uniform_point(rng, k))
}

/// A compass search from `x` for a larger criterion, each coordinate stepped both ways and
/// clamped to [0, 1] (so a bound is reached exactly), the step halved when no move helps;
/// points taken are not moved to.
fn compass(
    criterion: &dyn Fn(&[f64]) -> f64,
    mut x: Vec<f64>,
    mut c: f64,
    taken: &[Vec<f64>],
) -> (Vec<f64>, f64) {
    let k = x.len();
    let mut step = 0.05;
    let mut evals = 0;
    while step > 1e-4 && evals < 60 * k {
        let mut moved = false;
        for i in 0..k {
            for dir in [1.0, -1.0] {
                let mut y = x.clone();
                y[i] = (y[i] + dir * step).clamp(0.0, 1.0);
                if y[i] == x[i] || is_taken(&y, taken) {
                    continue;
                }
                let cy = criterion(&y);
                evals += 1;
                if cy > c {
                    x = y;
                    c = cy;
                    moved = true;
                    break;
                }
            }
        }
        if !moved {
            step /= 2.0;
        }
    }
    (x, c)
}

#[cfg(test)]
mod tests {
    use super::super::{
        Bound, Constraint, Evaluate, Method, Over, Problem, Progress, Statistic, Stats,
    };
    use super::*;
    use crate::metrics::ForceStatistics;
    use crate::study::Study;
    use std::sync::atomic::AtomicBool;

    /// Closed-form problems on the unit square, no simulation: `f(x)` is reported as σ and
    /// `g(x)` as Fm, each point feasible by the problem's own constraint test.
    struct Analytic(fn(&[f64]) -> (f64, f64));

    impl Evaluate for Analytic {
        fn evaluate(
            &self,
            problem: &Problem,
            points: &[Vec<f64>],
            _: &AtomicBool,
            _: &(dyn Fn(Progress) + Sync),
        ) -> Result<Vec<Point>> {
            Ok(points
                .iter()
                .map(|x| {
                    let (f, g) = (self.0)(x);
                    let st = Stats {
                        speed_kmh: 300.0,
                        contact_force: ForceStatistics {
                            mean_n: g,
                            std_n: f,
                            stat_max_n: 0.0,
                            stat_min_n: 0.0,
                            max_n: 0.0,
                            min_n: 0.0,
                            loss_percent: 0.0,
                            samples: 1,
                        },
                        uplift_max_mm: 0.0,
                    };
                    let why = problem
                        .constraints
                        .iter()
                        .find(|c| c.violation(&st) > 0.0)
                        .map(|c| c.text());
                    Point {
                        objective: Some(f),
                        parameters: problem.values(x),
                        feasible: why.is_none(),
                        infeasible: why,
                        per_speed: vec![st],
                        failed: false,
                        on_bound: Vec::new(),
                    }
                })
                .collect())
        }

        fn baseline(
            &self,
            problem: &Problem,
            stop: &AtomicBool,
            progress: &(dyn Fn(Progress) + Sync),
        ) -> Result<Point> {
            let x = problem.baseline_position().unwrap_or(vec![0.5, 0.5]);
            Ok(self.evaluate(problem, &[x], stop, progress)?.remove(0))
        }
    }

    /// en50318's head and frame damping (base values 10 and 90 N s/m, inside the bounds).
    fn problem(budget: usize, seed: u64, constraints: &[&str]) -> Problem {
        let study = Study::load("en50318").unwrap();
        let base = study.base_case(None).unwrap();
        Problem {
            bounds: [
                "pantograph[0].stages[0].damping_ns_per_m=0:100",
                "pantograph[0].stages[1].damping_ns_per_m=0:350",
            ]
            .iter()
            .map(|v| Bound::parse(v, &base).unwrap())
            .collect(),
            study,
            speeds_kmh: vec![300.0],
            objective: Statistic::Std,
            over: Over::Worst,
            constraints: constraints
                .iter()
                .map(|c| Constraint::parse(c).unwrap())
                .collect(),
            budget,
            seed,
            method: Method::Bayes,
        }
    }

    fn run(p: &Problem, f: fn(&[f64]) -> (f64, f64)) -> super::super::Optimisation {
        p.run_with(&Analytic(f), &AtomicBool::new(false), &|_| {})
            .unwrap()
    }

    /// Branin's function on the unit square (global minimum 0.397887 at three points).
    fn branin(x: &[f64]) -> (f64, f64) {
        use std::f64::consts::PI;
        let (a, b) = (15.0 * x[0] - 5.0, 15.0 * x[1]);
        let f = (b - 5.1 * a * a / (4.0 * PI * PI) + 5.0 * a / PI - 6.0).powi(2)
            + 10.0 * (1.0 - 1.0 / (8.0 * PI)) * a.cos()
            + 10.0;
        (f, 0.0)
    }

    /// On Branin's function (values 0.4 to 308 on the square), 30 evaluations come within
    /// 3 % of the global minimum for every seed tried (the region within 3 % is 0.022 % of the
    /// square, by 2·10⁶ uniform samples: random points would need ≈ 4 500 for one hit).
    #[test]
    fn it_finds_the_minimum_of_branins_function() {
        for budget in [24, 30] {
            for seed in 1..=5 {
                let r = run(&problem(budget, seed, &[]), branin);
                let best = r.best.unwrap().objective.unwrap();
                println!("Branin, budget {budget}, seed {seed}: {best:.6}");
                if budget == 30 {
                    assert!(best < 0.397887 * 1.03, "seed {seed}: {best}");
                }
            }
        }
    }

    /// A constrained optimum on the constraint's edge: the nearest point to (0.8, 0.7) with
    /// x₀ + x₁ ≤ 1 is (0.55, 0.45), f = 0.125; reached to 2 %, and the best is feasible.
    #[test]
    fn it_finds_a_constrained_minimum_on_the_edge() {
        let f = |x: &[f64]| ((x[0] - 0.8).powi(2) + (x[1] - 0.7).powi(2), x[0] + x[1]);
        let r = run(&problem(30, 1, &["mean_n<=1"]), f);
        let best = r.best.unwrap();
        assert!(best.feasible);
        let o = best.objective.unwrap();
        assert!((0.125..0.125 * 1.02).contains(&o), "{o}");
        assert!(
            r.history.iter().any(|e| !e.feasible),
            "the edge was crossed"
        );
    }

    /// An optimum in a corner is reached exactly, and flagged as on its bounds.
    #[test]
    fn a_corner_is_reached_exactly() {
        let r = run(&problem(12, 1, &[]), |x| (x[0] + 2.0 * (1.0 - x[1]), 0.0));
        let best = r.best.unwrap();
        assert_eq!(best.objective, Some(0.0));
        let b: Vec<(String, &str)> = best
            .on_bound
            .iter()
            .map(|b| (b.path.clone(), b.bound))
            .collect();
        assert_eq!(
            b,
            [
                ("pantograph[0].stages[0].damping_ns_per_m".to_string(), "lo"),
                ("pantograph[0].stages[1].damping_ns_per_m".to_string(), "hi")
            ]
        );
    }

    /// The same seed gives the same points; a longer budget repeats a shorter one's points
    /// first (the start does not depend on the budget once it is ≥ 2 (2k + 2)); the baseline
    /// is the first point.
    #[test]
    fn the_points_depend_on_the_seed_only() {
        let params = |r: &super::super::Optimisation| -> Vec<Vec<f64>> {
            r.history
                .iter()
                .map(|e| e.parameters.0.iter().map(|p| p.1).collect())
                .collect()
        };
        let a = params(&run(&problem(16, 4, &[]), branin));
        let b = params(&run(&problem(16, 4, &[]), branin));
        let c = params(&run(&problem(24, 4, &[]), branin));
        let d = params(&run(&problem(16, 5, &[]), branin));
        assert_eq!(a, b);
        assert_eq!(a[..], c[..16]);
        assert_ne!(a, d);
        assert_eq!(a[0], vec![10.0, 90.0], "the baseline first");
    }
}
