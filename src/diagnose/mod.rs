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

pub mod data;
pub mod report;

use crate::error::{Error, Result};
use crate::experiment::periodic::uniaxial_path;
use crate::law::{self, LawParams};
use crate::specimen::SpecimenParams;
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use data::Dataset;
use rayon::prelude::*;
use serde::Serialize;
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
    /// anisotropy (Zener ratio above [`ZENER_BOUND`]) or not at all: a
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

/// A law parameter: its name, the map from the unconstrained θ to its value
/// at the probe E*, and whether it scales with E* (a modulus: then the
/// fitted law's value is θ's times E*/probe, and stress stays linear in E*).
type Parameter = (&'static str, fn(f64) -> f64, bool);

/// What a model gives on the data: fitted E* [Pa], objective, predictions.
type Evaluation = (f64, f64, Vec<(f64, f64)>);

/// A model: the law that carries it and how θ (unconstrained) maps to its
/// parameters.
struct Candidate {
    cause: Cause,
    law: &'static str,
    /// (parameter name, θ → value).
    params: &'static [Parameter],
    init: &'static [f64],
    /// kn/ks held at this value (not fitted from the lateral strain).
    kn_over_ks: Option<f64>,
    /// What the extension is, in words.
    what: &'static str,
}

fn exp(u: f64) -> f64 {
    u.exp()
}
fn sigmoid(u: f64) -> f64 {
    0.95 / (1.0 + (-u).exp())
}

const CANDIDATES: &[Candidate] = &[
    Candidate {
        cause: Cause::None,
        law: "linear_contact",
        params: &[],
        init: &[],
        kn_over_ks: None,
        what: "the paper's linear contact bond",
    },
    Candidate {
        cause: Cause::NonlinearElasticity,
        law: "softening_bond",
        params: &[("saturation_stretch", exp, false)],
        init: &[-3.0],
        kn_over_ks: None,
        what: "the whole bond softened with its energy, E = Wc ln(1 + W/Wc): smooth, reversible",
    },
    Candidate {
        cause: Cause::TensionCompressionAsymmetry,
        law: "bilinear_normal",
        params: &[("compression_ratio", exp, false)],
        init: &[0.0],
        kn_over_ks: None,
        what: "normal stiffness kn in tension, compression_ratio x kn in compression",
    },
    Candidate {
        cause: Cause::RateDependence,
        law: "maxwell_bond",
        params: &[("maxwell_ratio", exp, false), ("relaxation_time_s", exp, false)],
        init: &[-0.7, 0.0],
        kn_over_ks: None,
        what: "a Maxwell branch (maxwell_ratio x the bond, relaxation time) parallel to the whole bond",
    },
    Candidate {
        cause: Cause::Hysteresis,
        law: "mullins_bond",
        params: &[("damage", sigmoid, false)],
        init: &[-1.0],
        kn_over_ks: None,
        what: "Mullins softening of the whole bond below its largest past energy (damage d)",
    },
    Candidate {
        cause: Cause::PermanentSet,
        law: "plastic_bond",
        params: &[("yield_stretch", exp, false), ("hardening", exp, false)],
        init: &[-6.0, -1.0],
        kn_over_ks: None,
        what: "an elastoplastic normal spring (yield stretch, linear hardening)",
    },
    Candidate {
        cause: Cause::Compressibility,
        law: "volumetric_bond",
        params: &[("bulk_modulus_pa", exp, true)],
        init: &[3.0],
        kn_over_ks: Some(1.0),
        what: "kn = ks (an isotropic lattice) plus a volumetric energy K Omega (ln J)^2/2 per particle: bulk modulus up by K, shear unchanged",
    },
];

/// Zener ratio above which a lattice's match of the lateral strain counts
/// as an extreme anisotropy (cause `compressibility`): for BCC, kn/ks above
/// 14.5, i.e. ν[100] above 0.45; FCC never exceeds 2 (its ν[100] ≤ 1/3).
pub const ZENER_BOUND: f64 = 10.0;

/// Lateral-strain misfit of the baseline, in noise levels, beyond which it
/// cannot match the lateral strain at all.
pub const LATERAL_THRESHOLD: f64 = 3.0;

/// The probe E* the unit responses are computed with [Pa].
const PROBE: f64 = 1e6;

/// One fitted candidate.
#[derive(Debug, Clone, Serialize)]
pub struct Fit {
    pub cause: Cause,
    pub law: &'static str,
    pub extension: &'static str,
    /// estar_pa, kn_over_ks and the law's own parameters.
    pub parameters: BTreeMap<String, f64>,
    /// RMSE of the stress on all points after fitting on all [Pa].
    pub train_rmse_pa: f64,
    /// RMSE of the stress on held-out points (5-fold) [Pa].
    pub heldout_rmse_pa: f64,
    /// RMSE of the lateral strain on held-out points (None without data).
    pub heldout_rmse_lateral: Option<f64>,
    /// Akaike information criterion on the stress (n ln(SSE/n) + 2k).
    pub aic: f64,
    /// baseline held-out RMSE / this held-out RMSE.
    pub gain: f64,
    /// Model stress and lateral strain at every data point (time order).
    #[serde(skip)]
    pub predicted: Vec<(f64, f64)>,
}

/// Statistics of the baseline's residuals: structure or noise?
#[derive(Debug, Clone, Serialize)]
pub struct ResidualStatistics {
    /// Noise of the stress from second differences along each test [Pa].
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
}

/// The baseline lattice that matches the measured lateral strain: how
/// anisotropic it has to be, and whether it matches at all.
#[derive(Debug, Clone, Serialize)]
pub struct Anisotropy {
    pub baseline_kn_over_ks: f64,
    /// Zener ratio 2 C44/(C11 − C12) of the baseline lattice (1 = isotropic).
    pub baseline_zener: f64,
    /// ν along [111] and the two lateral ratios under [110] loading that the
    /// baseline then predicts (an isotropic solid has one ν).
    pub baseline_nu_111: f64,
    pub baseline_nu_110: (f64, f64),
    /// Baseline lateral-strain RMSE (held-out) over the lateral noise.
    pub lateral_rmse_over_noise: f64,
    /// Zener above [`ZENER_BOUND`] or lateral misfit above [`LATERAL_THRESHOLD`].
    pub extreme: bool,
}

fn anisotropy(specimen: &SpecimenParams, base: &Fit, lateral_noise: f64) -> Option<Anisotropy> {
    let ratio = base.parameters["kn_over_ks"];
    let lateral = base.heldout_rmse_lateral? / lateral_noise;
    let law = law::build(&LawParams {
        kn_over_ks: ratio,
        ..LawParams::default()
    })
    .ok()?;
    let d = crate::experiment::periodic::check_lattice_stable(specimen, law.as_ref())
        .and_then(|c| c.directional())
        .ok();
    let zener = d.as_ref().map_or(f64::INFINITY, |d| d.zener_ratio);
    Some(Anisotropy {
        baseline_kn_over_ks: ratio,
        baseline_zener: zener,
        baseline_nu_111: d.as_ref().map_or(f64::NAN, |d| d.along_111.poisson_ratio_1),
        baseline_nu_110: d.as_ref().map_or((f64::NAN, f64::NAN), |d| {
            (d.along_110.poisson_ratio_1, d.along_110.poisson_ratio_2)
        }),
        lateral_rmse_over_noise: lateral,
        extreme: zener > ZENER_BOUND || lateral > LATERAL_THRESHOLD,
    })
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

fn law_params(c: &Candidate, theta: &[f64], ratio: f64, estar: f64) -> LawParams {
    let mut p = LawParams {
        name: c.law.into(),
        estar_pa: estar,
        kn_over_ks: ratio,
        ..LawParams::default()
    };
    for ((name, f, modulus), u) in c.params.iter().zip(theta) {
        let scale = if *modulus { estar / PROBE } else { 1.0 };
        p.parameters.insert((*name).into(), scale * f(*u));
    }
    p
}

/// Unit responses: (nominal stress per unit E* [-], lateral strain) at every
/// data point, by the engine.
fn respond(
    stations: &[Vec<(f64, f64)>],
    spec: &SpecimenParams,
    c: &Candidate,
    theta: &[f64],
    ratio: f64,
) -> Option<Vec<(f64, f64)>> {
    let law = law::build(&law_params(c, theta, ratio, PROBE)).ok()?;
    let mut out = Vec::with_capacity(stations.iter().map(Vec::len).sum());
    for test in stations {
        let path = uniaxial_path(spec, law.as_ref(), test).ok()?;
        out.extend(
            path.iter()
                .map(|s| (s.nominal_stress_pa / PROBE, s.lateral_strain)),
        );
    }
    Some(out)
}

#[derive(Clone)]
struct Problem<'a> {
    /// The data's rows and stations, derived once per fit (the objective
    /// runs thousands of times).
    rows: &'a [&'a data::Row],
    stations: &'a [Vec<(f64, f64)>],
    spec: &'a SpecimenParams,
    c: &'a Candidate,
    /// Fit kn/ks too (last θ entry, ln kn/ks) — only with lateral data.
    fit_ratio: bool,
    ratio: f64,
    train: Vec<bool>,
    noise: (f64, f64),
}

impl Problem<'_> {
    fn split(&self, x: &[f64]) -> (Vec<f64>, f64) {
        let k = self.c.params.len();
        let ratio = if self.fit_ratio {
            1.0 + x[k].exp()
        } else {
            self.c.kn_over_ks.unwrap_or(self.ratio)
        };
        (x[..k].to_vec(), ratio)
    }

    /// E* by least squares on the training points, and the objective.
    fn evaluate(&self, x: &[f64]) -> Option<Evaluation> {
        let (theta, ratio) = self.split(x);
        let g = respond(self.stations, self.spec, self.c, &theta, ratio)?;
        let ys = self.rows;
        let (mut num, mut den) = (0.0, 0.0);
        for ((r, p), &t) in ys.iter().zip(&g).zip(&self.train) {
            if t {
                num += r.stress_pa * p.0;
                den += p.0 * p.0;
            }
        }
        if den <= 0.0 {
            return None;
        }
        let estar = num / den;
        let mut j = 0.0;
        for ((r, p), &t) in ys.iter().zip(&g).zip(&self.train) {
            if t {
                j += ((r.stress_pa - estar * p.0) / self.noise.0).powi(2);
                if let Some(l) = r.lateral_strain {
                    j += ((l - p.1) / self.noise.1).powi(2);
                }
            }
        }
        let pred = g.iter().map(|p| (estar * p.0, p.1)).collect();
        Some((estar, j, pred))
    }
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Self::Param) -> std::result::Result<f64, argmin::core::Error> {
        Ok(self.evaluate(x).map_or(1e300, |v| v.1))
    }
}

/// Nelder–Mead from `x0` (simplex steps of 0.5 in θ), or x0 itself if
/// there is nothing to search.
fn minimize(p: &Problem, x0: &[f64], iters: u64) -> Vec<f64> {
    if x0.is_empty() {
        return Vec::new();
    }
    let mut simplex = vec![x0.to_vec()];
    for k in 0..x0.len() {
        let mut v = x0.to_vec();
        v[k] += 0.5;
        simplex.push(v);
    }
    let Ok(solver) = NelderMead::new(simplex).with_sd_tolerance(1e-8) else {
        return x0.to_vec();
    };
    match Executor::new(p.clone(), solver)
        .configure(|s| s.max_iters(iters))
        .run()
    {
        Ok(r) => r
            .state()
            .get_best_param()
            .cloned()
            .unwrap_or_else(|| x0.to_vec()),
        Err(_) => x0.to_vec(),
    }
}

/// Noise of a series from second differences along each test, skipping
/// the turning points of the strain path.
fn noise(data: &Dataset, value: impl Fn(&data::Row) -> Option<f64>) -> f64 {
    let (mut sum, mut count) = (0.0, 0usize);
    for (_, rows) in &data.tests {
        for w in rows.windows(3) {
            let (d1, d2) = (w[1].strain - w[0].strain, w[2].strain - w[1].strain);
            // Equal spacing in strain, no turning point: the second
            // difference of a smooth curve is ~0, of noise 6σ².
            if d1 * d2 <= 0.0 || (d1 - d2).abs() > 0.2 * d1.abs().max(d2.abs()) {
                continue;
            }
            if let (Some(a), Some(b), Some(c)) = (value(&w[0]), value(&w[1]), value(&w[2])) {
                sum += (a - 2.0 * b + c).powi(2);
                count += 1;
            }
        }
    }
    if count == 0 {
        return f64::NAN;
    }
    (sum / (6.0 * count as f64)).sqrt()
}

fn fit_candidate(
    data: &Dataset,
    spec: &SpecimenParams,
    c: &Candidate,
    ratio0: f64,
    noise: (f64, f64),
) -> Result<Fit> {
    let n = data.len();
    let fit_ratio = data.has_lateral() && c.kn_over_ks.is_none();
    let mut x0: Vec<f64> = c.init.to_vec();
    if fit_ratio {
        x0.push((ratio0 - 1.0).max(1e-3).ln());
    }
    let all = vec![true; n];
    let rows: Vec<&data::Row> = data.rows().collect();
    let stations = data.stations();
    let problem = |train: &[bool]| -> Problem {
        Problem {
            rows: &rows,
            stations: &stations,
            spec,
            c,
            fit_ratio,
            ratio: ratio0,
            train: train.to_vec(),
            noise,
        }
    };
    // Full fit, from a few starts of the extension's main parameter.
    let full = problem(&all);
    let mut best = minimize(&full, &x0, 300);
    if !c.params.is_empty() {
        for shift in [-2.0, 2.0] {
            let mut s = x0.clone();
            s[0] += shift;
            let cand = minimize(&full, &s, 300);
            if full.cost(&cand).unwrap_or(1e300) < full.cost(&best).unwrap_or(1e300) {
                best = cand;
            }
        }
    }
    let (estar, _, predicted) = full
        .evaluate(&best)
        .ok_or_else(|| Error::Solver(format!("{}: the fitted law does not run", c.law)))?;
    let sse: f64 = rows
        .iter()
        .zip(&predicted)
        .map(|(r, p)| (r.stress_pa - p.0).powi(2))
        .sum();
    // Held-out: interleaved 5-fold, each fold refitted from the full fit.
    let mut held = vec![(0.0, 0.0); n];
    for fold in 0..5 {
        let train: Vec<bool> = (0..n).map(|i| i % 5 != fold).collect();
        let p = problem(&train);
        let x = minimize(&p, &best, 120);
        let Some((_, _, pred)) = p.evaluate(&x).or_else(|| p.evaluate(&best)) else {
            return Err(Error::Solver(format!("{}: held-out fit failed", c.law)));
        };
        for i in (0..n).filter(|i| i % 5 == fold) {
            held[i] = pred[i];
        }
    }
    let heldout = (rows
        .iter()
        .zip(&held)
        .map(|(r, p)| (r.stress_pa - p.0).powi(2))
        .sum::<f64>()
        / n as f64)
        .sqrt();
    let heldout_lat = data.has_lateral().then(|| {
        (rows
            .iter()
            .zip(&held)
            .map(|(r, p)| (r.lateral_strain.unwrap_or(0.0) - p.1).powi(2))
            .sum::<f64>()
            / n as f64)
            .sqrt()
    });
    let (theta, ratio) = full.split(&best);
    let lp = law_params(c, &theta, ratio, estar);
    // A fit is a law the engine accepts, or no fit: the optimiser may not
    // wander outside the law's own valid range (E* > 0, ranges of its
    // parameters), where `run` would refuse the same numbers.
    crate::law::build(&lp).map_err(|e| {
        Error::Solver(format!(
            "the {} fit left the law's valid range ({e})",
            c.law
        ))
    })?;
    let mut parameters: BTreeMap<String, f64> = lp.parameters.clone();
    parameters.insert("estar_pa".into(), estar);
    parameters.insert("kn_over_ks".into(), ratio);
    let k = c.params.len() + 1 + usize::from(fit_ratio);
    Ok(Fit {
        cause: c.cause,
        law: c.law,
        extension: c.what,
        parameters,
        train_rmse_pa: (sse / n as f64).sqrt(),
        heldout_rmse_pa: heldout,
        heldout_rmse_lateral: heldout_lat,
        aic: n as f64 * (sse / n as f64).max(1e-300).ln() + 2.0 * k as f64,
        gain: 1.0,
        predicted,
    })
}

fn statistics(data: &Dataset, base: &Fit, noise: (f64, f64)) -> ResidualStatistics {
    let rows: Vec<&data::Row> = data.rows().collect();
    let res: Vec<f64> = rows
        .iter()
        .zip(&base.predicted)
        .map(|(r, p)| r.stress_pa - p.0)
        .collect();
    let n = res.len() as f64;
    // Runs test on the signs.
    let (pos, neg) = (
        res.iter().filter(|r| **r > 0.0).count() as f64,
        res.iter().filter(|r| **r <= 0.0).count() as f64,
    );
    let runs = 1 + res
        .windows(2)
        .filter(|w| (w[0] > 0.0) != (w[1] > 0.0))
        .count();
    let mu = 2.0 * pos * neg / n + 1.0;
    let var = 2.0 * pos * neg * (2.0 * pos * neg - n) / (n * n * (n - 1.0));
    let runs_z = (runs as f64 - mu) / var.max(1e-300).sqrt();
    let e2: Vec<f64> = rows.iter().map(|r| r.strain * r.strain).collect();
    let corr = correlation(&e2, &res);
    // Loading/unloading from the sign of the strain increment within a test.
    let mut dirs = Vec::new();
    for (_, rs) in &data.tests {
        let mut last = 0.0;
        for r in rs {
            dirs.push((r.strain.abs() - f64::abs(last)) >= 0.0);
            last = r.strain;
        }
    }
    let mean_where = |f: &dyn Fn(usize) -> bool| {
        let v: Vec<f64> = (0..res.len()).filter(|&i| f(i)).map(|i| res[i]).collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let diff = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => Some((a - b) / noise.0),
        _ => None,
    };
    let lu = diff(mean_where(&|i| dirs[i]), mean_where(&|i| !dirs[i]));
    let tc = diff(
        mean_where(&|i| rows[i].strain > 0.0),
        mean_where(&|i| rows[i].strain < 0.0),
    );
    let rates: Vec<f64> = rows.iter().filter_map(|r| r.strain_rate_per_s).collect();
    let fs = if rates.is_empty() {
        None
    } else {
        let (lo, hi) = rates
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), r| (a.min(*r), b.max(*r)));
        if hi > 1.5 * lo {
            diff(
                mean_where(&|i| rows[i].strain_rate_per_s == Some(hi)),
                mean_where(&|i| rows[i].strain_rate_per_s == Some(lo)),
            )
        } else {
            None
        }
    };
    let last = data.tests.last().and_then(|t| t.1.last());
    let lateral = data.has_lateral().then(|| {
        let r: f64 = rows
            .iter()
            .zip(&base.predicted)
            .map(|(r, p)| (r.lateral_strain.unwrap_or(0.0) - p.1).powi(2))
            .sum();
        (r / n).sqrt() / noise.1
    });
    ResidualStatistics {
        noise_pa: noise.0,
        rmse_over_noise: base.train_rmse_pa / noise.0,
        runs_z,
        corr_strain_squared: corr,
        loading_minus_unloading: lu,
        tension_minus_compression: tc,
        fast_minus_slow: fs,
        stress_at_end_over_range: last
            .map_or(0.0, |r| r.stress_pa / data.stress_range().max(1e-300)),
        lateral_rmse_over_noise: lateral,
    }
}

fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma).powi(2);
        sbb += (y - mb).powi(2);
    }
    sab / (saa * sbb).sqrt().max(1e-300)
}

/// Minimum held-out gain for a cause to be named.
pub const GAIN_THRESHOLD: f64 = 1.25;
/// The baseline must miss by this many noise levels for any cause.
pub const NOISE_THRESHOLD: f64 = 1.5;

/// Diagnoses `data` against the packing and law of `specimen` / `law`
/// (kn/ks the starting value, fitted when the data has lateral strain).
pub fn diagnose(data: &Dataset, specimen: &SpecimenParams, law: &LawParams) -> Result<Diagnosis> {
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
        .map(|c| fit_candidate(data, specimen, c, law.kn_over_ks, (ns, nl)))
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
    let mut ranking: Vec<RankEntry> = fits
        .iter()
        .filter(|f| f.cause != Cause::None)
        .map(|f| RankEntry {
            cause: f.cause,
            gain: f.gain,
            heldout_rmse_pa: f.heldout_rmse_pa,
            delta_aic: f.aic - base.aic,
        })
        .collect();
    ranking.sort_by(|a, b| b.gain.total_cmp(&a.gain));
    let stats = statistics(data, &base, (ns, nl));
    let top = &ranking[0];
    let significant = top.gain >= GAIN_THRESHOLD
        && base.heldout_rmse_pa >= NOISE_THRESHOLD * ns
        && top.delta_aic < -10.0;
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
                " Cause: compressibility. Extended law `{}`: {}; parameters {}. It matches the stress (held-out RMSE {:.3} vs {:.3} MPa) and the lateral strain ({:.2} noise levels) with an isotropic lattice.",
                v.law,
                v.extension,
                v.parameters
                    .iter()
                    .map(|(k, x)| format!("{k} = {x:.4e}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                1e-6 * v.heldout_rmse_pa,
                1e-6 * base.heldout_rmse_pa,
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
    })
}

/// Whether the data's protocol can show a cause at all: path effects need
/// unloading, rate effects two rates, asymmetry both signs of strain. A
/// cause the protocol cannot reveal is not fitted (on loading alone,
/// plasticity and softening elasticity give the same curve).
fn identifiable(data: &Dataset, cause: Cause) -> std::result::Result<(), String> {
    let rows: Vec<&data::Row> = data.rows().collect();
    let count = |f: &dyn Fn(&data::Row) -> bool| rows.iter().filter(|r| f(r)).count();
    match cause {
        Cause::Hysteresis | Cause::PermanentSet => {
            let mut unloading = 0;
            for (_, rs) in &data.tests {
                for w in rs.windows(2) {
                    if w[1].strain.abs() < w[0].strain.abs() {
                        unloading += 1;
                    }
                }
            }
            if unloading >= 5 {
                Ok(())
            } else {
                Err(format!(
                    "needs unloading data ({unloading} unloading points, at least 5)"
                ))
            }
        }
        Cause::RateDependence => {
            let mut rates: Vec<f64> = rows.iter().filter_map(|r| r.strain_rate_per_s).collect();
            rates.sort_by(f64::total_cmp);
            match (rates.first(), rates.last()) {
                (Some(lo), Some(hi)) if hi > &(1.5 * lo) => Ok(()),
                _ => {
                    Err("needs tests at two or more strain rates (column strain_rate_per_s)".into())
                }
            }
        }
        Cause::TensionCompressionAsymmetry => {
            let (t, c) = (count(&|r| r.strain > 0.0), count(&|r| r.strain < 0.0));
            if t >= 5 && c >= 5 {
                Ok(())
            } else {
                Err(format!(
                    "needs tension and compression data ({t} and {c} points, at least 5 each)"
                ))
            }
        }
        Cause::Compressibility => {
            if data.has_lateral() {
                Ok(())
            } else {
                Err("needs lateral strain (column lateral_strain)".into())
            }
        }
        Cause::None | Cause::NonlinearElasticity => Ok(()),
    }
}

/// The baseline on the finite specimen (sliding grips, a few strains of
/// the first test's loading) beside the periodic cell.
fn confirm_finite(
    data: &Dataset,
    specimen: &SpecimenParams,
    base: &Fit,
) -> Result<Vec<(f64, f64, f64)>> {
    let first = &data.tests[0].1;
    let peak = first
        .iter()
        .map(|r| r.strain)
        .fold(0.0, |a: f64, e| if e.abs() > a.abs() { e } else { a });
    if peak == 0.0 {
        return Ok(Vec::new());
    }
    let lp = LawParams {
        estar_pa: base.parameters["estar_pa"],
        kn_over_ks: base.parameters["kn_over_ks"],
        ..LawParams::default()
    };
    let test = crate::experiment::TestParams {
        strain: peak,
        steps: 4,
        grips: crate::experiment::GripMode::Sliding,
        ..crate::experiment::TestParams::default()
    };
    let law = law::build(&lp)?;
    let s = crate::specimen::Specimen::build(specimen)?;
    let run = crate::experiment::uniaxial::run(
        &s,
        law.as_ref(),
        &test,
        &crate::solver::SolverOptions::default(),
    )?;
    // The same stations on the periodic cell, from rest.
    let stations: Vec<(f64, f64)> = run
        .result
        .path
        .iter()
        .map(|p| (p.measurement.strain, 0.0))
        .collect();
    let per = uniaxial_path(specimen, law.as_ref(), &stations)?;
    Ok(run
        .result
        .path
        .iter()
        .zip(&per)
        .map(|(p, q)| {
            (
                p.measurement.strain,
                p.measurement.stress_grip_occupied_pa,
                q.nominal_stress_pa,
            )
        })
        .collect())
}

fn summary_text(
    chosen: &Fit,
    base: &Fit,
    s: &ResidualStatistics,
    significant: bool,
    noise: f64,
) -> String {
    let mut out = format!(
        "The paper's model (linear contact bond, E* {:.2} MPa, kn/ks {:.3}) misses the data by {:.3} MPa RMSE on held-out points, {:.1} times the measurement noise ({:.2e} MPa). ",
        1e-6 * base.parameters["estar_pa"],
        base.parameters["kn_over_ks"],
        1e-6 * base.heldout_rmse_pa,
        base.heldout_rmse_pa / noise,
        1e-6 * noise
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
            "Cause: {}. Extended law `{}`: {}; parameters {}. Held-out RMSE falls from {:.3} to {:.3} MPa (gain {:.2}).",
            chosen.cause.name(),
            chosen.law,
            chosen.extension,
            chosen
                .parameters
                .iter()
                .map(|(k, v)| format!("{k} = {v:.4e}"))
                .collect::<Vec<_>>()
                .join(", "),
            1e-6 * base.heldout_rmse_pa,
            1e-6 * chosen.heldout_rmse_pa,
            base.heldout_rmse_pa / chosen.heldout_rmse_pa
        );
    } else if chosen.cause == Cause::None {
        out += "Cause: none: no extension improves the held-out fit beyond the noise; the paper's model explains the data.";
    }
    out
}
