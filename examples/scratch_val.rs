use rubberdem::law::{self, LawParams};
use rubberdem::validate::{validate_law, ValidateOptions};
fn main() {
    for (name, key, val, ratio) in [("linear_contact", "", 0.0, 4.5), ("volumetric_bond", "bulk_modulus_pa", 300e6, 1.0), ("volume_factor_bond", "volume_factor_n", -2.0, 1.0), ("volume_factor_bond", "volume_factor_n", -2.0, f64::INFINITY)] {
        let mut lp = LawParams { name: name.into(), kn_over_ks: ratio, ..LawParams::default() };
        if !key.is_empty() { lp.parameters.insert(key.into(), val); }
        let l = law::build(&lp).unwrap();
        let mut o = ValidateOptions::default(); o.peers = false; let rep = validate_law(l.as_ref(), &o);
        println!("== {name} passed {}", rep.passed);
        for c in &rep.checks { println!("  {} {} {:?} {}", c.name, c.passed, c.value, c.note); }
    }
}
