//! Builders the integration tests share: load paths and laws at given
//! parameters. Each test binary compiles this module on its own and uses a
//! part of it, so the rest is dead code there.
#![allow(dead_code)]

use rubberdem::law::{self, BondLaw, LawParams};

/// `n` equal strain steps from `from` (excluded) to `to` (included).
pub fn ramp(from: f64, to: f64, n: usize) -> Vec<f64> {
    (1..=n)
        .map(|k| from + (to - from) * k as f64 / n as f64)
        .collect()
}

/// Load and unload to each of `peaks` in turn from zero, `n` steps a ramp.
pub fn cycle(peaks: &[f64], n: usize) -> Vec<f64> {
    let mut out = Vec::new();
    let mut at = 0.0;
    for &p in peaks {
        out.extend(ramp(at, p, n));
        at = p;
        out.extend(ramp(at, 0.0, n));
        at = 0.0;
    }
    out
}

/// The law `name` (Table 1's linear bond beneath) with `params` set.
pub fn law_params(name: &str, params: &[(&str, f64)]) -> LawParams {
    let mut p = LawParams {
        name: name.into(),
        ..LawParams::default()
    };
    for (k, v) in params {
        p.parameters.insert((*k).into(), *v);
    }
    p
}

/// [`law_params`] built.
pub fn law_with(name: &str, params: &[(&str, f64)]) -> Box<dyn BondLaw> {
    law::build(&law_params(name, params)).unwrap()
}

/// A cube of side `side_m` of `packing` with the paper's spheres (R =
/// 0.3 mm, Table 1), as a specimen's parameters.
pub fn cube_params(
    packing: rubberdem::specimen::Packing,
    side_m: f64,
) -> rubberdem::specimen::SpecimenParams {
    rubberdem::specimen::SpecimenParams {
        packing,
        length_m: side_m,
        width_m: side_m,
        ..Default::default()
    }
}

/// [`cube_params`] built.
pub fn cube(packing: rubberdem::specimen::Packing, side_m: f64) -> rubberdem::specimen::Specimen {
    rubberdem::specimen::Specimen::build(&cube_params(packing, side_m)).unwrap()
}
