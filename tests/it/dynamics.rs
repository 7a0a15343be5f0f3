//! Dynamics of full runs: the pantograph's force balance over whole spans, convergence in the
//! time step and the mesh, and determinism.

use crate::common;

use pantocat::case::Case;
use pantocat::dynamics::simulation::{Model, RunResult};
use pantocat::pantograph::Pantograph;
use pantocat::report;
use std::sync::OnceLock;

/// en50318 at 300 km/h with the shipped discretisation, run once for the tests of this file.
fn baseline() -> &'static (Model, RunResult) {
    static RUN: OnceLock<(Model, RunResult)> = OnceLock::new();
    RUN.get_or_init(|| common::run_case(&en50318_300(|_| {})))
}

fn en50318_300(edit: impl FnOnce(&mut Case)) -> Case {
    common::builtin_with("en50318", |c| {
        c.run.speed_kmh = 300.0;
        edit(c);
    })
}

/// σ of the 0–20 Hz filtered contact force over the analysis window.
fn sigma(model: &Model, result: &RunResult) -> f64 {
    report::analyse(model, result).summary.pantographs[0]
        .contact_force
        .std_n
}

/// Over a whole number of spans (quasi-periodic motion, inertia and damper terms average out),
/// the pantograph's momentum balance gives mean(P) = P₀ − k_ground·(mean(y_last) − y_rest),
/// the ground spring at rest where the last stage started.
fn check_force_balance(model: &Model, result: &RunResult) {
    let case = &model.case;
    let [a, b] = case.analysis_window_m();
    let l = case.line.span_length_m;
    let spans = (b - a) / l;
    assert!(
        (spans - spans.round()).abs() < 1e-9 && spans >= 1.0,
        "the window is whole spans"
    );
    let pan = &model.pantographs[0];
    let h = &result.pantographs[0];
    let w = common::window(&h.x_m, a, b);
    assert!(w.len() > 1000);
    let mean_p = common::mean_at(&h.contact_force_n, &w);
    let y_last = common::mean_at(&h.last_stage_m, &w) - h.last_stage_m[0];
    // the ground damper's mean force over the window, c_g·Δy_last/T, known exactly
    let c_g = pan.damping[(pan.stages() - 1, pan.stages() - 1)];
    let (i0, i1) = (w[0], w[w.len() - 1]);
    let damper =
        c_g * (h.last_stage_m[i1] - h.last_stage_m[i0]) / (result.time_s[i1] - result.time_s[i0]);
    let expected = pan.static_contact_force_n - pan.ground_stiffness() * y_last;
    let err = common::rel(mean_p, expected);
    println!(
        "{} at {} km/h: mean P {mean_p:.3} N over {a}-{b} m, P0 {:.3} N − k_g {} N/m × (ȳ_last − y_rest) {:.2} mm = {expected:.3} N; difference {:.3} % (with the ground damper's mean {damper:.3} N: {:.3} N, {:.3} %)",
        case.name,
        case.run.speed_kmh,
        pan.static_contact_force_n,
        pan.ground_stiffness(),
        y_last * 1e3,
        err * 100.0,
        expected - damper,
        common::rel(mean_p, expected - damper) * 100.0
    );
    assert!(
        err < 0.01,
        "{}: force balance off by {:.3} %",
        case.name,
        err * 100.0
    );
}

#[test]
fn mean_contact_force_balance_en50318() {
    let (model, result) = baseline();
    assert_eq!(model.pantographs[0].static_contact_force_n, 120.0);
    assert_eq!(model.pantographs[0].ground_stiffness(), 50.0);
    check_force_balance(model, result);
}

#[test]
fn mean_contact_force_balance_zhou_zhang_with_aerodynamic_uplift() {
    let case = common::builtin("zhou-zhang-2011");
    let v = case.run.speed_kmh;
    // reference notes §4: F0 = 70 N, F_aero = 0.00095 v² + 0.0017 v − 0.2 N (v in km/h)
    let p0 = 70.0 + 0.00095 * v * v + 0.0017 * v - 0.2;
    let pan = Pantograph::new(&case, &case.pantographs[0]);
    assert!(
        (pan.static_contact_force_n - p0).abs() < 1e-9,
        "P0 {} N vs {p0} N at {v} km/h",
        pan.static_contact_force_n
    );
    let (model, result) = common::run_case(&case);
    check_force_balance(&model, &result);
}

#[test]
fn sigma_converges_in_the_time_step() {
    let (model, result) = baseline();
    let s0 = sigma(model, result);
    let case = en50318_300(|c| c.integration.dt_s = 0.25e-3);
    let (m1, r1) = common::run_case(&case);
    let s1 = sigma(&m1, &r1);
    let d = common::rel(s1, s0);
    println!(
        "σ: dt 0.5 ms {s0:.3} N, dt 0.25 ms {s1:.3} N, change {:.3} %",
        d * 100.0
    );
    assert!(d < 0.02, "halving dt changes σ by {:.2} %", d * 100.0);
}

#[test]
fn sigma_converges_in_the_element_length() {
    let (model, result) = baseline();
    let s0 = sigma(model, result);
    let case = en50318_300(|c| c.line.element_length_m = 0.125);
    let (m1, r1) = common::run_case(&case);
    assert_eq!(
        m1.catenary.n_nodes(),
        2 * (model.catenary.n_nodes() - 1) + 1
    );
    let s1 = sigma(&m1, &r1);
    let d = common::rel(s1, s0);
    println!(
        "σ: h 0.25 m {s0:.3} N, h 0.125 m {s1:.3} N, change {:.3} %",
        d * 100.0
    );
    assert!(
        d < 0.02,
        "halving the element length changes σ by {:.2} %",
        d * 100.0
    );
}

#[test]
fn runs_are_deterministic() {
    let (_, first) = baseline();
    let (_, second) = common::run_case(&en50318_300(|_| {}));
    let a = &first.pantographs[0];
    let b = &second.pantographs[0];
    assert_eq!(a.contact_force_n.len(), b.contact_force_n.len());
    for (series_a, series_b, what) in [
        (&a.contact_force_n, &b.contact_force_n, "contact force"),
        (&a.head_m, &b.head_m, "head displacement"),
        (&a.wire_m, &b.wire_m, "wire displacement"),
    ] {
        for (i, (x, y)) in series_a.iter().zip(series_b).enumerate() {
            assert_eq!(
                x.to_bits(),
                y.to_bits(),
                "{what} differs at step {i}: {x} vs {y}"
            );
        }
    }
    // the history is not trivially constant
    let (lo, hi) = a
        .contact_force_n
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    assert!(hi - lo > 10.0);
}

/// Two identical pantographs at the same place are, by linearity, one pantograph with every
/// mass, spring, damper, uplift and contact stiffness doubled: each must carry exactly half of
/// the doubled one's contact force, step by step. This exercises the multi-contact active set.
#[test]
fn two_coincident_pantographs_equal_one_doubled() {
    let short = |c: &mut pantocat::case::Case| {
        c.run.speed_kmh = 300.0;
        c.run.end_m = Some(150.0);
        c.run.analysis_window_m = Some([60.0, 120.0]);
    };
    let pair = common::builtin_with("en50318", |c| {
        short(c);
        let twin = c.pantographs[0].clone();
        c.pantographs.push(twin);
    });
    let single = common::builtin_with("en50318", |c| {
        short(c);
        c.contact.stiffness_n_per_m *= 2.0;
        let p = &mut c.pantographs[0];
        p.static_force_n *= 2.0;
        for s in &mut p.stages {
            s.mass_kg *= 2.0;
            s.stiffness_n_per_m *= 2.0;
            s.damping_ns_per_m *= 2.0;
        }
    });
    let (_, r2) = common::run_case(&pair);
    let (_, r1) = common::run_case(&single);
    let f1 = &r1.pantographs[0].contact_force_n;
    let peak = f1.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let mut worst = 0.0f64;
    for k in 0..2 {
        let f = &r2.pantographs[k].contact_force_n;
        assert_eq!(f.len(), f1.len());
        for (a, b) in f.iter().zip(f1) {
            worst = worst.max((a - 0.5 * b).abs());
        }
    }
    println!(
        "two coincident pantographs vs one doubled: max |P − P₂/2| = {worst:.3e} N (peak {peak:.1} N)"
    );
    assert!(worst < 1e-6 * peak, "{worst} N");
}

/// The band factor and faer's sparse Cholesky (AMD) give the same run: the contact force of
/// a short en50318 run agrees to round-off.
#[test]
fn band_and_sparse_cholesky_give_the_same_run() {
    let short = |c: &mut pantocat::case::Case| {
        c.run.speed_kmh = 300.0;
        c.run.end_m = Some(150.0);
        c.run.analysis_window_m = Some([60.0, 120.0]);
    };
    let band = common::builtin_with("en50318", short);
    let sparse = common::builtin_with("en50318", |c| {
        short(c);
        c.integration.linear_solver = pantocat::case::LinearSolver::SparseCholesky;
    });
    let (_, rb) = common::run_case(&band);
    let (_, rs) = common::run_case(&sparse);
    let fb = &rb.pantographs[0].contact_force_n;
    let fs = &rs.pantographs[0].contact_force_n;
    let worst = fb
        .iter()
        .zip(fs)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!("band vs faer sparse Cholesky: max |ΔP| = {worst:.3e} N");
    assert!(worst < 1e-6, "{worst} N");
}

/// Collects, from the frames, the largest uplift of every support while each pantograph is
/// nearest to it (the frames' `nearest_support` and its uplift, step by step).
struct PassingUplift {
    max_m: Vec<Vec<f64>>,
}

impl pantocat::dynamics::simulation::Observer for PassingUplift {
    fn step(&mut self, frame: &pantocat::frames::StepFrame) {
        for (p, st) in frame.pantographs[..frame.pantograph_count]
            .iter()
            .enumerate()
        {
            let m = &mut self.max_m[p][st.nearest_support];
            *m = m.max(st.nearest_support_uplift_m);
        }
    }
}

/// Two pantographs 200 m apart: each reports the uplift of the window's supports while it
/// passes them (recomputed here from the frames, exactly), the two differ, and the line's
/// value (the largest uplift at a support at any time) is reported once, as the catenary's,
/// and is at least either pantograph's.
#[test]
fn each_pantograph_reports_its_own_uplift() {
    let case = en50318_300(|c| {
        let mut p = c.pantographs[0].clone();
        p.offset_m = 200.0;
        c.pantographs.push(p);
        // where both run: the trailing one ends 200 m behind the leading one, at 340 m
        c.run.analysis_window_m = Some([240.0, 300.0]);
    });
    let model = Model::build(&case).expect("model");
    let supports = model.catenary.supports.len();
    let mut obs = PassingUplift {
        max_m: vec![vec![0.0; supports]; 2],
    };
    let result = pantocat::dynamics::simulation::run(&model, &mut obs);
    assert!(result.end.is_completed());
    let s = report::analyse(&model, &result).summary;
    let line = s.catenary.uplift_max_mm;
    let at_supports = s
        .catenary
        .uplift_at_supports
        .iter()
        .map(|u| u.uplift_mm)
        .fold(0.0, f64::max);
    assert_eq!(line, at_supports);
    for (p, ps) in s.pantographs.iter().enumerate() {
        assert_eq!(
            ps.uplift_max_mm, line,
            "the line's value, kept per pantograph"
        );
        for u in &ps.passing_uplift_at_supports {
            let i = model
                .catenary
                .supports
                .iter()
                .position(|x| x.x_m == u.x_m)
                .expect("support");
            assert_eq!(
                u.uplift_mm,
                obs.max_m[p][i] * 1e3,
                "pantograph {p}, x = {} m",
                u.x_m
            );
        }
        println!(
            "pantograph {}: {:.2} mm while it passes (line {line:.2} mm)",
            p + 1,
            ps.passing_uplift_max_mm
        );
        assert!(ps.passing_uplift_max_mm <= line && ps.passing_uplift_max_mm > 0.0);
    }
    let (a, b) = (
        s.pantographs[0].passing_uplift_max_mm,
        s.pantographs[1].passing_uplift_max_mm,
    );
    assert!(
        (a - b).abs() > 0.1,
        "the two pantographs' uplifts: {a} and {b} mm"
    );
}
