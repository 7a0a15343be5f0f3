//! Lock-step batches of pantograph-only variants (`dynamics::batch`, `study::run_batch`):
//! each lane must give what its own separate run gives, to round-off.

use crate::common;
use pantocat::case::Case;
use pantocat::dynamics::batch::{self, lockstep_compatible};
use pantocat::dynamics::simulation::{self, Model, NoObserver, RunResult};
use pantocat::report;
use pantocat::study::{self, Planned, Study, Variant};
use std::sync::atomic::AtomicBool;

/// en50318 at 300 km/h over 200 m: short enough for CI, long enough for a settled window.
fn short_case() -> Case {
    common::builtin_with("en50318", |c| {
        c.run.speed_kmh = 300.0;
        c.run.end_m = Some(200.0);
        c.run.analysis_window_m = Some([60.0, 180.0]);
    })
}

/// The variants of the test: the base, a stiffer and heavier head, more frame damping, a
/// heavy static force that lifts the line until droppers go slack, and a light one that
/// loses contact.
fn variants(base: &Case) -> Vec<(&'static str, Case)> {
    let with = |f: &dyn Fn(&mut Case)| {
        let mut c = base.clone();
        f(&mut c);
        c.validate().expect("valid variant");
        c
    };
    vec![
        ("base", base.clone()),
        (
            "head",
            with(&|c| {
                c.pantographs[0].stages[0].mass_kg *= 1.5;
                c.pantographs[0].stages[0].stiffness_n_per_m *= 1.3;
            }),
        ),
        (
            "frame damping",
            with(&|c| {
                let s = c.pantographs[0].stages.len() - 1;
                c.pantographs[0].stages[s].damping_ns_per_m *= 3.0;
            }),
        ),
        ("slack", with(&|c| c.pantographs[0].static_force_n = 400.0)),
        ("loss", with(&|c| c.pantographs[0].static_force_n = 15.0)),
    ]
}

/// Largest |a − b| over two histories, relative to the largest |a|.
fn rel_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = a.iter().fold(1e-300f64, |m, v| m.max(v.abs()));
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

fn compare(label: &str, model: &Model, lane: &RunResult, alone: &RunResult) {
    assert_eq!(lane.steps_done, alone.steps_done, "{label}");
    assert_eq!(lane.end, alone.end, "{label}");
    for (p, q) in lane.pantographs.iter().zip(&alone.pantographs) {
        for (name, a, b) in [
            ("contact force", &q.contact_force_n, &p.contact_force_n),
            ("head", &q.head_m, &p.head_m),
            ("wire", &q.wire_m, &p.wire_m),
        ] {
            let d = rel_diff(a, b);
            assert!(d <= 1e-9, "{label}: {name} differs by {d:e} (relative)");
        }
    }
    let ex = (&lane.extremes, &alone.extremes);
    assert_eq!(
        ex.0.dropper_slack_steps, ex.1.dropper_slack_steps,
        "{label}"
    );
    assert!(rel_diff(&ex.1.dropper_force_min_n, &ex.0.dropper_force_min_n) <= 1e-9);
    assert!(rel_diff(&ex.1.support_uplift_max_m, &ex.0.support_uplift_max_m) <= 1e-9);
    // the wire stresses (a batch updates them for all lanes at once): the same bits
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for (name, a, b) in [
        (
            "contact-wire stress max",
            &ex.0.contact_wire_stress_max_pa,
            &ex.1.contact_wire_stress_max_pa,
        ),
        (
            "contact-wire stress min",
            &ex.0.contact_wire_stress_min_pa,
            &ex.1.contact_wire_stress_min_pa,
        ),
        (
            "messenger stress max",
            &ex.0.messenger_stress_max_pa,
            &ex.1.messenger_stress_max_pa,
        ),
        (
            "messenger stress min",
            &ex.0.messenger_stress_min_pa,
            &ex.1.messenger_stress_min_pa,
        ),
    ] {
        assert!(!a.is_empty(), "{label}: {name} tracked");
        assert_eq!(bits(a), bits(b), "{label}: {name}");
    }
    assert_eq!(
        lane.events.len(),
        alone.events.len(),
        "{label}: loss events"
    );
    let (s1, s2) = (
        report::analyse(model, lane).summary,
        report::analyse(model, alone).summary,
    );
    let (f1, f2) = (
        &s1.pantographs[0].contact_force,
        &s2.pantographs[0].contact_force,
    );
    for (name, a, b) in [
        ("mean", f1.mean_n, f2.mean_n),
        ("std", f1.std_n, f2.std_n),
        ("max", f1.max_n, f2.max_n),
    ] {
        assert!(
            (a - b).abs() <= 1e-9 * b.abs().max(1.0),
            "{label}: {name} {a} vs {b}"
        );
    }
}

/// K lanes in lock-step against K separate runs: the same histories, extremes and summary
/// statistics, including a lane whose droppers go slack and one that loses contact.
#[test]
fn lanes_equal_separate_runs() {
    let base = short_case();
    let vs = variants(&base);
    for (_, c) in &vs {
        assert!(lockstep_compatible(&base, c));
    }
    let model = Model::build(&base).expect("model");
    let lanes: Vec<_> = vs
        .iter()
        .map(|(_, c)| Model::pantographs_of(c).expect("pantographs"))
        .collect();
    let results = batch::run_lockstep(&model, &lanes, &|| false).expect("batch");
    assert_eq!(results.len(), vs.len());
    let mut bitwise = 0;
    for ((label, c), lane) in vs.iter().zip(&results) {
        let m = Model::build(c).expect("variant model");
        let alone = simulation::run(&m, &mut NoObserver);
        compare(label, &m, lane, &alone);
        if lane.pantographs[0]
            .contact_force_n
            .iter()
            .zip(&alone.pantographs[0].contact_force_n)
            .all(|(a, b)| a.to_bits() == b.to_bits())
        {
            bitwise += 1;
        }
        match *label {
            "slack" => assert!(
                alone.extremes.dropper_slack_steps.iter().sum::<u64>() > 0,
                "the heavy lane must slacken droppers"
            ),
            "loss" => assert!(
                alone.pantographs[0].contact_force_n.contains(&0.0),
                "the light lane must lose contact"
            ),
            _ => {}
        }
    }
    println!(
        "{bitwise} of {} lanes bit-identical to their own run",
        vs.len()
    );
}

/// A second pantograph `offset_m` behind the first on en50318 (then `edit`), run to `end_m`
/// with the statistics over `window_m`, and a variant with a heavier static force on
/// pantograph `heavier` and more head damping on the first: both lanes of one batch against
/// their separate runs.
fn two_pantograph_lanes_match(
    label: &str,
    offset_m: f64,
    end_m: f64,
    window_m: [f64; 2],
    heavier: usize,
    edit: impl FnOnce(&mut Case),
) {
    let base = common::builtin_with("en50318", |c| {
        let mut p = c.pantographs[0].clone();
        p.name = "trailing".into();
        p.offset_m = offset_m;
        c.pantographs.push(p);
        c.run.end_m = Some(end_m);
        c.run.analysis_window_m = Some(window_m);
        edit(c);
    });
    let mut other = base.clone();
    other.pantographs[heavier].static_force_n = 150.0;
    other.pantographs[0].stages[0].damping_ns_per_m += 20.0;
    let model = Model::build(&base).expect("model");
    let lanes = vec![
        Model::pantographs_of(&base).unwrap(),
        Model::pantographs_of(&other).unwrap(),
    ];
    let results = batch::run_lockstep(&model, &lanes, &|| false).expect("batch");
    for (c, lane) in [&base, &other].into_iter().zip(&results) {
        let m = Model::build(c).unwrap();
        compare(label, &m, lane, &simulation::run(&m, &mut NoObserver));
    }
}

/// On faer's sparse Cholesky factor (no nodal columns there: each contact column is solved
/// directly, as the single run's multi-column solve does): the same results as separate runs.
#[test]
fn lanes_on_the_sparse_factor_equal_separate_runs() {
    // both pantographs run over [60, 180] m
    two_pantograph_lanes_match("sparse factor", 60.0, 240.0, [70.0, 170.0], 0, |c| {
        c.integration.linear_solver = pantocat::case::LinearSolver::SparseCholesky;
    });
}

/// Two pantographs 100 m apart: the contact columns of both heads are shared by the lanes.
#[test]
fn two_pantograph_lanes_equal_separate_runs() {
    // both pantographs run over [100, 200] m
    two_pantograph_lanes_match("two pantographs", 100.0, 300.0, [110.0, 190.0], 1, |_| {});
}

/// What may share a batch: pantograph fields only; a tension, a speed or an offset may not.
#[test]
fn compatibility_is_pantograph_fields_only() {
    let base = short_case();
    let mut c = base.clone();
    c.pantographs[0].name = "other".into();
    c.pantographs[0].stages[1].mass_kg += 1.0;
    c.pantographs[0].aerodynamic = None;
    assert!(lockstep_compatible(&base, &c));
    for edit in [
        (|c: &mut Case| c.contact_wire.tension_n += 1.0) as fn(&mut Case),
        |c| c.run.speed_kmh = 250.0,
        |c| c.pantographs[0].offset_m = 1.0,
        |c| c.integration.dt_s *= 0.5,
        |c| c.contact.stiffness_n_per_m *= 2.0,
    ] {
        let mut d = base.clone();
        edit(&mut d);
        assert!(!lockstep_compatible(&base, &d));
    }
}

/// A study with batching gives the outcomes of the same study without, in the same order;
/// runs at two speeds are never mixed in one batch.
#[test]
fn batched_study_equals_unbatched_study() {
    let base = common::builtin_with("en50318", |c| {
        c.line.element_length_m = 0.5;
        c.run.end_m = Some(160.0);
        c.run.analysis_window_m = Some([90.0, 150.0]);
    });
    let mut study = Study::from_case(&base).expect("study");
    study.variants = vec![
        Variant::number("pantograph[0].static_force_n", 100.0),
        Variant::number("contact_wire.tension_n", 21000.0),
        Variant::number("pantograph[0].static_force_n", 140.0),
        Variant::number("pantograph[0].stages[0].mass_kg", 9.0),
    ];
    study.speeds_kmh = vec![250.0, 300.0];
    study.jobs = 1;
    let runs: Vec<Planned> = study.prepare().expect("prepare");
    let groups = study::plan_batches(&runs, 1, 8);
    // per speed one batch of the three pantograph variants, the tension variant alone
    let mut sizes: Vec<usize> = groups.iter().map(Vec::len).collect();
    sizes.sort();
    assert_eq!(sizes, vec![1, 1, 3, 3], "{groups:?}");
    for g in &groups {
        assert!(g.iter().all(|&i| runs[i].speed_kmh == runs[g[0]].speed_kmh));
    }
    let stop = AtomicBool::new(false);
    study.batch = 8;
    let batched = study.run(&stop, &|_| {}).expect("batched");
    study.batch = 1;
    let alone = study.run(&stop, &|_| {}).expect("alone");
    assert_eq!(batched.len(), alone.len());
    for (b, a) in batched.iter().zip(&alone) {
        assert_eq!((b.variant, b.speed_kmh), (a.variant, a.speed_kmh));
        let (sb, sa) = (b.summary.as_ref().unwrap(), a.summary.as_ref().unwrap());
        let (fb, fa) = (
            &sb.pantographs[0].contact_force,
            &sa.pantographs[0].contact_force,
        );
        for (x, y) in [
            (fb.mean_n, fa.mean_n),
            (fb.std_n, fa.std_n),
            (fb.max_n, fa.max_n),
        ] {
            assert!((x - y).abs() <= 1e-9 * y.abs().max(1.0), "{x} vs {y}");
        }
        assert_eq!(
            sb.pantographs[0].uplift_max_mm,
            sa.pantographs[0].uplift_max_mm
        );
    }
}

/// A stop before the batch starts gives every lane "interrupted", not a result.
#[test]
fn stopped_batch_reports_interrupted() {
    let base = short_case();
    let cases = [base.clone(), base];
    let refs: Vec<&Case> = cases.iter().collect();
    let out = study::run_batch(&refs, &AtomicBool::new(true));
    assert_eq!(out.len(), 2);
    assert!(
        out.iter()
            .all(|o| matches!(o, Err(pantocat::Error::Interrupted(_))))
    );
}
