//! The elasticity (`catenary::elasticity`, `pantocat elasticity`; issue 25 §3) against closed
//! forms: one span whose wires are anchored (pinned) at both ends and joined by one dropper.
//!
//! A tensioned beam (EI, T) simply supported on [0, L] has the static Green's function
//! `G(x, ξ) = [x(L − ξ)/L − λ·sinh(x/λ)·sinh((L − ξ)/λ)/sinh(L/λ)] / T` for x ≤ ξ, λ = √(EI/T)
//! (the sine series of 1/(EI k⁴ + T k²) = (1/T)[1/k² − 1/(k² + 1/λ²)]; EI → 0: the string's
//! x(L − ξ)/(T L)). A dropper of stiffness k at d joins the contact wire to the messenger,
//! so a unit force at x on the contact wire lifts it by
//! `e(x) = G_c(x, x) − G_c(x, d)² / (1/k + G_c(d, d) + G_m(d, d))`.

use crate::common::{json_of, ok, pantocat, tmp_path};
use pantocat::case::Case;
use pantocat::catenary::Catenary;
use pantocat::catenary::elasticity::{self, Stretch};

const L: f64 = 60.0;
const T_CW: f64 = 20_000.0;
const T_MW: f64 = 16_000.0;

/// One 60 m span, element `h`, wires of bending stiffness `ei_cw`, `ei_mw`, one dropper of
/// stiffness `k` at `d`.
fn one_span(h: f64, ei_cw: f64, ei_mw: f64, d: f64, k: f64) -> String {
    format!(
        r#"name = "one-span"
[line]
spans = 1
span_length_m = {L}
encumbrance_m = 1.2
contact_wire_height_m = 5.3
element_length_m = {h}
dropper_positions_m = [{d}]
[contact_wire]
linear_density_kg_per_m = 1.35
bending_stiffness_nm2 = {ei_cw}
tension_n = {T_CW}
cross_section_m2 = 150e-6
[messenger_wire]
linear_density_kg_per_m = 1.07
bending_stiffness_nm2 = {ei_mw}
tension_n = {T_MW}
cross_section_m2 = 120e-6
[droppers]
stiffness_n_per_m = {k}
[supports]
messenger_stiffness_n_per_m = 50000.0
steady_arm_stiffness_n_per_m = 300.0
[damping]
kind = "rayleigh"
alpha_per_s = 0.0125
beta_s = 0.0001
[[pantograph]]
name = "p"
static_force_n = 120.0
[[pantograph.stages]]
name = "head"
mass_kg = 7.2
stiffness_n_per_m = 4200.0
damping_ns_per_m = 10.0
[run]
speed_kmh = 100.0
# a line of one span needs its run's end (issue 24): inside the anchored span
end_m = 60.0
analysis_window_m = [10.0, 60.0]
"#
    )
}

/// The simply supported tensioned beam's Green's function (m/N); `ei = 0` is the string.
fn green(x: f64, xi: f64, t: f64, ei: f64) -> f64 {
    let (x, xi) = if x <= xi { (x, xi) } else { (xi, x) };
    let string = x * (L - xi) / L;
    if ei == 0.0 {
        return string / t;
    }
    let lam = (ei / t).sqrt();
    // λ sinh(a) sinh(b) / sinh(c), c = a + b + (xi − x)/λ, in exponentials that do not overflow
    let (a, b, c) = (x / lam, (L - xi) / lam, L / lam);
    let bending = lam
        * 0.5
        * ((a + b - c).exp() - (a - b - c).exp() - (-a + b - c).exp() + (-a - b - c).exp())
        / (1.0 - (-2.0 * c).exp());
    (string - bending) / t
}

/// The closed form of the module doc (m/N).
fn coupled(x: f64, ei_cw: f64, ei_mw: f64, d: f64, k: f64) -> f64 {
    let g = green(x, d, T_CW, ei_cw);
    green(x, x, T_CW, ei_cw)
        - g * g / (1.0 / k + green(d, d, T_CW, ei_cw) + green(d, d, T_MW, ei_mw))
}

/// The profile of the whole span every 2.5 m (mm/N), interior points only.
fn profile(text: &str) -> Vec<(f64, f64)> {
    let case = Case::from_toml(text).unwrap();
    let cat = Catenary::build(&case).unwrap();
    let stretch = Stretch::between(&cat, 0.0, L).unwrap();
    assert_eq!(stretch.span, Some(1));
    elasticity::profile(&cat, stretch, 2.5, "step", 120.0)
        .unwrap()
        .points
        .iter()
        .filter(|p| p.x_m > 0.0 && p.x_m < L)
        .map(|p| (p.x_m, p.elasticity_mm_per_n))
        .collect()
}

/// A string pinned at both ends: e(x) = x(L − x)/(T·L). (EI 1e-6 N m²; the one dropper, of
/// the smallest stiffness allowed, one element from an anchor, changes e by < 1e-4.) The
/// Hermite element cannot hold the string's kink under the force, so the model is below the
/// closed form by O(h): within 1 % at h = 0.25 m, and half as far at h/2.
#[test]
fn a_pinned_string_has_x_times_l_minus_x_over_t_l() {
    let error = |h: f64| -> Vec<(f64, f64)> {
        profile(&one_span(h, 1e-6, 1e-6, h, 100.0))
            .into_iter()
            .map(|(x, e)| {
                let exact = 1e3 * x * (L - x) / (T_CW * L);
                (x, (e - exact) / exact)
            })
            .collect()
    };
    let (coarse, fine) = (error(0.25), error(0.125));
    assert_eq!(coarse.len(), 23);
    for &(x, r) in &coarse {
        assert!(
            r.abs() < 0.01,
            "x = {x} m: {:.3} % from the string",
            100.0 * r
        );
    }
    let mid = |v: &[(f64, f64)]| v.iter().find(|p| p.0 == 30.0).unwrap().1;
    let ratio = mid(&fine) / mid(&coarse);
    assert!(
        (0.4..0.6).contains(&ratio),
        "halving h moves the mid-span error by {ratio}: {} → {}",
        mid(&coarse),
        mid(&fine)
    );
}

/// Tensioned beams (the EN 50318 wires' EI) joined by a stiff dropper at mid-span: the
/// coupled closed form within 0.2 % everywhere, where the dropper takes 40 % off the
/// uncoupled beam's mid-span value (so the coupling is what is checked).
#[test]
fn tensioned_beams_joined_by_a_dropper_match_the_closed_form() {
    let (ei_cw, ei_mw, d, k) = (195.0, 131.7, 30.0, 1e4);
    let got = profile(&one_span(0.25, ei_cw, ei_mw, d, k));
    for &(x, e) in &got {
        let exact = 1e3 * coupled(x, ei_cw, ei_mw, d, k);
        assert!(
            ((e - exact) / exact).abs() < 2e-3,
            "x = {x} m: {e} mm/N against {exact}"
        );
    }
    let alone = green(30.0, 30.0, T_CW, ei_cw);
    assert!(coupled(30.0, ei_cw, ei_mw, d, k) < 0.6 * alone);
}

/// The central span of en50318 (span 5 of 10, far from the anchors) is mirror-symmetric
/// about its middle, as its droppers are.
#[test]
fn en50318s_central_span_is_symmetric() {
    let (case, _) = Case::load("en50318").unwrap();
    let cat = Catenary::build(&case).unwrap();
    let s = Stretch::central(&cat);
    assert_eq!((s.from_m, s.to_m, s.span), (240.0, 300.0, Some(5)));
    let p = elasticity::profile(&cat, s, 0.5, "step", 120.0).unwrap();
    let n = p.points.len();
    assert_eq!(n, 121);
    for i in 0..n {
        let (a, b) = (p.points[i], p.points[n - 1 - i]);
        assert!((a.x_m - 240.0 - (300.0 - b.x_m)).abs() < 1e-9);
        let r = (a.elasticity_mm_per_n - b.elasticity_mm_per_n).abs() / a.elasticity_mm_per_n;
        assert!(r < 1e-6, "x = {} m against {} m: {r}", a.x_m, b.x_m);
    }
    // the summary's uniformity is its definition of the profile's own extremes
    let e: Vec<f64> = p.points.iter().map(|q| q.elasticity_mm_per_n).collect();
    let (max, min) = (
        e.iter().copied().fold(f64::MIN, f64::max),
        e.iter().copied().fold(f64::MAX, f64::min),
    );
    assert!((p.summary.uniformity - (max - min) / (max + min)).abs() < 1e-12);
    assert_eq!(p.summary.at_supports.len(), 2);
    assert_eq!(p.summary.at_mid_spans[0].x_m, 270.0);
}

/// The command on a case file: the JSON's profile is the string's closed form, the CSV has
/// every point, the SVG parses; the support and mid-span values are printed.
#[test]
fn the_command_writes_the_profile_as_json_csv_and_svg() {
    let case = tmp_path("elasticity-string.toml");
    std::fs::write(&case, one_span(0.25, 1e-6, 1e-6, 0.25, 100.0)).unwrap();
    let (json, csv, svg) = (
        tmp_path("elasticity.json"),
        tmp_path("elasticity.csv"),
        tmp_path("elasticity.svg"),
    );
    let out = pantocat(&[
        "elasticity",
        case.to_str().unwrap(),
        "--step",
        "1",
        "--json",
        json.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    ok("elasticity", &out);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("span 1 (0 m → 60 m), 61 points every 1 m"),
        "{text}"
    );
    assert!(text.contains("mid-span"), "{text}");
    let doc = json_of(&json);
    assert_eq!(doc["force_n"], 1.0);
    let points = doc["points"].as_array().unwrap();
    assert_eq!(points.len(), 61);
    // The cubic element cannot hold the string's kink at the force: a conforming element is
    // stiffer, so e is below the closed form, by at most the energy of the best C¹ cubic that
    // matches the string everywhere but the two elements at the force (slope averaged at the
    // kink F/T, each element's slope error a quadratic of least square): F·h/(16·T) at every
    // point, for a force on a node. 3 % above that for the dropper next to the anchor.
    let h = 0.25;
    let bound = 1e3 * h / (16.0 * T_CW);
    for p in points {
        let x = p["x_m"].as_f64().unwrap();
        let e = p["elasticity_mm_per_n"].as_f64().unwrap();
        let exact = 1e3 * x * (L - x) / (T_CW * L);
        if x == 0.0 || x == L {
            assert_eq!(e, 0.0, "the anchors hold the wire");
            continue;
        }
        let below = exact - e;
        assert!(
            below > 0.0 && below <= 1.03 * bound,
            "x = {x}: {e} mm/N is {below} below {exact}, the bound is {bound}"
        );
    }
    let s = &doc["summary"];
    let exact_mid = 1e3 * L / (4.0 * T_CW);
    let mid = s["at_mid_spans"][0]["elasticity_mm_per_n"]
        .as_f64()
        .unwrap();
    assert!((mid - exact_mid).abs() < 0.01 * exact_mid);
    assert_eq!(s["max_at_m"], 30.0);
    assert_eq!(s["min_mm_per_n"], 0.0, "the anchors hold the wire");
    let lines = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(lines.lines().next(), Some("x_m,elasticity_mm_per_n"));
    assert_eq!(lines.lines().count(), 62);
    let svg_text = std::fs::read_to_string(&svg).unwrap();
    roxmltree::Document::parse(&svg_text).expect("well-formed SVG");
    assert!(svg_text.contains("e_max"));
    for f in [&case, &json, &csv, &svg] {
        let _ = std::fs::remove_file(f);
    }
}

/// Bad stretches and steps: exit 2 naming the flag, nothing written.
#[test]
fn bad_stretches_are_refused_naming_the_flag() {
    let json = tmp_path("elasticity-bad.json");
    let j = json.to_str().unwrap();
    for (args, flag) in [
        (&["--span", "0"][..], "--span"),
        (&["--span", "11"], "--span"),
        (&["--from", "300", "--to", "200"], "--from/--to"),
        (&["--from", "-5", "--to", "10"], "--from"),
        (&["--from", "10", "--to", "700"], "--to"),
        (&["--step", "0"], "--step"),
        (&["--step", "-1"], "--step"),
        (&["--step", "1e-9"], "--step"),
        (&["--step", "nan"], "--step"),
        (&["--from", "10"], "--to"),
        (&["--span", "2", "--from", "0", "--to", "3"], "--span"),
    ] {
        let mut a = vec!["elasticity", "en50318", "--json", j];
        a.extend_from_slice(args);
        let out = pantocat(&a);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(flag), "{args:?} should name {flag}: {err}");
        assert!(!json.exists(), "{args:?} left {json:?}");
    }
}

/// Across an overlap the head presses on whichever wires it reaches: against an independent
/// computation of the same contact problem (the compliances from faer's sparse Cholesky of the
/// static stiffness, AMD order, and the head's rise found by minimising the wires' static
/// energy ½FᵀEF + hᵀF over the force shares F_a + F_b = P, F ≥ 0, by golden section), every
/// 2 m over the overlap of a three-section line; where both wires are at working height
/// alike wires act in parallel (e about half of one wire's); one wire's e outside the overlap
/// is `Elasticity::at` exactly, whatever the force; and the profile is continuous where the
/// raised wire comes down to the head.
#[test]
fn an_overlap_is_two_wires_under_the_head() {
    use faer::linalg::solvers::Solve;
    use faer::sparse::{SparseColMat, Triplet};
    use pantocat::catenary::elasticity::Elasticity;
    let case = crate::overlap::three_sections();
    let cat = Catenary::build(&case).expect("catenary");
    let p = case.pantographs[0].static_force_n;
    let [a, b] = case.overlap_ranges_m()[0];
    // the static stiffness's upper triangle, factored by faer (its own ordering)
    let upper: Vec<Triplet<u32, u32, f64>> = cat
        .stiffness
        .entries
        .iter()
        .filter(|e| e.row <= e.col)
        .map(|e| Triplet::new(e.row, e.col, e.val))
        .collect();
    let n_free = cat.n_free;
    let k = SparseColMat::<u32, f64>::try_new_from_triplets(n_free, n_free, &upper).expect("K");
    let llt = k
        .sp_cholesky(faer::Side::Upper)
        .expect("K is positive definite");
    let column = |w: usize, x: f64| {
        let (d, n) = cat.contact_interpolation_on(w, x);
        let mut z = vec![0.0; n_free];
        for i in 0..4 {
            z[d[i]] += n[i];
        }
        llt.solve_in_place(faer::MatMut::from_column_major_slice_mut(&mut z, n_free, 1));
        (d, n, z)
    };
    let mut e = Elasticity::new(&cat).expect("factor");
    let mut x = a;
    let (mut both, mut changes, mut previous) = (0, 0, None::<(f64, bool)>);
    while x <= b + 1e-9 {
        let wires = cat.contact_wires_at(x);
        let got = e.under_head(x, p);
        if wires[1] == usize::MAX {
            assert_eq!(got.to_bits(), e.at(x).to_bits(), "one wire at {x} m");
        } else {
            let (da, na, za) = column(wires[0], x);
            let (db, nb, zb) = column(wires[1], x);
            let dot =
                |d: [usize; 4], n: [f64; 4], z: &[f64]| (0..4).map(|i| n[i] * z[d[i]]).sum::<f64>();
            let (eaa, ebb, eab) = (dot(da, na, &za), dot(db, nb, &zb), dot(db, nb, &za));
            let h = [
                cat.static_contact_wire_on(wires[0], x),
                cat.static_contact_wire_on(wires[1], x),
            ];
            // the static energy of the wires under the shares (F_a, P − F_a)
            let energy = |fa: f64| {
                let fb = p - fa;
                0.5 * (eaa * fa * fa + 2.0 * eab * fa * fb + ebb * fb * fb) + h[0] * fa + h[1] * fb
            };
            let (mut lo, mut hi) = (0.0, p);
            let g = 0.5 * (5f64.sqrt() - 1.0);
            for _ in 0..200 {
                let (m1, m2) = (hi - g * (hi - lo), lo + g * (hi - lo));
                if energy(m1) < energy(m2) {
                    hi = m2;
                } else {
                    lo = m1;
                }
            }
            let fa = 0.5 * (lo + hi);
            let fb = p - fa;
            // the head is at the height of a wire it presses (the one carrying more)
            let y = if fa >= fb {
                h[0] + eaa * fa + eab * fb
            } else {
                h[1] + eab * fa + ebb * fb
            };
            let want = (y - h[0].min(h[1])) / p;
            assert!(
                (got - want).abs() < 1e-6 * want,
                "{x} m: {got} against {want} m/N (F_a {fa:.2} N of {p} N)"
            );
            if (h[0] - h[1]).abs() < 1e-3 {
                // both at working height: two alike wires in parallel, 1/e ≈ 1/e_aa + 1/e_bb
                both += 1;
                let parallel = (eaa * ebb - eab * eab) / (eaa + ebb - 2.0 * eab);
                let ratio = got / eaa.max(ebb);
                assert!(
                    (0.4..0.6).contains(&ratio) && (got - parallel).abs() < 0.05 * parallel,
                    "{x} m: both wires at working height, e {got} against one wire's {eaa}, {ebb} (parallel {parallel})"
                );
            }
        }
        // where the head goes over from one wire to both (or back), no jump: over every
        // centimetre between the two points e changes by less than 1 %
        let touched = wires[1] != usize::MAX && {
            let h0 = cat.static_contact_wire_on(wires[0], x);
            let h1 = cat.static_contact_wire_on(wires[1], x);
            (h0 - h1).abs() < got * p
        };
        if let Some((prev_x, prev_touched)) = previous
            && prev_touched != touched
        {
            changes += 1;
            let mut last = e.under_head(prev_x, p);
            for i in 1..=200 {
                let xi = prev_x + 0.01 * i as f64;
                let ei = e.under_head(xi, p);
                assert!(
                    (ei - last).abs() < 0.01 * last,
                    "{xi} m: e jumps from {last} to {ei} m/N over 1 cm"
                );
                last = ei;
            }
        }
        previous = Some((x, touched));
        x += 2.0;
    }
    assert!(both > 20, "both wires touched at {both} points");
    assert!(
        changes >= 2,
        "the head goes over to both wires and back: {changes}"
    );
}
