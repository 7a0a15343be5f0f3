//! Closed-form checks (reference notes §6): natural frequencies of a simply supported tensioned
//! beam, Frýba's moving constant force on it, and the natural frequencies of the 3-mass
//! pantograph chain from det(K − ω²M) = 0.

use crate::common;

use nalgebra::DMatrix;
use pantocat::catenary::element::{beam_mass, beam_stiffness, hermite};
use pantocat::dynamics::newmark::{Coefficients, Load4, MassDamping, Stepper};
use pantocat::internals::Triplets;
use pantocat::pantograph::Pantograph;
use std::f64::consts::PI;

/// The contact wire of en50318 (reference notes §2).
const RHO: f64 = 1.35;
const EI: f64 = 195.0;
const T: f64 = 20_000.0;
const L: f64 = 60.0;

/// One simply supported span meshed with elements of length `h`: w = 0 at both ends, θ free.
struct Beam {
    h: f64,
    elements: usize,
    /// Global DOF (2 per node: w, θ) → free DOF.
    map: Vec<Option<usize>>,
    n: usize,
    mass: Triplets,
    stiffness: Triplets,
}

impl Beam {
    fn new(h: f64) -> Beam {
        let elements = (L / h).round() as usize;
        assert!((elements as f64 * h - L).abs() < 1e-9);
        let nodes = elements + 1;
        let mut map = vec![None; 2 * nodes];
        let mut n = 0;
        for (g, slot) in map.iter_mut().enumerate() {
            let node = g / 2;
            let is_w = g % 2 == 0;
            if !(is_w && (node == 0 || node == elements)) {
                *slot = Some(n);
                n += 1;
            }
        }
        let ke = beam_stiffness(EI, T, h);
        let me = beam_mass(RHO, h);
        let mut mass = Triplets::new(n);
        let mut stiffness = Triplets::new(n);
        for e in 0..elements {
            let dofs: Vec<Option<usize>> = (0..4).map(|a| map[2 * e + a]).collect();
            for a in 0..4 {
                let Some(da) = dofs[a] else { continue };
                for b in 0..4 {
                    let Some(db) = dofs[b] else { continue };
                    if db >= da {
                        stiffness.add_sym(da, db, ke[a][b]);
                        mass.add_sym(da, db, me[a][b]);
                    }
                }
            }
        }
        Beam {
            h,
            elements,
            map,
            n,
            mass,
            stiffness,
        }
    }

    fn dense(&self, t: &Triplets) -> DMatrix<f64> {
        let mut m = DMatrix::zeros(self.n, self.n);
        for e in &t.entries {
            m[(e.row as usize, e.col as usize)] += e.val;
        }
        m
    }

    /// Generalised eigenvalues ω² of K φ = ω² M φ, ascending: with M = L Lᵀ, the eigenvalues
    /// of the symmetric L⁻¹ K L⁻ᵀ.
    fn eigenvalues(&self) -> Vec<f64> {
        let k = self.dense(&self.stiffness);
        let m = self.dense(&self.mass);
        let chol = m
            .cholesky()
            .expect("the consistent mass is positive definite");
        let l = chol.l();
        let x = l.solve_lower_triangular(&k).expect("L is regular"); // L⁻¹K
        let a = l
            .solve_lower_triangular(&x.transpose())
            .expect("L is regular"); // L⁻¹ K L⁻ᵀ
        let a = (&a + a.transpose()) * 0.5;
        let mut w: Vec<f64> = a.symmetric_eigenvalues().iter().copied().collect();
        w.sort_by(|p, q| p.partial_cmp(q).unwrap());
        w
    }

    /// The Hermite load vector of a unit force at `x` in free DOFs (fixed DOFs weight 0).
    fn point_load(&self, x: f64) -> Load4 {
        let e = ((x / self.h).floor() as usize).min(self.elements - 1);
        let xi = ((x - e as f64 * self.h) / self.h).clamp(0.0, 1.0);
        let nv = hermite(xi, self.h);
        let mut load = Load4::default();
        for (a, &na) in nv.iter().enumerate() {
            if let Some(d) = self.map[2 * e + a] {
                load.dofs[a] = d;
                load.vals[a] = na;
            }
        }
        load
    }
}

/// ω_n² of the simply supported tensioned Euler–Bernoulli beam.
fn omega2_exact(n: usize) -> f64 {
    let k = n as f64 * PI / L;
    k.powi(4) * EI / RHO + k * k * T / RHO
}

/// Relative errors of the first `modes` natural frequencies (ω, not ω²).
fn frequency_errors(h: f64, modes: usize) -> Vec<f64> {
    let w2 = Beam::new(h).eigenvalues();
    (1..=modes)
        .map(|n| (w2[n - 1].sqrt() - omega2_exact(n).sqrt()).abs() / omega2_exact(n).sqrt())
        .collect()
}

#[test]
fn tensioned_beam_natural_frequencies_match_closed_form() {
    let fine = frequency_errors(0.25, 5);
    let coarse = frequency_errors(1.0, 5);
    for n in 1..=5 {
        println!(
            "mode {n}: exact {:.6} Hz, error h=0.25 m {:.3e}, h=1 m {:.3e}",
            omega2_exact(n).sqrt() / (2.0 * PI),
            fine[n - 1],
            coarse[n - 1]
        );
        assert!(
            fine[n - 1] < 5e-3,
            "mode {n}: error {:.3e} at h = 0.25 m",
            fine[n - 1]
        );
    }
    // convergence: the coarse mesh must be measurably worse (the check can fail)
    let worst_fine = fine.iter().copied().fold(0.0, f64::max);
    let worst_coarse = coarse.iter().copied().fold(0.0, f64::max);
    assert!(
        worst_coarse > worst_fine,
        "no convergence: h=1 m {worst_coarse:.3e} vs h=0.25 m {worst_fine:.3e}"
    );
    assert!(fine[4] < coarse[4], "mode 5 does not converge");
}

/// Frýba's series for a constant force F moving at v over the undamped simply supported beam,
/// zero initial state, while the force is on the span.
fn fryba(x: f64, t: f64, f: f64, v: f64, terms: usize) -> f64 {
    (1..=terms)
        .map(|n| {
            let w = omega2_exact(n).sqrt();
            let om = n as f64 * PI * v / L;
            2.0 * f / (RHO * L)
                * (n as f64 * PI * x / L).sin()
                * ((om * t).sin() - om / w * (w * t).sin())
                / (w * w - om * om)
        })
        .sum()
}

#[test]
fn moving_constant_force_matches_fryba() {
    let beam = Beam::new(0.25);
    let v = 300.0 / 3.6;
    let f = 120.0;
    let dt = 0.5e-3;
    let coeffs = Coefficients::new(dt, 0.0, 0.25, 0.5);
    let no_damping = MassDamping::none(beam.n);
    let mut stepper = Stepper::new(&beam.mass, &no_damping, 0.0, &beam.stiffness, coeffs, 1)
        .expect("K_eff is positive definite");
    // midspan node: its w DOF (2 per node, w first)
    let mid = beam.map[2 * (beam.elements / 2)].expect("midspan w is free");
    assert!((beam.elements / 2) as f64 * beam.h == L / 2.0);
    let steps = (L / (v * dt) - 1e-9).floor() as usize;
    let mut max_diff: f64 = 0.0;
    let mut peak: f64 = 0.0;
    for s in 1..=steps {
        let t = s as f64 * dt;
        let load = beam.point_load(v * t);
        stepper.predict(&[load]);
        stepper.update_with(&[(f, 0)], &[]);
        let exact = fryba(L / 2.0, t, f, v, 200);
        max_diff = max_diff.max((stepper.displacement()[mid] - exact).abs());
        peak = peak.max(exact.abs());
    }
    let err = max_diff / peak;
    println!(
        "Frýba: peak midspan deflection {:.3} mm (static FL/4T = {:.3} mm), max |FE − series| = {:.4} mm = {:.3} % of the peak",
        peak * 1e3,
        f * L / (4.0 * T) * 1e3,
        max_diff * 1e3,
        err * 100.0
    );
    assert!(peak > f * L / (4.0 * T), "a moving force amplifies");
    assert!(err < 0.01, "FE vs Frýba: {:.3} % of the peak", err * 100.0);
}

/// The curvature w'' of Frýba's series at x, t: its terms −k²·sin(kx)·A_n(t), and the tail
/// beyond `terms` in its quasi-static form (the terms tend to −2F·sin²(kx)/(L(k²EI + T)),
/// whose mean sin² is ½): −F/(π√(EI·T))·(π/2 − atan(k_N·λ)).
fn fryba_curvature(x: f64, t: f64, f: f64, v: f64, terms: usize) -> f64 {
    let series: f64 = (1..=terms)
        .map(|n| {
            let w = omega2_exact(n).sqrt();
            let k = n as f64 * PI / L;
            let om = k * v;
            -k * k * 2.0 * f / (RHO * L) * (k * x).sin() * ((om * t).sin() - om / w * (w * t).sin())
                / (w * w - om * om)
        })
        .sum();
    let k_n = terms as f64 * PI / L;
    series - f / (PI * (EI * T).sqrt()) * (PI / 2.0 - (k_n * (EI / T).sqrt()).atan())
}

/// The curvature under a constant force moving at 300 km/h over the simply supported contact
/// wire, recovered from the elements (the moving kink taken out of the end values and nodal
/// accelerations, the rest from the exact tensioned-beam solution, the kink's curvature added
/// back: what the stresses do), against Frýba's series (40 000 terms and the tail), over the
/// middle 40 m of the span: within 3 % on average and 5 % rms at h = 0.25 m and dt = 0.5 ms,
/// where the cubic's own curvature is 20 % low (its κ'' of a 0.25 m element cannot hold a
/// kink of λ_v = 0.14 m). The series' steady part is the closed form −F/(2√(EI·(T − ρv²))).
#[test]
fn curvature_under_a_moving_force_matches_fryba() {
    use pantocat::catenary::bending::{Bending, MovingKink};
    use pantocat::catenary::element::hermite_curvature;
    let beam = Beam::new(0.25);
    let h = beam.h;
    let (v, f, dt) = (300.0 / 3.6, 120.0, 0.5e-3);
    let bending = Bending::new(EI, T, RHO, h);
    let kink = MovingKink::new(&bending, v);
    let coeffs = Coefficients::new(dt, 0.0, 0.25, 0.5);
    let mut stepper = Stepper::new(
        &beam.mass,
        &MassDamping::none(beam.n),
        0.0,
        &beam.stiffness,
        coeffs,
        1,
    )
    .expect("K_eff is positive definite");
    let values =
        |v: &[f64], e: usize| [0, 1, 2, 3].map(|a| beam.map[2 * e + a].map_or(0.0, |d| v[d]));
    let steps = (L / (v * dt) - 1e-9).floor() as usize;
    let (mut bias, mut sq, mut cubic, mut n) = (0.0, 0.0, 0.0, 0usize);
    for s in 1..=steps {
        let t = s as f64 * dt;
        let x = v * t;
        stepper.predict(&[beam.point_load(x)]);
        stepper.update_with(&[(f, 0)], &[]);
        if s % 10 != 0 || !(10.0..=50.0).contains(&x) {
            continue;
        }
        let e = ((x / h).floor() as usize).min(beam.elements - 1);
        let sc = x - e as f64 * h;
        let (ue, ae) = (
            values(stepper.displacement(), e),
            values(stepper.acceleration(), e),
        );
        let (gu, ga) = kink.on_element(e as f64 * h, h, x);
        let rest = [0, 1, 2, 3].map(|k| ue[k] - f * gu[k]);
        let rest_a = [0, 1, 2, 3].map(|k| ae[k] - f * ga[k]);
        let got = bending.curvature(sc, &rest, &rest_a, 0.0) + f * kink.at(0.0)[2];
        let herm: f64 = (0..4)
            .map(|k| hermite_curvature(sc / h, h)[k] * ue[k])
            .sum();
        let exact = fryba_curvature(x, t, f, v, 40_000);
        bias += got / exact - 1.0;
        sq += (got / exact - 1.0).powi(2);
        cubic += herm / exact - 1.0;
        n += 1;
    }
    let (bias, rms, cubic) = (bias / n as f64, (sq / n as f64).sqrt(), cubic / n as f64);
    let steady = -f / (2.0 * (EI * kink.tension_n).sqrt());
    println!(
        "curvature under the moving force, {n} samples: recovered {:+.2} % on average, {:.2} % rms; the cubic's {:+.2} %; steady closed form {steady:.5} 1/m",
        100.0 * bias,
        100.0 * rms,
        100.0 * cubic
    );
    assert!(
        bias.abs() < 0.03 && rms < 0.05,
        "recovered: {bias:+.4} mean, {rms:.4} rms"
    );
    assert!(
        cubic < -0.15,
        "the cubic's curvature is not low: {cubic:+.4}"
    );
}

/// Determinant of a 3×3 matrix by cofactors.
fn det3(a: &[[f64; 3]; 3]) -> f64 {
    a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
        - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
        + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
}

#[test]
fn three_mass_pantograph_frequencies_match_characteristic_equation() {
    let case = common::builtin("zhou-zhang-2011");
    let pan = Pantograph::new(&case, &case.pantographs[0]);
    let got = pan.natural_frequencies_hz();

    // Eq. (5) with the published DSA380 numbers (reference notes §4): k1 between m1 and m2,
    // k2 between m2 and m3, k3 from m3 to the ground.
    let (m1, m2, m3) = (7.12, 6.0, 5.8);
    let (k1, k2, k3) = (9430.0, 14100.0, 0.1);
    let m = [m1, m2, m3];
    let k = [[k1, -k1, 0.0], [-k1, k1 + k2, -k2], [0.0, -k2, k2 + k3]];
    let d = |lambda: f64| {
        let mut a = k;
        for i in 0..3 {
            a[i][i] -= lambda * m[i];
        }
        det3(&a)
    };
    // all ω² lie in (0, λ_max] with λ_max the Gershgorin bound of M⁻¹K
    let upper = (0..3)
        .map(|i| k[i].iter().map(|v| v.abs()).sum::<f64>() / m[i])
        .fold(0.0, f64::max)
        * 1.01;
    let lower = 1e-9;
    let grid = 4000;
    let at = |i: usize| lower * (upper / lower).powf(i as f64 / grid as f64);
    let mut roots = Vec::new();
    for i in 0..grid {
        let (mut a, mut b) = (at(i), at(i + 1));
        let (fa, fb) = (d(a), d(b));
        if fa == 0.0 {
            roots.push(a);
            continue;
        }
        if fa.signum() == fb.signum() {
            continue;
        }
        for _ in 0..200 {
            let c = 0.5 * (a + b);
            if d(c).signum() == d(a).signum() {
                a = c;
            } else {
                b = c;
            }
        }
        roots.push(0.5 * (a + b));
    }
    assert_eq!(roots.len(), 3, "ω² roots found: {roots:?}");
    let expected: Vec<f64> = roots.iter().map(|l| l.sqrt() / (2.0 * PI)).collect();
    assert_eq!(got.len(), 3);
    for (g, e) in got.iter().zip(&expected) {
        println!(
            "DSA380: {g:.9} Hz vs det root {e:.9} Hz, rel {:.2e}",
            common::rel(*g, *e)
        );
        assert!(common::rel(*g, *e) < 1e-6, "{g} Hz vs {e} Hz");
    }
}
