//! `rubberdem periodic`.

use super::*;
use rubberdem::experiment::periodic;

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Packing: sc, bcc, fcc or hcp.
    #[arg(long, default_value = "bcc")]
    pub packing: String,
    /// Normal-to-shear stiffness ratio kn/ks [-], 0.01 to 1e6 (`inf`: ks = 0).
    #[arg(long, default_value_t = 4.5, allow_hyphen_values = true)]
    pub kn_over_ks: f64,
    /// Particle effective modulus E* [Pa], 1e3 to 1e12.
    #[arg(long, default_value_t = 20e6, allow_hyphen_values = true)]
    pub estar_pa: f64,
    /// Particle radius before growth [m], 1e-6 to 1.
    #[arg(long, default_value_t = 3e-4, allow_hyphen_values = true)]
    pub radius_m: f64,
    /// Overlap by eq. 3, as a fraction in [0, 0.3).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub overlap: f64,
    /// Conventional cells per edge of the periodic box, 1 to 8. The
    /// infinite lattice's stiffness under a homogeneous strain does not
    /// depend on it (translation symmetry); more cells only cost time
    /// (8 HCP cells: 2,048 particles, seconds).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u16).range(1..=8))]
    pub cells: u16,
    /// Write the JSON result here (all outputs or none).
    #[arg(long)]
    pub json: Option<PathBuf>,
}

pub fn execute(args: Args) -> Result<()> {
    let Args {
        packing,
        kn_over_ks,
        estar_pa,
        radius_m,
        overlap,
        cells,
        json,
    } = args;

    let mut out = Outputs::new();
    plan_file(&mut out, "--json", json.as_ref())?;
    let packing = Packing::parse(&packing)
        .ok_or_else(|| Error::invalid("--packing", &packing, "sc, bcc, fcc or hcp"))?;
    let sp = SpecimenParams {
        packing,
        radius_m,
        overlap,
        ..SpecimenParams::default()
    };
    let lp = LawParams {
        estar_pa,
        kn_over_ks,
        ..LawParams::default()
    };
    let law = law::build(&lp).map_err(|e| {
        e.with_field_alias(&[
            ("law.estar_pa", "--estar-pa"),
            ("law.kn_over_ks", "--kn-over-ks"),
        ])
    })?;
    // The SI ranges first: they are the ranges --help states.
    sp.check_si()
        .and_then(|()| sp.validate_lattice())
        .map_err(|e| {
            e.with_field_alias(&[
                ("specimen.radius_m", "--radius-m"),
                ("specimen.overlap", "--overlap"),
            ])
        })?;
    let r = periodic::run(&sp, law.as_ref(), cells as usize)?;
    io::check_finite(&r)?;
    println!(
        "{packing} periodic cell ({} particles, {} bonds, coordination {:.3}): E = {}, nu = {:.4} (y {:.4}, z {:.4})",
        r.particles,
        r.bonds,
        r.coordination,
        mpa(r.young_modulus_pa),
        r.poisson_ratio,
        r.poisson_ratio_y,
        r.poisson_ratio_z
    );
    #[derive(serde::Serialize)]
    struct Out<'a> {
        #[serde(flatten)]
        result: &'a periodic::PeriodicResult,
        specimen: SpecimenParams,
        law: LawParams,
    }
    stage_json(
        &mut out,
        json.as_ref(),
        &Out {
            result: &r,
            specimen: sp,
            law: lp,
        },
    )?;
    out.commit()
}
