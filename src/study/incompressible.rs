//! Rubber-like near-incompressibility with a volumetric star term: the
//! calibration of (E*, kn/ks, volumetric parameter) to a target E and ν on
//! the periodic cell, and what the calibrated lattice then does in every
//! direction.
//!
//! Why it works: with kn = ks the bond is an isotropic spring and every
//! packing here is elastically isotropic with ν = 0 (λ = 0); a volumetric
//! term adds λ_v δ_ij δ_kl and nothing to the shear moduli, so ν = λ/(2(λ +
//! μ)) can be set anywhere in [0, ½) while staying isotropic. Two forms:
//! - `volumetric_bond` (energy ½ K Ω (ln J)² per particle): kn/ks = 1, K = λ.
//! - `volume_factor_bond` (LAMMPS's volume/factor force): its a_v acts on
//!   the deviatoric bond strain only, as an extra normal stiffness a_v/L0;
//!   a_v = −(kn − ks) L0 makes the deviatoric normal stiffness equal to ks
//!   (isotropy) while kn carries the volume: kn/ks then sets ν.
//!
//! Each calibration solves for the parameters from periodic-cell runs at unit
//! values (the stiffness is linear in each), then runs the periodic cell at
//! the answer; the result is checked against the closed forms in the tests.

use crate::error::{Error, Result};
use crate::experiment::periodic;
use crate::law::{self, volume_factor_bond, volumetric_bond, LawParams};
use crate::specimen::{Packing, SpecimenParams};
use crate::theory::Directional;
use serde::Serialize;

/// Which volumetric term is calibrated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum VolumetricForm {
    /// `volumetric_bond`: a per-particle energy in ln J (hyperelastic).
    Energy,
    /// `volume_factor_bond`: LAMMPS bpm/spring's volume/factor force.
    VolumeFactor,
}

impl VolumetricForm {
    pub fn law_name(self) -> &'static str {
        match self {
            VolumetricForm::Energy => volumetric_bond::NAME,
            VolumetricForm::VolumeFactor => volume_factor_bond::NAME,
        }
    }
}

/// A calibrated lattice and its directional response on the periodic cell.
#[derive(Debug, Clone, Serialize)]
pub struct Calibration {
    pub packing: Packing,
    pub form: VolumetricForm,
    pub target_young_modulus_pa: f64,
    pub target_poisson_ratio: f64,
    /// The law found (E*, kn/ks, and its volumetric parameter).
    pub law: LawParams,
    /// E and ν along [100], [110], [111], Zener ratio and K/G of the
    /// periodic cell run with `law`.
    pub directional: Directional,
    /// The smallest of the six directional Poisson's ratios.
    pub min_poisson_ratio: f64,
}

fn spec(packing: Packing) -> SpecimenParams {
    SpecimenParams {
        packing,
        ..SpecimenParams::default()
    }
}

fn periodic_voigt(packing: Packing, law: &LawParams) -> Result<nalgebra::Matrix6<f64>> {
    let s = spec(packing);
    let l = law::build(law)?;
    Ok(periodic::run(&s, l.as_ref(), periodic::periodic_cells(&s))?
        .stiffness
        .voigt)
}

fn with(form: VolumetricForm, estar: f64, kn_over_ks: f64, value: f64) -> LawParams {
    let mut p = LawParams {
        name: form.law_name().to_string(),
        estar_pa: estar,
        kn_over_ks,
        ..LawParams::default()
    };
    let key = match form {
        VolumetricForm::Energy => "bulk_modulus_pa",
        VolumetricForm::VolumeFactor => "volume_factor_n",
    };
    p.parameters.insert(key.to_string(), value);
    p
}

/// Finds the law of `form` on `packing` whose periodic cell has Young's
/// modulus `young_modulus_pa` and Poisson's ratio `poisson_ratio` in every
/// direction (isotropic), and runs it.
pub fn calibrate(
    packing: Packing,
    form: VolumetricForm,
    young_modulus_pa: f64,
    poisson_ratio: f64,
) -> Result<Calibration> {
    if !(young_modulus_pa.is_finite() && young_modulus_pa > 0.0) {
        return Err(Error::invalid(
            "target.young_modulus_pa",
            young_modulus_pa,
            "a finite number > 0 [Pa]",
        ));
    }
    if !(0.0..0.5).contains(&poisson_ratio) {
        return Err(Error::invalid(
            "target.poisson_ratio",
            poisson_ratio,
            "[0, 0.5): ν = 0.5 needs an infinite bulk modulus",
        ));
    }
    let mu = young_modulus_pa / (2.0 * (1.0 + poisson_ratio));
    let lambda = 2.0 * mu * poisson_ratio / (1.0 - 2.0 * poisson_ratio);
    // kn = ks springs at a unit E*: shear modulus and λ per unit E*.
    let unit = 1e6;
    let c1 = periodic_voigt(packing, &with(form, unit, 1.0, 0.0))?;
    let estar_s = unit * mu / c1[(3, 3)];
    let lambda_springs = c1[(0, 1)] * estar_s / unit;
    let s = spec(packing);
    let law = match form {
        VolumetricForm::Energy => with(form, estar_s, 1.0, lambda - lambda_springs),
        VolumetricForm::VolumeFactor => {
            // ks from the shear modulus; kn = ks + Δ with a_v = −Δ L0 adds
            // λ linearly in Δ: its slope from one run at Δ = ks.
            let ks = law::build(&with(form, estar_s, 1.0, 0.0))?
                .physics(s.grown_radius(), 2.0 * s.radius_m)
                .kn;
            let l0 = 2.0 * s.radius_m;
            let c2 = periodic_voigt(packing, &with(form, 2.0 * estar_s, 2.0, -ks * l0))?;
            let slope = (c2[(0, 1)] - lambda_springs) / ks;
            let delta = (lambda - lambda_springs) / slope;
            let kn = ks + delta;
            with(form, estar_s * kn / ks, kn / ks, -delta * l0)
        }
    };
    let voigt = periodic_voigt(packing, &law)?;
    let directional = crate::theory::Stiffness { voigt }.directional()?;
    Ok(Calibration {
        packing,
        form,
        target_young_modulus_pa: young_modulus_pa,
        target_poisson_ratio: poisson_ratio,
        law,
        min_poisson_ratio: super::rubber::min_nu(&directional),
        directional,
    })
}
