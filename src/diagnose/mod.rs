//! `rubberdem diagnose`: from measured data to what the paper's model gets
//! wrong, its cause, the extended bond law that fixes it, and the gain.
//!
//! Every model is a bond law run by the engine on the infinite lattice of
//! the experiment's packing (`experiment::periodic::uniaxial_path`: stations
//! in time order, zero lateral stress, history committed), so an extension
//! is a real DEM law, not a curve fit. E* enters every law as a factor of
//! all stiffnesses, and the lattice's configuration does not depend on it,
//! so the stress is E* × g(θ): E* is solved by least squares and only the
//! extension's dimensionless parameters θ (and kn/ks, with lateral data) are
//! searched (Nelder–Mead, argmin). Candidates are compared on held-out
//! points (interleaved 5-fold) and by AIC; the cause is the largest gain
//! that stands out of the measurement noise, else `none`.

mod candidates;
pub mod data;
pub mod features;
mod fit;
pub mod report;
mod statistics;

use crate::error::{Error, Result};
use crate::experiment::periodic::uniaxial_path;
use crate::law::{self, LawParams};
use crate::specimen::SpecimenParams;
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
pub use candidates::Fit;
use candidates::*;
use data::Dataset;
use fit::*;
use rayon::prelude::*;
use serde::Serialize;
use statistics::*;
use std::collections::BTreeMap;

/// The machine-readable vocabulary of causes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Cause {
    None,
    NonlinearElasticity,
    TensionCompressionAsymmetry,
    RateDependence,
    Hysteresis,
    PermanentSet,
    /// Lateral strain the pair-spring lattice matches only by an extreme
    /// anisotropy (Zener ratio above `ZENER_BOUND`) or not at all: a
    /// nearly incompressible material.
    Compressibility,
}

impl Cause {
    pub fn name(self) -> &'static str {
        match self {
            Cause::None => "none",
            Cause::NonlinearElasticity => "nonlinear_elasticity",
            Cause::TensionCompressionAsymmetry => "tension_compression_asymmetry",
            Cause::RateDependence => "rate_dependence",
            Cause::Hysteresis => "hysteresis",
            Cause::PermanentSet => "permanent_set",
            Cause::Compressibility => "compressibility",
        }
    }
}

/// Statistics of the baseline's residuals: structure or noise?
#[derive(Debug, Clone, Serialize)]
pub struct ResidualStatistics {
    /// Noise of the stress from second differences along each test \[Pa\].
    pub noise_pa: f64,
    /// Baseline stress RMSE over the noise.
    pub rmse_over_noise: f64,
    /// Wald–Wolfowitz runs test on the residual signs: z (|z| > 3: structure).
    pub runs_z: f64,
    /// Correlation of the residual with strain² (curvature the line misses).
    pub corr_strain_squared: f64,
    /// Mean residual loading − unloading, over the noise.
    pub loading_minus_unloading: Option<f64>,
    /// Mean residual tension − compression, over the noise.
    pub tension_minus_compression: Option<f64>,
    /// Mean residual of the fastest test − the slowest, over the noise.
    pub fast_minus_slow: Option<f64>,
    /// Measured stress at the last unloading point over the stress range
    /// (non-zero at zero strain: a set).
    pub stress_at_end_over_range: f64,
    /// Lateral-strain RMSE over its noise (with lateral data).
    pub lateral_rmse_over_noise: Option<f64>,
}

/// What `rubberdem diagnose` writes as JSON.
#[derive(Debug, Clone, Serialize)]
pub struct Diagnosis {
    pub cause: Cause,
    pub gain: f64,
    pub baseline_rmse_pa: f64,
    pub extended_rmse_pa: f64,
    pub parameters: BTreeMap<String, f64>,
    pub ranking: Vec<RankEntry>,
    pub confidence: String,
    pub statistics: ResidualStatistics,
    pub baseline: Fit,
    pub fits: Vec<Fit>,
    /// The baseline run on the finite specimen (sliding grips) at a few
    /// strains: (strain, finite nominal stress, periodic nominal stress).
    pub finite_confirmation: Vec<(f64, f64, f64)>,
    pub summary: String,
    pub points: usize,
    /// Causes the data's protocol cannot reveal, with the reason.
    pub not_identifiable: Vec<Unidentifiable>,
    /// How the baseline matches the lateral strain (with lateral data).
    pub anisotropy: Option<Anisotropy>,
    /// Rows of the data file, and the rule that thinned them to `points`
    /// stations (None: every row was used).
    pub rows_read: usize,
    pub thinning: Option<String>,
    /// The stations the diagnosis used (the data, thinned).
    #[serde(skip)]
    pub data: Dataset,
    /// The model-free features measured on the data before any fit.
    pub features: features::Features,
}

/// The baseline lattice that matches the measured lateral strain: how
/// anisotropic it has to be, and whether it matches at all.
#[derive(Debug, Clone, Serialize)]
pub struct Anisotropy {
    pub baseline_kn_over_ks: f64,
    /// Zener ratio 2 C44/(C11 − C12) of the baseline lattice (1 = isotropic).
    pub baseline_zener: f64,
    /// ν along \[111\] and the two lateral ratios under \[110\] loading that the
    /// baseline then predicts (an isotropic solid has one ν).
    pub baseline_nu_111: f64,
    pub baseline_nu_110: (f64, f64),
    /// Baseline lateral-strain RMSE (held-out) over the lateral noise.
    pub lateral_rmse_over_noise: f64,
    /// Zener above `ZENER_BOUND` or lateral misfit above `LATERAL_THRESHOLD`.
    pub extreme: bool,
}

#[derive(Debug, Clone, Serialize)]
pub struct Unidentifiable {
    pub cause: Cause,
    pub reason: String,
}

#[derive(Debug, Clone, Serialize)]
pub struct RankEntry {
    pub cause: Cause,
    pub gain: f64,
    pub heldout_rmse_pa: f64,
    pub delta_aic: f64,
}

/// A stress for the summary, in the SI multiple that suits it, to four
/// significant digits (a soft gel's kPa are not printed as "0.00 MPa").
pub fn stress(pa: f64) -> String {
    let (scale, unit) = match pa.abs() {
        x if x >= 1e9 => (1e9, "GPa"),
        x if x >= 1e6 => (1e6, "MPa"),
        x if x >= 1e3 => (1e3, "kPa"),
        _ => (1.0, "Pa"),
    };
    let v = pa / scale;
    let decimals = if v.abs() >= 100.0 {
        1
    } else if v.abs() >= 10.0 {
        2
    } else {
        3
    };
    format!("{v:.decimals$} {unit}")
}

/// The least noise a channel is credited with, as a fraction of its range:
/// a test machine's channel resolves about 1e-5 of its full scale, and
/// data written without noise have none to read.
pub const NOISE_FLOOR: f64 = 1e-6;

/// Minimum held-out gain for a cause to be named.
pub const GAIN_THRESHOLD: f64 = 1.25;
/// The baseline must miss by this many noise levels for any cause.
pub const NOISE_THRESHOLD: f64 = 1.5;

/// Diagnoses `data` against the packing and law of `specimen` / `law`
/// (kn/ks the starting value, fitted when the data has lateral strain).
pub fn diagnose(data: &Dataset, specimen: &SpecimenParams, law: &LawParams) -> Result<Diagnosis> {
    // The start must be a lattice the fits can move from: kn/ks is fitted
    // on a log scale, so ks = 0 is no start, and an unstable lattice has
    // no E or ν to fit.
    crate::experiment::periodic::check_lattice_stable(specimen, law::build(law)?.as_ref())?;
    if !law.kn_over_ks.is_finite() {
        return Err(Error::invalid(
            "law.kn_over_ks",
            law.kn_over_ks,
            "a finite starting value for the diagnosis, 1e-2 to 1e6 (ks = 0 cannot be fitted from)",
        ));
    }
    let rows_read = data.len();
    let (thinned, thinning) = data.thinned(data::MAX_STATIONS);
    let data = &thinned;
    let ns = noise(data, |r| Some(r.stress_pa));
    let nl = if data.has_lateral() {
        noise(data, |r| r.lateral_strain)
    } else {
        1.0
    };
    let nl = if nl.is_finite() && nl > 0.0 { nl } else { 1e-6 };
    // Unevenly spaced data has no second differences to read the noise
    // from: then the successive differences of the baseline's residuals
    // (a misfit that varies slowly between neighbours cancels in them).
    let ns = if ns.is_finite() && ns > 0.0 {
        ns
    } else {
        let provisional = (1e-3 * data.stress_range()).max(1e-300);
        let base = fit_candidate(
            data,
            specimen,
            &CANDIDATES[0],
            law.kn_over_ks,
            (provisional, nl),
            None,
        )?;
        let res: Vec<f64> = data
            .rows()
            .zip(&base.predicted)
            .map(|(r, p)| r.stress_pa - p.0)
            .collect();
        let d2: f64 = res.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum();
        let est = (d2 / (2.0 * (res.len() - 1) as f64)).sqrt();
        if est > 0.0 {
            est
        } else {
            provisional
        }
    };
    // A noise estimate below the data's resolution (noise-free or
    // quantised data) would make every feature "significant" by factors of
    // 1e15: each channel is credited at least NOISE_FLOOR of its range.
    let lateral_range = data
        .rows()
        .filter_map(|r| r.lateral_strain)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        });
    let floors = (
        NOISE_FLOOR * data.stress_range(),
        if data.has_lateral() {
            NOISE_FLOOR * (lateral_range.1 - lateral_range.0)
        } else {
            0.0
        },
    );
    let floored = ns < floors.0 || (data.has_lateral() && nl < floors.1);
    let (ns, nl) = (ns.max(floors.0), nl.max(floors.1));
    let features = features::measure(data, ns, nl);
    let mut not_identifiable: Vec<Unidentifiable> = CANDIDATES
        .iter()
        .filter_map(|c| {
            identifiable(data, c.cause)
                .err()
                .map(|reason| Unidentifiable {
                    cause: c.cause,
                    reason,
                })
        })
        .collect();
    let fits: Vec<Result<Fit>> = CANDIDATES
        .par_iter()
        .filter(|c| identifiable(data, c.cause).is_ok())
        .map(|c| {
            fit_candidate(
                data,
                specimen,
                c,
                law.kn_over_ks,
                (ns, nl),
                features.estimate(c.cause),
            )
        })
        .collect();
    // The baseline must fit; an extension whose fit failed is listed with
    // the reason, not named.
    let mut kept: Vec<Fit> = Vec::new();
    for (c, f) in CANDIDATES
        .iter()
        .filter(|c| identifiable(data, c.cause).is_ok())
        .zip(fits)
    {
        match f {
            Ok(f) => kept.push(f),
            Err(e) if c.cause != Cause::None => not_identifiable.push(Unidentifiable {
                cause: c.cause,
                reason: e.to_string(),
            }),
            Err(e) => return Err(e),
        }
    }
    let mut fits = kept;
    let base = fits
        .iter()
        .find(|f| f.cause == Cause::None)
        .cloned()
        .expect("baseline");
    for f in fits.iter_mut() {
        f.gain = base.heldout_rmse_pa / f.heldout_rmse_pa.max(1e-300);
    }
    let ranking: Vec<RankEntry> = fits
        .iter()
        .filter(|f| f.cause != Cause::None)
        .map(|f| RankEntry {
            cause: f.cause,
            gain: f.gain,
            heldout_rmse_pa: f.heldout_rmse_pa,
            delta_aic: f.aic - base.aic,
        })
        .collect();
    // Effect first: the extensions whose signature the data show, then the
    // rest, each by gain. A richer extension can contain a poorer one (the
    // Mullins bond with no damage is the softening bond) and tie its gain
    // on data without its own effect: one that fits no better (held-out
    // RMSE within 1 %) than an extension with fewer parameters and a lower
    // AIC adds nothing of its own, and ranks after the others.
    let redundant = |r: &RankEntry| {
        let k = |c: Cause| {
            fits.iter()
                .find(|f| f.cause == c)
                .map_or(0, |f| f.parameters.len())
        };
        ranking.iter().any(|o| {
            o.cause != r.cause
                && k(o.cause) < k(r.cause)
                && o.heldout_rmse_pa <= 1.01 * r.heldout_rmse_pa
                && o.delta_aic < r.delta_aic
        })
    };
    let keys: Vec<(bool, bool)> = ranking
        .iter()
        .map(|r| (features.signature(r.cause) == Some(true), !redundant(r)))
        .collect();
    let mut order: Vec<usize> = (0..ranking.len()).collect();
    order.sort_by(|&a, &b| {
        keys[b]
            .cmp(&keys[a])
            .then(ranking[b].gain.total_cmp(&ranking[a].gain))
    });
    let ranking: Vec<RankEntry> = order.into_iter().map(|i| ranking[i].clone()).collect();
    let stats = statistics(data, &base, (ns, nl));
    // The best extension whose effect the data show (its signature), if it
    // also explains the misfit; a fit alone names nothing.
    let explains = |r: &RankEntry| {
        r.gain >= GAIN_THRESHOLD
            && base.heldout_rmse_pa >= NOISE_THRESHOLD * ns
            && r.delta_aic < -10.0
    };
    let top = ranking
        .iter()
        .find(|r| features.signature(r.cause) == Some(true))
        .unwrap_or(&ranking[0]);
    let significant = explains(top) && features.signature(top.cause) == Some(true);
    let unexplained_misfit = !significant && explains(&ranking[0]);
    // Compressibility is a cause of another kind: the baseline may match
    // the data, but only as a near-mechanism. Named when no other cause is,
    // the baseline's lattice is extreme and the isotropic volumetric
    // extension matches the stress as well (held-out) and the lateral
    // strain within the noise.
    let anis = anisotropy(specimen, &base, nl);
    let volumetric = fits.iter().find(|f| f.cause == Cause::Compressibility);
    let compressible = match (&anis, volumetric) {
        (Some(a), Some(v)) => {
            a.extreme
                && v.heldout_rmse_pa <= 1.1 * base.heldout_rmse_pa.max(ns)
                && v.heldout_rmse_lateral.unwrap_or(f64::INFINITY) <= LATERAL_THRESHOLD * nl
        }
        _ => false,
    };
    let chosen = if significant {
        fits.iter()
            .find(|f| f.cause == top.cause)
            .cloned()
            .expect("ranked fit")
    } else if compressible {
        volumetric.cloned().expect("volumetric fit")
    } else {
        base.clone()
    };
    let confidence = match ranking.get(1) {
        Some(second) => format!(
            "best {} (gain {:.2}, delta AIC {:.0}); second {} (gain {:.2}, delta AIC {:.0})",
            top.cause.name(),
            top.gain,
            top.delta_aic,
            second.cause.name(),
            second.gain,
            second.delta_aic
        ),
        None => format!(
            "{} is the only identifiable extension (gain {:.2}, delta AIC {:.0})",
            top.cause.name(),
            top.gain,
            top.delta_aic
        ),
    };
    let finite_confirmation = confirm_finite(data, specimen, &base).unwrap_or_default();
    let mut summary = summary_text(&chosen, &base, &stats, significant, ns);
    if floored {
        summary += &format!(
            " The noise read from the data is below {NOISE_FLOOR:e} of a channel's range (their resolution): that channel's significances are counted against this floor."
        );
    }
    summary += &format!(" Model-free features: {}.", features.describe());
    if unexplained_misfit && !compressible {
        summary += &format!(
            " The best extension ({}, gain {:.2}) improves the fit, but the data show none of its signature: the misfit is a property of the lattice model (e.g. its geometric nonlinearity), not named as a material cause.",
            ranking[0].cause.name(),
            ranking[0].gain
        );
    }
    if let Some(a) = anis.as_ref().filter(|a| a.extreme) {
        summary += &format!(
            " The baseline matches the lateral strain only with kn/ks = {:.3}: a lattice with Zener ratio {:.1} (bound {ZENER_BOUND}; 1 = isotropic), nu[111] = {:.3} and lateral ratios {:.3} / {:.3} under [110] loading, lateral misfit {:.1} noise levels.",
            a.baseline_kn_over_ks,
            a.baseline_zener,
            a.baseline_nu_111,
            a.baseline_nu_110.0,
            a.baseline_nu_110.1,
            a.lateral_rmse_over_noise
        );
        if compressible && !significant {
            let v = volumetric.expect("volumetric fit");
            summary += &format!(
                " Cause: compressibility. Extended law `{}`: {}; parameters {}. It matches the stress (held-out RMSE {} vs {}) and the lateral strain ({:.2} noise levels) with an isotropic lattice.",
                v.law,
                v.extension,
                v.parameters
                    .iter()
                    .map(|(k, x)| format!("{k} = {x:.4e}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                stress(v.heldout_rmse_pa),
                stress(base.heldout_rmse_pa),
                v.heldout_rmse_lateral.unwrap_or(0.0) / nl
            );
        }
    }
    if !not_identifiable.is_empty() {
        summary += &format!(
            " Not identifiable with this protocol: {}.",
            not_identifiable
                .iter()
                .map(|u| format!("{} ({})", u.cause.name(), u.reason))
                .collect::<Vec<_>>()
                .join("; ")
        );
    }
    Ok(Diagnosis {
        cause: chosen.cause,
        gain: base.heldout_rmse_pa / chosen.heldout_rmse_pa.max(1e-300),
        baseline_rmse_pa: base.heldout_rmse_pa,
        extended_rmse_pa: chosen.heldout_rmse_pa,
        parameters: chosen.parameters.clone(),
        ranking,
        confidence,
        statistics: stats,
        baseline: base,
        fits,
        finite_confirmation,
        summary,
        points: data.len(),
        rows_read,
        thinning,
        data: thinned.clone(),
        not_identifiable,
        anisotropy: anis,
        features,
    })
}

fn summary_text(
    chosen: &Fit,
    base: &Fit,
    s: &ResidualStatistics,
    significant: bool,
    noise: f64,
) -> String {
    let mut out = format!(
        "The paper's model (linear contact bond, E* {}, kn/ks {:.3}) misses the data by {} RMSE on held-out points, {:.1} times the measurement noise ({}). ",
        stress(base.parameters["estar_pa"]),
        base.parameters["kn_over_ks"],
        stress(base.heldout_rmse_pa),
        base.heldout_rmse_pa / noise,
        stress(noise)
    );
    out += &format!(
        "Residual structure: runs-test z = {:.1}, correlation with strain^2 {:+.2}",
        s.runs_z, s.corr_strain_squared
    );
    if let Some(v) = s.loading_minus_unloading {
        out += &format!(", loading - unloading {v:+.1} noise levels");
    }
    if let Some(v) = s.tension_minus_compression {
        out += &format!(", tension - compression {v:+.1}");
    }
    if let Some(v) = s.fast_minus_slow {
        out += &format!(", fast - slow {v:+.1}");
    }
    out += ". ";
    if significant {
        out += &format!(
            "Cause: {}. Extended law `{}`: {}; parameters {}. Held-out RMSE falls from {} to {} (gain {:.2}).",
            chosen.cause.name(),
            chosen.law,
            chosen.extension,
            chosen
                .parameters
                .iter()
                .map(|(k, v)| format!("{k} = {v:.4e}"))
                .collect::<Vec<_>>()
                .join(", "),
            stress(base.heldout_rmse_pa),
            stress(chosen.heldout_rmse_pa),
            base.heldout_rmse_pa / chosen.heldout_rmse_pa
        );
    } else if chosen.cause == Cause::None {
        // Said from the same ratio the summary's first sentence prints: the
        // model explains the data only where it misses by no more than the
        // noise threshold.
        let misfit = base.heldout_rmse_pa / noise;
        if misfit <= NOISE_THRESHOLD {
            out += "Cause: none: no extension improves the held-out fit beyond the noise; the paper's model explains the data.";
        } else {
            out += &format!(
                "Cause: none named, and the misfit is unexplained: the paper's model misses the data by {misfit:.1} noise levels (above {NOISE_THRESHOLD}), and no extension passes the gate that names a cause."
            );
        }
    }
    out
}
