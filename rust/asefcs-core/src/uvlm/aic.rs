//! Aerodynamic influence coefficients of the bound rings and their kept LU factorisation (faer's,
//! [`super::lu`]).
//!
//! AIC_ij = n_i · v_j(c_i): the normal-wash at collocation point i of a unit ring j (Katz &
//! Plotkin §12.3), evaluated in Prandtl–Glauert coordinates. The matrix depends only on the
//! bound lattice's shape: it is unchanged when the lattice moves as a rigid body (velocities and
//! normals rotate together). [`Influence`] therefore keeps the factorisation and the points it was
//! made for. When a Kabsch fit shows that the lattice has deformed (or, with compressibility,
//! rotated: the Prandtl–Glauert stretch does not commute with rotation) the AIC is rebuilt and
//! solved by iterative refinement on the kept factorisation, which is redone only when the
//! refinement stops converging fast (a large deformation).

use super::biot_savart::{ring_normalwash, Soa3};
use super::lu::DenseLu;
use super::panels::BoundGeometry;
use super::{check_points, Compressibility, FlowOptions, Lattice};
use crate::CoreError;
use faer::Par;
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;

/// A steady wake: each trailing-edge ring is continued by one ring of the same strength
/// reaching `length` downstream along `direction` (the horseshoe vortex of the steady VLM).
#[derive(Debug, Clone, Copy)]
pub(crate) struct SteadyWake {
    pub direction: [f64; 3],
    pub length: f64,
}

impl SteadyWake {
    /// Corners (A, B, C, D) of the wake ring behind shedding-line points `a` (left), `b` (right).
    pub fn ring(&self, a: [f64; 3], b: [f64; 3]) -> [[f64; 3]; 4] {
        let far = |p: [f64; 3]| [0, 1, 2].map(|i| p[i] + self.length * self.direction[i]);
        [a, b, far(b), far(a)]
    }
}

/// The AIC of a step's first deformed lattice, kept for the coupler's later sub-iterations of the
/// step, which redo it with lattices micrometres apart (see [`AssembledAic::of`]); kept by the solver
/// across the coupler's restores. As with the old wake's velocity (`wake::OldWakeVelocity`), only
/// the first AIC of a state is kept, so that a replayed run repeats the step bitwise.
#[derive(Debug, Clone)]
pub(crate) struct AssembledAic {
    stamp: u64,
    a: Vec<f64>,
    zeta: Vec<[f64; 3]>,
    /// The AIC of a later sub-iteration's lattice too far from the first, not kept.
    scratch: Vec<f64>,
    /// Solves that took the AIC assembled for an earlier lattice.
    pub reuses: usize,
}

impl AssembledAic {
    pub fn new(n_panels: usize, n_points: usize) -> Self {
        let n2 = n_panels * n_panels;
        AssembledAic { stamp: 0, a: vec![0.0; n2], zeta: vec![[0.0; 3]; n_points], scratch: vec![0.0; n2], reuses: 0 }
    }

    /// The AIC of `geom` in the step from the state `stamp`: the kept one when every lattice point is
    /// within `tolerance` (metres) of the points it was assembled for, else assembled now (and kept
    /// when it is the state's first). [`super::unsteady::REUSE_TOLERANCE`]; 0 takes the kept AIC at
    /// the very same points only, which changes nothing bitwise.
    pub fn of(&mut self, stamp: u64, geom: &BoundGeometry, comp: &Compressibility, core: f64, tolerance: f64) -> &[f64] {
        if self.stamp == stamp {
            let near =
                self.zeta.iter().zip(&geom.zeta).all(|(p, q)| (0..3).map(|k| (p[k] - q[k]).powi(2)).sum::<f64>() <= tolerance * tolerance);
            if near {
                self.reuses += 1;
                return &self.a;
            }
            assemble(geom, comp, core, None, &mut self.scratch);
            return &self.scratch;
        }
        assemble(geom, comp, core, None, &mut self.a);
        self.zeta.copy_from_slice(&geom.zeta);
        self.stamp = stamp;
        &self.a
    }
}

#[derive(Debug)]
pub(crate) struct Influence {
    lu: DenseLu,
    n: usize,
    /// Refinement work vectors.
    rhs: Vec<f64>,
    residual: Vec<f64>,
    /// Lattice points the factorisation was made for, and whether it is valid.
    reference: Vec<[f64; 3]>,
    extent: f64,
    valid: bool,
    /// Number of factorisations and of refinement sweeps so far.
    pub factorisations: usize,
    pub refinements: usize,
}

/// Assemble the AIC of `geom` (plus a steady wake if given) into `out`, column-major.
pub(crate) fn assemble(geom: &BoundGeometry, comp: &Compressibility, core: f64, wake: Option<SteadyWake>, out: &mut [f64]) {
    let n = geom.n_panels;
    let (targets, normals): (&Soa3, &Soa3) = (&geom.colloc_pg, &geom.normal_pg);
    out.par_chunks_mut(n).enumerate().for_each(|(p, col)| {
        col.fill(0.0);
        let l = geom.layout.iter().rev().find(|l| l.panel <= p).expect("panel belongs to a surface");
        let (i, j) = ((p - l.panel) / l.n_s, (p - l.panel) % l.n_s);
        let c = geom.ring_corners(l, i, j).map(|p| comp.stretch(p));
        ring_normalwash(&c, core, targets, normals, col);
        if let (Some(w), true) = (wake, i + 1 == l.n_c) {
            let r = geom.ring_corners(l, i, j);
            let c = w.ring(r[3], r[2]).map(|p| comp.stretch(p));
            ring_normalwash(&c, core, targets, normals, col);
        }
    });
}

/// The AIC of the bound rings of `lattice` at points `zeta` (3 per point) in `flow`'s
/// Prandtl–Glauert coordinates, without wake: the matrix the unsteady solver factorises, n x n
/// column-major (entry (i, j) at `j * n + i`).
pub fn influence_matrix(lattice: &Lattice, zeta: &[f64], flow: &FlowOptions) -> Result<Vec<f64>, CoreError> {
    flow.check()?;
    let zeta_dot = vec![0.0; zeta.len()];
    check_points(lattice, zeta, &zeta_dot)?;
    let comp = flow.compressibility();
    let mut geom = BoundGeometry::new(lattice);
    geom.update(zeta, &zeta_dot, &comp);
    let mut out = vec![0.0; geom.n_panels * geom.n_panels];
    assemble(&geom, &comp, flow.core_radius, None, &mut out);
    Ok(out)
}

clone_by_fields!(Influence { lu, n, rhs, residual, reference, extent, valid, factorisations, refinements });

impl Influence {
    pub fn new(n_panels: usize, n_points: usize, par: Par) -> Self {
        Influence {
            lu: DenseLu::new(n_panels, par),
            n: n_panels,
            rhs: vec![0.0; n_panels],
            residual: vec![0.0; n_panels],
            reference: vec![[0.0; 3]; n_points],
            extent: 0.0,
            valid: false,
            factorisations: 0,
            refinements: 0,
        }
    }

    /// Drop the kept factorisation, so that the next solve factorises the lattice it is given: a
    /// run restarted on the same solver then takes the same path as on a new one.
    pub fn forget(&mut self) {
        self.valid = false;
    }

    /// The parallelism of the factorisation and its solves.
    pub fn parallelism(&self) -> Par {
        self.lu.parallelism()
    }

    pub fn set_parallelism(&mut self, par: Par) {
        self.lu.set_parallelism(par);
    }

    /// Solve AIC(geom) Γ = b in place (`b` becomes Γ); a deformed lattice's AIC comes from
    /// `(aic, stamp, tolerance)` ([`AssembledAic::of`]).
    ///
    /// * The lattice moved rigidly (to `RIGID_TOL` times its extent, the accuracy of the Kabsch
    ///   rotation of a long flat lattice): the kept factorisation solves it directly.
    /// * It deformed: the AIC is rebuilt and the kept factorisation of the earlier AIC A₀ serves as
    ///   preconditioner of iterative refinement, Γ ← Γ + A₀⁻¹(b − A Γ), up to `max_refinements`
    ///   sweeps while each one at least halves the residual, to a relative residual of 1e-12.
    /// * Otherwise (or with `max_refinements` = 0) the new AIC is factorised in place.
    pub fn solve(
        &mut self,
        geom: &BoundGeometry,
        comp: &Compressibility,
        core: f64,
        max_refinements: usize,
        (aic, stamp, tolerance): (&mut AssembledAic, u64, f64),
        b: &mut [f64],
    ) -> Result<(), CoreError> {
        if self.valid && rigid_image(&self.reference, &geom.zeta, RIGID_TOL * self.extent, comp.is_active()) {
            self.lu.solve(b);
            return Ok(());
        }
        let a_now = aic.of(stamp, geom, comp, core, tolerance);
        if self.valid && max_refinements > 0 {
            self.rhs.copy_from_slice(b);
            let target = 1e-12 * norm(&self.rhs);
            self.lu.solve(b);
            let mut last = f64::INFINITY;
            for sweep in 0..=max_refinements {
                residual(self.n, a_now, b, &self.rhs, &mut self.residual);
                let r = norm(&self.residual);
                if r <= target {
                    self.refinements += sweep;
                    return Ok(());
                }
                if r > 0.5 * last || sweep == max_refinements {
                    break;
                }
                last = r;
                self.lu.solve(&mut self.residual);
                b.iter_mut().zip(&self.residual).for_each(|(x, d)| *x += d);
            }
            b.copy_from_slice(&self.rhs);
        }
        self.lu.a.copy_from_slice(a_now);
        self.valid = false;
        self.lu.factor()?;
        self.reference.copy_from_slice(&geom.zeta);
        self.extent = extent(&self.reference);
        self.valid = true;
        self.factorisations += 1;
        self.lu.solve(b);
        Ok(())
    }
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// r = b − A x for the column-major n x n matrix `a`.
fn residual(n: usize, a: &[f64], x: &[f64], b: &[f64], r: &mut [f64]) {
    r.copy_from_slice(b);
    for (col, xj) in a.chunks_exact(n).zip(x) {
        r.iter_mut().zip(col).for_each(|(ri, aij)| *ri -= aij * xj);
    }
}

/// Relative tolerance of the rigid-image test.
const RIGID_TOL: f64 = 1e-9;

/// Largest distance of a point from the first point.
fn extent(p: &[[f64; 3]]) -> f64 {
    p.iter().map(|q| (0..3).map(|i| (q[i] - p[0][i]).powi(2)).sum::<f64>().sqrt()).fold(0.0, f64::max)
}

/// Whether `now` is a rigid-body image of `reference` to within `tol` (metres): Kabsch fit of a
/// rotation and a translation; with `translation_only` the rotation must be the identity.
fn rigid_image(reference: &[[f64; 3]], now: &[[f64; 3]], tol: f64, translation_only: bool) -> bool {
    let n = reference.len() as f64;
    let centroid = |p: &[[f64; 3]]| {
        let mut c = Vector3::zeros();
        p.iter().for_each(|q| c += Vector3::from(*q));
        c / n
    };
    let (c0, c1) = (centroid(reference), centroid(now));
    let mut h = Matrix3::zeros();
    for (p, q) in reference.iter().zip(now) {
        h += (Vector3::from(*p) - c0) * (Vector3::from(*q) - c1).transpose();
    }
    let r = if translation_only {
        Matrix3::identity()
    } else {
        let svd = h.svd(true, true);
        let (u, vt) = (svd.u.expect("u"), svd.v_t.expect("v_t"));
        let d = (vt.transpose() * u.transpose()).determinant().signum();
        vt.transpose() * Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, d)) * u.transpose()
    };
    reference.iter().zip(now).all(|(p, q)| (r * (Vector3::from(*p) - c0) + c1 - Vector3::from(*q)).norm() <= tol)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::uvlm::steady::tests::{flow, rectangle};
    use crate::uvlm::{UnsteadyOptions, UnsteadyUvlm, WakeModel};

    #[test]
    fn influence_matrix_is_the_one_the_first_unsteady_step_solves() {
        // At the impulsive start there is no wake: AIC Γ = −U∞·n at every collocation point.
        let l = rectangle(4.0, 3, 5);
        let f = flow(0.05, 0.5);
        let z = l.reference_points();
        let zd = vec![0.0; z.len()];
        let a = influence_matrix(&l, &z, &f).unwrap();
        let opts = UnsteadyOptions {
            dt: l.trailing_edge_panel_length() / f.speed(),
            wake_length: 4.0,
            wake: WakeModel::Prescribed,
            flow: f.clone(),
        };
        let mut s = UnsteadyUvlm::new(&l, opts).unwrap();
        s.step(&z, &zd).unwrap();
        let (n, gamma) = (s.gamma().len(), s.gamma());
        let mut geom = BoundGeometry::new(&l);
        geom.update(&z, &zd, &f.compressibility());
        for i in 0..n {
            let lhs: f64 = (0..n).map(|j| a[j * n + i] * gamma[j]).sum();
            let rhs = -(0..3).map(|k| f.u_inf[k] * geom.normal[i][k]).sum::<f64>();
            assert!((lhs - rhs).abs() < 1e-12 * f.speed(), "panel {i}: {lhs} vs {rhs}");
        }
    }

    #[test]
    fn kabsch_accepts_rotations_and_refuses_deformation() {
        let pts: Vec<[f64; 3]> = (0..20).map(|k| [k as f64 * 0.1, (k * k) as f64 * 0.01, (k % 3) as f64 * 0.05]).collect();
        let (s, c) = 0.3f64.sin_cos();
        let moved: Vec<[f64; 3]> = pts.iter().map(|p| [c * p[0] + s * p[2] + 1.0, p[1] - 2.0, -s * p[0] + c * p[2]]).collect();
        assert!(rigid_image(&pts, &moved, 1e-12, false));
        assert!(!rigid_image(&pts, &moved, 1e-12, true));
        let mut bent = moved.clone();
        bent[7][2] += 1e-6;
        assert!(!rigid_image(&pts, &bent, 1e-9, false));
    }
}
