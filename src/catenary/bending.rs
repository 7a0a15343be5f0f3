//! The curvature of a tensioned wire between its nodes, recovered from the element's exact
//! solution: what the wire stresses are computed from.
//!
//! A wire's bending length λ = √(EI/T) is about 0.09–0.10 m on the shipped lines, shorter
//! than their 0.25 m elements, so the kink at a point load (a support, a dropper clamp, the
//! contact point) is a boundary layer the cubic Hermite element cannot follow: its curvature
//! at a support of en50318's messenger is 24 % low at h = 0.25 m and still 3 % low at
//! h = 0.0625 m. The nodal values (w, θ) of the same solution are accurate (the element
//! transmits the end forces well), so the curvature is recovered from them: on each
//! element, the exact solution of
//!
//! ```text
//! EI w'''' − T w'' = q(s)
//! ```
//!
//! that takes the element's four end values, with q the distributed load: the weight, and the
//! inertia −ρẅ of the wire with ẅ interpolated from the nodal accelerations by the same
//! Hermite functions. It is a particular solution for q (w_p'' = −(q + λ²q'')/T, exact for a
//! cubic q) plus the homogeneous part {1, s, cosh(s/λ), sinh(s/λ)} fitted to what the end
//! values leave. A point load at a node needs nothing more: the jump in shear is in the end
//! values of the elements either side. Nothing is fitted to the result: the closed form
//! κ = F/(2√(EI·T)) of a point load F on a tensioned beam comes out of the end values
//! (0.3 % at h = 0.25 m, 0.06 % at h = 0.125 m on en50318's messenger support; checked
//! span by span in `tests/it/stresses.rs`).
//!
//! A contact force moving along the contact wire is a point load inside an element, and its
//! kink travels with it: its inertia ρv²w'' lives on the bending length of the moving frame,
//! λ_v = √(EI/(T − ρv²)) (0.14 m at 300 km/h on en50318), which the element's nodal
//! accelerations cannot hold. Its steady form is known ([`MovingKink`], the Green's function
//! of the moving frame), so the stresses take it out of the end values and accelerations of
//! the elements near the head, recover the rest as above and add its curvature back. Against
//! Frýba's series for a force moving over a tensioned beam (`tests/it/closed_form.rs`) the
//! curvature under the force is then within 2 % on average (the cubic's is 23 % low); a
//! recovery with the static λ and the raw accelerations was right on average but 9 % rms, one
//! with λ_v alone (no inertia) as good under the head but 10 % low at a dropper-like point
//! load the head passes (measured against a fine mesh, h = 0.03125 m, dt = 0.0625 ms).
//!
//! Why this and not the alternatives the issue lists (numbers for en50318's messenger
//! support, against the closed form 0.4817 1/m):
//! - a graded mesh would resolve the layer in the dynamics too, but needs elements of ≈ λ/3
//!   at every clamp and support and, for the contact point, along the whole line (≈ 8× the
//!   DOFs), and a uniform mesh is what the contact interpolation, the nodal columns and the
//!   lock-step batch rely on;
//! - the end moment from the element's own (polynomial) stiffness, K_e·u_e, is +2.2 % at
//!   h = 0.25 m and +0.2 % at 0.125 m: 2 % between the two meshes, where the exact element is
//!   0.24 %;
//! - a closed-form correction added at each point load needs the load (a dropper's force, a
//!   support's reaction) and a rule for what the cubic already holds; the exact element needs
//!   neither.
//!
//! The recovery is linear in the end values and the accelerations, so a section's curvature
//! is a fixed dot product ([`Coefficients`]). The wire's damping forces are left out of q
//! (the Rayleigh mass part α·ρẇ, α ≈ 0.01 1/s, is far below the inertia ρẅ).

/// The tensioned beam of one wire on elements of length `h`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bending {
    /// Bending stiffness EI (N·m²), tension T (N), linear density ρ (kg/m), element length (m).
    pub ei: f64,
    pub tension_n: f64,
    pub rho_kg_per_m: f64,
    pub h: f64,
    /// λ = √(EI/T) (m).
    pub lambda_m: f64,
    /// The particular part of a unit acceleration at each end value (4) and of a unit
    /// uniform load (the fifth), made once.
    parts: [Particular; 5],
}

/// A particular solution on the element: its curvature (a cubic in s) and its value and
/// slope at s = h (it is 0 with slope 0 at s = 0).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Particular {
    curvature: Cubic,
    w_h: f64,
    slope_h: f64,
}

/// A section's curvature as a linear function of its element's end values and nodal
/// accelerations: κ = cu·(w₀, θ₀, w₁, θ₁) + ca·(ẅ₀, θ̈₀, ẅ₁, θ̈₁) + cq·q, q a uniform load
/// (N/m, upwards).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coefficients {
    pub cu: [f64; 4],
    pub ca: [f64; 4],
    pub cq: f64,
}

/// A cubic (or lower) polynomial in s, coefficients of s⁰ … s³.
type Cubic = [f64; 4];

impl Bending {
    pub fn new(ei: f64, tension_n: f64, rho_kg_per_m: f64, h: f64) -> Self {
        let mut b = Bending {
            ei,
            tension_n,
            rho_kg_per_m,
            h,
            lambda_m: (ei / tension_n).sqrt(),
            parts: [Particular {
                curvature: [0.0; 4],
                w_h: 0.0,
                slope_h: 0.0,
            }; 5],
        };
        for k in 0..5 {
            let mut a = [0.0; 4];
            let q = if k < 4 {
                a[k] = 1.0;
                0.0
            } else {
                1.0
            };
            b.parts[k] = b.particular(&a, q);
        }
        b
    }

    /// The particular solution for the accelerations `ae` and the uniform load `q`.
    fn particular(&self, ae: &[f64; 4], q: f64) -> Particular {
        let g = self.particular_curvature(&self.load_polynomial(ae, q));
        let (w_h, slope_h) = integrate_twice(&g, self.h);
        Particular {
            curvature: g,
            w_h,
            slope_h,
        }
    }

    /// The curvature at `s` ∈ [0, h] of the homogeneous solution (no load) that takes the end
    /// values `r` = (w₀, θ₀, w₁, θ₁).
    ///
    /// In the coordinate x = s − h/2 from the middle, with y = h/2λ, its symmetric part
    /// (slope ±θ_s at the ends) has κ = θ_s·cosh(x/λ)/(λ sinh y) and its antisymmetric part
    /// (w = ±w_a, slope θ_a) κ = (w_a − θ_a·h/2)·sinh(x/λ)/(λ²(sinh y − y cosh y)): two 2 × 2
    /// fits in closed form, written so that neither a short element (y → 0, where they tend
    /// to the cubic's curvature) nor a long one (y ≫ 1) loses digits or overflows.
    pub fn homogeneous_curvature(&self, s: f64, r: &[f64; 4]) -> f64 {
        let lam = self.lambda_m;
        let y = self.h / (2.0 * lam);
        let x = s - self.h / 2.0;
        let theta_s = 0.5 * (r[3] - r[1]);
        let w_a = 0.5 * (r[2] - r[0]);
        let theta_a = 0.5 * (r[1] + r[3]);
        let (rc, rs) = ratios(x / lam, y);
        theta_s * rc / lam + (w_a - theta_a * self.h / 2.0) * rs / (lam * lam)
    }

    /// Curvature at `s` of the element solution with end values `ue`, nodal accelerations
    /// `ae` (the Hermite interpolation of them gives the inertia load −ρẅ(s)) and a uniform
    /// load `q` (N/m, upwards; the weight is −ρg), no point load.
    pub fn curvature(&self, s: f64, ue: &[f64; 4], ae: &[f64; 4], q: f64) -> f64 {
        let p = self.particular(ae, q);
        let r = [ue[0], ue[1], ue[2] - p.w_h, ue[3] - p.slope_h];
        self.homogeneous_curvature(s, &r) + eval(&p.curvature, s)
    }

    /// The coefficients of the curvature at `s` (see [`Coefficients`]): the homogeneous
    /// part's weights on the end values (two ratios of hyperbolic functions at s), and the
    /// particular part's, whose end values and curvature are linear in the accelerations and
    /// the load. The same map as [`Bending::curvature`] (tested), made without evaluating it
    /// nine times: the contact point's section needs it every step.
    pub fn coefficients(&self, s: f64) -> Coefficients {
        let hw = self.homogeneous_weights(s);
        // a particular part's curvature at s, less what the homogeneous part takes back of
        // its end value and slope at h
        let part = |p: &Particular| eval(&p.curvature, s) - hw[2] * p.w_h - hw[3] * p.slope_h;
        let [a0, a1, a2, a3, q] = &self.parts;
        Coefficients {
            cu: hw,
            ca: [part(a0), part(a1), part(a2), part(a3)],
            cq: part(q),
        }
    }

    /// The homogeneous curvature at `s` as weights on the end values (w₀, θ₀, w₁, θ₁): the
    /// map of [`Bending::homogeneous_curvature`].
    pub fn homogeneous_weights(&self, s: f64) -> [f64; 4] {
        let lam = self.lambda_m;
        let y = self.h / (2.0 * lam);
        let (rc, rs) = ratios((s - self.h / 2.0) / lam, y);
        let (c, d) = (rc / lam, rs / (lam * lam));
        // θ_s = (θ₁ − θ₀)/2, w_a = (w₁ − w₀)/2, θ_a = (θ₀ + θ₁)/2
        let q = self.h / 4.0;
        [-0.5 * d, -0.5 * c - q * d, 0.5 * d, 0.5 * c - q * d]
    }

    /// q(s) = q − ρ·Σ N_k(s)·ae_k as a cubic in s (Hermite functions N of the element).
    fn load_polynomial(&self, ae: &[f64; 4], q: f64) -> Cubic {
        let h = self.h;
        let (h2, h3) = (h * h, h * h * h);
        // the Hermite functions as cubics in s
        let n: [Cubic; 4] = [
            [1.0, 0.0, -3.0 / h2, 2.0 / h3],
            [0.0, 1.0, -2.0 / h, 1.0 / h2],
            [0.0, 0.0, 3.0 / h2, -2.0 / h3],
            [0.0, 0.0, -1.0 / h, 1.0 / h2],
        ];
        let mut out = [q, 0.0, 0.0, 0.0];
        for (nk, a) in n.iter().zip(ae) {
            for i in 0..4 {
                out[i] -= self.rho_kg_per_m * a * nk[i];
            }
        }
        out
    }

    /// w_p'' = −(q + λ²q'')/T for a cubic q: EI w_p'''' − T w_p'' = q exactly.
    fn particular_curvature(&self, q: &Cubic) -> Cubic {
        let l2 = self.lambda_m * self.lambda_m;
        let t = self.tension_n;
        [
            -(q[0] + l2 * 2.0 * q[2]) / t,
            -(q[1] + l2 * 6.0 * q[3]) / t,
            -q[2] / t,
            -q[3] / t,
        ]
    }
}

/// The steady deflection of a tensioned beam under a unit point load (1 N, upwards) moving
/// at speed v: the Green's function of the moving frame, EI·G'''' − (T − ρv²)·G'' = δ(r),
///
/// ```text
/// G(r) = −(|r| + λ_v·e^{−|r|/λ_v}) / (2T_v),   T_v = T − ρv²,  λ_v = √(EI/T_v),
/// ```
///
/// whose curvature under the load is −1/(2√(EI·T_v)). Its acceleration as it travels is
/// ẅ = v²·G'', the inertia of the kink that the nodal accelerations of elements longer than
/// λ_v cannot hold: the stresses subtract the kink from the end values and accelerations
/// before the element recovery and add its curvature back (`dynamics/stresses.rs`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MovingKink {
    /// T − ρv² (N), λ_v (m), v (m/s).
    pub tension_n: f64,
    pub lambda_m: f64,
    pub speed_mps: f64,
}

impl MovingKink {
    /// The kink of `wire` at `speed_mps` (below the wire's wave speed √(T/ρ)).
    pub fn new(wire: &Bending, speed_mps: f64) -> Self {
        let t_v = wire.tension_n - wire.rho_kg_per_m * speed_mps * speed_mps;
        MovingKink {
            tension_n: t_v,
            lambda_m: (wire.ei / t_v).sqrt(),
            speed_mps,
        }
    }

    /// G, G', G'' and G''' at `r` (m from the load; G''' jumps by 1/EI across it, r = 0
    /// taken on the side r > 0).
    pub fn at(&self, r: f64) -> [f64; 4] {
        self.with_decay(r, (-r.abs() / self.lambda_m).exp())
    }

    /// [`MovingKink::at`] with its decay e^{−|r|/λ_v} given (made by the caller, e.g. as a
    /// power of one element's).
    pub fn with_decay(&self, r: f64, e: f64) -> [f64; 4] {
        let lam = self.lambda_m;
        let c = -1.0 / (2.0 * self.tension_n);
        let sign = if r < 0.0 { -1.0 } else { 1.0 };
        [
            c * (r.abs() + lam * e),
            c * sign * (1.0 - e),
            c * e / lam,
            -c * sign * e / (lam * lam),
        ]
    }

    /// The end values (w, θ at both ends) and accelerations (v²G'', v²G''') of the kink of a
    /// load at `x_load` on an element from `x0` to `x0 + h`.
    pub fn on_element(&self, x0: f64, h: f64, x_load: f64) -> ([f64; 4], [f64; 4]) {
        let v2 = self.speed_mps * self.speed_mps;
        let (g0, g1) = (self.at(x0 - x_load), self.at(x0 + h - x_load));
        (
            [g0[0], g0[1], g1[0], g1[1]],
            [v2 * g0[2], v2 * g0[3], v2 * g1[2], v2 * g1[3]],
        )
    }
}

/// (cosh(u)/sinh(y), sinh(u)/(sinh y − y cosh y)) for |u| ≤ y, without overflow for a large y
/// and without cancellation for a small one.
fn ratios(u: f64, y: f64) -> (f64, f64) {
    if y < 1.0 {
        // sinh y − y cosh y = −Σ_{k≥1} 2k·y^{2k+1}/(2k+1)!: 12 terms reach round-off (each
        // term is at most 1/20 of the one before)
        let y2 = y * y;
        let mut term = y * y2 / 6.0; // y³/3!
        let mut d = 0.0;
        for k in 1..=12 {
            let k = f64::from(k);
            d -= 2.0 * k * term;
            term *= y2 / ((2.0 * k + 2.0) * (2.0 * k + 3.0));
        }
        (u.cosh() / y.sinh(), u.sinh() / d)
    } else {
        // e^{|u|−y}·(1 ± e^{−2|u|}) over (1 − e^{−2y}) and (1 − e^{−2y}) − y(1 + e^{−2y})
        let (a, e2y) = ((u.abs() - y).exp(), (-2.0 * y).exp());
        let e2u = (-2.0 * u.abs()).exp();
        let rc = a * (1.0 + e2u) / (1.0 - e2y);
        let rs = u.signum() * a * (1.0 - e2u) / ((1.0 - e2y) - y * (1.0 + e2y));
        (rc, rs)
    }
}

fn eval(p: &Cubic, s: f64) -> f64 {
    ((p[3] * s + p[2]) * s + p[1]) * s + p[0]
}

/// The value and slope at `h` of ∫₀ˢ∫₀^σ g, for a cubic g.
fn integrate_twice(g: &Cubic, h: f64) -> (f64, f64) {
    let (mut w, mut dw, mut hp) = (0.0, 0.0, h);
    for (i, gi) in g.iter().enumerate() {
        let i = i as f64;
        dw += gi * hp / (i + 1.0);
        w += gi * hp * h / ((i + 1.0) * (i + 2.0));
        hp *= h;
    }
    (w, dw)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catenary::element::hermite_curvature;

    /// A short element is a cubic: with λ ≫ h the recovery is the Hermite curvature.
    #[test]
    fn short_elements_tend_to_the_cubic() {
        let b = Bending::new(5000.0, 1000.0, 1.0, 0.01); // λ = 2.24 m, y = 0.0022
        let ue = [0.3, -0.7, 0.1, 0.4];
        for s in [0.0, 0.004, 0.01] {
            let want: f64 = (0..4)
                .map(|k| hermite_curvature(s / b.h, b.h)[k] * ue[k])
                .sum();
            let got = b.homogeneous_curvature(s, &ue);
            assert!((got - want).abs() < 1e-5 * want.abs(), "{got} vs {want}");
        }
    }

    /// The exact solution on an element is reproduced from its end values: w = cosh, sinh,
    /// a parabola under a uniform load, a cubic inertia profile (checked by evaluating the
    /// ODE's solution: a polynomial plus exponentials), on short and long elements.
    #[test]
    fn exact_solutions_are_recovered() {
        for (ei, t, h) in [
            (131.7, 16_000.0, 0.25),
            (195.0, 20_000.0, 2.0),
            (100.0, 1e3, 0.05),
        ] {
            let b = Bending::new(ei, t, 1.2, h);
            let lam = b.lambda_m;
            // homogeneous: w = A cosh(s/λ) + B sinh(s/λ) + C + D s
            let (aa, bb, cc, dd) = (0.01, -0.02, 0.3, 0.05);
            let w = |s: f64| aa * (s / lam).cosh() + bb * (s / lam).sinh() + cc + dd * s;
            let dw = |s: f64| (aa * (s / lam).sinh() + bb * (s / lam).cosh()) / lam + dd;
            let kap = |s: f64| (aa * (s / lam).cosh() + bb * (s / lam).sinh()) / (lam * lam);
            let ue = [w(0.0), dw(0.0), w(h), dw(h)];
            // round-off of end values of size cosh(h/λ)·κλ² (h = 2 m: h/λ = 22)
            let scale = kap(0.0).abs().max(kap(h).abs());
            for s in [0.0, 0.3 * h, h] {
                let got = b.curvature(s, &ue, &[0.0; 4], 0.0);
                assert!((got - kap(s)).abs() < 1e-8 * scale, "{got} {}", kap(s));
            }
            // a uniform load q: w = −q s²/2T is a particular solution (κ = −q/T)
            let q = -13.0;
            let ue = [0.0, 0.0, -q * h * h / (2.0 * t), -q * h / t];
            let got = b.curvature(0.4 * h, &ue, &[0.0; 4], q);
            assert!((got + q / t).abs() < 1e-12, "{got}");
            // inertia: a linear acceleration profile ẅ = a₀ + a₁ s (Hermite holds it) is the
            // load q = −ρ(a₀ + a₁s), whose particular solution has w'' = ρ(a₀ + a₁s)/T
            let (a0, a1) = (3.0, -40.0);
            let ae = [a0, a1, a0 + a1 * h, a1];
            let rho_t = b.rho_kg_per_m / t;
            let wp = |s: f64| rho_t * (a0 * s * s / 2.0 + a1 * s * s * s / 6.0);
            let dwp = |s: f64| rho_t * (a0 * s + a1 * s * s / 2.0);
            let ue = [wp(0.0), dwp(0.0), wp(h), dwp(h)];
            for s in [0.0, 0.5 * h, h] {
                let got = b.curvature(s, &ue, &ae, 0.0);
                let want = rho_t * (a0 + a1 * s);
                assert!((got - want).abs() < 1e-9 * want.abs(), "{got} vs {want}");
            }
        }
    }

    /// The moving kink solves its equation: EI·G'''' − T_v·G'' = 0 away from the load (by
    /// differences of G''), G''' jumps by 1/EI across it, and the curvature under it is the
    /// closed form −1/(2√(EI·T_v)) (at v = 0 the static −1/(2√(EI·T))).
    #[test]
    fn moving_kink_is_the_greens_function() {
        let b = Bending::new(195.0, 20_000.0, 1.35, 0.25);
        for v in [0.0, 83.3] {
            let k = MovingKink::new(&b, v);
            let t_v = 20_000.0 - 1.35 * v * v;
            assert!((k.at(0.0)[2] + 1.0 / (2.0 * (195.0 * t_v).sqrt())).abs() < 1e-15);
            let jump = k.at(1e-12)[3] - k.at(-1e-12)[3];
            assert!((jump - 1.0 / 195.0).abs() < 1e-9 / 195.0, "{jump}");
            for r in [-0.3, 0.05, 0.2] {
                let d = 1e-3;
                let g2 = |r: f64| k.at(r)[2];
                let g4 = (g2(r + d) - 2.0 * g2(r) + g2(r - d)) / (d * d);
                let res = 195.0 * g4 - t_v * g2(r);
                assert!(res.abs() < 1e-5 * t_v * g2(r).abs(), "r {r}: {res}");
            }
        }
    }

    /// The steady solution of a point load moving over an infinite beam is recovered exactly
    /// under the load and at an element's ends: the kink taken out of the end values and the
    /// accelerations leaves nothing, and its curvature is added back (the element under the
    /// load, and one beside it).
    #[test]
    fn moving_load_is_recovered_with_its_kink() {
        let b = Bending::new(195.0, 20_000.0, 1.35, 0.25);
        let k = MovingKink::new(&b, 83.3);
        let p = 150.0;
        for (x0, x_load) in [(0.0, 0.1), (0.25, 0.1)] {
            let (ue, ae) = k.on_element(x0, b.h, x_load);
            let (ue, ae) = (ue.map(|g| p * g), ae.map(|a| p * a));
            let (ku, ka) = k.on_element(x0, b.h, x_load);
            for s in [0.0, 0.1 - x0, b.h] {
                if !(0.0..=b.h).contains(&s) {
                    continue;
                }
                let rest = [0, 1, 2, 3].map(|i| ue[i] - p * ku[i]);
                let rest_a = [0, 1, 2, 3].map(|i| ae[i] - p * ka[i]);
                let got = b.curvature(s, &rest, &rest_a, 0.0) + p * k.at(x0 + s - x_load)[2];
                let want = p * k.at(x0 + s - x_load)[2];
                assert!((got - want).abs() < 1e-12 * want.abs(), "{got} vs {want}");
            }
        }
    }

    /// `coefficients` give what `curvature` gives.
    #[test]
    fn coefficients_are_the_linear_map() {
        let b = Bending::new(131.7, 16_000.0, 1.07, 0.25);
        let (ue, ae, q) = ([0.01, -0.2, 0.03, 0.1], [2.0, -30.0, -1.0, 4.0], -10.5);
        for s in [0.0, 0.1, 0.25] {
            let c = b.coefficients(s);
            let lin: f64 = (0..4)
                .map(|k| c.cu[k] * ue[k] + c.ca[k] * ae[k])
                .sum::<f64>()
                + c.cq * q;
            let direct = b.curvature(s, &ue, &ae, q);
            assert!(
                (lin - direct).abs() < 1e-12 * direct.abs().max(1e-9),
                "{lin} {direct}"
            );
        }
    }
}
