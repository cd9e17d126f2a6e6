//! The time-stepping UVLM (Katz & Plotkin, 2nd ed., §13.12).
//!
//! Each [`UnsteadyUvlm::step`] takes the lattice point positions and velocities at t_n and
//!
//! 1. convects the wake by U∞ Δt (prescribed wake) or by (U∞ + u) Δt with u the velocity induced
//!    by all rings at the wake points (free wake), and sheds a row carrying the previous
//!    trailing-edge circulation (the discrete Kutta condition);
//! 2. updates the bound rings;
//! 3. solves AIC Γ = −(U∞ − ζ̇_c + u_wake)·n with the kept factorisation: directly if the lattice
//!    moved rigidly, by iterative refinement on the rebuilt AIC if it deformed, refactorising only
//!    if that stops converging fast (see `aic`);
//! 4. computes the loads with ∂Γ/∂t by the second-order backward difference (first order on the
//!    first step).
//!
//! Sub-iterations: the FOM's coupler redoes a step from the state at t_n (restored with
//! `clone_from`) with lattices that differ by its corrections, micrometres. A redone step whose
//! lattice points all lie within [`REUSE_TOLERANCE`] times the shortest panel side of the step's
//! first lattice takes that lattice's AIC and the velocity of the wake's old segments (all but
//! those on the shedding line) from the first, and evaluates only the newest wake row again: the
//! later sub-iterations cost a small part of the first. On the fighter FOM (1 s, 3 sub-iterations
//! a step) the modal coordinates differ from evaluating everything anew by 5e-11 of their largest
//! value and the sensors by 1.1e-8, against the coupling tolerance of 1e-5.
//!
//! Convection rule: the wake panels continue the trailing-edge row, so Δt |U∞| must equal the mean
//! chordwise length of the trailing-edge panels (to 1 %); the ring offset of a quarter panel then
//! puts the newest shed vortex 0.25 U∞ Δt behind the trailing edge, as K&P recommend. Nothing is
//! allocated after construction, whether the lattice moves rigidly or deforms: refactorising
//! reuses the factorisation's buffer and workspace (`tests/uvlm_allocation.rs`; with the default,
//! sequential, factorisation: faer's parallel matrix product allocates at every call).

use super::aic::{AssembledAic, Influence, SteadyWake};
use super::biot_savart::{induced_velocity, Segments, Soa3};
use super::grid_kernel::{sheet_velocity, Part};
use super::lu::DEFAULT_PARALLELISM;
use super::panels::{dot, BoundGeometry};
use super::steady::solve_on;
use super::wake::{OldWakeVelocity, Wake};
use super::{check_points, loads, Compressibility, FlowOptions, Lattice, Loads, RigidMotion};
use crate::CoreError;
use faer::Par;
use std::sync::atomic::{AtomicU64, Ordering};

/// Default distance, times the shortest panel side, that the lattice points may move between the
/// coupler's sub-iterations of one step with the first sub-iteration's AIC and old-wake velocity
/// kept ([`UnsteadyUvlm::set_reuse_tolerance`]). Both change by about δ/h of themselves for a move
/// δ, h a collocation point's distance from the nearest ring side or wake segment (at least a
/// quarter of the shortest side): 1e-6 keeps that change a tenth of the FOM's coupling tolerance
/// (1e-5), and far above the sub-iterations' corrections (on the fighter at most 1.1e-7 m,
/// 4e-7 of its shortest side).
pub const REUSE_TOLERANCE: f64 = 1e-6;

/// Stamps identifying a solver state: each step, start and new solver takes the next one.
static NEXT_STAMP: AtomicU64 = AtomicU64::new(1);

fn new_stamp() -> u64 {
    NEXT_STAMP.fetch_add(1, Ordering::Relaxed)
}

/// How the wake moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WakeModel {
    /// Convected with the free stream (the default; linear theory's flat wake).
    Prescribed,
    /// Convected with the local velocity (free-stream plus induced), using the vortex core.
    Free,
}

#[derive(Debug, Clone, PartialEq)]
pub struct UnsteadyOptions {
    pub flow: FlowOptions,
    /// Time step (s); see the convection rule in the module docs.
    pub dt: f64,
    /// Wake length (m) kept behind each surface; at least one reference chord.
    pub wake_length: f64,
    pub wake: WakeModel,
}

/// Time histories of a prescribed-motion run: one entry per step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct History {
    pub force: Vec<[f64; 3]>,
    pub moment: Vec<[f64; 3]>,
    /// Panel forces of every step (n_steps x n_panels), when recorded.
    pub panel_forces: Vec<[f64; 3]>,
}

/// The UVLM state: lattice, wakes, circulation history, factorised AIC and work buffers.
/// `clone_from` restores a backup without allocating (for the coupler's sub-iterations).
#[derive(Debug)]
pub struct UnsteadyUvlm {
    lattice: Lattice,
    opts: UnsteadyOptions,
    comp: Compressibility,
    geom: BoundGeometry,
    influence: Influence,
    max_refinements: usize,
    wakes: Vec<Wake>,
    gamma: Vec<f64>,
    gamma_prev: Vec<f64>,
    gamma_prev2: Vec<f64>,
    dgamma_dt: Vec<f64>,
    /// Solutions made so far (history available for ∂Γ/∂t).
    steps: usize,
    history: usize,
    segs: Segments,
    targets: Soa3,
    vel: Soa3,
    wake_vel: Soa3,
    loads: Loads,
    /// The state's identity, and the old wake's velocity of the state it was last computed for
    /// (kept by `clone_from`: the coupler restores the state of t_n before each sub-iteration).
    stamp: u64,
    old_wake: OldWakeVelocity,
    aic: AssembledAic,
    reuse_tolerance: f64,
    /// Each wake's points in Prandtl–Glauert coordinates (work buffers of the sheet kernel).
    sheet_points: Vec<Soa3>,
}

clone_by_fields!(UnsteadyUvlm {
    lattice,
    opts,
    comp,
    geom,
    influence,
    max_refinements,
    wakes,
    gamma,
    gamma_prev,
    gamma_prev2,
    dgamma_dt,
    steps,
    history,
    segs,
    targets,
    vel,
    wake_vel,
    loads,
    stamp,
    reuse_tolerance,
} keep { old_wake, aic, sheet_points });

/// The shortest chordwise or spanwise panel side of `lattice` undeformed (m).
fn shortest_side(geom: &BoundGeometry, lattice: &Lattice, comp: &Compressibility) -> f64 {
    let mut g = geom.clone();
    let zeta = lattice.reference_points();
    g.update(&zeta, &vec![0.0; zeta.len()], comp);
    g.len_c.iter().chain(&g.len_s).copied().fold(f64::INFINITY, f64::min)
}

impl UnsteadyUvlm {
    /// A solver for `lattice`; the first step starts from rest (Γ = 0, no wake) unless
    /// [`Self::start_steady`] is called first.
    pub fn new(lattice: &Lattice, opts: UnsteadyOptions) -> Result<Self, CoreError> {
        opts.flow.check()?;
        let u = opts.flow.speed();
        let c_ref = lattice.reference_chord();
        let invalid = |what, reason: String| Err(CoreError::Invalid { what, reason });
        if !(opts.dt.is_finite() && opts.dt > 0.0) {
            return invalid("uvlm dt", "expected a positive time step".into());
        }
        let panel = lattice.trailing_edge_panel_length();
        if ((opts.dt * u - panel) / panel).abs() > 0.01 {
            return invalid(
                "uvlm dt",
                format!(
                    "dt*|U| = {:.6e} m breaks the convection rule; expected dt = {:.6e} s (trailing-edge panel length {:.6e} m / |U|)",
                    opts.dt * u,
                    panel / u,
                    panel
                ),
            );
        }
        if !(opts.wake_length.is_finite() && opts.wake_length >= c_ref * (1.0 - 1e-9)) {
            return invalid("uvlm wake_length", format!("{} m is shorter than one chord ({c_ref} m)", opts.wake_length));
        }
        let rows = (opts.wake_length / (u * opts.dt)).round().max(1.0) as usize;
        let comp = opts.flow.compressibility();
        let geom = BoundGeometry::new(lattice);
        let shortest = shortest_side(&geom, lattice, &comp);
        let (n, np) = (geom.n_panels, geom.n_points);
        let wakes: Vec<Wake> = lattice.surfaces.iter().map(|s| Wake::new(s.n_s, rows, &vec![[0.0; 3]; s.n_s + 1])).collect();
        let n_wake_pts: usize = wakes.iter().map(|w| (w.max_rows + 1) * (w.n_s + 1)).sum();
        let n_segs: usize = wakes.iter().map(|w| 2 * (w.max_rows + 1) * (w.n_s + 1)).sum::<usize>() + 2 * (np + n);
        let zeros = vec![0.0; n];
        let sheet_points = wakes.iter().map(|w| Soa3::with_capacity((w.max_rows + 1) * (w.n_s + 1))).collect();
        Ok(UnsteadyUvlm {
            lattice: lattice.clone(),
            comp,
            influence: Influence::new(n, np, DEFAULT_PARALLELISM),
            max_refinements: 12,
            geom,
            wakes,
            gamma: zeros.clone(),
            gamma_prev: zeros.clone(),
            gamma_prev2: zeros.clone(),
            dgamma_dt: zeros,
            steps: 0,
            history: 0,
            segs: Segments::with_capacity(n_segs),
            sheet_points,
            targets: Soa3::with_capacity(n_wake_pts.max(n)),
            vel: Soa3::with_capacity(n_wake_pts.max(n)),
            wake_vel: Soa3::with_capacity(n),
            loads: Loads::new(n, np),
            stamp: new_stamp(),
            old_wake: OldWakeVelocity::with_capacity(n),
            aic: AssembledAic::new(n, np),
            reuse_tolerance: REUSE_TOLERANCE * shortest,
            opts,
        })
    }

    pub fn lattice(&self) -> &Lattice {
        &self.lattice
    }
    pub fn options(&self) -> &UnsteadyOptions {
        &self.opts
    }
    /// Ring circulations of the last solution (panel order).
    pub fn gamma(&self) -> &[f64] {
        &self.gamma
    }
    pub fn loads(&self) -> &Loads {
        &self.loads
    }
    /// Number of AIC factorisations so far (1 for a lattice that only moves rigidly, at M = 0).
    pub fn factorisations(&self) -> usize {
        self.influence.factorisations
    }
    /// Iterative-refinement sweeps allowed on the kept factorisation when the lattice deforms
    /// (default 12; 0 refactorises at every deformation).
    pub fn set_max_refinements(&mut self, sweeps: usize) {
        self.max_refinements = sweeps;
    }
    /// Run the AIC's factorisations and solves with `par` (default [`DEFAULT_PARALLELISM`]).
    pub fn set_lu_parallelism(&mut self, par: Par) {
        self.influence.set_parallelism(par);
    }
    pub fn lu_parallelism(&self) -> Par {
        self.influence.parallelism()
    }
    /// Distance (m) each lattice point may move between the sub-iterations of a coupled step with the
    /// first sub-iteration's AIC and old-wake velocity kept (default [`REUSE_TOLERANCE`] times the
    /// shortest panel side; 0: only at the very same points, which changes nothing bitwise).
    pub fn set_reuse_tolerance(&mut self, metres: f64) {
        self.reuse_tolerance = metres;
    }
    pub fn reuse_tolerance(&self) -> f64 {
        self.reuse_tolerance
    }
    /// Solves that took the AIC, and steps that took the old wake's velocity, from an earlier
    /// sub-iteration of the same step.
    pub fn reuses(&self) -> (usize, usize) {
        (self.aic.reuses, self.old_wake.reuses)
    }
    /// Number of iterative-refinement sweeps so far (deforming lattices).
    pub fn refinements(&self) -> usize {
        self.influence.refinements
    }
    /// Ring rows in the wake of each surface now.
    pub fn wake_rows(&self) -> Vec<usize> {
        self.wakes.iter().map(|w| w.rows).collect()
    }
    /// Wake points of surface `s` (active rows only).
    pub fn wake_points(&self, s: usize) -> &[[f64; 3]] {
        let w = &self.wakes[s];
        &w.points[..w.n_active_points()]
    }

    /// Start from the steady solution at `zeta` (moving with `zeta_dot`): the wake is filled along
    /// the free stream with the steady trailing-edge circulation, and ∂Γ/∂t starts at zero. The
    /// kept AIC factorisation is dropped, so a restart follows the path of a new solver bitwise.
    pub fn start_steady(&mut self, zeta: &[f64], zeta_dot: &[f64]) -> Result<&Loads, CoreError> {
        check_points(&self.lattice, zeta, zeta_dot)?;
        self.influence.forget();
        self.geom.update(zeta, zeta_dot, &self.comp);
        let f = &self.opts.flow;
        let u = f.speed();
        let length = self.wakes[0].max_rows as f64 * u * self.opts.dt;
        let wake = SteadyWake { direction: f.u_inf.map(|v| v / u), length };
        let vel = solve_on(&self.geom, f, wake, self.influence.parallelism(), &mut self.gamma)?;
        let step = f.u_inf.map(|v| v * self.opts.dt);
        for (s, w) in self.wakes.iter_mut().enumerate() {
            let l = self.geom.layout[s];
            let te = &self.gamma[l.pan(l.n_c - 1, 0)..l.pan(l.n_c - 1, 0) + l.n_s];
            w.fill_steady(self.geom.shedding_line(s), step, te);
        }
        self.gamma_prev.copy_from_slice(&self.gamma);
        self.gamma_prev2.copy_from_slice(&self.gamma);
        self.dgamma_dt.fill(0.0);
        self.history = 2;
        self.steps = 1;
        self.stamp = new_stamp();
        loads::compute(&self.geom, &self.gamma, &self.dgamma_dt, &vel, f.u_inf, f.rho, f.moment_point, &mut self.loads);
        Ok(&self.loads)
    }

    /// Advance one time step to lattice points `zeta` moving with `zeta_dot` (3 per point).
    pub fn step(&mut self, zeta: &[f64], zeta_dot: &[f64]) -> Result<&Loads, CoreError> {
        check_points(&self.lattice, zeta, zeta_dot)?;
        let (dt, u_inf) = (self.opts.dt, self.opts.flow.u_inf);
        if self.steps > 0 && self.opts.wake == WakeModel::Free {
            self.free_wake_velocities();
        }
        self.geom.update(zeta, zeta_dot, &self.comp);
        let mut offset = 0;
        for (s, w) in self.wakes.iter_mut().enumerate() {
            if self.steps == 0 {
                w.set_shedding_line(self.geom.shedding_line(s));
                continue;
            }
            let np = w.n_active_points();
            match self.opts.wake {
                WakeModel::Prescribed => w.convect(dt, |_| u_inf),
                WakeModel::Free => {
                    let v = &self.vel;
                    w.convect(dt, |k| [0, 1, 2].map(|i| u_inf[i] + [v.x[offset + k], v.y[offset + k], v.z[offset + k]][i]));
                }
            }
            offset += np;
            let l = self.geom.layout[s];
            let te = &self.gamma[l.pan(l.n_c - 1, 0)..l.pan(l.n_c - 1, 0) + l.n_s];
            w.shed(self.geom.shedding_line(s), te);
        }
        let core = self.opts.flow.core_radius;
        let keep = self.old_wake.holds_for(self.stamp, &self.geom.colloc_pg, self.reuse_tolerance);
        self.wake_vel.reset(self.geom.n_panels);
        let (wakes, points, comp, targets) = (&self.wakes, &mut self.sheet_points, &self.comp, &self.geom.colloc_pg);
        for (w, p) in wakes.iter().zip(points.iter_mut()) {
            sheet_velocity(&w.sheet(comp, p), Part::FirstRow, core, targets, &mut self.wake_vel);
        }
        let old = if keep {
            self.old_wake.reuse()
        } else {
            self.old_wake.evaluate(self.stamp, targets, |out| {
                for (w, p) in wakes.iter().zip(points.iter_mut()) {
                    sheet_velocity(&w.sheet(comp, p), Part::AfterFirstRow, core, targets, out);
                }
            })
        };
        for (v, w) in [(&mut self.wake_vel.x, &old.x), (&mut self.wake_vel.y, &old.y), (&mut self.wake_vel.z, &old.z)] {
            v.iter_mut().zip(w).for_each(|(a, b)| *a += b);
        }
        std::mem::swap(&mut self.gamma_prev2, &mut self.gamma_prev);
        std::mem::swap(&mut self.gamma_prev, &mut self.gamma);
        for p in 0..self.geom.n_panels {
            let w = self.comp.stretch(self.wake_vel.get(p));
            (self.wake_vel.x[p], self.wake_vel.y[p], self.wake_vel.z[p]) = (w[0], w[1], w[2]);
            let v = self.geom.colloc_vel[p];
            self.gamma[p] = -dot([0, 1, 2].map(|k| u_inf[k] - v[k] + w[k]), self.geom.normal[p]);
        }
        let reuse = (&mut self.aic, self.stamp, self.reuse_tolerance);
        self.influence.solve(&self.geom, &self.comp, core, self.max_refinements, reuse, &mut self.gamma)?;
        for p in 0..self.geom.n_panels {
            self.dgamma_dt[p] = if self.history >= 2 {
                (3.0 * self.gamma[p] - 4.0 * self.gamma_prev[p] + self.gamma_prev2[p]) / (2.0 * dt)
            } else {
                (self.gamma[p] - self.gamma_prev[p]) / dt
            };
        }
        self.history = (self.history + 1).min(2);
        self.steps += 1;
        self.stamp = new_stamp();
        let f = &self.opts.flow;
        loads::compute(&self.geom, &self.gamma, &self.dgamma_dt, &self.wake_vel, u_inf, f.rho, f.moment_point, &mut self.loads);
        Ok(&self.loads)
    }

    /// Run the prescribed rigid motions `motions`, one per step (the first one is the current
    /// step, or the steady start if `steady_start`), recording the loads.
    pub fn run_rigid(&mut self, motions: &[RigidMotion], steady_start: bool, record_panels: bool) -> Result<History, CoreError> {
        let n = 3 * self.lattice.n_points();
        let (mut zeta, mut zeta_dot) = (vec![0.0; n], vec![0.0; n]);
        let mut h = History::default();
        for (k, m) in motions.iter().enumerate() {
            self.lattice.rigid_motion(m, &mut zeta, &mut zeta_dot)?;
            let loads = if k == 0 && steady_start { self.start_steady(&zeta, &zeta_dot)? } else { self.step(&zeta, &zeta_dot)? };
            h.force.push(loads.force);
            h.moment.push(loads.moment);
            if record_panels {
                h.panel_forces.extend_from_slice(&loads.panel_forces);
            }
        }
        Ok(h)
    }

    /// Velocity induced by the bound rings and all wakes at every active wake point, into `vel`
    /// (physical), in wake order.
    fn free_wake_velocities(&mut self) {
        self.segs.clear();
        self.geom.push_segments(&self.gamma, &self.comp, &mut self.segs);
        self.targets.clear();
        for w in &self.wakes {
            w.push_segments(&self.comp, &mut self.segs);
            w.push_points(&self.comp, &mut self.targets);
        }
        self.vel.reset(self.targets.len());
        induced_velocity(&self.segs, self.opts.flow.core_radius, &self.targets, &mut self.vel);
        for k in 0..self.vel.len() {
            let v = self.comp.stretch(self.vel.get(k));
            (self.vel.x[k], self.vel.y[k], self.vel.z[k]) = (v[0], v[1], v[2]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::uvlm::steady::tests::{flow, rectangle};
    use crate::uvlm::SteadyVlm;

    fn options(l: &Lattice, alpha: f64, wake: WakeModel) -> UnsteadyOptions {
        let f = flow(alpha, 0.0);
        UnsteadyOptions { dt: l.trailing_edge_panel_length() / f.speed(), wake_length: 8.0, wake, flow: f }
    }

    #[test]
    fn impulsive_start_converges_to_the_steady_solution_with_one_factorisation() {
        let a = 0.05;
        let l = rectangle(6.0, 4, 6);
        let z = l.reference_points();
        let zd = vec![0.0; z.len()];
        let mut s = UnsteadyUvlm::new(&l, options(&l, a, WakeModel::Prescribed)).unwrap();
        let first = s.step(&z, &zd).unwrap().force[2];
        let mut last = 0.0;
        for _ in 0..60 {
            last = s.step(&z, &zd).unwrap().force[2];
        }
        let steady = SteadyVlm::solve(&l, &z, &zd, &flow(a, 0.0), 8.0).unwrap().loads.force[2];
        // After 60 steps (15 chords) the lift is within 2 % of the steady lift; the wake has started
        // well below it (Wagner: about one half, plus the impulsive added mass at the first step).
        assert!(((last - steady) / steady).abs() < 0.02, "{last} vs {steady}");
        assert!(first > steady, "added-mass spike at the impulsive start");
        assert_eq!(s.factorisations(), 1);
        assert_eq!(s.wake_rows(), vec![32]);
    }

    #[test]
    fn steady_start_stays_steady_and_rigid_pitch_reuses_the_factorisation() {
        let a = 0.05;
        let l = rectangle(4.0, 4, 4);
        let z = l.reference_points();
        let zd = vec![0.0; z.len()];
        let mut s = UnsteadyUvlm::new(&l, options(&l, a, WakeModel::Prescribed)).unwrap();
        let f0 = s.start_steady(&z, &zd).unwrap().force;
        let f1 = s.step(&z, &zd).unwrap().force;
        assert!((f1[2] - f0[2]).abs() < 1e-9 * f0[2].abs(), "{f0:?} {f1:?}");
        let (mut zeta, mut zeta_dot) = (z.clone(), zd.clone());
        let m = RigidMotion { pitch: 0.01, pivot: [0.25, 0.0, 0.0], ..Default::default() };
        l.rigid_motion(&m, &mut zeta, &mut zeta_dot).unwrap();
        s.step(&zeta, &zeta_dot).unwrap();
        assert_eq!(s.factorisations(), 1, "factorised at the first step, reused for the rigid pitch");
        let mut bent = zeta.to_vec();
        bent[2] += 1e-3;
        s.step(&bent, &zeta_dot).unwrap();
        assert_eq!(s.factorisations(), 1, "a small deformation is solved by refinement");
        assert!(s.refinements() >= 1);
    }

    #[test]
    fn refinement_on_the_kept_factorisation_equals_refactorising_each_step() {
        let l = rectangle(6.0, 4, 6);
        let z = l.reference_points();
        let zd = vec![0.0; z.len()];
        let run = |max_refinements| {
            let mut s = UnsteadyUvlm::new(&l, options(&l, 0.05, WakeModel::Prescribed)).unwrap();
            s.set_max_refinements(max_refinements);
            for k in 0..12 {
                // Bending: tip up by up to 2 % of the semi-span, growing each step.
                let bent: Vec<f64> = z.chunks(3).flat_map(|p| [p[0], p[1], p[2] + 0.002 * k as f64 * (p[1] / 3.0).powi(2) * 3.0]).collect();
                s.step(&bent, &zd).unwrap();
            }
            (s.gamma().to_vec(), s.factorisations(), s.refinements())
        };
        let (refined, f1, sweeps) = run(12);
        let (direct, f2, _) = run(0);
        assert_eq!(f2, 12);
        assert!(f1 < 4 && sweeps > 0, "{f1} factorisations, {sweeps} sweeps");
        for (a, b) in refined.iter().zip(&direct) {
            assert!((a - b).abs() < 1e-9 * direct.iter().fold(0.0f64, |m, g| m.max(g.abs())));
        }
    }

    /// Three sub-iterations of one step as the coupler runs them: the state at t_n kept aside, the
    /// step redone from it at lattices `bent(e)` for each `e`; the last solution and the reuses.
    fn sub_iterations(tolerance: f64, e: &[f64]) -> (Vec<f64>, (usize, usize)) {
        let l = rectangle(6.0, 4, 6);
        let z = l.reference_points();
        let zd = vec![0.0; z.len()];
        let bent = |e: f64| -> Vec<f64> { z.chunks(3).flat_map(|p| [p[0], p[1], p[2] + e * (p[1] / 3.0).powi(2)]).collect() };
        let mut s = UnsteadyUvlm::new(&l, options(&l, 0.05, WakeModel::Prescribed)).unwrap();
        s.set_reuse_tolerance(tolerance);
        for k in 0..8 {
            s.step(&bent(1e-3 * k as f64), &zd).unwrap();
        }
        let backup = s.clone();
        for &e in e {
            s.clone_from(&backup);
            s.step(&bent(e), &zd).unwrap();
        }
        (s.gamma().to_vec(), s.reuses())
    }

    #[test]
    fn sub_iterations_reuse_the_first_aic_and_old_wake_within_the_tolerance_only() {
        let tol = 1e-6; // metres; the corrections below move points by at most 4e-8 m
        let (first, near) = (8e-3, 8e-3 + 1e-8);
        // Micrometre corrections: both reused, and the solution within 1e-9 of the one solved afresh.
        let (kept, reuses) = sub_iterations(tol, &[first, near, near]);
        assert_eq!(reuses, (2, 2));
        let (fresh, none) = sub_iterations(0.0, &[first, near, near]);
        assert_eq!(none, (0, 0), "a tolerance of 0 reuses nothing at other points");
        let scale = fresh.iter().fold(0.0f64, |m, g| m.max(g.abs()));
        let worst = kept.iter().zip(&fresh).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(worst > 0.0 && worst < 1e-9 * scale, "{worst:e} of {scale:e}");
        // The very same lattice: reused even at a tolerance of 0, bitwise what solving again gives.
        let (same, reuses) = sub_iterations(0.0, &[first, first]);
        assert_eq!(reuses, (1, 1));
        assert_eq!(same, sub_iterations(0.0, &[first]).0);
        // A correction beyond the tolerance is solved afresh, and leaves the first one kept: the third
        // sub-iteration, back near the first lattice, reuses it.
        let (_, reuses) = sub_iterations(tol, &[first, first + 1e-3, near]);
        assert_eq!(reuses, (1, 1));
    }

    #[test]
    fn a_backup_restored_with_clone_from_replays_the_same_steps() {
        let l = rectangle(4.0, 4, 4);
        let z = l.reference_points();
        let zd: Vec<f64> = z.chunks(3).flat_map(|p| [0.0, 0.0, 0.1 * p[1]]).collect();
        let mut s = UnsteadyUvlm::new(&l, options(&l, 0.05, WakeModel::Free)).unwrap();
        for _ in 0..5 {
            s.step(&z, &zd).unwrap();
        }
        let mut backup = UnsteadyUvlm::new(&l, options(&l, 0.0, WakeModel::Free)).unwrap();
        backup.clone_from(&s);
        let first = s.step(&z, &zd).unwrap().clone();
        s.step(&z, &zd).unwrap();
        s.clone_from(&backup);
        assert_eq!(s.step(&z, &zd).unwrap(), &first);
    }

    #[test]
    fn free_wake_agrees_with_prescribed_wake_at_small_incidence() {
        let a = 0.02;
        let l = rectangle(4.0, 3, 4);
        let z = l.reference_points();
        let zd = vec![0.0; z.len()];
        let run = |model| {
            let mut o = options(&l, a, model);
            o.flow.core_radius = 0.02;
            let mut s = UnsteadyUvlm::new(&l, o).unwrap();
            (0..30).map(|_| s.step(&z, &zd).unwrap().force[2]).last().unwrap()
        };
        let (p, f) = (run(WakeModel::Prescribed), run(WakeModel::Free));
        assert!(((f - p) / p).abs() < 0.01, "{f} vs {p}");
        assert!(f != p, "the free wake moves");
    }

    #[test]
    fn bad_time_step_and_short_wake_are_refused() {
        let l = rectangle(4.0, 4, 4);
        let mut o = options(&l, 0.0, WakeModel::Prescribed);
        o.dt *= 1.5;
        assert!(UnsteadyUvlm::new(&l, o.clone()).unwrap_err().to_string().contains("convection rule"));
        o.dt /= 1.5;
        o.wake_length = 0.5;
        assert!(UnsteadyUvlm::new(&l, o).unwrap_err().to_string().contains("shorter than one chord"));
    }
}
