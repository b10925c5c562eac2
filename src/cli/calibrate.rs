//! `rubberdem calibrate`.

use super::*;

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Packing: sc, bcc, fcc or hcp.
    #[arg(long, default_value = "bcc")]
    pub packing: String,
    /// "energy" (volumetric_bond, hyperelastic) or "volume-factor"
    /// (volume_factor_bond, LAMMPS's bpm/spring volume/factor form).
    #[arg(long, default_value = "energy")]
    pub form: String,
    /// Target Young's modulus [Pa], 1e3 to 1e12.
    #[arg(long, default_value_t = 20e6, allow_hyphen_values = true)]
    pub young_modulus_pa: f64,
    /// Target Poisson's ratio, in [0, 0.5).
    #[arg(long, default_value_t = 0.49, allow_hyphen_values = true)]
    pub poisson_ratio: f64,
    /// Particle radius [m], 1e-6 to 1 (the volume-factor form's a_v scales with R²).
    #[arg(long, default_value_t = 3e-4, allow_hyphen_values = true)]
    pub radius_m: f64,
    /// Write the calibration as JSON here (all outputs or none).
    #[arg(long)]
    pub json: Option<PathBuf>,
}

pub fn execute(args: Args) -> Result<()> {
    let Args {
        packing,
        form,
        young_modulus_pa,
        poisson_ratio,
        radius_m,
        json,
    } = args;

    use rubberdem::study::incompressible::{calibrate_specimen, VolumetricForm};
    let mut out = Outputs::new();
    plan_file(&mut out, "--json", json.as_ref())?;
    let packing = Packing::parse(&packing)
        .ok_or_else(|| Error::invalid("--packing", &packing, "sc, bcc, fcc or hcp"))?;
    let form = match form.as_str() {
        "energy" => VolumetricForm::Energy,
        "volume-factor" => VolumetricForm::VolumeFactor,
        other => {
            return Err(Error::invalid("--form", other, "energy or volume-factor"));
        }
    };
    let spec = SpecimenParams {
        packing,
        radius_m,
        ..SpecimenParams::default()
    };
    spec.check_si()
        .and_then(|()| spec.validate_lattice())
        .map_err(|e| e.with_field_alias(&[("specimen.radius_m", "--radius-m")]))?;
    rubberdem::error::check_range("--young-modulus-pa", young_modulus_pa, 1e3, 1e12, "Pa")?;
    // The law's bulk modulus E / (3 (1 − 2ν)) stays within its 1e12 Pa range.
    let most = 0.5 - young_modulus_pa / (6.0 * 1e12);
    if poisson_ratio.is_finite() && poisson_ratio > most && poisson_ratio < 0.5 {
        return Err(Error::invalid(
            "--poisson-ratio",
            poisson_ratio,
            &format!(
                "below {most:.9} for --young-modulus-pa {young_modulus_pa:e}: the bulk modulus E / (3 (1 - 2 nu)) must stay at most 1e12 Pa"
            ),
        ));
    }
    let c = calibrate_specimen(&spec, form, young_modulus_pa, poisson_ratio)?;
    io::check_finite(&c)?;
    let d = &c.directional;
    println!(
        "[law]\nname = \"{}\"\nestar_pa = {:e}\nkn_over_ks = {}\n[law.parameters]",
        c.law.name, c.law.estar_pa, c.law.kn_over_ks
    );
    for (k, v) in &c.law.parameters {
        println!("{k} = {v:e}");
    }
    println!(
        "# {packing} periodic cell, R = {radius_m:e} m: E [100] {}, [110] {}, [111] {}; nu [100] {:.4}, [110] {:.4} / {:.4}, [111] {:.4}; Zener {:.6}, K/G {:.3}",
        mpa(d.along_100.young_modulus_pa),
        mpa(d.along_110.young_modulus_pa),
        mpa(d.along_111.young_modulus_pa),
        d.along_100.poisson_ratio_1,
        d.along_110.poisson_ratio_1,
        d.along_110.poisson_ratio_2,
        d.along_111.poisson_ratio_1,
        d.zener_ratio,
        d.bulk_over_shear
    );
    stage_json(&mut out, json.as_ref(), &c)?;
    out.commit()
}
