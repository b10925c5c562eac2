//! The causes' candidate extensions: which law can express each effect, its parameters and their maps from the optimiser's unbounded space.

use super::*;

/// A law parameter: its name, the map from the unconstrained θ to its value
/// at the probe E*, and whether it scales with E* (a modulus: then the
/// fitted law's value is θ's times E*/probe, and stress stays linear in E*).
pub(super) type Parameter = (&'static str, fn(f64) -> f64, bool);

/// What a model gives on the data: fitted E* [Pa], objective, predictions.
pub(super) type Evaluation = (f64, f64, Vec<(f64, f64)>);

/// A model: the law that carries it and how θ (unconstrained) maps to its
/// parameters.
pub(super) struct Candidate {
    pub(super) cause: Cause,
    pub(super) law: &'static str,
    /// (parameter name, θ → value).
    pub(super) params: &'static [Parameter],
    pub(super) init: &'static [f64],
    /// kn/ks held at this value (not fitted from the lateral strain).
    pub(super) kn_over_ks: Option<f64>,
    /// What the extension is, in words.
    pub(super) what: &'static str,
}

pub(super) fn exp(u: f64) -> f64 {
    u.exp()
}

pub(super) fn sigmoid(u: f64) -> f64 {
    0.95 / (1.0 + (-u).exp())
}

pub(super) const CANDIDATES: &[Candidate] = &[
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
        law: crate::law::asymmetric_bond::NAME,
        params: &[("compression_ratio", exp, false)],
        init: &[0.0],
        kn_over_ks: None,
        what: "the whole bond (normal and shear) compression_ratio x as stiff in compression as in tension",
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
        params: &[
            ("damage", sigmoid, false),
            ("damage_shape", exp, false),
            ("saturation_stretch", exp, false),
        ],
        init: &[-1.0, 0.0, 0.0],
        kn_over_ks: None,
        what: "Mullins softening of the whole bond below its largest past energy (damage d, Ogden-Roxburgh's shape m), on a virgin path that may soften (saturation stretch)",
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
pub(super) const PROBE: f64 = 1e6;

/// One fitted candidate.
#[derive(Debug, Clone, Serialize)]
pub struct Fit {
    pub cause: Cause,
    pub law: &'static str,
    pub extension: &'static str,
    /// estar_pa, kn_over_ks and the law's own parameters.
    pub parameters: BTreeMap<String, f64>,
    /// RMSE of the stress on all points after fitting on all \[Pa\].
    pub train_rmse_pa: f64,
    /// RMSE of the stress on held-out points (5-fold) \[Pa\].
    pub heldout_rmse_pa: f64,
    /// RMSE of the lateral strain on held-out points (None without data).
    pub heldout_rmse_lateral: Option<f64>,
    /// Akaike information criterion on the stress (n ln(SSE/n) + 2k).
    pub aic: f64,
    /// baseline held-out RMSE / this held-out RMSE.
    pub gain: f64,
    /// Nelder–Mead starts tried for the full fit (the law's own, shifted
    /// ones, and where the features give one, the data's estimate).
    pub starts: usize,
    /// (worst − best) / best objective over the starts after their
    /// exploration (before the best is polished): 0 when every start found
    /// the same minimum; large when the objective has several.
    pub start_spread: f64,
    /// Model stress and lateral strain at every data point (time order).
    #[serde(skip)]
    pub predicted: Vec<(f64, f64)>,
}

pub(super) fn law_params(c: &Candidate, theta: &[f64], ratio: f64, estar: f64) -> LawParams {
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
