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
use crate::physics::LatticeBond;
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
    /// Particle radius of the lattice calibrated for \[m\].
    pub radius_m: f64,
    pub form: VolumetricForm,
    pub target_young_modulus_pa: f64,
    pub target_poisson_ratio: f64,
    /// The law found (E*, kn/ks, and its volumetric parameter).
    pub law: LawParams,
    /// E and ν along \[100\], \[110\], \[111\], Zener ratio and K/G of the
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

fn periodic_voigt(s: &SpecimenParams, law: &LawParams) -> Result<nalgebra::Matrix6<f64>> {
    let l = law::build(law)?;
    Ok(periodic::run(s, l.as_ref(), periodic::periodic_cells(s))?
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

/// Finds the law of `form` on `packing` (the default specimen's spheres,
/// R = 0.3 mm) whose periodic cell has Young's modulus `young_modulus_pa`
/// and Poisson's ratio `poisson_ratio` in every direction (isotropic), and
/// runs it.
pub fn calibrate(
    packing: Packing,
    form: VolumetricForm,
    young_modulus_pa: f64,
    poisson_ratio: f64,
) -> Result<Calibration> {
    calibrate_specimen(&spec(packing), form, young_modulus_pa, poisson_ratio)
}

/// [`calibrate`] for the lattice of `specimen` (packing, radius, overlap).
/// E*, kn/ks and K do not depend on the radius; the LAMMPS form's a_v \[N\]
/// does (a_v = −(kn − ks) L0 ∝ R²), so it is calibrated for this one.
pub fn calibrate_specimen(
    specimen: &SpecimenParams,
    form: VolumetricForm,
    young_modulus_pa: f64,
    poisson_ratio: f64,
) -> Result<Calibration> {
    let packing = specimen.packing;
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
    let c1 = periodic_voigt(specimen, &with(form, unit, 1.0, 0.0))?;
    let estar_s = unit * mu / c1[(3, 3)];
    let lambda_springs = c1[(0, 1)] * estar_s / unit;
    let s = specimen;
    let law = match form {
        VolumetricForm::Energy => with(form, estar_s, 1.0, lambda - lambda_springs),
        VolumetricForm::VolumeFactor => {
            // ks from the shear modulus; kn = ks + Δ with a_v = −Δ L0 adds
            // λ linearly in Δ: its slope from one run at Δ = ks.
            let ks = LatticeBond::of(law::build(&with(form, estar_s, 1.0, 0.0))?.as_ref(), s).kn;
            let l0 = 2.0 * s.radius_m;
            let c2 = periodic_voigt(specimen, &with(form, 2.0 * estar_s, 2.0, -ks * l0))?;
            let slope = (c2[(0, 1)] - lambda_springs) / ks;
            let delta = (lambda - lambda_springs) / slope;
            let kn = ks + delta;
            with(form, estar_s * kn / ks, kn / ks, -delta * l0)
        }
    };
    let voigt = periodic_voigt(specimen, &law)?;
    let directional = crate::theory::Stiffness { voigt }.directional()?;
    Ok(Calibration {
        packing,
        radius_m: specimen.radius_m,
        form,
        target_young_modulus_pa: young_modulus_pa,
        target_poisson_ratio: poisson_ratio,
        law,
        min_poisson_ratio: super::rubber::min_nu(&directional),
        directional,
    })
}

/// The gripped 10 mm cube with a calibrated law.
#[derive(Debug, Clone, Serialize)]
pub struct FiniteCube {
    pub grips: crate::experiment::GripMode,
    pub radius_m: f64,
    pub particles: usize,
    /// Sphere stress over the sphere's own strain \[Pa\] (the material's E
    /// where the grips leave the centre uniform).
    pub young_modulus_pa: f64,
    /// ν by eq. 2 (mid-length width).
    pub poisson_ratio: f64,
    /// ν from the measurement sphere's own strains.
    pub poisson_ratio_sphere: f64,
}

/// The report's part: directional ν of BCC at E = 20 MPa with pair springs
/// only (kn/ks chosen for ν\[100\]) and with the volumetric term (calibrated),
/// the calibration table, the finite cube, and their checks.
#[derive(Debug, Clone, Serialize)]
pub struct IncompressibleStudy {
    pub sweep: super::Sweep,
    pub calibrations: Vec<Calibration>,
    pub finite: Vec<FiniteCube>,
}

fn finite_cube(
    law: &LawParams,
    radius_m: f64,
    grips: crate::experiment::GripMode,
) -> Result<FiniteCube> {
    let sp = SpecimenParams {
        radius_m,
        ..SpecimenParams::default()
    };
    let test = crate::experiment::TestParams {
        strain: 1e-3,
        steps: 1,
        unload: false,
        grips,
        measurement_sphere_diameter_m: 6e-3,
        breakpoints: Vec::new(),
        strain_rate_per_s: 0.0,
    };
    let f = super::finite(&sp, law, &test)?;
    let s = f.summary;
    Ok(FiniteCube {
        grips,
        radius_m,
        particles: f.particles,
        young_modulus_pa: s.young_modulus_sphere_strain_pa,
        poisson_ratio: s.poisson_ratio,
        poisson_ratio_sphere: 0.5 * (s.poisson_ratio_sphere_y + s.poisson_ratio_sphere_z),
    })
}

pub fn study(options: &super::StudyOptions) -> Result<IncompressibleStudy> {
    use super::{Check, FigureId, Point, Series, SeriesKind, Sweep};
    use crate::experiment::GripMode;
    let start = std::time::Instant::now();
    let e_target = 20e6;
    let mut sweep = Sweep::new(
        FigureId::Incompressible,
        "BCC at E = 20 MPa: Poisson's ratios by direction, pair springs alone vs with the volumetric term",
        "target nu along [100] [-]",
        1.0,
        format!(
            "pair springs: kn/ks = (1 + nu)/(1 - 2 nu) (exact theory); volumetric_bond: kn = ks, K calibrated on the periodic cell; finite: 10 mm cube, R = {} mm, sliding grips, 0.1 % tension",
            1e3 * options.sweep_radius()
        ),
    );
    let xs = [0.0, 0.1, 0.2, 0.3, 0.4, 0.45, 0.48, 0.49, 0.495, 0.499];
    let labels = ["[100]", "[110]->[001]", "[110]->[1-10]", "[111]"];
    let pick = |d: &Directional| {
        [
            d.along_100.poisson_ratio_1,
            d.along_110.poisson_ratio_1,
            d.along_110.poisson_ratio_2,
            d.along_111.poisson_ratio_1,
        ]
    };
    let nu_point = |x: f64, nu: f64| Point {
        x,
        poisson_ratio: Some(nu),
        ..Point::default()
    };
    let mut pair: Vec<Vec<Point>> = vec![Vec::new(); 4];
    let mut vol: Vec<Vec<Point>> = vec![Vec::new(); 4];
    let mut worst_min = 0.0f64;
    for &x in &xs {
        let d = super::rubber::directional(Packing::Bcc, (1.0 + x) / (1.0 - 2.0 * x))?;
        for (k, nu) in pick(&d).into_iter().enumerate() {
            pair[k].push(nu_point(x, nu));
        }
        let c = calibrate(Packing::Bcc, VolumetricForm::Energy, e_target, x)?;
        for (k, nu) in pick(&c.directional).into_iter().enumerate() {
            vol[k].push(Point {
                young_modulus_pa: Some(c.directional.along_100.young_modulus_pa),
                ..nu_point(x, nu)
            });
        }
        worst_min = worst_min.max(x - c.min_poisson_ratio);
    }
    for (k, l) in labels.iter().enumerate() {
        sweep.series.push(Series::new(
            format!("{l} pair springs"),
            SeriesKind::Theory,
            pair[k].clone(),
        ));
        sweep.series.push(Series::new(
            format!("{l} volumetric"),
            SeriesKind::Periodic,
            vol[k].clone(),
        ));
    }
    sweep.checks.push(Check::against(
        "incompressible: BCC volumetric_bond calibrated to nu 0 ... 0.499: target - smallest directional nu",
        worst_min.max(0.0),
        0.0,
        1e-9,
    ));
    // Calibrations: every packing and both forms at 0.49, BCC up to 0.499.
    let mut calibrations = Vec::new();
    for form in [VolumetricForm::Energy, VolumetricForm::VolumeFactor] {
        for packing in [Packing::Sc, Packing::Bcc, Packing::Fcc, Packing::Hcp] {
            calibrations.push(calibrate(packing, form, e_target, 0.49)?);
        }
    }
    for nu in [0.495, 0.499] {
        calibrations.push(calibrate(
            Packing::Bcc,
            VolumetricForm::Energy,
            e_target,
            nu,
        )?);
    }
    for c in &calibrations {
        // The closed form of the calibrated law, independent of the cell.
        let sp = SpecimenParams {
            radius_m: c.radius_m,
            ..spec(c.packing)
        };
        let l = law::build(&c.law)?;
        let (stiff, _) = crate::physics::LatticeBond::of(l.as_ref(), &sp).lattice(&sp);
        let u = stiff.uniaxial_x()?;
        sweep.checks.push(Check::against(
            format!(
                "incompressible: {} {} at nu {}: closed-form E of the calibrated law vs 20 MPa",
                c.packing.name().to_uppercase(),
                c.form.law_name(),
                c.target_poisson_ratio
            ),
            u.young_modulus_pa,
            e_target,
            1e-8,
        ));
        sweep.checks.push(Check::against(
            format!(
                "incompressible: {} {} at nu {}: Zener ratio of the periodic cell",
                c.packing.name().to_uppercase(),
                c.form.law_name(),
                c.target_poisson_ratio
            ),
            c.directional.zener_ratio,
            1.0,
            1e-6,
        ));
    }
    // The finite cube at 0.3, 0.45, 0.49 (sliding), and clamped at 0.49.
    let mut finite = Vec::new();
    let mut fin_points = Vec::new();
    for x in [0.3, 0.45, 0.49] {
        let c = calibrate(Packing::Bcc, VolumetricForm::Energy, e_target, x)?;
        let f = finite_cube(&c.law, options.sweep_radius(), GripMode::Sliding)?;
        fin_points.push(Point {
            young_modulus_pa: Some(f.young_modulus_pa),
            ..nu_point(x, f.poisson_ratio)
        });
        sweep.checks.push(Check::against(
            format!(
                "incompressible: finite 10 mm BCC cube (sliding grips) at calibrated nu {x}: nu by eq. 2 (tolerance 0.01 absolute)"
            ),
            f.poisson_ratio - x,
            0.0,
            0.01,
        ));
        finite.push(f);
    }
    let c49 = calibrate(Packing::Bcc, VolumetricForm::Energy, e_target, 0.49)?;
    let clamped = finite_cube(&c49.law, options.sweep_radius(), GripMode::Clamped)?;
    sweep.series.push(Series::new(
        "finite cube, sliding grips (eq. 2)",
        SeriesKind::Finite,
        fin_points,
    ));
    let d49 = super::rubber::directional(Packing::Bcc, 74.5)?;
    sweep.findings.push(format!(
        "Pair springs alone reach nu[100] = 0.49 only at kn/ks = 74.5, where nu[111] = {:.3} and the [110] lateral ratios are {:.3} and {:.3} (Zener {:.1}); with the volumetric term (kn = ks, K = {:.1} MPa, E* = {:.2} MPa) every direction has nu = {:.4} and E = {:.3} MPa, Zener {:.6}, K/G {:.2}.",
        d49.along_111.poisson_ratio_1,
        d49.along_110.poisson_ratio_1,
        d49.along_110.poisson_ratio_2,
        d49.zener_ratio,
        1e-6 * c49.law.parameters["bulk_modulus_pa"],
        1e-6 * c49.law.estar_pa,
        c49.min_poisson_ratio,
        1e-6 * c49.directional.along_100.young_modulus_pa,
        c49.directional.zener_ratio,
        c49.directional.bulk_over_shear
    ));
    if let Some(f) = finite.last() {
        sweep.findings.push(format!(
            "The finite 10 mm cube ({} spheres, sliding grips) at the nu = 0.49 calibration: nu by eq. 2 = {:.4}, sphere nu {:.4}, E (sphere stress / sphere strain) {:.3} MPa. With clamped grips the same material gives nu by eq. 2 = {:.4} (sphere {:.4}): a nearly incompressible block whose ends cannot contract must narrow more at mid-length (barrelling inwards), so eq. 2 on a clamped specimen over-reads nu for rubber-like materials.",
            f.particles,
            f.poisson_ratio,
            f.poisson_ratio_sphere,
            1e-6 * f.young_modulus_pa,
            clamped.poisson_ratio,
            clamped.poisson_ratio_sphere
        ));
    }
    finite.push(clamped);
    sweep.wall_time_s = start.elapsed().as_secs_f64();
    Ok(IncompressibleStudy {
        sweep,
        calibrations,
        finite,
    })
}
