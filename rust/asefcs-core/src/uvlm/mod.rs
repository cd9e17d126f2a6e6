//! Unsteady vortex-lattice method (UVLM): the aerodynamics of the full-order model (the paper's
//! Sec. II; asefcs uses a UVLM in place of the paper's Euler CFD, see `docs/uvlm.md`).
//!
//! * [`lattice`]: surfaces, spacing, control surfaces — the lattice points.
//! * [`kinematics`]: prescribed rigid motion (plunge, pitch, control-surface rotation) of the points.
//! * [`biot_savart`]: the segment kernel with a vortex core; [`grid_kernel`]: the same law swept over
//!   a sheet of rings (a wake), one square root per grid point.
//! * [`steady`]: the steady vortex-lattice solution (straight wake along the free stream).
//! * [`unsteady`]: the time-stepping UVLM with a shed wake, prescribed or free.
//! * [`lu`]: the kept dense LU factorisation of the influence matrix (faer's).
//!
//! Both solvers take the lattice point positions and velocities (`zeta`, `zeta_dot`) and return
//! [`Loads`]: panel forces, work-conjugate point forces, total force and moment. That is the whole
//! interface of the future aeroelastic coupling.
//!
//! Compressibility: the Prandtl–Glauert (Göthert) rule. Distances in the Biot–Savart law are
//! measured with the free-stream component divided by β = √(1 − M²), and the induced velocity's
//! free-stream component is divided by β again, which solves β²φ_xx + φ_yy + φ_zz = 0 for the
//! perturbation potential; loads follow from the same potential jumps. Valid for thin surfaces at
//! subsonic Mach without shocks (in practice M ≤ 0.7 for unswept wings of moderate thickness) and,
//! for unsteady flow, only at low reduced frequency: acoustic lag is ignored (the quasi-steady
//! limit, error growing with k M²/β²).

/// `Clone` field by field, with `clone_from` reusing every buffer: the coupler keeps a backup of the
/// solver for its sub-iterations and restores it without allocating. Fields after `keep` are cloned
/// by `clone` but left as they are by `clone_from` (what the restored solver keeps of its own).
macro_rules! clone_by_fields {
    ($t:ident { $($f:ident),* $(,)? }) => {
        clone_by_fields!($t { $($f),* } keep {});
    };
    ($t:ident { $($f:ident),* $(,)? } keep { $($k:ident),* $(,)? }) => {
        impl Clone for $t {
            fn clone(&self) -> Self {
                $t { $($f: self.$f.clone(),)* $($k: self.$k.clone(),)* }
            }
            fn clone_from(&mut self, source: &Self) {
                $(self.$f.clone_from(&source.$f);)*
            }
        }
    };
}

pub mod biot_savart;
pub mod grid_kernel;
pub mod kinematics;
pub mod lattice;
pub mod lu;
pub mod steady;
pub mod unsteady;

mod aic;
mod loads;
mod panels;
mod spacing;
mod wake;

pub use aic::influence_matrix;
pub use faer::Par;
pub use kinematics::RigidMotion;
pub use lattice::{ControlSurface, ControlSurfaceSpec, Lattice, Spacing, Surface, SurfaceSpec};
pub use loads::Loads;
pub use lu::DEFAULT_PARALLELISM;
pub use steady::SteadyVlm;
pub use unsteady::{History, UnsteadyOptions, UnsteadyUvlm, WakeModel};

use crate::CoreError;

/// The flow: free stream, density, Mach number, vortex core radius, moment reference point.
#[derive(Debug, Clone, PartialEq)]
pub struct FlowOptions {
    /// Free-stream velocity (m/s), in lattice axes (x aft, z up): U (cos α, 0, sin α).
    pub u_inf: [f64; 3],
    /// Density (kg/m³).
    pub rho: f64,
    /// Mach number for the Prandtl–Glauert correction, 0 ≤ M < 1.
    pub mach: f64,
    /// Vortex core radius δ (m) of every segment.
    pub core_radius: f64,
    /// Point about which moments are taken.
    pub moment_point: [f64; 3],
}

impl FlowOptions {
    pub(crate) fn check(&self) -> Result<(), CoreError> {
        let all = self.u_inf.iter().chain(&self.moment_point).chain([&self.rho, &self.mach, &self.core_radius]);
        if all.into_iter().any(|v| !v.is_finite()) {
            return Err(CoreError::NonFinite { what: "uvlm flow" });
        }
        let invalid = |what, reason: &str| Err(CoreError::Invalid { what, reason: reason.into() });
        if !(0.0..1.0).contains(&self.mach) {
            return invalid("uvlm mach", "expected 0 <= Mach < 1 (Prandtl-Glauert is subsonic only)");
        }
        if self.rho <= 0.0 {
            return invalid("uvlm rho", "expected a positive density");
        }
        if self.speed() <= 0.0 {
            return invalid("uvlm u_inf", "expected a non-zero free stream");
        }
        if self.core_radius < 0.0 {
            return invalid("uvlm core_radius", "expected a core radius >= 0");
        }
        Ok(())
    }

    pub fn speed(&self) -> f64 {
        self.u_inf.iter().map(|v| v * v).sum::<f64>().sqrt()
    }

    pub(crate) fn compressibility(&self) -> Compressibility {
        Compressibility::new(self.u_inf, self.mach)
    }
}

/// The Prandtl–Glauert map: p ↦ p + (1/β − 1)(p·e)e along the free-stream direction e.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Compressibility {
    e: [f64; 3],
    f: f64,
}

impl Compressibility {
    pub fn new(u_inf: [f64; 3], mach: f64) -> Self {
        let u = u_inf.iter().map(|v| v * v).sum::<f64>().sqrt();
        let e = if u > 0.0 { u_inf.map(|v| v / u) } else { [1.0, 0.0, 0.0] };
        Compressibility { e, f: 1.0 / (1.0 - mach * mach).sqrt() - 1.0 }
    }
    /// Stretch a point into Prandtl–Glauert coordinates; the same map turns a transformed-space
    /// velocity into the physical perturbation velocity.
    #[inline]
    pub fn stretch(&self, p: [f64; 3]) -> [f64; 3] {
        let s = self.f * (p[0] * self.e[0] + p[1] * self.e[1] + p[2] * self.e[2]);
        [p[0] + s * self.e[0], p[1] + s * self.e[1], p[2] + s * self.e[2]]
    }
    pub fn is_active(&self) -> bool {
        self.f != 0.0
    }
}

/// Check that `zeta`/`zeta_dot` hold 3 finite numbers per lattice point.
pub(crate) fn check_points(lattice: &Lattice, zeta: &[f64], zeta_dot: &[f64]) -> Result<(), CoreError> {
    let n = 3 * lattice.n_points();
    for (what, v) in [("uvlm zeta", zeta), ("uvlm zeta_dot", zeta_dot)] {
        if v.len() != n {
            return Err(CoreError::Shape { what, expected: format!("({n},)"), got: format!("({},)", v.len()) });
        }
        if v.iter().any(|x| !x.is_finite()) {
            return Err(CoreError::NonFinite { what });
        }
    }
    Ok(())
}
