//! Measured data: a CSV with a header row, `#` comment lines, columns
//! `strain` and `stress_pa` (required), `lateral_strain`,
//! `strain_rate_per_s`, `test` (optional). Rows are in time order within a
//! test. Anything else is refused with its row and column named.

use crate::error::{Error, Result};

/// One measured point.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub strain: f64,
    pub stress_pa: f64,
    pub lateral_strain: Option<f64>,
    pub strain_rate_per_s: Option<f64>,
    pub test: String,
    /// 1-based line of the CSV it came from.
    pub line: usize,
}

/// The rows grouped by test, each in time order.
#[derive(Debug, Clone)]
pub struct Dataset {
    pub tests: Vec<(String, Vec<Row>)>,
}

const COLUMNS: [&str; 5] = [
    "strain",
    "stress_pa",
    "lateral_strain",
    "strain_rate_per_s",
    "test",
];

fn bad(line: usize, column: &str, value: &str, allowed: &str) -> Error {
    Error::invalid(&format!("row {line}, column {column}"), value, allowed)
}

impl Dataset {
    /// Reads and checks a data file. Every fault of the file is an input
    /// fault (exit 2) naming it: missing, a folder, not UTF-8 (with the
    /// row), or a bad row.
    pub fn load(path: &std::path::Path) -> Result<Dataset> {
        let name = path.display().to_string();
        if path.is_dir() {
            return Err(Error::Parse {
                path: name,
                message: "is a folder, not a CSV file".into(),
            });
        }
        let bytes = std::fs::read(path).map_err(|source| Error::ReadFile {
            path: name.clone(),
            source,
        })?;
        let text = String::from_utf8(bytes).map_err(|e| {
            let at = e.utf8_error().valid_up_to();
            let row = 1 + e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count();
            Error::Parse {
                path: name.clone(),
                message: format!(
                    "row {row}: byte 0x{:02x} is not UTF-8 (save the file as UTF-8)",
                    e.as_bytes()[at]
                ),
            }
        })?;
        Self::parse(&text).map_err(|e| match e {
            Error::InvalidInput {
                field,
                value,
                allowed,
            } => Error::Parse {
                path: name,
                message: format!("invalid value for `{field}`: {value} (allowed: {allowed})"),
            },
            other => other,
        })
    }

    /// Parses and checks the CSV text.
    pub fn parse(text: &str) -> Result<Dataset> {
        let mut reader = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        let header: Vec<String> = reader
            .headers()
            .map_err(|e| Error::invalid("header row", e.to_string(), "a CSV header"))?
            .iter()
            .map(str::to_string)
            .collect();
        for h in &header {
            if !COLUMNS.contains(&h.as_str()) {
                return Err(Error::invalid(
                    "header row, column",
                    h,
                    &format!("one of {COLUMNS:?}"),
                ));
            }
        }
        let col = |name: &str| header.iter().position(|h| h == name);
        let (Some(ci), Some(si)) = (col("strain"), col("stress_pa")) else {
            return Err(Error::invalid(
                "header row",
                header.join(","),
                "must name the columns strain and stress_pa",
            ));
        };
        let (li, ri, ti) = (col("lateral_strain"), col("strain_rate_per_s"), col("test"));
        let mut tests: Vec<(String, Vec<Row>)> = Vec::new();
        for rec in reader.records() {
            let rec = rec.map_err(|e| {
                let line = e.position().map_or(0, |p| p.line() as usize);
                Error::invalid(
                    &format!("row {line}"),
                    e.to_string(),
                    "a CSV record with one value per header column",
                )
            })?;
            let line = rec.position().map_or(0, |p| p.line() as usize);
            let num = |i: usize, name: &str| -> Result<f64> {
                let v = rec.get(i).unwrap_or("");
                match v.parse::<f64>() {
                    Ok(x) if x.is_finite() => Ok(x),
                    _ => Err(bad(line, name, v, "a finite number")),
                }
            };
            let rate = match ri {
                Some(i) if !rec.get(i).unwrap_or("").is_empty() => {
                    let r = num(i, "strain_rate_per_s")?;
                    if r <= 0.0 {
                        return Err(bad(
                            line,
                            "strain_rate_per_s",
                            &r.to_string(),
                            "> 0 [1/s] (a rate magnitude)",
                        ));
                    }
                    Some(r)
                }
                _ => None,
            };
            let row = Row {
                strain: num(ci, "strain")?,
                stress_pa: num(si, "stress_pa")?,
                lateral_strain: match li {
                    Some(i) if !rec.get(i).unwrap_or("").is_empty() => {
                        Some(num(i, "lateral_strain")?)
                    }
                    _ => None,
                },
                strain_rate_per_s: rate,
                test: ti.and_then(|i| rec.get(i)).unwrap_or("").to_string(),
                line,
            };
            if row.strain.abs() >= 1.0 {
                return Err(bad(
                    line,
                    "strain",
                    &row.strain.to_string(),
                    "(-1, 1) (engineering strain as a fraction)",
                ));
            }
            match tests.iter_mut().find(|(t, _)| *t == row.test) {
                Some((_, rows)) => rows.push(row),
                None => tests.push((row.test.clone(), vec![row])),
            }
        }
        let n: usize = tests.iter().map(|t| t.1.len()).sum();
        if n < 5 {
            return Err(Error::invalid("rows", n, "at least 5 data points"));
        }
        let with_lateral = tests
            .iter()
            .flat_map(|t| &t.1)
            .filter(|r| r.lateral_strain.is_some())
            .count();
        if with_lateral != 0 && with_lateral != n {
            return Err(Error::invalid(
                "column lateral_strain",
                format!("{with_lateral} of {n} rows"),
                "on every row or on none",
            ));
        }
        Ok(Dataset { tests })
    }

    pub fn len(&self) -> usize {
        self.tests.iter().map(|t| t.1.len()).sum()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn has_lateral(&self) -> bool {
        self.rows().any(|r| r.lateral_strain.is_some())
    }

    pub fn rows(&self) -> impl Iterator<Item = &Row> {
        self.tests.iter().flat_map(|t| t.1.iter())
    }

    /// Stations (strain, time since the previous one) of each test: the
    /// time from |Δε| / rate (0 without a rate: no clock).
    pub fn stations(&self) -> Vec<Vec<(f64, f64)>> {
        self.tests
            .iter()
            .map(|(_, rows)| {
                let mut last = 0.0;
                rows.iter()
                    .map(|r| {
                        let dt = r
                            .strain_rate_per_s
                            .map_or(0.0, |rate| (r.strain - last).abs() / rate);
                        last = r.strain;
                        (r.strain, dt)
                    })
                    .collect()
            })
            .collect()
    }

    /// Range of the measured stress [Pa].
    pub fn stress_range(&self) -> f64 {
        let (lo, hi) = self
            .rows()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
                (a.min(r.stress_pa), b.max(r.stress_pa))
            });
        hi - lo
    }
}
