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
/// tracker gives, over steps at several head positions (the ends and two heads in one
/// element included), with displacements, accelerations and forces of both signs.
#[test]
fn lanes_are_each_lanes_own() {
    const K: usize = 3;
    let (case, _) = Case::load("en50318").expect("case");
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
    let (mut u, mut a) = (vec![0.0; n * K], vec![0.0; n * K]);
    for x in [0.0, 0.3 * line, 0.3 * line + 7.0, 120.1, line] {
        for (v, s) in u.iter_mut().zip(a.iter_mut()) {
            *v = 0.1 * rnd();
            *s = 40.0 * rnd();
        }
        let heads = [(x, x < line), (x - 0.05, x - 0.05 > 0.0)];
        let forces: Vec<[f64; 2]> = (0..K)
            .map(|_| [200.0 * (rnd() + 0.5), 150.0 * rnd()])
            .collect();
        for (l, s) in alone.iter_mut().enumerate() {
            let lane = |v: &[f64]| (0..n).map(|d| [v[d * K + l]]).collect::<Vec<[f64; 1]>>();
            s.update::<1>(cat, &lane(&u), &lane(&a), &heads, |i| [forces[l][i]]);
        }
        let (ru, ra) = (u.as_chunks::<K>().0, a.as_chunks::<K>().0);
        lanes.update::<K>(cat, ru, ra, &heads, |i| {
            std::array::from_fn(|l| forces[l][i])
        });
    }
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    for (l, s) in alone.iter().enumerate() {
        let mut given = Stresses::new(&case, cat);
        lanes.give_back(l, &mut given);
        for w in 0..2 {
            assert_eq!(bits(&s.kappa_max[w]), bits(&given.kappa_max[w]), "lane {l}");
            assert_eq!(bits(&s.kappa_min[w]), bits(&given.kappa_min[w]), "lane {l}");
        }
        assert_eq!(bits(&s.contact_max), bits(&given.contact_max), "lane {l}");
        assert_eq!(
            bits(&s.contact_min_at_m),
            bits(&given.contact_min_at_m),
            "lane {l}"
        );
        let moved = s.kappa_max[0]
            .iter()
            .zip(&s.wires[0].nodes)
            .filter(|(k, n)| **k > n.kappa_static)
            .count();
        assert!(moved > 100, "lane {l}: {moved} sections moved");
    }
}
