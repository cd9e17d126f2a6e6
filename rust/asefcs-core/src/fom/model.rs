//! The coupled full-order model: modal structure, coupling map and UVLM, stepped in time with
//! sub-iterations (the paper's Sec. II and V).
//!
//! One step t_n → t_{n+1} with the hinge moments H held over the step (the FCS output of the
//! previous sample, the paper's one-step delay):
//!
//! 1. predict the generalised aerodynamic force f⁰_{n+1} = 2 f_n − f_{n−1} (modal structure: the
//!    modal force; nonlinear structure: the nodal loads of the carrying nodes);
//! 2. advance the structure (generalised-α; on the nonlinear structure with Newton iterations)
//!    under f^k_{n+1} and the hinge moments (XᵀTᵢᵀ H, or Tᵢᵀ H on the nodes), in `substeps`
//!    structural steps of Δt/n under the force interpolated linearly from f_n to f^k_{n+1}
//!    (structural sub-cycling: the lattice's convection rule fixes Δt, the structure's period
//!    error falls as (Δt/n)²);
//! 3. place the lattice on the new structural state through the coupling map and advance the
//!    aerodynamics (`aero`: the UVLM from its state at t_n, kept aside so the step can be redone,
//!    or the TSD's Newton iterations from its last trial);
//! 4. the lattice force gives g^k = Xᵀ Lᵀ f_lattice (nonlinear: Lᵀ f_lattice); stop when ‖g^k − f^k‖ ≤ tol ‖g^k‖, else
//!    f^{k+1} = f^k + ω_k (g^k − f^k) with Aitken's dynamic relaxation (Küttler & Wall, Comput.
//!    Mech. 43, 2008): ω_0 = 1, ω_k = −ω_{k−1} r_{k−1}·(r_k − r_{k−1}) / ‖r_k − r_{k−1}‖², r = g − f.
//!
//! The static aeroelastic equilibrium (the starting point) is the fixed point
//! Ω² d = Xᵀ Lᵀ f_steady(d) + XᵀTᵢᵀ H of the steady aerodynamics on the deformed shape (nonlinear:
//! f_int(q) = Tᵀ (Lᵀ f_steady(q) + Tᵢᵀ H), each update by Newton iterations): the steady vortex
//! lattice with the wake length of the time-stepping solver, or the steady TSD solution (the
//! transonic flow, shocks included), so that the unsteady run starts exactly steady.

use super::aero::FomAero;
use super::coupling::CouplingMap;
use super::nonlinear::NonlinearFom;
use super::structure::{ModalFom, ModalState};
use crate::uvlm::{Lattice, Loads, Par, UnsteadyOptions};
use crate::CoreError;

/// Resolution of the static equilibrium with the TSD, and the generalised force (over q S times the
/// largest mode shape value) below which its steady loads are solver noise.
const TSD_STATIC_TOLERANCE: f64 = 1e-6;
const TSD_NOISE: f64 = 1e-7;

/// Sub-iteration settings.
#[derive(Debug, Clone, PartialEq)]
pub struct CouplingOptions {
    /// Relative tolerance on the generalised aerodynamic force between sub-iterations.
    pub tolerance: f64,
    /// Sub-iterations allowed per step (1: the predictor alone, explicit coupling).
    pub max_iterations: usize,
}

/// Outcome of one step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepReport {
    pub iterations: usize,
    pub residual: f64,
    pub converged: bool,
}

/// The static aeroelastic equilibrium.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticSolution {
    pub d: Vec<f64>,
    pub loads: Loads,
    pub iterations: usize,
    pub residual: f64,
}

/// The structural side of the FOM seen by the coupling: the linear modal structure or the
/// geometrically nonlinear FEM.
#[derive(Debug, Clone)]
pub enum FomStructure {
    Modal(Box<ModalFom>),
    Nonlinear(Box<NonlinearFom>),
}

impl FomStructure {
    fn check(&self, n_nodes: usize) -> Result<(), CoreError> {
        match self {
            FomStructure::Modal(s) => s.check(n_nodes),
            FomStructure::Nonlinear(s) if s.n_carriers() != n_nodes => Err(CoreError::Shape {
                what: "fom carriers",
                expected: format!("{n_nodes} carrying nodes"),
                got: format!("{}", s.n_carriers()),
            }),
            FomStructure::Nonlinear(_) => Ok(()),
        }
    }
    /// Modal coordinates reported (the modes, or the projections on them).
    pub fn n_modes(&self) -> usize {
        match self {
            FomStructure::Modal(s) => s.n_modes(),
            FomStructure::Nonlinear(s) => s.n_modes(),
        }
    }
    /// Structural coordinates: modal d, or the reduced DOFs q.
    pub fn n_coordinates(&self) -> usize {
        match self {
            FomStructure::Modal(s) => s.n_modes(),
            FomStructure::Nonlinear(s) => s.n_reduced(),
        }
    }
    fn n_force(&self, n_nodes: usize) -> usize {
        match self {
            FomStructure::Modal(s) => s.n_modes(),
            FomStructure::Nonlinear(_) => 6 * n_nodes,
        }
    }
    pub fn n_inputs(&self) -> usize {
        match self {
            FomStructure::Modal(s) => s.n_inputs,
            FomStructure::Nonlinear(s) => s.n_inputs(),
        }
    }
    pub fn n_sensors(&self) -> usize {
        match self {
            FomStructure::Modal(s) => s.n_sensors(),
            FomStructure::Nonlinear(s) => s.n_sensors(),
        }
    }
    fn set_hinge(&mut self, hinge: &[f64]) {
        match self {
            FomStructure::Modal(s) => s.set_hinge(hinge),
            FomStructure::Nonlinear(s) => s.set_hinge(hinge),
        }
    }
    fn nodal_motion(&self, x: &[f64], v: &[f64], u: &mut [f64], w: &mut [f64]) {
        match self {
            FomStructure::Modal(s) => s.nodal_motion(x, v, u, w),
            FomStructure::Nonlinear(s) => s.nodal_motion(x, v, u, w),
        }
    }
    fn generalised_force(&self, nodal: &[f64], out: &mut [f64]) {
        match self {
            FomStructure::Modal(s) => s.generalised_force(nodal, out),
            FomStructure::Nonlinear(_) => out.copy_from_slice(nodal),
        }
    }
    /// Committed structural coordinates, rates and the method's acceleration variable.
    pub fn coordinates(&self) -> (&[f64], &[f64], &[f64]) {
        match self {
            FomStructure::Modal(s) => (&s.state().d, &s.state().v, &s.state().a),
            FomStructure::Nonlinear(s) => s.coordinates(),
        }
    }
    /// Modal coordinates of structural coordinates `x`.
    pub fn modal(&self, x: &[f64]) -> Vec<f64> {
        match self {
            FomStructure::Modal(_) => x.to_vec(),
            FomStructure::Nonlinear(s) => s.modal(x),
        }
    }
    /// Physical acceleration of the structural coordinates at t_n.
    pub fn acceleration(&self) -> &[f64] {
        match self {
            FomStructure::Modal(s) => s.acceleration(),
            FomStructure::Nonlinear(s) => s.acceleration(),
        }
    }
}

/// The full-order model in time.
#[derive(Debug, Clone)]
pub struct Fom {
    lattice: Lattice,
    coupling: CouplingMap,
    structure: FomStructure,
    coupling_opts: CouplingOptions,
    aero: FomAero,
    reference: Vec<f64>,
    f_aero: Vec<f64>,
    f_prev: Vec<f64>,
    f_next: Vec<f64>,
    u_nodal: Vec<f64>,
    v_nodal: Vec<f64>,
    nodal_f: Vec<f64>,
    zeta: Vec<f64>,
    zeta_dot: Vec<f64>,
    step_index: u64,
    force_floor: f64,
    /// The hinge moments set last (held over the last step).
    hinge: Vec<f64>,
}

fn l2(v: impl Iterator<Item = f64>) -> f64 {
    v.map(|x| x * x).sum::<f64>().sqrt()
}

impl Fom {
    /// The FOM with the UVLM.
    pub fn new(
        lattice: &Lattice,
        coupling: CouplingMap,
        structure: FomStructure,
        uvlm: UnsteadyOptions,
        coupling_opts: CouplingOptions,
    ) -> Result<Self, CoreError> {
        uvlm.flow.check()?;
        let aero = FomAero::uvlm(lattice, uvlm)?;
        Self::with_aero(lattice, coupling, structure, aero, coupling_opts)
    }

    /// The FOM with either aerodynamic model.
    pub fn with_aero(
        lattice: &Lattice,
        coupling: CouplingMap,
        structure: FomStructure,
        aero: FomAero,
        coupling_opts: CouplingOptions,
    ) -> Result<Self, CoreError> {
        if coupling.n_points() != lattice.n_points() {
            return Err(CoreError::Shape {
                what: "fom coupling",
                expected: format!("{} lattice points", lattice.n_points()),
                got: format!("{}", coupling.n_points()),
            });
        }
        structure.check(coupling.n_nodes())?;
        if !(coupling_opts.tolerance.is_finite() && coupling_opts.tolerance > 0.0) || coupling_opts.max_iterations == 0 {
            return Err(CoreError::Invalid {
                what: "fom coupling options",
                reason: "expected tolerance > 0 and max_iterations >= 1".into(),
            });
        }
        let reference: Vec<f64> = lattice.surfaces.iter().flat_map(|s| s.points.iter().flatten().copied()).collect();
        let (nn, np) = (coupling.n_nodes(), lattice.n_points());
        let n_g = structure.n_force(nn);
        let q_inf = aero.dynamic_pressure();
        let shape_max = match &structure {
            FomStructure::Modal(s) => s.shapes.iter().fold(0.0f64, |a, &b| a.max(b.abs())),
            FomStructure::Nonlinear(_) => 1.0,
        };
        let force_floor = 1e-12 * q_inf * lattice.area() * shape_max.max(1e-30);
        Ok(Fom {
            lattice: lattice.clone(),
            coupling,
            coupling_opts,
            aero,
            reference,
            f_aero: vec![0.0; n_g],
            f_prev: vec![0.0; n_g],
            f_next: vec![0.0; n_g],
            u_nodal: vec![0.0; 6 * nn],
            v_nodal: vec![0.0; 6 * nn],
            nodal_f: vec![0.0; 6 * nn],
            zeta: vec![0.0; 3 * np],
            zeta_dot: vec![0.0; 3 * np],
            step_index: 0,
            force_floor,
            hinge: vec![0.0; structure.n_inputs()],
            structure,
        })
    }

    pub fn structure(&self) -> &FomStructure {
        &self.structure
    }
    pub fn n_modes(&self) -> usize {
        self.structure.n_modes()
    }
    pub fn n_coordinates(&self) -> usize {
        self.structure.n_coordinates()
    }
    pub fn n_inputs(&self) -> usize {
        self.structure.n_inputs()
    }
    pub fn n_sensors(&self) -> usize {
        self.structure.n_sensors()
    }
    pub fn dt(&self) -> f64 {
        self.aero.dt()
    }
    pub fn step_index(&self) -> u64 {
        self.step_index
    }
    /// Committed structural coordinates (modal d or reduced q), rates and acceleration variable.
    pub fn coordinates(&self) -> (&[f64], &[f64], &[f64]) {
        self.structure.coordinates()
    }
    /// The modal state at t_n (the modal structure's own; the nonlinear structure's projections).
    pub fn state(&self) -> ModalState {
        let (x, v, a) = self.coordinates();
        ModalState { d: self.structure.modal(x), v: self.structure.modal(v), a: self.structure.modal(a) }
    }
    /// Physical modal acceleration at t_n (projected, on the nonlinear structure).
    pub fn acceleration(&self) -> Vec<f64> {
        self.structure.modal(self.structure.acceleration())
    }
    /// Generalised aerodynamic force at t_n and at t_{n−1}.
    pub fn aero_force(&self) -> (&[f64], &[f64]) {
        (&self.f_aero, &self.f_prev)
    }
    pub fn loads(&self) -> &Loads {
        self.aero.loads()
    }
    /// Lattice point positions at t_n (3 per point).
    pub fn zeta(&self) -> &[f64] {
        &self.zeta
    }
    /// Displacements of the carrying nodes at the last lattice placement (6 per node).
    pub fn nodal_displacements(&self) -> &[f64] {
        &self.u_nodal
    }
    pub fn aero(&self) -> &FomAero {
        &self.aero
    }
    pub fn aero_mut(&mut self) -> &mut FomAero {
        &mut self.aero
    }
    /// Run the UVLM's AIC factorisations and solves with `par` (see `UnsteadyUvlm::set_lu_parallelism`;
    /// the TSD's parallelism is rayon's).
    pub fn set_lu_parallelism(&mut self, par: Par) {
        self.aero.set_lu_parallelism(par);
    }
    /// Largest distance of a lattice point from its reference position (m).
    pub fn max_displacement(&self) -> f64 {
        self.zeta.chunks(3).zip(self.reference.chunks(3)).map(|(a, b)| l2((0..3).map(|i| a[i] - b[i]))).fold(0.0, f64::max)
    }

    /// Nodal displacements and velocities of the structural coordinates at the carrying nodes,
    /// then the lattice.
    fn place_lattice(&mut self, x: &[f64], v: &[f64]) {
        self.structure.nodal_motion(x, v, &mut self.u_nodal, &mut self.v_nodal);
        self.coupling.lattice_motion(&self.u_nodal, &self.v_nodal, &mut self.zeta, &mut self.zeta_dot);
    }

    /// Generalised force of the lattice point forces `loads` at the current lattice.
    fn generalised_force(&mut self, loads: &Loads, out: &mut [f64]) {
        let f: Vec<f64> = loads.point_forces.iter().flatten().copied().collect();
        self.coupling.nodal_loads(&f, &self.zeta, &self.u_nodal, &mut self.nodal_f);
        self.structure.generalised_force(&self.nodal_f, out);
    }

    fn set_hinge(&mut self, hinge: &[f64]) -> Result<(), CoreError> {
        let n_i = self.n_inputs();
        if hinge.len() != n_i {
            return Err(CoreError::Shape { what: "fom hinge moments", expected: format!("({n_i},)"), got: format!("({},)", hinge.len()) });
        }
        if hinge.iter().any(|v| !v.is_finite()) {
            return Err(CoreError::NonFinite { what: "fom hinge moments" });
        }
        self.structure.set_hinge(hinge);
        self.hinge.copy_from_slice(hinge);
        Ok(())
    }

    /// The static aeroelastic equilibrium under hinge moments `hinge` (fixed point of
    /// x = S(f(x)), S the structure's static response; `rigid`: the undeformed shape, x = 0).
    /// The solution's `d` holds the structural coordinates.
    pub fn static_equilibrium(
        &mut self,
        hinge: &[f64],
        rigid: bool,
        tolerance: f64,
        max_iterations: usize,
    ) -> Result<StaticSolution, CoreError> {
        self.set_hinge(hinge)?;
        let n = self.n_coordinates();
        let n_g = self.f_aero.len();
        let (mut d, mut f) = (vec![0.0; n], vec![0.0; n_g]);
        let zero = vec![0.0; n];
        let mut residual = f64::INFINITY;
        // The TSD's steady solutions carry the iteration error of its tolerance: its fixed point is
        // resolved to TSD_STATIC_TOLERANCE, and loads below TSD_NOISE q S of the generalised force
        // (an unloaded equilibrium: a symmetric section at zero incidence) are that noise.
        let tsd = self.aero.is_tsd();
        let tolerance = if tsd { tolerance.max(TSD_STATIC_TOLERANCE) } else { tolerance };
        for it in 1..=max_iterations.max(1) {
            self.place_lattice(&d, &zero);
            let loads = self.aero.steady(&self.lattice, &self.zeta, &self.zeta_dot)?;
            self.generalised_force(&loads, &mut f);
            if rigid {
                return Ok(StaticSolution { d, loads, iterations: 1, residual: 0.0 });
            }
            let new = match &mut self.structure {
                FomStructure::Modal(s) => s.static_update(&f)?,
                FomStructure::Nonlinear(s) => s.static_update(&d, &f, None)?,
            };
            let change = l2(new.iter().zip(&d).map(|(a, b)| a - b));
            let size = l2(new.iter().copied());
            if !size.is_finite() {
                return Err(CoreError::Invalid { what: "fom static equilibrium", reason: "diverged (above the divergence speed?)".into() });
            }
            d = new;
            // Reduced DOFs (m, rad) below 1e-12 are rounding noise of the internal force.
            let floor = if matches!(self.structure, FomStructure::Nonlinear(_)) { 1e-12 } else { 0.0 };
            let noise = tsd && l2(f.iter().copied()) <= TSD_NOISE / 1e-12 * self.force_floor;
            residual = if size > floor && !noise { change / size } else { 0.0 };
            if residual <= tolerance {
                self.place_lattice(&d, &zero);
                let loads = self.aero.steady(&self.lattice, &self.zeta, &self.zeta_dot)?;
                return Ok(StaticSolution { d, loads, iterations: it, residual });
            }
        }
        Err(CoreError::Invalid {
            what: "fom static equilibrium",
            reason: format!("no convergence in {max_iterations} iterations (relative change {residual:.3e}; above the divergence speed?)"),
        })
    }

    /// The static deflection about the structural coordinates `x` under the extra generalised
    /// load `extra` (modal forces, or reduced loads of the nonlinear structure) added to the
    /// steady aerodynamic loads at `x` (`aero`) and the hinge moments `hinge`: modal,
    /// x + Ω⁻² extra; nonlinear, the solution of f_int(q) = Tᵀ f(x) + extra by Newton iterations
    /// from x. The initial condition "deflected in a mode shape" of the nonlinear structure, whose
    /// stiff DOFs a linear mode shape would leave out of balance.
    pub fn deflected(&mut self, x: &[f64], extra: &[f64], aero: bool, hinge: &[f64]) -> Result<Vec<f64>, CoreError> {
        let n = self.n_coordinates();
        if x.len() != n || extra.len() != n {
            return Err(CoreError::Shape {
                what: "fom deflection",
                expected: format!("({n},)"),
                got: format!("({},), ({},)", x.len(), extra.len()),
            });
        }
        self.set_hinge(hinge)?;
        let mut f = vec![0.0; self.f_aero.len()];
        if aero {
            self.place_lattice(x, &vec![0.0; n]);
            let loads = self.aero.steady(&self.lattice, &self.zeta, &self.zeta_dot)?;
            self.generalised_force(&loads, &mut f);
        }
        match &mut self.structure {
            FomStructure::Modal(s) => Ok(s.modal.omega.iter().enumerate().map(|(j, w)| x[j] + extra[j] / (w * w)).collect()),
            FomStructure::Nonlinear(s) => s.static_update(x, &f, Some(extra)),
        }
    }

    /// Start at structural coordinates `x` and rates `v` from the steady flow about that shape,
    /// with hinge moments `hinge`.
    pub fn start(&mut self, x: &[f64], v: &[f64], hinge: &[f64]) -> Result<(), CoreError> {
        let n = self.n_coordinates();
        if x.len() != n || v.len() != n {
            return Err(CoreError::Shape {
                what: "fom initial state",
                expected: format!("({n},)"),
                got: format!("({},), ({},)", x.len(), v.len()),
            });
        }
        if x.iter().chain(v).any(|x| !x.is_finite()) {
            return Err(CoreError::NonFinite { what: "fom initial state" });
        }
        self.set_hinge(hinge)?;
        self.place_lattice(x, v);
        let loads = self.aero.start(&self.zeta, &self.zeta_dot)?;
        let mut f = vec![0.0; self.f_aero.len()];
        self.generalised_force(&loads, &mut f);
        self.f_aero.copy_from_slice(&f);
        self.f_prev.copy_from_slice(&f);
        match &mut self.structure {
            FomStructure::Modal(s) => s.start(x, v, &f),
            FomStructure::Nonlinear(s) => s.start(x, v, &f)?,
        }
        self.step_index = 0;
        Ok(())
    }

    /// Advance one step with the hinge moments `hinge` (N m, one per input) held over it.
    pub fn step(&mut self, hinge: &[f64]) -> Result<StepReport, CoreError> {
        self.set_hinge(hinge)?;
        let m = self.f_aero.len();
        let h = self.dt();
        let mut guess: Vec<f64> = (0..m).map(|j| 2.0 * self.f_aero[j] - self.f_prev[j]).collect();
        self.aero.begin_step();
        let mut report = StepReport { iterations: 0, residual: f64::INFINITY, converged: false };
        let (mut r_prev, mut omega) = (vec![0.0; m], 1.0);
        for k in 0..self.coupling_opts.max_iterations {
            let (d, v) = match &mut self.structure {
                FomStructure::Modal(s) => s.solve(h, &self.f_aero, &guess),
                FomStructure::Nonlinear(s) => s.solve(&self.f_aero, &guess)?,
            };
            if d.iter().chain(&v).any(|x| !x.is_finite()) {
                return Err(CoreError::NonFinite { what: "fom structural state" });
            }
            self.place_lattice(&d, &v);
            let loads = self.aero.trial(k, &self.zeta, &self.zeta_dot)?;
            let mut f = std::mem::take(&mut self.f_next);
            self.generalised_force(&loads, &mut f);
            let change = l2(f.iter().zip(&guess).map(|(a, b)| a - b));
            let size = l2(f.iter().copied()).max(self.force_floor);
            report = StepReport { iterations: k + 1, residual: change / size, converged: change <= self.coupling_opts.tolerance * size };
            let r: Vec<f64> = f.iter().zip(&guess).map(|(a, b)| a - b).collect();
            if k > 0 {
                let (mut num, mut den) = (0.0, 0.0);
                for j in 0..m {
                    let dr = r[j] - r_prev[j];
                    num += r_prev[j] * dr;
                    den += dr * dr;
                }
                if den > 0.0 {
                    omega = (-omega * num / den).clamp(0.05, 2.0);
                }
            }
            self.f_next = f;
            if report.converged {
                break;
            }
            guess.iter_mut().zip(&r).for_each(|(g, rj)| *g += omega * rj);
            r_prev = r;
        }
        self.aero.commit();
        match &mut self.structure {
            FomStructure::Modal(s) => s.accept(&self.f_next),
            FomStructure::Nonlinear(s) => s.accept(&self.f_next)?,
        }
        self.f_prev.copy_from_slice(&self.f_aero);
        self.f_aero.copy_from_slice(&self.f_next);
        self.step_index += 1;
        Ok(report)
    }

    /// The IMU signals at t_n (6 per sensor, channels ax ay az p q r): accelerations of the
    /// translation rows and rates of the rotation rows (Eq. 10–11).
    pub fn sensors(&self, out: &mut [f64]) {
        match &self.structure {
            FomStructure::Modal(s) => s.sensors(out),
            FomStructure::Nonlinear(s) => s.sensors(out),
        }
    }

    /// What a replay of the last accepted step needs. With the UVLM, the hinge moments held over it:
    /// the replay redoes the step, sub-iterations and all (its later sub-iterations reuse the first's
    /// AIC and old-wake velocity, so the step costs little more than one UVLM solve, and only a
    /// step redone as the run did it repeats it bitwise). With the TSD, which is restored from its
    /// state and not replayed, the structure's record (modal: d and v; nonlinear: the final load
    /// guess and the hinge moments, from which it redoes the step bitwise) and the step's
    /// generalised force.
    pub fn replay_record(&self) -> Vec<f64> {
        if !self.aero.is_tsd() {
            return self.hinge.clone();
        }
        let mut record = match &self.structure {
            FomStructure::Modal(s) => s.replay_record(),
            FomStructure::Nonlinear(s) => s.replay_record(),
        };
        record.extend_from_slice(&self.f_aero);
        record
    }

    /// Rebuild the state of an earlier run from the record of one of its steps
    /// ([`Self::replay_record`]; checkpoint resume): with the UVLM the step redone with its hinge
    /// moments; with the TSD, which is not stepped (the record carries its generalised force and
    /// the checkpoint its state), the structure's step (the modal structure is not stepped, the
    /// nonlinear one redoes its step from the generalised forces at its start, which the replay
    /// carries along as the run did).
    pub fn replay_step(&mut self, record: &[f64]) -> Result<(), CoreError> {
        let n_g = self.f_aero.len();
        if !self.aero.is_tsd() {
            if record.len() != self.hinge.len() {
                return Err(CoreError::Shape {
                    what: "fom replay record",
                    expected: format!("({},) hinge moments", self.hinge.len()),
                    got: format!("({},)", record.len()),
                });
            }
            return self.step(record).map(|_| ());
        }
        if record.len() < n_g {
            return Err(CoreError::Shape {
                what: "fom replay record",
                expected: format!("at least ({n_g},)"),
                got: format!("({},)", record.len()),
            });
        }
        let structural = &record[..record.len() - n_g];
        let (d, v) = match &mut self.structure {
            FomStructure::Modal(s) => s.replay(structural)?,
            FomStructure::Nonlinear(s) => s.replay(&self.f_aero, structural)?,
        };
        self.place_lattice(&d, &v);
        let mut f = std::mem::take(&mut self.f_next);
        f.copy_from_slice(&record[record.len() - n_g..]);
        self.f_prev.copy_from_slice(&self.f_aero);
        self.f_aero.copy_from_slice(&f);
        self.f_next = f;
        Ok(())
    }

    /// Restore the structural side of a checkpoint (after the replay): the coordinates (checked
    /// against the replay on the nonlinear structure), forces, hinge moments and step index.
    pub fn restore(&mut self, state: ModalState, f_aero: &[f64], f_prev: &[f64], hinge: &[f64], step_index: u64) -> Result<(), CoreError> {
        let (n, n_g) = (self.n_coordinates(), self.f_aero.len());
        if [state.d.len(), state.v.len(), state.a.len()].iter().any(|&k| k != n) || f_aero.len() != n_g || f_prev.len() != n_g {
            return Err(CoreError::Shape {
                what: "fom checkpoint",
                expected: format!("({n},) coordinates, ({n_g},) forces"),
                got: "other sizes".into(),
            });
        }
        self.set_hinge(hinge)?;
        self.place_lattice(&state.d, &state.v);
        match &mut self.structure {
            FomStructure::Modal(s) => s.restore(state, f_aero),
            FomStructure::Nonlinear(s) => s.restore(&state.d, &state.v, &state.a, f_aero)?,
        }
        self.f_aero.copy_from_slice(f_aero);
        self.f_prev.copy_from_slice(f_prev);
        self.step_index = step_index;
        Ok(())
    }
}
