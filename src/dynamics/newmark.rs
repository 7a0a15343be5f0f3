//! Implicit time integration: Newmark-β and HHT-α on `M ü + C u̇ + K u = f`, with the
//! damping split as `C = D + β_R·K` (D mass-like: Rayleigh α·M or distributed wire damping).
//!
//! HHT-α (α ∈ [−⅓, 0]) balances the internal forces at t_{n+1+α}:
//! `M a₁ + (1+α)(C v₁ + K u₁) − α(C v₀ + K u₀) = f`, with β = (1−α)²/4, γ = ½ − α; α = 0 is
//! Newmark with the given β, γ. Eliminating a₁, v₁ by the Newmark relations gives
//! `K_eff u₁ = M p + D q + K r + f` with `K_eff = a₀M + c_D·D + c_K·K` and
//!
//! ```text
//! p = a₀u + a₂v + a₃a,   q = (1+α)(a₁u + a₄v + a₅a) + αv,   r = β_R q + αu,
//! c_D = (1+α)a₁,         c_K = (1+α)(1 + a₁β_R).
//! ```
//!
//! Since `K r = (K_eff r − a₀M r − c_D D r)/c_K`, the solution needs products with M and D
//! only, none with K: `u₁ = r/c_K + K_eff⁻¹[M(p − a₀r/c_K) + D(q − c_D r/c_K) + f]`.
//! The mass-like damping is `D = S·(M − E)` with S a diagonal scale per DOF (α for Rayleigh,
//! c/ρ of its wire for distributed damping) and E the lumped masses left undamped; since M
//! couples no DOFs of different scale, `M p + D q = M(p + S q) − S E q`: one product with M.
//!
//! The factor of K_eff is computed once. Forces that change every step (the moving contact,
//! slack droppers) enter as `f = Σ λᵢ sᵢ`: the step solves for `x₀` (f = 0), takes the
//! columns `zᵢ = K_eff⁻¹ sᵢ` (made of nodal columns kept across steps, or solved with x₀ on the
//! factors without a local solve), and `u₁ = x₀ + Σ λᵢ zᵢ` once the λᵢ are known
//! (a Schur complement on the fixed factor; exact for the linear scheme).

use crate::case::LinearSolver;
pub use crate::catenary::MassDamping;
use crate::dynamics::node_columns::NodeColumns;
pub(crate) use crate::linalg::Solver;
use crate::linalg::place_load;
use crate::linalg::{
    BandLdlt, Dia, Factor, NotPositiveDefinite, Triplets, TwistedLdlt, combine_upper,
};
pub use crate::linalg::{FlushDenormals, Load4, flush_denormals};
pub use crate::scheme::Coefficients;

/// The predictor of one DOF in the form the M/D product takes: the shift s = r/c_K, the
/// mass operand's part p − a₀s and q̄ = q − c_D·s. One formula for the single run's passes
/// and the lock-step batch's (the same IEEE operations, so the same bits).
#[derive(Clone, Copy, Debug)]
pub(crate) struct ShiftedPredictor {
    coeffs: Coefficients,
    beta_r: f64,
    a0: f64,
    c_d: f64,
    inv_ck: f64,
}

impl ShiftedPredictor {
    /// `(p − a₀s, s, q̄)` of a DOF with state u, v, a.
    #[inline(always)]
    pub(crate) fn at(&self, u: f64, v: f64, a: f64) -> (f64, f64, f64) {
        let (p, q, r) = self.coeffs.predictor(self.beta_r, u, v, a);
        let s = r * self.inv_ck;
        (p - self.a0 * s, s, q - self.c_d * s)
    }

    /// p̄ = (p − a₀s) + S·q̄ of a DOF of damping scale S (S·q̄ folded into the mass operand),
    /// and its shift s.
    #[inline(always)]
    pub(crate) fn pbar_and_shift(&self, u: f64, v: f64, a: f64, scale: f64) -> (f64, f64) {
        let (pa, s, qbar) = self.at(u, v, a);
        (pa + scale * qbar, s)
    }

    /// q̄ of a DOF (for the −S·E·q̄ term of the rows with undamped lumped mass).
    #[inline(always)]
    pub(crate) fn qbar(&self, u: f64, v: f64, a: f64) -> f64 {
        self.at(u, v, a).2
    }
}

/// Band solver up to this half-bandwidth, faer's sparse Cholesky (AMD) beyond.
const BAND_LIMIT: usize = 16;

/// The time stepper of one linear sparse system, with its fixed factor and all buffers.
pub struct Stepper {
    pub coeffs: Coefficients,
    pub(crate) beta_r: f64,
    pub(crate) c_k: f64,
    pub(crate) factor: Solver,
    pub(crate) mass: Dia,
    /// S and S·E of the damping.
    pub(crate) scale: Vec<f64>,
    pub(crate) scale_undamped: Vec<f64>,
    /// The rows with S·E ≠ 0 (undamped lumped mass), ascending: the only rows whose
    /// −S·E·q̄ term is not a no-op (x − 0·q̄ = x, but for the sign of a zero x); none on
    /// en50318, 54 of 5 120 on zhou-zhang-2011.
    pub(crate) se_rows: Vec<usize>,
    n: usize,
    max_columns: usize,
    pub(crate) u: Vec<f64>,
    pub(crate) v: Vec<f64>,
    pub(crate) a: Vec<f64>,
    /// Operand p − a₀s + S·(q − c_D s) of the M/D product (q − c_D s itself is recomputed
    /// at the few rows of `se_rows`).
    pbar: Vec<f64>,
    /// The predictor's shift s = r/c_K: x₀ = column 0 + s, added where x₀ is read
    /// ([`Stepper::x0_at`]) and in the update (a pass of its own cost ≈ 3 % of a run).
    s: Vec<f64>,
    /// Column 0: x₀ − s after `predict` (then u₁ after the update); columns 1..: K_eff⁻¹ sᵢ.
    cols: Vec<f64>,
    /// Per column, the rows that may be non-zero (the rest are +0).
    dirty: Vec<(usize, usize)>,
    /// The nodal columns the contact columns are made of (twisted band factor only; see
    /// `node_columns`).
    node_columns: Vec<NodeColumns>,
}

impl Stepper {
    /// The displacements u of the free DOFs at the last step (m; rad for the rotations).
    pub fn displacement(&self) -> &[f64] {
        &self.u
    }

    /// The velocities u̇ of the free DOFs at the last step (m/s; rad/s).
    pub fn velocity(&self) -> &[f64] {
        &self.v
    }

    /// The accelerations ü of the free DOFs at the last step (m/s²; rad/s²).
    pub fn acceleration(&self) -> &[f64] {
        &self.a
    }

    /// Assembles and factorises K_eff; `max_columns` load columns per step. The band factor
    /// is used when the matrix is narrow, faer's sparse Cholesky otherwise.
    pub fn new(
        mass: &Triplets,
        damping: &MassDamping,
        beta_r: f64,
        stiffness: &Triplets,
        coeffs: Coefficients,
        max_columns: usize,
    ) -> Result<Stepper, NotPositiveDefinite> {
        Self::with_solver(
            mass,
            damping,
            beta_r,
            stiffness,
            coeffs,
            max_columns,
            LinearSolver::Band,
        )
    }

    /// As `new`, with the factorisation chosen: `Band` (falls back to faer beyond a
    /// half-bandwidth of 16) or faer's `SparseCholesky` (AMD ordering) always.
    pub fn with_solver(
        mass: &Triplets,
        damping: &MassDamping,
        beta_r: f64,
        stiffness: &Triplets,
        coeffs: Coefficients,
        max_columns: usize,
        solver: LinearSolver,
    ) -> Result<Stepper, NotPositiveDefinite> {
        let n = mass.n;
        let (c_m, c_d, c_k) = coeffs.effective_weights(beta_r);
        let damping_d = damping.matrix(mass);
        let k_eff = combine_upper(&[(c_m, mass), (c_d, &damping_d), (c_k, stiffness)]);
        let bandwidth = BandLdlt::bandwidth(&k_eff);
        let factor = if solver == LinearSolver::Band && bandwidth <= BAND_LIMIT {
            if k_eff.nrows() >= 4 * bandwidth + 4 {
                Solver::Twisted(TwistedLdlt::new(&k_eff)?)
            } else {
                Solver::Band(BandLdlt::new(&k_eff)?)
            }
        } else {
            Solver::Sparse(Box::new(Factor::new(&k_eff, max_columns + 1, false)?))
        };
        let scale_undamped: Vec<f64> = damping
            .scale
            .iter()
            .zip(&damping.undamped_mass)
            .map(|(s, e)| s * e)
            .collect();
        let se_rows: Vec<usize> = (0..n).filter(|&i| scale_undamped[i] != 0.0).collect();
        let node_columns = NodeColumns::sets_for(&factor, max_columns, n);
        Ok(Stepper {
            coeffs,
            beta_r,
            c_k,
            factor,
            mass: Dia::new(mass),
            scale: damping.scale.clone(),
            scale_undamped,
            se_rows,
            n,
            max_columns,
            u: vec![0.0; n],
            v: vec![0.0; n],
            a: vec![0.0; n],
            pbar: vec![0.0; n],
            s: vec![0.0; n],
            cols: vec![0.0; n * (max_columns + 1)],
            dirty: vec![(0, 0); max_columns + 1],
            node_columns,
        })
    }

    pub fn n(&self) -> usize {
        self.n
    }

    pub fn factor_nnz(&self) -> usize {
        self.factor.factor_nnz()
    }

    /// Computes x₀ (the new displacement without the step's loads) and zᵢ = K_eff⁻¹ sᵢ for
    /// every load vector, in one solve.
    pub fn predict(&mut self, loads: &[Load4]) {
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked above).
            return unsafe { self.predict_avx2(loads) };
        }
        self.predict_portable(loads)
    }

    /// The vector loops compiled for AVX2: the same IEEE operations in the same order, so
    /// the results are bit-identical to the portable path.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn predict_avx2(&mut self, loads: &[Load4]) {
        self.predict_portable(loads)
    }

    /// The predictor of this stepper's coefficients (see [`ShiftedPredictor`]).
    pub(crate) fn shifted_predictor(&self) -> ShiftedPredictor {
        let (a0, c_d, _) = self.coeffs.effective_weights(self.beta_r);
        ShiftedPredictor {
            coeffs: self.coeffs,
            beta_r: self.beta_r,
            a0,
            c_d,
            inv_ck: 1.0 / self.c_k,
        }
    }

    #[inline(always)]
    fn predict_portable(&mut self, loads: &[Load4]) {
        assert!(loads.len() <= self.max_columns);
        let n = self.n;
        let pred = self.shifted_predictor();
        // M p̄ + D q̄ = M(p̄ + S q̄) − S E q̄: S q̄ is folded into p̄ here
        for (((((u, v), a), s), pb), sc) in self
            .u
            .iter()
            .zip(&self.v)
            .zip(&self.a)
            .zip(self.s.iter_mut())
            .zip(self.pbar.iter_mut())
            .zip(&self.scale)
        {
            (*pb, *s) = pred.pbar_and_shift(*u, *v, *a, *sc);
        }
        let k = loads.len() + 1;
        let x0 = &mut self.cols[..n];
        self.mass.mul(&self.pbar, x0);
        // −S·E·q̄ at the rows with S·E ≠ 0 (q̄ recomputed, the same operations as above;
        // elsewhere x − 0·q̄ is a no-op, as in the lock-step batch: the full pass it was
        // cost ≈ 4 % of a run)
        for &i in &self.se_rows {
            x0[i] -= self.scale_undamped[i] * pred.qbar(self.u[i], self.v[i], self.a[i]);
        }
        self.solve_loads(loads, k);
    }

    /// Solves column 0 (x₀'s right-hand side, in place) and the load columns zᵢ = K_eff⁻¹ sᵢ.
    ///
    /// On the twisted band factor, x₀ alone is solved (a 1-column solve: the top and bottom
    /// chains side by side) and every load's column is made of the nodal columns K_eff⁻¹e_d
    /// of its element (`node_columns`: each solved once over its non-zero rows, ≈ 1 800 of
    /// 9 600 on en50318, as the head reaches its node), which costs less than a second
    /// column of the packed solve and holds only those rows (so the column is neither cleared
    /// nor added to x in full). On the other factors every column rides in one multi-column
    /// solve. Only the rows a column last held (`dirty`) are cleared.
    fn solve_loads(&mut self, loads: &[Load4], k: usize) {
        let n = self.n;
        if !matches!(self.factor, Solver::Twisted(_)) {
            for (j, l) in loads.iter().enumerate() {
                let c = j + 1;
                place_load(&mut self.cols[c * n..(c + 1) * n], self.dirty[c], l);
                self.dirty[c] = (0, n);
            }
            self.factor.solve_in_place(&mut self.cols[..n * k], k);
            return;
        }
        self.factor.solve_in_place(&mut self.cols[..n], 1);
        for (j, l) in loads.iter().enumerate() {
            let c = j + 1;
            let col = &mut self.cols[c * n..(c + 1) * n];
            self.dirty[c] = self.node_columns[j].column(&mut self.factor, l, col, self.dirty[c]);
        }
    }

    /// x₀ at DOF `dof` after `predict`: column 0 plus the shift.
    #[inline]
    pub fn x0_at(&self, dof: usize) -> f64 {
        self.cols[dof] + self.s[dof]
    }

    /// Column zᵢ of load i (0-based) of the last `predict`.
    pub fn column(&self, i: usize) -> &[f64] {
        &self.cols[(i + 1) * self.n..(i + 2) * self.n]
    }

    /// K_eff⁻¹·s into `out` (for cached influence columns).
    pub fn solve_load(&mut self, load: &Load4, out: &mut [f64]) {
        self.factor.solve_load(load, out)
    }

    /// Accepts x as u₁ and updates v, a (Newmark relations).
    pub fn update(&mut self) {
        self.update_with(&[], &[])
    }

    /// x += Σ λ·(column i) + Σ λ·z, then accepts x as u₁ and updates v, a: one pass over
    /// the state in row blocks that stay in L1 (instead of one pass per added column).
    pub fn update_with(&mut self, columns: &[(f64, usize)], vectors: &[(f64, &[f64])]) {
        assert!(vectors.iter().all(|(_, z)| z.len() == self.n));
        let n = vectors.len();
        self.update_dispatch(columns, n, |k| vectors[k])
    }

    /// As `update_with`, with the added vectors given as (λ, slot) of a store that holds
    /// vector s at `s·n..(s+1)·n` (the cached dropper columns).
    pub fn update_with_store(
        &mut self,
        columns: &[(f64, usize)],
        vectors: &[(f64, usize)],
        store: &[f64],
    ) {
        let n = self.n;
        assert!(vectors.iter().all(|&(_, s)| (s + 1) * n <= store.len()));
        self.update_dispatch(columns, vectors.len(), |k| {
            let (lambda, s) = vectors[k];
            (lambda, &store[s * n..(s + 1) * n])
        })
    }

    fn update_dispatch<'v>(
        &mut self,
        columns: &[(f64, usize)],
        vectors: usize,
        vector: impl Fn(usize) -> (f64, &'v [f64]),
    ) {
        assert!(columns.iter().all(|&(_, i)| i < self.max_columns));
        #[cfg(target_arch = "x86_64")]
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU supports AVX2 (checked above).
            return unsafe { self.update_avx2(columns, vectors, vector) };
        }
        self.update_portable(columns, vectors, vector)
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn update_avx2<'v>(
        &mut self,
        columns: &[(f64, usize)],
        vectors: usize,
        vector: impl Fn(usize) -> (f64, &'v [f64]),
    ) {
        self.update_portable(columns, vectors, vector)
    }

    #[inline(always)]
    fn update_portable<'v>(
        &mut self,
        columns: &[(f64, usize)],
        vectors: usize,
        vector: impl Fn(usize) -> (f64, &'v [f64]),
    ) {
        const BLOCK: usize = 512;
        let n = self.n;
        let c = self.coeffs;
        let (x_all, rest) = self.cols.split_at_mut(n);
        let mut lo = 0;
        while lo < n {
            let hi = (lo + BLOCK).min(n);
            let x = &mut x_all[lo..hi];
            // x₀ = column 0 + s, then + Σ λ z in the constraints' order
            for (x, s) in x.iter_mut().zip(&self.s[lo..hi]) {
                *x += s;
            }
            for &(lambda, i) in columns {
                // z_i is +0 outside the rows it holds, where x + λ·(+0) = x
                let (a, b) = held_in(self.dirty[i + 1], lo, hi);
                for (x, z) in x[a - lo..b - lo]
                    .iter_mut()
                    .zip(&rest[i * n + a..i * n + b])
                {
                    *x += lambda * z;
                }
            }
            for k in 0..vectors {
                let (lambda, z) = vector(k);
                for (x, z) in x.iter_mut().zip(&z[lo..hi]) {
                    *x += lambda * z;
                }
            }
            for (((x, u), v), a) in x
                .iter()
                .zip(self.u[lo..hi].iter_mut())
                .zip(self.v[lo..hi].iter_mut())
                .zip(self.a[lo..hi].iter_mut())
            {
                let (v1, a1) = c.correct(*x, *u, *v, *a);
                *u = *x;
                *v = v1;
                *a = a1;
            }
            lo = hi;
        }
    }
}

/// The rows of `lo..hi` inside `held` (a column's possibly non-zero rows), as `a..b` with
/// `lo ≤ a ≤ b ≤ hi` (empty: a = b).
#[inline]
pub(crate) fn held_in(held: (usize, usize), lo: usize, hi: usize) -> (usize, usize) {
    let a = held.0.clamp(lo, hi);
    (a, held.1.clamp(a, hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hht_with_zero_alpha_is_average_acceleration() {
        let c = Coefficients::new(1e-3, 0.0, 0.25, 0.5);
        assert!((c.a0 - 4e6).abs() < 1e-6);
        assert!((c.a1 - 2e3).abs() < 1e-9);
        assert_eq!(c.a4, 1.0);
        assert_eq!(c.a5, 0.0);
    }

    /// One undamped oscillator: average acceleration has no amplitude error and the period
    /// error 1 + (ωΔt)²/12 of the closed form.
    #[test]
    fn single_oscillator_period_and_amplitude() {
        let (m, k) = (2.0, 800.0);
        let mut mt = Triplets::new(1);
        mt.add_sym(0, 0, m);
        let mut kt = Triplets::new(1);
        kt.add_sym(0, 0, k);
        let d = MassDamping::none(1);
        let w = (k / m).sqrt();
        let dt = 0.01;
        let mut s =
            Stepper::new(&mt, &d, 0.0, &kt, Coefficients::new(dt, 0.0, 0.25, 0.5), 0).unwrap();
        s.u[0] = 1.0;
        s.a[0] = -k / m;
        let mut peak: f64 = 0.0;
        let mut crossings = Vec::new();
        let mut prev = 1.0;
        for step in 1..=2000 {
            s.predict(&[]);
            s.update();
            peak = peak.max(s.u[0].abs());
            if prev > 0.0 && s.u[0] <= 0.0 {
                let t = (step as f64 - 1.0 + prev / (prev - s.u[0])) * dt;
                crossings.push(t);
            }
            prev = s.u[0];
        }
        assert!((peak - 1.0).abs() < 1e-3, "{peak}");
        let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
        let t_exact = 2.0 * std::f64::consts::PI / w;
        // average acceleration: period elongation ≈ (ωΔt)²/12
        let expected = t_exact * (1.0 + (w * dt).powi(2) / 12.0);
        assert!(
            (period - expected).abs() < 2e-3 * t_exact,
            "{period} vs {expected}"
        );
    }

    #[test]
    fn held_rows_within_a_block() {
        assert_eq!(held_in((5, 10), 0, 8), (5, 8));
        assert_eq!(held_in((5, 10), 6, 9), (6, 9));
        assert_eq!(held_in((5, 10), 8, 16), (8, 10));
        // outside the block, either side, and a column that holds nothing: empty
        assert_eq!(held_in((5, 10), 12, 20), (12, 12));
        assert_eq!(held_in((5, 10), 0, 3), (3, 3));
        assert_eq!(held_in((0, 0), 4, 8), (4, 4));
    }

    /// One oscillator whose mass is half distributed (damped, D = S·(M − E)) and half lumped
    /// (E, undamped): its free decay has the logarithmic decrement 2πζ/√(1 − ζ²) of
    /// c = S·(M − E), ζ = c/(2√(kM)) — twice that if the lumped half were damped too (the
    /// −S·E·q̄ term of `predict`, made only on the rows with S·E ≠ 0).
    #[test]
    fn partly_undamped_mass_decays_at_its_own_damping() {
        let (m_damped, m_lumped, k, scale) = (1.0, 1.0, 800.0, 2.0);
        let m = m_damped + m_lumped;
        let mut mt = Triplets::new(1);
        mt.add_sym(0, 0, m);
        let mut kt = Triplets::new(1);
        kt.add_sym(0, 0, k);
        let d = MassDamping {
            scale: vec![scale],
            undamped_mass: vec![m_lumped],
        };
        let dt = 1e-3;
        let mut s =
            Stepper::new(&mt, &d, 0.0, &kt, Coefficients::new(dt, 0.0, 0.25, 0.5), 0).unwrap();
        s.u[0] = 1.0;
        s.a[0] = -k / m;
        let mut u = vec![1.0];
        for _ in 0..2000 {
            s.predict(&[]);
            s.update();
            u.push(s.u[0]);
        }
        let peaks: Vec<f64> = u
            .windows(3)
            .filter(|w| w[1] > w[0] && w[1] > w[2])
            .map(|w| w[1])
            .collect();
        assert!(peaks.len() >= 5, "{} peaks", peaks.len());
        let measured = (peaks[0] / peaks[4]).ln() / 4.0;
        let zeta = scale * m_damped / (2.0 * (k * m).sqrt());
        let expected = 2.0 * std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt();
        assert!(
            (measured - expected).abs() < 0.01 * expected,
            "decrement {measured} vs {expected}"
        );
    }
}
