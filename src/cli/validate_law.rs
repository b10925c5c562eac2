//! `rubberdem validate-law`.

use super::*;

#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// Registered law name (see --list).
    pub name: Option<String>,
    /// List the registered laws.
    #[arg(long)]
    pub list: bool,
    /// Write the report as JSON here (all outputs or none).
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Take the law's parameters from this experiment file's [law]
    /// section (its name must match NAME).
    #[arg(long)]
    pub experiment: Option<PathBuf>,
    /// Run at the law's defaults (for most extensions the linear bond)
    /// instead of its working parameters (`--list` shows both).
    #[arg(long, conflicts_with = "experiment")]
    pub defaults: bool,
}

pub fn execute(args: Args) -> Result<()> {
    let Args {
        name,
        list,
        json,
        experiment,
        defaults,
    } = args;

    if list {
        for e in law::REGISTRY {
            println!("{}\t{}", e.name, e.summary);
            for p in e.parameters {
                println!(
                    "    {} [{}]: {}; allowed {}; default {}, working {}",
                    p.name,
                    if p.unit.is_empty() { "-" } else { p.unit },
                    p.meaning,
                    p.allowed,
                    p.default,
                    p.working
                );
            }
        }
        return Ok(());
    }
    let mut out = Outputs::new();
    plan_input(&mut out, "experiment", experiment.as_ref())?;
    plan_file(&mut out, "--json", json.as_ref())?;
    let name = name.ok_or_else(|| {
        Error::invalid(
            "NAME",
            "(none)",
            "a registered law name (validate-law --list)",
        )
    })?;
    let lp = match &experiment {
        Some(f) => {
            let exp = Experiment::load(f)?;
            if exp.law.name != name {
                return Err(Error::invalid(
                    "law.name",
                    &exp.law.name,
                    &format!("{name} (the NAME given)"),
                ));
            }
            exp.law
        }
        None => match law::REGISTRY.iter().find(|e| e.name == name) {
            Some(e) if !defaults => e.working_params(),
            _ => LawParams {
                name: name.clone(),
                ..LawParams::default()
            },
        },
    };
    if !lp.parameters.is_empty() {
        let at: Vec<String> = lp
            .parameters
            .iter()
            .map(|(k, v)| format!("{k} = {v}"))
            .collect();
        println!("law {name} at {}", at.join(", "));
    }
    let law = law::build(&lp)?;
    let report = rubberdem::validate::validate_law_observed(
        law.as_ref(),
        &rubberdem::validate::ValidateOptions::default(),
        &mut |c| {
            println!(
                "{:<28} {:<6} value {:>10}  tolerance {:>8.1e}  {}",
                c.name,
                if c.passed { "pass" } else { "FAIL" },
                if c.value.is_finite() {
                    format!("{:.3e}", c.value)
                } else {
                    "not finite".to_string()
                },
                c.tolerance,
                c.note
            )
        },
    );
    println!(
        "law {}: {}",
        report.law,
        if report.passed { "passed" } else { "FAILED" }
    );
    stage_json(&mut out, json.as_ref(), &report)?;
    out.commit()?;
    if !report.passed {
        std::process::exit(1);
    }
    Ok(())
}
