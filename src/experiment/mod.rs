//! Experiments on a bonded specimen: the gripped uniaxial test of the paper
//! ([`uniaxial`]), the periodic cell of the infinite lattice ([`periodic`]),
//! and the measurements they share ([`measure`]).

pub mod measure;
pub mod periodic;
pub mod uniaxial;

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// The smallest |test.strain| accepted. A bond's stretch is the difference
/// of two lengths of order 2R, each rounded to ε_mach = 2.2e-16 relative,
/// so the forces a strain ε makes carry a relative round-off of about
/// ε_mach/ε: 2e-7 at 1e-9, while at 1e-12 and below it reaches per cent and
/// the sign of E becomes noise.
pub const MIN_STRAIN: f64 = 1e-9;

/// How the end layers are held.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum GripMode {
    /// Every degree of freedom of the end layers prescribed (PFC's
    /// `ball fix velocity spin` on the end balls).
    #[default]
    Clamped,
    /// Axial displacement of the end layers prescribed, lateral
    /// displacements free (laterally free grips); their rotations are held,
    /// as PFC's `ball fix spin` does. With free rotations as well, the
    /// uniform gear and radial rotation modes of BCC and SC stay free, and
    /// the prestress of a loaded specimen makes one of them weakly unstable,
    /// so the static equilibrium would be a saddle.
    Sliding,
}

/// The test section of an experiment file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TestParams {
    /// Target axial engineering strain (L − L0)/L0 [-]: > 0 tension, < 0
    /// compression, in (−0.5, 1.0). The paper reports E and ν at 1 %.
    pub strain: f64,
    /// Load steps from zero to the target strain.
    pub steps: usize,
    /// Unload back to zero strain in as many steps after loading.
    pub unload: bool,
    /// Grip mode of the end layers: "clamped" or "sliding".
    pub grips: GripMode,
    /// Diameter of the measurement sphere at the specimen centre \[m\] (paper: 6 mm).
    pub measurement_sphere_diameter_m: f64,
    /// Extra load stations between 0 and `strain` (same sign), merged with
    /// the uniform steps: where a study must see the specimen, e.g. the
    /// strains at which the paper switched E* (Table 2).
    pub breakpoints: Vec<f64>,
    /// Nominal strain rate of the static test [1/s]: each load step then
    /// lasts |Δε|/rate, the clock of rate-dependent bond laws. 0 = no clock
    /// (rate-dependent laws respond instantaneously). The explicit solver's
    /// clock is its own time step.
    pub strain_rate_per_s: f64,
}

impl Default for TestParams {
    fn default() -> Self {
        TestParams {
            strain: 0.01,
            steps: 2,
            unload: false,
            grips: GripMode::Clamped,
            measurement_sphere_diameter_m: 0.006,
            breakpoints: Vec::new(),
            strain_rate_per_s: 0.0,
        }
    }
}

impl TestParams {
    pub fn validate(&self) -> Result<()> {
        if !(self.strain.is_finite()
            && self.strain > -0.5
            && self.strain < 1.0
            && self.strain.abs() >= MIN_STRAIN)
        {
            return Err(Error::invalid(
                "test.strain",
                crate::error::num(self.strain),
                &format!(
                    "(-0.5, 1.0) with |strain| >= {MIN_STRAIN:e} (a fraction: 0.01 = 1 %; below {MIN_STRAIN:e} double precision cannot resolve the bond stretch)"
                ),
            ));
        }
        if self.steps == 0 || self.steps > 100_000 {
            return Err(Error::invalid("test.steps", self.steps, "1 to 100000"));
        }
        crate::error::check_range(
            "test.measurement_sphere_diameter_m",
            self.measurement_sphere_diameter_m,
            1e-7,
            1e3,
            "m",
        )?;
        if !(self.strain_rate_per_s.is_finite() && (0.0..=1e9).contains(&self.strain_rate_per_s)) {
            return Err(Error::invalid(
                "test.strain_rate_per_s",
                self.strain_rate_per_s,
                "0 to 1e9 [1/s] (0 = no clock)",
            ));
        }
        for (k, &b) in self.breakpoints.iter().enumerate() {
            if !(b.is_finite() && b * self.strain > 0.0 && b.abs() < self.strain.abs()) {
                return Err(Error::invalid(
                    &format!("test.breakpoints[{k}]"),
                    b,
                    "strictly between 0 and test.strain, with its sign",
                ));
            }
        }
        Ok(())
    }

    /// Every state of the test in order, (strain, on the unloading
    /// branch): the loading strains, then back down to zero if `unload`.
    pub fn load_path(&self) -> Vec<(f64, bool)> {
        let loading = self.loading_strains();
        let mut path: Vec<(f64, bool)> = loading.iter().map(|&s| (s, false)).collect();
        if self.unload {
            path.extend(
                loading[..loading.len() - 1]
                    .iter()
                    .rev()
                    .chain(std::iter::once(&0.0))
                    .map(|&s| (s, true)),
            );
        }
        path
    }

    /// The largest |strain| of the load path \[-\] (the target, or a
    /// breakpoint beyond it).
    pub fn largest_strain(&self) -> f64 {
        self.loading_strains()
            .iter()
            .fold(0.0, |m, s| m.max(s.abs()))
    }

    /// The strains of the loading branch: the uniform steps and the
    /// breakpoints, in order of magnitude, without repeats.
    pub fn loading_strains(&self) -> Vec<f64> {
        let mut s: Vec<f64> = (1..=self.steps)
            .map(|k| self.strain * k as f64 / self.steps as f64)
            .chain(self.breakpoints.iter().copied())
            .collect();
        s.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
        s.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * self.strain.abs());
        s
    }
}
