//! The explicit solver's options, the `[solver.dynamics]` section: the
//! damping (with the quasi-static default) and its constants, the time
//! step, the grips' speed, the tolerance, density scaling and the step
//! budget, each checked with the field's name and allowed range.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Damping of the explicit solver.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum DampingKind {
    /// The quasi-static default: FIRE for a law without history (the same
    /// equilibrium as the static solver in hundreds of steps), PFC's local
    /// damping for a law with one (its load path matters).
    #[default]
    Auto,
    /// PFC's local non-viscous damping: each force and torque component is
    /// reduced by α |F| sign(v). With the grips at 1 mm/s and the ratio
    /// 1e-6 (the defaults) this is the paper's literal protocol.
    Local,
    /// Global viscous damping F − 2 ζ ω_max m v: ζ is the fraction of
    /// critical damping of the stiffest mode (ω_max from the time-step bound).
    Viscous,
    /// Per-bond dashpots on the relative velocity at the contact point,
    /// normal and tangential, each with c = 2 ζ √(m/2 · k) (k = kn or ks):
    /// ζ is the fraction of critical damping of the bonded pair. A physical
    /// damping, slow as a quasi-static solver: it is stiffness-proportional
    /// (a mode of frequency ω has the ratio ζ ω / ω_pair), so the soft
    /// modes (long waves, edge particles' hinges) are barely damped and
    /// relax in a time that grows as 1/ω²; and the time step must respect
    /// the dashpots' own bound (`stability::dashpot_bound`, Gershgorin on
    /// M⁻¹C, largest on the rotational rows: a sphere's inertia 2/5 m R²
    /// is small against the tangential dashpots' lever arm R), which takes
    /// it to about a quarter of local damping's. For an equilibrium use
    /// FIRE (`auto`) or local.
    Bond,
    /// No damping (energy-conserving).
    None,
    /// FIRE (Bitzek et al. 2006, LAMMPS's `min_style fire`): undamped
    /// steps whose velocities are turned towards the forces, v ← (1 − α) v
    /// plus α |v| F/|F| (translations and rotations each), with α decaying
    /// while the power F·v stays positive and the velocities zeroed (α
    /// reset, step halved) when it turns negative. A minimiser, not a
    /// physical damping: relaxation in O(√κ) steps instead of local
    /// damping's O(κ). For laws without history only (the path it takes
    /// is not a load path); the grips then move to each load step at once,
    /// with the free particles displaced affinely.
    Fire,
}

/// Options of the explicit solver (the `[dynamics]` section).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DynamicsOptions {
    pub damping: DampingKind,
    /// α of local damping (PFC default 0.7) [-].
    pub local_damping: f64,
    /// ζ of viscous damping, as a fraction of critical for the stiffest mode [-].
    pub viscous_damping: f64,
    /// ζ of the bond dashpots, as a fraction of critical for a bonded pair [-].
    pub bond_damping: f64,
    /// Time step as a fraction of the critical one [-].
    pub safety_factor: f64,
    /// A user time step \[s\]; 0 = safety_factor × critical. Refused above critical.
    pub time_step_s: f64,
    /// Speed at which each grip moves [m/s] (the paper: at most 1 mm/s).
    pub grip_velocity_m_per_s: f64,
    /// Unbalanced-force ratio to reach before a measurement (paper: 1e-6);
    /// the grips pause while it is exceeded by more than 100×.
    pub tolerance: f64,
    /// Density scaling factor for quasi-static runs (masses × this) [-].
    pub density_scaling: f64,
    /// Steps allowed per load step before giving up.
    pub max_steps: usize,
    /// Who hears the run's progress (every 512 steps: steps, phase and
    /// ratio); silent by default, not part of the experiment file.
    #[serde(skip)]
    pub progress: crate::progress::ProgressHandle,
}

impl Default for DynamicsOptions {
    fn default() -> Self {
        DynamicsOptions {
            damping: DampingKind::Auto,
            local_damping: 0.7,
            viscous_damping: 0.1,
            bond_damping: 0.3,
            safety_factor: 0.8,
            time_step_s: 0.0,
            grip_velocity_m_per_s: 1e-3,
            tolerance: 1e-6,
            density_scaling: 1.0,
            max_steps: 50_000_000,
            progress: Default::default(),
        }
    }
}

impl DynamicsOptions {
    pub fn validate(&self) -> Result<()> {
        let unit = |f: &str, v: f64| {
            if v.is_finite() && (0.0..1.0).contains(&v) {
                Ok(())
            } else {
                Err(Error::invalid(f, v, "[0, 1)"))
            }
        };
        unit("solver.dynamics.local_damping", self.local_damping)?;
        unit("solver.dynamics.viscous_damping", self.viscous_damping)?;
        unit("solver.dynamics.bond_damping", self.bond_damping)?;
        if !(self.safety_factor > 0.0 && self.safety_factor <= 1.0) {
            return Err(Error::invalid(
                "solver.dynamics.safety_factor",
                self.safety_factor,
                "(0, 1]",
            ));
        }
        if !(self.time_step_s.is_finite() && self.time_step_s >= 0.0) {
            return Err(Error::invalid(
                "solver.dynamics.time_step_s",
                self.time_step_s,
                ">= 0 (0 = automatic)",
            ));
        }
        if !(self.grip_velocity_m_per_s.is_finite() && self.grip_velocity_m_per_s > 0.0) {
            return Err(Error::invalid(
                "solver.dynamics.grip_velocity_m_per_s",
                self.grip_velocity_m_per_s,
                "> 0",
            ));
        }
        if self.max_steps == 0 || self.max_steps > 10_000_000_000 {
            return Err(Error::invalid(
                "solver.dynamics.max_steps",
                self.max_steps,
                "1 to 1e10 steps per load step",
            ));
        }
        if !(self.tolerance >= 1e-14 && self.tolerance < 1.0) {
            return Err(Error::invalid(
                "solver.dynamics.tolerance",
                self.tolerance,
                "[1e-14, 1) (below 1e-14 round-off dominates the ratio)",
            ));
        }
        if !(self.density_scaling.is_finite() && self.density_scaling >= 1.0) {
            return Err(Error::invalid(
                "solver.dynamics.density_scaling",
                self.density_scaling,
                ">= 1",
            ));
        }
        Ok(())
    }
}
