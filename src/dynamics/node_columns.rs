//! The influence column of a moving contact point from the columns of the nodes it moves
//! between: `z = K_eff⁻¹N = Σ_k N_k·K_eff⁻¹e_{d_k}`, with N the Hermite vector of the
//! contact-wire element under the head (values N_k at its DOFs d_k: w and θ of both nodes).
//!
//! Solving `K_eff z = N` afresh costs one local sweep of the factor per step (≈ 1 800 rows
//! of a 5-wide chain: 8.6–17 µs on en50318 on this project's machine, as busy as the host
//! is). The nodal columns K_eff⁻¹e_d depend only on the DOF, and the head stays on one
//! element for several steps (0.25 m at 83 m/s and Δt = 0.5 ms: 6 steps), so the nodal
//! columns are solved once each, as the head reaches their node (two per element: the new
//! node's w and θ; the other node's are kept), and each step's column is their combination
//! with that step's N_k — one short vector pass instead of a sweep. The result is the same
//! column to round-off (not bit for bit: Σ N_k·(K⁻¹e_k) rounds differently from
//! K⁻¹(Σ N_k e_k)).
//!
//! Used for every contact column on the twisted band factor, by the single run and the
//! lock-step batch alike, so that a lane's column is bit for bit a separate run's. It beat
//! solving the first column with x₀ in a packed two-column solve (the code before it): a run
//! of en50318 at 300 km/h ≈ 4 % faster (paired rounds, median), and the column holds only the
//! rows near its head, so it is neither cleared nor added to the state in full each step.

use crate::linalg::{Load4, Solver};

/// Nodal columns kept: the four DOFs of the element under the head.
const SLOTS: usize = 4;
/// Marks an empty slot.
const EMPTY: usize = usize::MAX;

/// The nodal columns of one contact point, allocated once (SLOTS × n).
pub(crate) struct NodeColumns {
    n: usize,
    /// Slot s at `s·n..(s+1)·n`: K_eff⁻¹e_{dof[s]}, +0 outside `held[s]`.
    cols: Vec<f64>,
    dof: [usize; SLOTS],
    held: [(usize, usize); SLOTS],
    /// Nodal columns solved so far (two per element crossed).
    solves: u64,
}

impl NodeColumns {
    /// The sets of `contacts` contact columns on `factor` (n rows): one for each column on
    /// the twisted band factor, none on the others (their columns are solved directly).
    pub(crate) fn sets_for(factor: &Solver, contacts: usize, n: usize) -> Vec<NodeColumns> {
        let sets = match factor {
            Solver::Twisted(_) => contacts,
            _ => 0,
        };
        (0..sets).map(|_| NodeColumns::new(n)).collect()
    }

    pub(crate) fn new(n: usize) -> Self {
        NodeColumns {
            n,
            cols: vec![0.0; SLOTS * n],
            dof: [EMPTY; SLOTS],
            held: [(0, n); SLOTS],
            solves: 0,
        }
    }

    /// Nodal columns solved so far.
    #[cfg(test)]
    pub(crate) fn solves(&self) -> u64 {
        self.solves
    }

    /// The slot holding K_eff⁻¹e_d, solved into a slot whose DOF `load` does not use when no
    /// slot holds it yet.
    fn slot_of(&mut self, factor: &mut Solver, d: usize, load: &Load4) -> usize {
        if let Some(s) = self.dof.iter().position(|&x| x == d) {
            return s;
        }
        let in_load = |x: usize| (0..4).any(|k| load.vals[k] != 0.0 && load.dofs[k] == x);
        // at most three of the load's other DOFs are held, so one of the four slots is free
        let s = (0..SLOTS)
            .find(|&s| self.dof[s] == EMPTY || !in_load(self.dof[s]))
            .unwrap_or(0);
        let unit = Load4 {
            dofs: [d; 4],
            vals: [1.0, 0.0, 0.0, 0.0],
        };
        let n = self.n;
        self.held[s] =
            factor.solve_load_column(&mut self.cols[s * n..(s + 1) * n], self.held[s], &unit);
        self.dof[s] = d;
        self.solves += 1;
        s
    }

    /// K_eff⁻¹N of `load` into `col` (n entries, +0 outside `held`); returns the rows it now
    /// holds. Made only for the twisted band factor (`sets_for`); on another, the nodal
    /// columns would be full solves, still right.
    pub(crate) fn column(
        &mut self,
        factor: &mut Solver,
        load: &Load4,
        col: &mut [f64],
        held: (usize, usize),
    ) -> (usize, usize) {
        let n = self.n;
        let mut terms = [(0.0, 0); 4];
        let mut m = 0;
        for k in 0..4 {
            if load.vals[k] != 0.0 {
                terms[m] = (load.vals[k], self.slot_of(factor, load.dofs[k], load));
                m += 1;
            }
        }
        let terms = &terms[..m];
        let lo = terms
            .iter()
            .map(|&(_, s)| self.held[s].0)
            .min()
            .unwrap_or(0);
        let hi = terms
            .iter()
            .map(|&(_, s)| self.held[s].1)
            .max()
            .unwrap_or(0);
        // the rows held before and not now back to +0
        col[held.0..held.1.min(lo).max(held.0)].fill(0.0);
        col[held.0.max(hi).min(held.1)..held.1].fill(0.0);
        let Some((&(v0, s0), rest)) = terms.split_first() else {
            return (0, 0);
        };
        let zs = |s: usize| &self.cols[s * n + lo..s * n + hi];
        if let [(v0, s0), (v1, s1), (v2, s2), (v3, s3)] = *terms {
            combine4(
                &mut col[lo..hi],
                [zs(s0), zs(s1), zs(s2), zs(s3)],
                [v0, v1, v2, v3],
            );
            return (lo, hi);
        }
        for (c, z) in col[lo..hi].iter_mut().zip(zs(s0)) {
            *c = v0 * z;
        }
        for &(v, s) in rest {
            for (c, z) in col[lo..hi].iter_mut().zip(zs(s)) {
                *c += v * z;
            }
        }
        (lo, hi)
    }
}

avx2_or_portable! {
    /// `col = ((v₀z₀ + v₁z₁) + v₂z₂) + v₃z₃` in one pass (the operations, in their order, of
    /// the first term and three accumulations).
    fn combine4(col: &mut [f64], zs: [&[f64]; 4], vals: [f64; 4]) {
        let [z0, z1, z2, z3] = zs;
        let m = col.len();
        let (z0, z1, z2, z3) = (&z0[..m], &z1[..m], &z2[..m], &z3[..m]);
        for r in 0..m {
            col[r] = vals[0] * z0[r] + vals[1] * z1[r] + vals[2] * z2[r] + vals[3] * z3[r];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::catenary::element::hermite;
    use crate::linalg::tests::mass_dominated_twisted;

    /// A load moved along a line of elements (w, θ of each node at 2i, 2i + 1) gives the
    /// column of a direct solve of its Hermite vector to round-off, at every position; the
    /// nodal columns are solved once each (two per element after the first), rows held
    /// before and not now are +0 again, and a jump away and back solves afresh.
    #[test]
    fn combined_column_is_the_direct_solve() {
        std::thread::spawn(|| {
            let _ftz = crate::linalg::flush_denormals();
            let n = 4001;
            let mut factor = Solver::Twisted(mass_dominated_twisted(n));
            let mut nodes = NodeColumns::new(n);
            let mut col = vec![0.0; n];
            let mut held = (0, n);
            let length = 0.25;
            let mut check = |factor: &mut Solver, nodes: &mut NodeColumns, e: usize, xi: f64| {
                let load = Load4 {
                    dofs: [2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3],
                    vals: hermite(xi, length),
                };
                held = nodes.column(factor, &load, &mut col, held);
                let mut direct = vec![0.0; n];
                factor.solve_load(&load, &mut direct);
                let scale = direct.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                assert!(scale > 0.0);
                for i in 0..n {
                    let d = (col[i] - direct[i]).abs();
                    assert!(d <= 1e-14 * scale, "element {e}, ξ {xi}, row {i}: {d:e}");
                    if i < held.0 || i >= held.1 {
                        assert_eq!(col[i].to_bits(), 0, "row {i} outside {held:?}");
                    }
                }
            };
            // the head over elements 300..310, six steps each
            for e in 300..310 {
                for s in 0..6 {
                    check(&mut factor, &mut nodes, e, s as f64 / 6.0);
                }
            }
            // ξ = 0 needs node 1's w only: 4 columns on the first element, 2 on each next
            assert_eq!(nodes.solves(), 1 + 3 + 2 * 9);
            // far away (rows held before all cleared) and back
            check(&mut factor, &mut nodes, 1500, 0.5);
            check(&mut factor, &mut nodes, 305, 0.5);
            assert_eq!(nodes.solves(), 22 + 4 + 4);
        })
        .join()
        .unwrap();
    }
}
