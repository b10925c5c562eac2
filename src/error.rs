//! One error type for the library. The CLI maps every variant to exit code 2
//! (bad input or a physically unusable model) or 1 (I/O, solver failure).

use thiserror::Error;

/// Everything that can go wrong in rubberdem.
#[derive(Debug, Error)]
pub enum Error {
    /// A user-supplied field is outside its allowed range. The message names
    /// the field, the offending value and the range, so the user can fix it.
    #[error("invalid value for `{field}`: {value} (allowed: {allowed})")]
    InvalidInput {
        field: String,
        value: String,
        allowed: String,
    },
    /// The bonded lattice has a zero-energy mode that the requested test
    /// excites, so E and ν do not exist: reported instead of numbers.
    #[error("unstable lattice: {0}")]
    UnstableLattice(String),
    /// The solver did not reach the requested unbalanced-force ratio.
    #[error("solver failed: {0}")]
    Solver(String),
    #[error("cannot read experiment file `{path}`: {source}")]
    ReadFile {
        path: String,
        source: std::io::Error,
    },
    #[error("experiment file `{path}`: {message}")]
    Parse { path: String, message: String },
    /// A measured-data file (diagnose's CSV) that cannot be read as data.
    #[error("data file `{path}`: {message}")]
    DataFile { path: String, message: String },
    #[error("i/o error on `{path}`: {source}")]
    Io {
        path: String,
        source: std::io::Error,
    },
}

impl Error {
    /// Shorthand for [`Error::InvalidInput`].
    pub fn invalid(field: &str, value: impl std::fmt::Display, allowed: &str) -> Self {
        Error::InvalidInput {
            field: field.to_string(),
            value: value.to_string(),
            allowed: allowed.to_string(),
        }
    }

    /// Renames the field of an [`Error::InvalidInput`] to the flag the user
    /// typed (`law.estar_pa` → `--estar-pa`), keeping the field in brackets.
    pub fn with_field_alias(self, aliases: &[(&str, &str)]) -> Self {
        match self {
            Error::InvalidInput {
                field,
                value,
                allowed,
            } => {
                let field = match aliases.iter().find(|(f, _)| *f == field) {
                    Some((f, flag)) => format!("{flag} ({f})"),
                    None => field,
                };
                Error::InvalidInput {
                    field,
                    value,
                    allowed,
                }
            }
            other => other,
        }
    }

    /// Exit code for the CLI: 2 for input the user must change, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            Error::InvalidInput { .. }
            | Error::UnstableLattice(_)
            | Error::ReadFile { .. }
            | Error::Parse { .. }
            | Error::DataFile { .. } => 2,
            Error::Solver(_) | Error::Io { .. } => 1,
        }
    }
}

pub type Result<T> = std::result::Result<T, Error>;

/// Refuses `v` unless it is finite and in `[lo, hi]`, naming the field and
/// the range with its `unit` (e.g. "m"). The ranges are physical: they keep
/// every quantity the solvers form (kn = π R E*/2, energies, time steps)
/// far from overflow and from denormal numbers.
pub fn check_range(field: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<()> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        let unit = if unit.is_empty() {
            String::new()
        } else {
            format!(" [{unit}]")
        };
        Err(Error::invalid(
            field,
            num(v),
            &format!("a number from {lo:e} to {hi:e}{unit}"),
        ))
    }
}

/// A number for a message: plain where that is short, else in scientific
/// notation (1.7e308 rather than 309 digits).
pub fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e6).contains(&v.abs()) {
        v.to_string()
    } else {
        format!("{v:e}")
    }
}
