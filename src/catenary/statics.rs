//! Shape finding: the droppers' lengths and the support offsets that put the contact wire at
//! its design heights, and the static state they give.
//!
//! # The problem
//! Unknown preloads π act on the linear model `K·u = f + B·π`: a dropper shortening `s`
//! (force `k(s + w_m − w_c)`: `+k·s` on the contact wire, `−k·s` on the messenger at its
//! station) and, at each interior support, a messenger-support and a steady-arm offset `p`
//! (force `k(p − w)`: `+k·p` on that DOF). Each preload has one target DOF: the contact wire
//! under a dropper at its design displacement `t = −presag`, both wires at the support height
//! (`u = 0`) at the supports. So there are as many unknowns as equations, `n` in all.
//!
//! # The numerics: eliminate, then one sparse solve
//! Instead of a dense influence matrix `K⁻¹B` (n × np) and a dense np × np system, each
//! preload is eliminated with its target:
//! - a support offset `p` enters only the row of its target DOF `c`, where `u_c = 0` is known:
//!   a Dirichlet condition whose unknown reaction is `k·p`. Row `c` is set aside;
//! - a dropper shortening `s` enters the contact-wire row `c` (+) and the messenger row `m`
//!   (−) at its station, and `u_c = t` is known. Replacing row `m` by the sum of rows `m` and
//!   `c` (the vertical balance of the whole station, in which the dropper's force cancels)
//!   leaves `s` in row `c` only, which is set aside.
//!
//! What remains is `A·y = b` in the `n − np` DOFs with no target, with the known targets moved
//! to the right-hand side: `b_r = Σ_{i→r} (f_i − Σ_{j target} K_ij·t_j)`. `A` is sparse and
//! banded in the interleaved DOF order (a summed row reaches one station further), and not
//! symmetric (the summed rows), so it is factored once by a band LU with partial pivoting
//! ([`BandLu`], LAPACK's `gbtf2` scheme), in O(n) memory and time. Each preload then follows
//! from its set-aside row: the residual `r = K·u − f` there is its force (`k·s = r_c`,
//! `k·p = r_c`).
//!
//! The droppers' own masses depend on their lengths, which the statics give: a fixed point
//! that only changes the load `f`, so the one factor is reused for every iteration.

use super::assembly::{Assembly, Mesh};
use super::{Dropper, Support};
use crate::case::{Case, GRAVITY};
use crate::linalg::Triplets;
use crate::{Error, Result};

/// Fixed-point iterations on the dropper masses; the lengths change by ~1e-4 of the dropper
/// weight's effect, so two or three suffice.
const MAX_ITERATIONS: usize = 20;
/// The lengths are converged when no dropper changes by more than this (m).
const LENGTH_TOLERANCE_M: f64 = 1e-12;
/// Largest relative residual of the equilibrium rows accepted from the solve.
const RESIDUAL_TOLERANCE: f64 = 1e-7;
const NONE: u32 = u32::MAX;

/// One unknown preload and its target DOF.
#[derive(Clone, Copy, Debug)]
pub(super) enum Target {
    /// Messenger support or steady arm at `dof`: `u[dof] = height` (0 but in an overlap).
    Support { dof: usize, height: f64 },
    /// Dropper between `cw_dof` and `mw_dof`: `u[cw_dof] = height`.
    Dropper {
        cw_dof: usize,
        mw_dof: usize,
        height: f64,
    },
}

impl Target {
    fn dof(&self) -> usize {
        match *self {
            Target::Support { dof, .. } => dof,
            Target::Dropper { cw_dof, .. } => cw_dof,
        }
    }

    fn value(&self) -> f64 {
        match *self {
            Target::Support { height, .. } | Target::Dropper { height, .. } => height,
        }
    }
}

/// The reduced system `A·y = b` of the module doc, factored.
pub(super) struct ShapeFinder {
    /// Reduced row that the equation of each free DOF is added to (`NONE`: set aside).
    row_of: Vec<u32>,
    /// Reduced unknown of each free DOF (`NONE`: a target, its value known).
    col_of: Vec<u32>,
    /// Known displacement at the targets, 0 elsewhere.
    known_u: Vec<f64>,
    /// `K·known_u`, moved to the right-hand side.
    known_force: Vec<f64>,
    lu: BandLu,
    /// Right-hand side and solution of the reduced system.
    rhs: Vec<f64>,
}

impl ShapeFinder {
    /// Builds and factors the reduced system of `k` (full symmetric triplets) for `targets`.
    pub fn new(k: &Triplets, targets: &[Target]) -> Result<ShapeFinder> {
        let n = k.n;
        let mut target_of = vec![NONE; n];
        for (i, t) in targets.iter().enumerate() {
            let d = t.dof();
            if target_of[d] != NONE {
                return Err(Error::Statics(format!(
                    "two preloads (a dropper and a support, or two droppers) hold free DOF {d}: its height cannot be set twice"
                )));
            }
            target_of[d] = i as u32;
        }
        let mut col_of = vec![NONE; n];
        let mut known_u = vec![0.0; n];
        let mut nr = 0u32;
        for d in 0..n {
            if target_of[d] == NONE {
                col_of[d] = nr;
                nr += 1;
            }
        }
        for t in targets {
            known_u[t.dof()] = t.value();
        }
        let mut row_of = col_of.clone();
        for t in targets {
            if let Target::Dropper { cw_dof, mw_dof, .. } = *t {
                if col_of[mw_dof] == NONE {
                    return Err(Error::Statics(format!(
                        "a dropper hangs from a messenger DOF ({mw_dof}) whose height is already held by a support"
                    )));
                }
                row_of[cw_dof] = col_of[mw_dof];
            }
        }
        let (mut kl, mut ku) = (0usize, 0usize);
        for e in &k.entries {
            let (r, c) = (row_of[e.row as usize], col_of[e.col as usize]);
            if r != NONE && c != NONE {
                kl = kl.max(r.saturating_sub(c) as usize);
                ku = ku.max(c.saturating_sub(r) as usize);
            }
        }
        let mut lu = BandLu::zeros(nr as usize, kl, ku);
        let mut known_force = vec![0.0; n];
        for e in &k.entries {
            let (i, j) = (e.row as usize, e.col as usize);
            let (r, c) = (row_of[i], col_of[j]);
            if c == NONE {
                known_force[i] += e.val * known_u[j];
            } else if r != NONE {
                lu.add(r as usize, c as usize, e.val);
            }
        }
        lu.factor()?;
        Ok(ShapeFinder {
            row_of,
            col_of,
            known_u,
            known_force,
            lu,
            rhs: vec![0.0; nr as usize],
        })
    }

    /// The displacement `u` that balances the load `f` with the targets held.
    pub fn solve(&mut self, f: &[f64], u: &mut [f64]) {
        self.rhs.iter_mut().for_each(|v| *v = 0.0);
        for (i, &r) in self.row_of.iter().enumerate() {
            if r != NONE {
                self.rhs[r as usize] += f[i] - self.known_force[i];
            }
        }
        self.lu.solve_in_place(&mut self.rhs);
        for (i, &c) in self.col_of.iter().enumerate() {
            u[i] = if c == NONE {
                self.known_u[i]
            } else {
                self.rhs[c as usize]
            };
        }
    }
}

/// The static state: displacement and the lumped masses (with the droppers' own).
pub(super) struct StaticState {
    pub u: Vec<f64>,
    pub lumped: Vec<f64>,
}

/// Shape finding for the assembled line: sets each dropper's static length and force and the
/// reactions of the interior supports, and returns the static displacement.
pub(super) fn find_shape(
    case: &Case,
    mesh: &Mesh,
    asm: &Assembly,
    droppers: &mut [Dropper],
    dropper_target: &[f64],
    supports: &mut [Support],
    overlap_arms: &mut [Support],
) -> Result<StaticState> {
    let n = mesh.n_free;
    let mut targets = Vec::with_capacity(droppers.len() + 2 * supports.len());
    for (d, &height) in droppers.iter().zip(dropper_target) {
        targets.push(Target::Dropper {
            cw_dof: d.cw_dof,
            mw_dof: d.mw_dof,
            height,
        });
    }
    // a support dropper (stitched lines) holds the contact wire at its support instead of
    // the steady arm, which then carries no static vertical load
    let mut held_by_dropper = vec![false; n];
    for d in droppers.iter() {
        held_by_dropper[d.cw_dof] = true;
    }
    for s in supports.iter().chain(overlap_arms.iter()) {
        if let (Some(c), Some(m)) = (s.cw_dof, s.mw_dof) {
            let height = s.held_at_m;
            targets.push(Target::Support { dof: m, height });
            if !held_by_dropper[c] {
                targets.push(Target::Support { dof: c, height });
            }
        }
    }
    let mut finder = ShapeFinder::new(&asm.stiffness, &targets)?;

    let encumbrance = case.line.encumbrance_m;
    let rho_d = case.droppers.linear_density_kg_per_m;
    let mut u = vec![0.0; n];
    let mut lumped = asm.lumped_fixed.clone();
    let mut f = vec![0.0; n];
    for _iteration in 0..MAX_ITERATIONS {
        lumped.copy_from_slice(&asm.lumped_fixed);
        for d in droppers.iter() {
            let half = 0.5 * rho_d * d.length_m;
            lumped[d.cw_dof] += half;
            lumped[d.mw_dof] += half;
        }
        for i in 0..n {
            f[i] = asm.wire_load[i] - lumped[i] * GRAVITY;
        }
        finder.solve(&f, &mut u);
        let mut change: f64 = 0.0;
        for d in droppers.iter_mut() {
            let len = encumbrance + u[d.mw_dof] - u[d.cw_dof];
            change = change.max((len - d.length_m).abs());
            d.length_m = len;
        }
        if u.iter().any(|v| !v.is_finite()) {
            return Err(Error::Statics(
                "the static displacement is not finite (check the wire, support and dropper data)"
                    .into(),
            ));
        }
        if change < LENGTH_TOLERANCE_M {
            break;
        }
    }

    // Preload forces from the set-aside rows: r = K·u − f.
    let mut r = vec![0.0; n];
    asm.stiffness.mul(&u, &mut r);
    for (ri, fi) in r.iter_mut().zip(&f) {
        *ri -= fi;
    }
    check_residual(&r, &f, droppers, &targets)?;
    for d in droppers.iter_mut() {
        // k·s = r_c, so F = k(s + w_m − w_c) = r_c + k(w_m − w_c).
        d.static_force_n = r[d.cw_dof] + d.stiffness_n_per_m * (u[d.mw_dof] - u[d.cw_dof]);
        if !(d.static_force_n > 0.0 && d.length_m > 0.0) {
            return Err(Error::Statics(format!(
                "the dropper at x = {:.2} m would be in compression (static force {:.1} N, length {:.3} m): the designed contact-wire heights ({}) cannot be held by droppers",
                d.x_m,
                d.static_force_n,
                d.length_m,
                heights_from(case, d.x_m)
            )));
        }
    }
    // k·p = r at the support's DOF, so the reaction k(p − u) = r − k·u.
    let sup = &case.supports;
    for s in supports.iter_mut().chain(overlap_arms.iter_mut()) {
        if let (Some(c), Some(m)) = (s.cw_dof, s.mw_dof) {
            s.messenger_reaction_n = r[m] - sup.messenger_stiffness_n_per_m * u[m];
            s.contact_reaction_n = if held_by_dropper[c] {
                // no preload: the steady arm's spring alone, at u = 0 held by the dropper
                -sup.steady_arm_stiffness_n_per_m * u[c]
            } else {
                r[c] - sup.steady_arm_stiffness_n_per_m * u[c]
            };
        }
    }
    Ok(StaticState { u, lumped })
}

/// The fields that set the designed contact-wire height at `x`: the span's presag (regular
/// or listed form) and, if the case has one, the `[irregularity]` added to it.
fn heights_from(case: &Case, x: f64) -> String {
    let presag = if case.spans_listed() {
        let supports = case.support_positions_m();
        let span = supports.windows(2).position(|w| x < w[1]).unwrap_or(0);
        format!("line.span[{span}].presag_m")
    } else {
        "line.presag_m".to_string()
    };
    match &case.irregularity {
        Some(_) => format!("{presag} with the [irregularity] added to it"),
        None => presag,
    }
}

/// The equations the reduced solve must satisfy: `r = 0` at every DOF without a preload, and
/// `r_c + r_m = 0` at each dropper's station (each row alone carries `±k·s`). A larger residual than round-off means the
/// system was singular or too ill-conditioned to trust.
fn check_residual(r: &[f64], f: &[f64], droppers: &[Dropper], targets: &[Target]) -> Result<()> {
    let mut is_target = vec![false; r.len()];
    for t in targets {
        is_target[t.dof()] = true;
        if let Target::Dropper { mw_dof, .. } = *t {
            is_target[mw_dof] = true;
        }
    }
    let scale = r
        .iter()
        .chain(f)
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    let mut worst = 0.0f64;
    for (i, &ri) in r.iter().enumerate() {
        if !is_target[i] {
            worst = worst.max(ri.abs());
        }
    }
    for d in droppers {
        worst = worst.max((r[d.cw_dof] + r[d.mw_dof]).abs());
    }
    if worst <= RESIDUAL_TOLERANCE * scale {
        Ok(())
    } else {
        Err(Error::Statics(format!(
            "the shape-finding system is singular or ill-conditioned (equilibrium residual {worst:.3e} N against forces of {scale:.3e} N)"
        )))
    }
}

/// LU factorisation with partial pivoting of an n × n band matrix with `kl` sub- and `ku`
/// super-diagonals, as LAPACK's `gbtf2`: row `i` is stored from column `i − kl` to
/// `i + kl + ku` (the extra `kl` hold the fill of the row swaps); the multipliers of step `k`
/// are kept apart, so a solve applies swap and elimination step by step.
struct BandLu {
    n: usize,
    kl: usize,
    ku: usize,
    /// Row width `2kl + ku + 1`.
    width: usize,
    /// The matrix, then `U` in its upper part.
    a: Vec<f64>,
    /// Multipliers of step k: rows k+1 ..= k+kl.
    l: Vec<f64>,
    piv: Vec<u32>,
}

impl BandLu {
    fn zeros(n: usize, kl: usize, ku: usize) -> BandLu {
        let width = 2 * kl + ku + 1;
        BandLu {
            n,
            kl,
            ku,
            width,
            a: vec![0.0; n * width],
            l: vec![0.0; n * kl],
            piv: vec![0; n],
        }
    }

    /// Index of (i, c); requires i − kl ≤ c ≤ i + kl + ku.
    #[inline]
    fn at(&self, i: usize, c: usize) -> usize {
        i * self.width + (c + self.kl - i)
    }

    /// Adds `v` at (i, c), inside the band given to `zeros`.
    fn add(&mut self, i: usize, c: usize, v: f64) {
        let k = self.at(i, c);
        self.a[k] += v;
    }

    fn factor(&mut self) -> Result<()> {
        let (n, kl, ku) = (self.n, self.kl, self.ku);
        for k in 0..n {
            let last = (k + kl).min(n - 1);
            let mut p = k;
            let mut best = self.a[self.at(k, k)].abs();
            for i in k + 1..=last {
                let v = self.a[self.at(i, k)].abs();
                if v > best {
                    best = v;
                    p = i;
                }
            }
            if !(best > 0.0 && best.is_finite()) {
                return Err(Error::Statics(format!(
                    "the shape-finding system is singular (no pivot in unknown {k} of {n})"
                )));
            }
            let cmax = (k + kl + ku).min(n - 1);
            if p != k {
                for c in k..=cmax {
                    let (x, y) = (self.at(k, c), self.at(p, c));
                    self.a.swap(x, y);
                }
            }
            self.piv[k] = p as u32;
            let pivot = self.a[self.at(k, k)];
            for i in k + 1..=last {
                let ik = self.at(i, k);
                let m = self.a[ik] / pivot;
                self.a[ik] = 0.0;
                self.l[k * kl + (i - k - 1)] = m;
                if m != 0.0 {
                    for c in k + 1..=cmax {
                        let (x, y) = (self.at(i, c), self.at(k, c));
                        self.a[x] -= m * self.a[y];
                    }
                }
            }
        }
        Ok(())
    }

    /// Solves `A·x = b` in place.
    fn solve_in_place(&self, b: &mut [f64]) {
        let (n, kl, ku) = (self.n, self.kl, self.ku);
        for k in 0..n {
            let p = self.piv[k] as usize;
            if p != k {
                b.swap(k, p);
            }
            let bk = b[k];
            let end = (k + kl).min(n - 1);
            let multipliers = &self.l[k * kl..k * kl + (end - k)];
            for (bi, m) in b[k + 1..=end].iter_mut().zip(multipliers) {
                *bi -= m * bk;
            }
        }
        for k in (0..n).rev() {
            // row k of U, columns k+1 ..= end, is contiguous in storage
            let end = (k + kl + ku).min(n - 1);
            let start = self.at(k, k) + 1;
            let row = &self.a[start..start + (end - k)];
            let s: f64 = row.iter().zip(&b[k + 1..=end]).map(|(a, x)| a * x).sum();
            b[k] = (b[k] - s) / self.a[self.at(k, k)];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::{CW_W, MW_W, assembly};
    use super::*;
    use crate::linalg::{Factor, combine_upper};
    use nalgebra::{DMatrix, DVector};

    #[test]
    fn band_lu_matches_a_dense_solve_and_pivots() {
        // Nonsymmetric band matrix with a zero leading diagonal (needs a row swap).
        let (n, kl, ku) = (40, 3, 2);
        let mut lu = BandLu::zeros(n, kl, ku);
        let mut dense = DMatrix::<f64>::zeros(n, n);
        for i in 0..n {
            for c in i.saturating_sub(kl)..=(i + ku).min(n - 1) {
                let v = if i == c && i % 7 == 0 {
                    0.0
                } else {
                    ((i * 31 + c * 17) % 13) as f64 - 6.0 + if i == c { 3.0 } else { 0.0 }
                };
                lu.add(i, c, v);
                dense[(i, c)] = v;
            }
        }
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
        let x_ref = dense
            .clone()
            .lu()
            .solve(&DVector::from_vec(b.clone()))
            .unwrap();
        lu.factor().unwrap();
        let mut x = b.clone();
        lu.solve_in_place(&mut x);
        let worst = (0..n).fold(0.0f64, |m, i| m.max((x[i] - x_ref[i]).abs()));
        let size = x_ref.amax();
        assert!(worst < 1e-10 * size, "{worst} vs {size}");
        assert!(lu.piv.iter().enumerate().any(|(k, &p)| p as usize != k));
    }

    #[test]
    fn band_lu_reports_a_singular_matrix() {
        let mut lu = BandLu::zeros(3, 1, 1);
        for (i, c, v) in [(0, 0, 1.0), (0, 1, 2.0), (1, 0, 2.0), (1, 1, 4.0)] {
            lu.add(i, c, v);
        }
        lu.add(2, 2, 1.0);
        assert!(matches!(lu.factor(), Err(Error::Statics(_))));
    }

    /// The reduced solve against the former method: influence columns `K⁻¹bⱼ` of every
    /// preload pattern (one Cholesky factor of `K`), the dense np × np system of the targets
    /// `C·K⁻¹(f + B·π) = t` solved by LU, and `u = K⁻¹f + Σ πⱼ·K⁻¹bⱼ`.
    #[test]
    fn shape_finder_matches_the_former_influence_matrix_method() {
        for name in ["en50318", "zhou-zhang-2011", "benchmark-55m"] {
            let (mut case, _) = Case::load(name).unwrap();
            case.line.spans = 3;
            case.run.end_m = None;
            let mesh = Mesh::new(&case).unwrap();
            let (supports, _) = assembly::supports(&mesh);
            let (droppers, heights) = assembly::droppers(&case, &mesh).unwrap();
            let asm = assembly::assemble(&case, &mesh, supports.iter(), &droppers).unwrap();
            let n = mesh.n_free;
            let f: Vec<f64> = (0..n)
                .map(|i| asm.wire_load[i] - asm.lumped_fixed[i] * GRAVITY)
                .collect();
            let mut targets = Vec::new();
            let mut patterns: Vec<Vec<(usize, f64)>> = Vec::new();
            for (d, &height) in droppers.iter().zip(&heights) {
                let k = d.stiffness_n_per_m;
                targets.push(Target::Dropper {
                    cw_dof: d.cw_dof,
                    mw_dof: d.mw_dof,
                    height,
                });
                patterns.push(vec![(d.cw_dof, k), (d.mw_dof, -k)]);
            }
            for s in &supports[1..supports.len() - 1] {
                let c = mesh.dof(s.node, CW_W).unwrap();
                let m = mesh.dof(s.node, MW_W).unwrap();
                targets.push(Target::Support {
                    dof: m,
                    height: 0.0,
                });
                patterns.push(vec![(m, case.supports.messenger_stiffness_n_per_m)]);
                targets.push(Target::Support {
                    dof: c,
                    height: 0.0,
                });
                patterns.push(vec![(c, case.supports.steady_arm_stiffness_n_per_m)]);
            }
            let np = targets.len();
            let mut factor =
                Factor::new(&combine_upper(&[(1.0, &asm.stiffness)]), 1, true).unwrap();
            let mut influence = vec![vec![0.0; n]; np];
            for (col, p) in influence.iter_mut().zip(&patterns) {
                for &(d, v) in p {
                    col[d] += v;
                }
                factor.solve_in_place(col, 1);
            }
            let mut ug = f.clone();
            factor.solve_in_place(&mut ug, 1);
            let a = DMatrix::from_fn(np, np, |i, j| influence[j][targets[i].dof()]);
            let rhs = DVector::from_fn(np, |i, _| targets[i].value() - ug[targets[i].dof()]);
            let preload = a.lu().solve(&rhs).unwrap();
            let mut dense = ug.clone();
            for (col, &p) in influence.iter().zip(preload.iter()) {
                for i in 0..n {
                    dense[i] += p * col[i];
                }
            }

            let mut finder = ShapeFinder::new(&asm.stiffness, &targets).unwrap();
            let mut u = vec![0.0; n];
            finder.solve(&f, &mut u);
            let size = dense.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let worst = (0..n).fold(0.0f64, |m, i| m.max((u[i] - dense[i]).abs()));
            println!(
                "{name}: {n} DOFs, {np} preloads, largest difference {worst:.3e} m of {size:.3e} m"
            );
            assert!(worst < 1e-9 * size, "{name}: {worst} m");
            // each preload from its set-aside row, against the dense one
            let mut r = vec![0.0; n];
            asm.stiffness.mul(&u, &mut r);
            for (j, (t, p)) in targets.iter().zip(&patterns).enumerate() {
                let force = r[t.dof()] - f[t.dof()];
                let dense_force = p[0].1 * preload[j];
                assert!(
                    (force - dense_force).abs() < 1e-7 * dense_force.abs().max(1.0),
                    "{name}: preload {j}: {force} vs {dense_force}"
                );
            }
        }
    }
}
