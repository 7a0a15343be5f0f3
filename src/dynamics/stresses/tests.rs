//! Tests of the stress sections and their lanes.

use super::*;
use crate::case::GRAVITY;
use crate::catenary::bending::Bending;

fn wire(ei: f64, a: f64, strand: Option<f64>) -> Wire {
    Wire {
        linear_density_kg_per_m: 1.0,
        bending_stiffness_nm2: ei,
        tension_n: 16_000.0,
        cross_section_m2: a,
        strand_diameter_m: strand,
    }
}

/// A stranded wire whose effective EI is the solid bar's (E·A²/4π): its strands of 2.8 mm
/// bend each on its own, σ_b = E·κ·d/2, the solid bar's E·κ·D/2 scaled by d/D.
#[test]
fn stranded_wire_bends_as_its_strands() {
    let (d, e, a) = (2.8e-3, 110e9, 120e-6);
    let pi = std::f64::consts::PI;
    let ei = e * a * a / (4.0 * pi);
    let s = WireStress::of(&wire(ei, a, Some(d)));
    let solid = WireStress::of(&wire(ei, a, None));
    assert!((s.axial_pa - 16_000.0 / a).abs() < 1e-6 * s.axial_pa);
    let kappa = 2e-3;
    let sigma = s.at(kappa) - s.axial_pa;
    let want = e * kappa * d / 2.0;
    assert!((sigma - want).abs() < 1e-6 * want, "{sigma} vs {want}");
    let big_d = 2.0 * (a / pi).sqrt();
    let ratio = s.bending_pa_per_curvature / solid.bending_pa_per_curvature;
    assert!((ratio - d / big_d).abs() < 1e-12, "{ratio}");
}

/// A solid round bar of diameter D: σ_b = E·κ·D/2, for either sign of κ.
#[test]
fn solid_wire_is_a_round_bar() {
    let (dd, e): (f64, f64) = (12e-3, 120e9);
    let pi = std::f64::consts::PI;
    let ei = e * pi * dd.powi(4) / 64.0;
    let a = pi * dd * dd / 4.0;
    let s = WireStress::of(&wire(ei, a, None));
    for kappa in [1.5e-3, -1.5e-3] {
        let sigma = s.at(kappa) - s.axial_pa;
        let want = e * kappa.abs() * dd / 2.0;
        assert!((sigma - want).abs() < 1e-6 * want, "{sigma} vs {want}");
    }
}

/// A node's section reads the mean of its two elements' end curvatures: against
/// `Bending::curvature` of each element, for a random state.
#[test]
fn node_sections_are_the_elements_mean() {
    let (case, _) = Case::load("en50318").expect("case");
    let model = crate::dynamics::simulation::Model::build(&case).expect("model");
    let cat = &model.catenary;
    let st = Stresses::new(&case, cat);
    let mut seed: u64 = 99;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    let u: Vec<f64> = (0..cat.n_free).map(|_| 0.05 * rnd()).collect();
    let a: Vec<f64> = (0..cat.n_free).map(|_| 30.0 * rnd()).collect();
    let h = cat.element_length_m;
    let wires = [
        (&case.contact_wire, CW_W, CW_T),
        (&case.messenger_wire, MW_W, MW_T),
    ];
    let last = cat.n_nodes() - 1;
    for (w, (wire, lw, lt)) in wires.iter().enumerate() {
        let b = Bending::new(
            wire.bending_stiffness_nm2,
            wire.tension_n,
            wire.linear_density_kg_per_m,
            h,
        );
        let q = -wire.linear_density_kg_per_m * GRAVITY;
        let values = |e: usize, v: &[f64], add_static: bool| {
            [(e, *lw), (e, *lt), (e + 1, *lw), (e + 1, *lt)].map(|(n, l)| {
                cat.dof(n, l).map_or(0.0, |d| {
                    v[d] + if add_static { cat.static_u[d] } else { 0.0 }
                })
            })
        };
        for j in [0, 1, 20, 240, 241, last - 1, last] {
            let mut sides = Vec::new();
            if j > 0 {
                sides.push(b.curvature(h, &values(j - 1, &u, true), &values(j - 1, &a, false), q));
            }
            if j < last {
                sides.push(b.curvature(0.0, &values(j, &u, true), &values(j, &a, false), q));
            }
            let want = sides.iter().sum::<f64>() / sides.len() as f64;
            let (ur, ar) = (u.as_chunks::<1>().0, a.as_chunks::<1>().0);
            let got = st.wires[w].node_kappa::<1>(j, ur, ar)[0];
            // the two-wire form where the node allows it: the same curvature
            let d = st.stations.first_dof[j];
            if d != FIXED_DOF {
                let both = st.stations.kappa::<1>(
                    &ur[d as usize..],
                    &ar[d as usize..],
                    st.static_kappa[j],
                );
                assert!(
                    (both[w][0] - got).abs() < 1e-12 * got.abs().max(1e-3),
                    "node {j}: {both:?} vs {got}"
                );
            }
            assert!(
                (got - want).abs() < 1e-9 * want.abs().max(1e-3),
                "wire {w} node {j}: {got} vs {want}"
            );
        }
    }
}

/// K lanes updated at once and given back are, bit for bit, what each lane's own one-lane
/// tracker gives, over steps at several head positions (the ends, two heads in one element,
/// inside an overlap), with displacements, accelerations and forces of both signs on both
/// wires a head can touch: on en50318 and on a stitched line of three sections (its wires
/// out of running: the stitch wires and the overlaps' second wires).
#[test]
fn lanes_are_each_lanes_own() {
    const K: usize = 3;
    for name in ["en50318", "system25-overlaps"] {
        let (case, _) = Case::load(name).expect("case");
        let model = crate::dynamics::simulation::Model::build(&case).expect("model");
        let cat = &model.catenary;
        let n = cat.n_free;
        let mut alone: Vec<Stresses> = (0..K).map(|_| Stresses::new(&case, cat)).collect();
        let mut lanes = Stresses::interleave(&alone.iter().collect::<Vec<_>>());
        let mut seed: u64 = 12345;
        let mut rnd = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let line = case.line_length_m();
        let overlap = case
            .overlap_ranges_m()
            .first()
            .map_or(0.5 * line, |r| 0.5 * (r[0] + r[1]));
        let (mut u, mut a) = (vec![0.0; n * K], vec![0.0; n * K]);
        for x in [
            0.0,
            0.3 * line,
            0.3 * line + 7.0,
            120.1,
            overlap,
            overlap + 0.1,
            line,
        ] {
            for (v, s) in u.iter_mut().zip(a.iter_mut()) {
                *v = 0.1 * rnd();
                *s = 40.0 * rnd();
            }
            let heads = [(x, x < line), (x - 0.05, x - 0.05 > 0.0)];
            let forces: Vec<[[f64; 2]; 2]> = (0..K)
                .map(|_| {
                    [
                        [200.0 * (rnd() + 0.5), 150.0 * rnd()],
                        [100.0 * (rnd() + 0.5), 80.0 * rnd()],
                    ]
                })
                .collect();
            for (l, s) in alone.iter_mut().enumerate() {
                let lane = |v: &[f64]| (0..n).map(|d| [v[d * K + l]]).collect::<Vec<[f64; 1]>>();
                s.update::<1>(cat, &lane(&u), &lane(&a), &heads, |i| {
                    forces[l][i].map(|f| [f])
                });
            }
            let (ru, ra) = (u.as_chunks::<K>().0, a.as_chunks::<K>().0);
            lanes.update::<K>(cat, ru, ra, &heads, |i| {
                std::array::from_fn(|w| std::array::from_fn(|l| forces[l][i][w]))
            });
        }
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        for (l, s) in alone.iter().enumerate() {
            let mut given = Stresses::new(&case, cat);
            lanes.give_back(l, &mut given);
            for w in 0..2 {
                assert_eq!(
                    bits(&s.kappa_max[w]),
                    bits(&given.kappa_max[w]),
                    "{name} lane {l}"
                );
                assert_eq!(
                    bits(&s.kappa_min[w]),
                    bits(&given.kappa_min[w]),
                    "{name} lane {l}"
                );
            }
            assert_eq!(
                bits(&s.contact.max),
                bits(&given.contact.max),
                "{name} lane {l}"
            );
            assert_eq!(
                bits(&s.contact.min_at_m),
                bits(&given.contact.min_at_m),
                "{name} lane {l}"
            );
            assert_eq!(s.others.len(), given.others.len());
            for (o, g) in s.others.iter().zip(&given.others) {
                assert_eq!(bits(&o.kappa_max), bits(&g.kappa_max), "{name} lane {l}");
                assert_eq!(bits(&o.kappa_min), bits(&g.kappa_min), "{name} lane {l}");
                assert_eq!(
                    bits(&o.contact.max),
                    bits(&g.contact.max),
                    "{name} lane {l}"
                );
                assert_eq!(
                    bits(&o.contact.min),
                    bits(&g.contact.min),
                    "{name} lane {l}"
                );
            }
            let moved = s.kappa_max[0]
                .iter()
                .zip(&s.wires[0].nodes)
                .filter(|(k, n)| **k > n.kappa_static)
                .count();
            assert!(moved > 100, "{name} lane {l}: {moved} sections moved");
            if name != "en50318" {
                // the wires out of running were read (stitch wires, overlaps' second wires),
                // and the second contact wire's contact point inside the overlap
                let moved: usize = s
                    .others
                    .iter()
                    .map(|o| {
                        o.kappa_max
                            .iter()
                            .zip(&o.sections.nodes)
                            .filter(|(k, n)| **k > n.kappa_static)
                            .count()
                    })
                    .sum();
                assert!(
                    moved > 100,
                    "{name} lane {l}: {moved} sections out of running moved"
                );
                assert!(
                    s.others
                        .iter()
                        .any(|o| o.contact.max.iter().any(|c| c.is_finite())),
                    "{name} lane {l}: no contact point on a wire out of running"
                );
            }
        }
    }
}

/// In an overlap each contact wire's sections see the kink of its own share of the head's
/// force only: at the static state, a force on the wire in running (slot 0) moves that wire's
/// contact-point curvature and not the other's, a force on the second wire (slot 1) the
/// second wire's and not the running one's.
#[test]
fn each_wire_of_an_overlap_feels_its_own_share() {
    let (case, _) = Case::load("system25-overlaps").expect("case");
    let model = crate::dynamics::simulation::Model::build(&case).expect("model");
    let cat = &model.catenary;
    let r = case.overlap_ranges_m()[0];
    let x = 0.5 * (r[0] + r[1]) + 0.1;
    let wires = cat.contact_wires_at(x);
    assert!(wires[1] != usize::MAX, "two contact wires at {x} m");
    let zero = vec![[0.0]; cat.n_free];
    // (running wire's contact-point extremes, the second wire's) after one step
    let contact = |forces: [f64; 2]| {
        let mut s = Stresses::new(&case, cat);
        s.update::<1>(cat, &zero, &zero, &[(x, true)], |_| forces.map(|f| [f]));
        let second = s
            .others
            .iter()
            .find(|o| o.index == wires[1])
            .expect("the second wire is out of running");
        let finite = |v: &[f64]| {
            v.iter()
                .copied()
                .filter(|c| c.is_finite())
                .collect::<Vec<_>>()
        };
        (
            [finite(&s.contact.max), finite(&s.contact.min)],
            [finite(&second.contact.max), finite(&second.contact.min)],
        )
    };
    let none = contact([0.0, 0.0]);
    let on_running = contact([150.0, 0.0]);
    let on_second = contact([0.0, 150.0]);
    assert_eq!(none.0[0].len(), 1, "one span's contact point");
    assert_eq!(
        none.1[0].len(),
        1,
        "one span's contact point on the second wire"
    );
    assert_ne!(on_running.0, none.0, "the running wire feels its force");
    assert_eq!(
        on_running.1, none.1,
        "the second wire does not feel the running wire's"
    );
    assert_eq!(
        on_second.0, none.0,
        "the running wire does not feel the second wire's"
    );
    assert_ne!(on_second.1, none.1, "the second wire feels its force");
    // alike wires at the static state: the same kink for the same force
    let kink = |c: &[Vec<f64>; 2], n: &[Vec<f64>; 2]| c[1][0] - n[1][0];
    let (k0, k1) = (kink(&on_running.0, &none.0), kink(&on_second.1, &none.1));
    assert!(
        k0 < 0.0 && (k0 - k1).abs() < 1e-9 * k0.abs(),
        "{k0} vs {k1}"
    );
}
