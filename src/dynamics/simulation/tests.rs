//! Tests of a lane's pantographs: where they start and what they carry on a rigid line.

use super::*;
use crate::case::Case;
use crate::catenary::CW_T;
use crate::dynamics::newmark::Load4;

/// A line that does not move: x₀ = 0 and no influence columns.
struct Rigid;
impl Predictor for Rigid {
    fn x_at(&self, _: usize) -> f64 {
        0.0
    }
    fn contact_at(&self, _: usize, _: usize) -> f64 {
        0.0
    }
    fn solve_load(&mut self, _: &Load4, out: &mut [f64]) {
        out.fill(0.0);
    }
}

/// Every stage's net force at the start, from the case's springs: the spring above pulls
/// by k_{i−1}(y_{i−1} − y_i), the one below by −k_i(y_i − y_{i+1}), the ground spring
/// −k_last(y_last − y_rest) with its rest at `rest_m` (the contact carries P₀, which the
/// reference state balances).
fn net_forces(case: &Case, p: usize, y: &[f64], rest_m: f64) -> Vec<f64> {
    let k: Vec<f64> = case.pantographs[p]
        .stages
        .iter()
        .map(|s| s.stiffness_n_per_m)
        .collect();
    let n = y.len();
    (0..n)
        .map(|i| {
            let above = if i > 0 {
                k[i - 1] * (y[i - 1] - y[i])
            } else {
                0.0
            };
            let below = if i + 1 < n {
                k[i] * (y[i] - y[i + 1])
            } else {
                k[i] * (y[i] - rest_m)
            };
            above - below
        })
        .collect()
}

/// Every pantograph of every built-in case starts in equilibrium where it is: each stage
/// at the head's actual height (the static wire height under it, computed here from the
/// static state, plus P₀/k_c), the ground spring at rest there, so the net force on every
/// stage, from the case's springs, is zero to round-off, and so is its acceleration.
#[test]
fn pantographs_start_in_equilibrium() {
    for name in [
        "en50318",
        "zhou-zhang-2011",
        "benchmark-55m",
        "cn-simple-irregular",
    ] {
        let (mut case, _) = Case::load(name).expect("case");
        if name == "en50318" {
            // a second pantograph, starting in mid-span
            let mut p = case.pantographs[0].clone();
            p.offset_m = 33.3;
            case.pantographs.push(p);
        }
        let model = Model::build(&case).expect("model");
        let lane = Lane::new(&model, &model.pantographs).expect("lane");
        let kc = case.contact.stiffness_n_per_m;
        for (i, p) in lane.pans.iter().enumerate() {
            let pan = &model.pantographs[i];
            let x0 = p.x0_m;
            // the static wire under the head: the Hermite interpolation of its element
            let cat = &model.catenary;
            let h = cat.element_length_m;
            let e = ((x0 / h).floor() as usize).min(cat.n_nodes() - 2);
            let xi = (x0 - e as f64 * h) / h;
            let nv = crate::catenary::element::hermite(xi, h);
            let wire: f64 = [(e, CW_W), (e, CW_T), (e + 1, CW_W), (e + 1, CW_T)]
                .iter()
                .zip(nv)
                .map(|(&(nd, l), n)| n * cat.value(&cat.static_u, nd, l))
                .sum();
            let height = wire + pan.static_contact_force_n / kc;
            let y = p.chain.y.as_slice();
            let scale = pan.static_contact_force_n + kc * height.abs();
            for (s, &ys) in y.iter().enumerate() {
                assert!(
                    (ys - height).abs() < 1e-15 + 1e-12 * height.abs(),
                    "{name}, pantograph {i}, stage {s}: at {ys} m, the head's height is {height} m"
                );
            }
            for (s, f) in net_forces(&case, i, y, height).iter().enumerate() {
                assert!(
                    f.abs() < 1e-12 * scale,
                    "{name} {i} stage {s}: net force {f} N"
                );
            }
            for (s, a) in p.chain.ydd.iter().enumerate() {
                let m = pan.mass[(s, s)];
                assert!(
                    (m * a).abs() < 1e-12 * scale,
                    "{name} {i} stage {s}: m·a = {} N",
                    m * a
                );
            }
            println!(
                "{name}, pantograph {}: starts at x = {x0} m, head at {:.4} mm, net forces 0",
                i + 1,
                height * 1e3
            );
        }
    }
}

/// On a rigid, flat line at any height (here 37 mm below the reference) a pantograph stays
/// at rest: the contact force is P₀ = F₀ (+ the aerodynamic term) at every step, so Fm over
/// the run is P₀ to 1e-9 (with the ground spring at rest at the reference height instead,
/// the force in force would differ by k_last × 34.6 mm: 1.7 N on en50318).
#[test]
fn rigid_flat_line_carries_the_static_force() {
    for name in ["en50318", "zhou-zhang-2011", "benchmark-55m"] {
        let (mut case, _) = Case::load(name).expect("case");
        case.run.start_m = Some(30.5);
        case.run.end_m = Some(150.0);
        case.run.analysis_window_m = Some([60.0, 120.0]);
        let mut model = Model::build(&case).expect("model");
        let cat = &mut model.catenary;
        for node in 0..cat.n_nodes() {
            if let Some(d) = cat.dof(node, CW_W) {
                cat.static_u[d] = -0.037;
            }
            if let Some(d) = cat.dof(node, CW_T) {
                cat.static_u[d] = 0.0;
            }
        }
        let mut lane = Lane::new(&model, &model.pantographs).expect("lane");
        let mut cache = ColumnCache::for_catenary(&model.catenary, model.catenary.n_free);
        let steps = lane.steps();
        let mut sum = 0.0;
        for step in 1..=steps {
            lane.step = step;
            lane.positions(lane.time_of(step));
            lane.predict_pantographs(|_| 0.0);
            lane.solve_constraints(&mut Rigid, &mut cache)
                .expect("settled");
            lane.correct_chains();
            sum += lane.contacts[0].force_n;
        }
        let fm = sum / steps as f64;
        let p0 = model.pantographs[0].static_contact_force_n;
        println!("{name}: Fm {fm} N over {steps} steps on a rigid flat line, P0 {p0} N");
        assert!((fm - p0).abs() < 1e-9 * p0, "{name}: Fm {fm} N, P0 {p0} N");
    }
}

/// A short en50318 model: the first three spans, a 0.5 m mesh.
fn short_model() -> Model {
    let mut case = Case::builtin("en50318").expect("case");
    case.line.element_length_m = 0.5;
    case.run.end_m = Some(180.0);
    case.run.analysis_window_m = Some([120.0, 180.0]);
    Model::build(&case).expect("model")
}

/// A hand-called `step` flushes subnormals only while it runs: after it, on the same thread,
/// a subnormal result is subnormal again (a guard left set would change the caller's
/// arithmetic), and the run is the one `run` gives, bit for bit.
#[cfg(target_arch = "x86_64")]
#[test]
fn step_restores_the_floating_point_mode() {
    std::thread::spawn(|| {
        let model = short_model();
        let mut sim = Simulation::new(&model).expect("simulation");
        for _ in 0..40 {
            assert_eq!(sim.step(), StepStatus::Ok);
            let tiny = std::hint::black_box(f64::MIN_POSITIVE);
            assert!(tiny / 4.0 > 0.0, "subnormals exist again after a step");
        }
        let force = sim.frame().pantographs[0].contact_force_n;
        let mut first = Vec::new();
        struct Forty<'a>(&'a mut Vec<f64>);
        impl Observer for Forty<'_> {
            fn step(&mut self, frame: &StepFrame) {
                self.0.push(frame.pantographs[0].contact_force_n);
            }
            fn should_stop(&self) -> bool {
                self.0.len() > 40
            }
        }
        let result = run(&model, &mut Forty(&mut first));
        assert_eq!(first[40].to_bits(), force.to_bits());
        assert!(result.end.is_stopped(), "{:?}", result.end);
    })
    .join()
    .unwrap();
}

/// An observer that stops the run ends it as `RunEnd::Stopped`, with the step it stopped at
/// in the message and the steps done counted; a run to the end is `Completed`.
#[test]
fn how_a_run_ended() {
    let model = short_model();
    struct StopAfter(u64, u64);
    impl Observer for StopAfter {
        fn step(&mut self, _: &StepFrame) {
            self.0 += 1;
        }
        fn should_stop(&self) -> bool {
            self.0 > self.1
        }
    }
    let r = run(&model, &mut StopAfter(0, 10));
    assert_eq!(r.steps_done, 10);
    match &r.end {
        RunEnd::Stopped(why) => assert!(why.contains("(step 10 of"), "{why}"),
        other => panic!("{other:?}"),
    }
    assert!(!r.end.is_diverged() && !r.end.is_completed());
    let r = run(&model, &mut NoObserver);
    assert_eq!(r.end, RunEnd::Completed);
    assert_eq!(r.end.reason(), None);
    assert_eq!(r.steps_done, r.steps_planned);
}
