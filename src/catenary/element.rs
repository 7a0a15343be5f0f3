//! Element matrices of the tensioned Euler–Bernoulli beam (2-node Hermite, DOFs w₁ θ₁ w₂ θ₂)
//! and the Hermite shape functions used to interpolate the wire at the moving contact point.
//!
//! The axial DOF u of the paper's 2-D beam is condensed out: in the linearised model about the
//! tensioned static state, axial and transverse motion are uncoupled (the tension enters the
//! transverse equation only through the geometric stiffness `T∫w'δw'`), and the catenary is
//! auto-tensioned, so the axial force stays the static tension.

/// 4×4 element matrix, row-major.
pub type Mat4 = [[f64; 4]; 4];

/// Bending stiffness `EI/L³ · [...]` plus geometric stiffness of the tension `T/(30L) · [...]`.
pub fn beam_stiffness(ei: f64, tension: f64, l: f64) -> Mat4 {
    let b = ei / (l * l * l);
    let g = tension / (30.0 * l);
    let l2 = l * l;
    let kb = [
        [12.0, 6.0 * l, -12.0, 6.0 * l],
        [6.0 * l, 4.0 * l2, -6.0 * l, 2.0 * l2],
        [-12.0, -6.0 * l, 12.0, -6.0 * l],
        [6.0 * l, 2.0 * l2, -6.0 * l, 4.0 * l2],
    ];
    let kg = [
        [36.0, 3.0 * l, -36.0, 3.0 * l],
        [3.0 * l, 4.0 * l2, -3.0 * l, -l2],
        [-36.0, -3.0 * l, 36.0, -3.0 * l],
        [3.0 * l, -l2, -3.0 * l, 4.0 * l2],
    ];
    let mut k = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            k[i][j] = b * kb[i][j] + g * kg[i][j];
        }
    }
    k
}

/// Consistent mass `ρA L/420 · [...]`.
pub fn beam_mass(rho: f64, l: f64) -> Mat4 {
    let c = rho * l / 420.0;
    let l2 = l * l;
    let m = [
        [156.0, 22.0 * l, 54.0, -13.0 * l],
        [22.0 * l, 4.0 * l2, 13.0 * l, -3.0 * l2],
        [54.0, 13.0 * l, 156.0, -22.0 * l],
        [-13.0 * l, -3.0 * l2, -22.0 * l, 4.0 * l2],
    ];
    let mut out = [[0.0; 4]; 4];
    for i in 0..4 {
        for j in 0..4 {
            out[i][j] = c * m[i][j];
        }
    }
    out
}

/// Consistent nodal load of a uniform line load `q` (N/m, positive upwards).
pub fn uniform_load(q: f64, l: f64) -> [f64; 4] {
    [
        q * l / 2.0,
        q * l * l / 12.0,
        q * l / 2.0,
        -q * l * l / 12.0,
    ]
}

/// Hermite shape functions at `xi = s/L ∈ [0, 1]`: w(s) = N·[w₁, θ₁, w₂, θ₂].
pub fn hermite(xi: f64, l: f64) -> [f64; 4] {
    let x2 = xi * xi;
    let x3 = x2 * xi;
    [
        1.0 - 3.0 * x2 + 2.0 * x3,
        l * (xi - 2.0 * x2 + x3),
        3.0 * x2 - 2.0 * x3,
        l * (x3 - x2),
    ]
}

/// Second derivative d²N/ds² at `xi` (curvature shape functions, 1/m²·[m, 1, m, 1]).
pub fn hermite_curvature(xi: f64, l: f64) -> [f64; 4] {
    let l2 = l * l;
    [
        (-6.0 + 12.0 * xi) / l2,
        (-4.0 + 6.0 * xi) / l,
        (6.0 - 12.0 * xi) / l2,
        (-2.0 + 6.0 * xi) / l,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hermite_partition_of_unity_and_end_values() {
        let l = 0.3;
        for k in 0..=10 {
            let xi = k as f64 / 10.0;
            let n = hermite(xi, l);
            // rigid translation: w = 1, θ = 0 everywhere
            assert!((n[0] + n[2] - 1.0).abs() < 1e-14);
            // rigid rotation about node 1: w = s, θ = 1
            let w = n[1] + n[2] * l + n[3];
            assert!((w - xi * l).abs() < 1e-14);
        }
        assert_eq!(hermite(0.0, l), [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(hermite(1.0, l), [0.0, 0.0, 1.0, 0.0]);
    }

    #[test]
    fn stiffness_has_rigid_body_null_space_and_string_energy() {
        let l = 0.5;
        let t = 1000.0;
        // translation gives no force; a rigid rotation none in bending alone, while under
        // tension it stores the string energy T/2·∫θ² ds = T·L/2 (unit rotation)
        let k = beam_stiffness(100.0, t, l);
        let kb = beam_stiffness(100.0, 0.0, l);
        let rot = [0.0, 1.0, l, 1.0];
        for (mat, mode) in [(&k, [1.0, 0.0, 1.0, 0.0]), (&kb, rot)] {
            for row in mat.iter() {
                let f: f64 = (0..4).map(|j| row[j] * mode[j]).sum();
                assert!(f.abs() < 1e-9, "{f}");
            }
        }
        let e_rot: f64 = (0..4)
            .map(|i| (0..4).map(|j| rot[i] * k[i][j] * rot[j]).sum::<f64>())
            .sum();
        assert!((e_rot - t * l).abs() < 1e-9 * t * l, "{e_rot}");
        // a parabola w = s²: bending energy EI·4·L/2·... and string energy T/2 ∫(2s)² ds
        let ei = 0.0;
        let k = beam_stiffness(ei, t, l);
        let u = [0.0, 0.0, l * l, 2.0 * l];
        let e: f64 = (0..4)
            .map(|i| (0..4).map(|j| u[i] * k[i][j] * u[j]).sum::<f64>())
            .sum();
        let exact = t * 4.0 * l * l * l / 3.0; // T ∫0^L (2s)² ds
        assert!((e - exact).abs() < 1e-9 * exact);
    }

    #[test]
    fn mass_sums_to_element_mass() {
        let m = beam_mass(1.35, 0.25);
        // kinetic energy of a unit translation = total mass
        let total: f64 = [0, 2]
            .iter()
            .map(|&i| [0, 2].iter().map(|&j| m[i][j]).sum::<f64>())
            .sum();
        assert!((total - 1.35 * 0.25).abs() < 1e-15);
    }
}
