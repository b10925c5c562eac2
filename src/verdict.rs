//! The one verdict type below every user: the study's and the report's
//! checks against an independent value, the validation suite's defect
//! measures, the crosscheck's comparisons all report a [`Check`].

use serde::Serialize;

/// One verification check: a measured value, what it is compared with,
/// the deviation that decides, and the tolerance.
///
/// Serialised as its fields, but a failed check's non-finite numbers (a law
/// that diverged) are written `null` with `not_finite` saying which and
/// why: the verdict file is written exactly when it matters. A passed check
/// keeps its numbers, so a non-finite one still meets the finite gate.
#[derive(Debug, Clone)]
pub struct Check {
    pub name: String,
    /// What was measured.
    pub value: f64,
    /// The independent value it is compared with (a closed form, another
    /// code, the paper); None when `value` is itself the deviation (a loop's
    /// work, an asymmetry, a residual).
    pub reference: Option<f64>,
    /// What the tolerance applies to: |value − reference|/|reference|
    /// (absolute if the reference is 0), else `value`.
    pub deviation: f64,
    pub tolerance: f64,
    /// deviation ≤ tolerance (a NaN deviation never passes).
    pub passed: bool,
    /// Skipped checks pass and say why here.
    pub skipped: bool,
    /// What was measured, how, or why the check was skipped.
    pub note: String,
}

impl Serialize for Check {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeStruct;
        let failed = !self.passed;
        let written = |v: f64| (v.is_finite() || !failed).then_some(v);
        let bad: Vec<String> = [
            ("value", self.value),
            ("reference", self.reference.unwrap_or(0.0)),
            ("deviation", self.deviation),
            ("tolerance", self.tolerance),
        ]
        .iter()
        .filter(|(_, v)| failed && !v.is_finite())
        .map(|(k, v)| format!("{k} = {v}"))
        .collect();
        let mut st = serializer.serialize_struct("Check", 9)?;
        st.serialize_field("name", &self.name)?;
        st.serialize_field("value", &written(self.value))?;
        st.serialize_field("reference", &self.reference.and_then(written))?;
        st.serialize_field("deviation", &written(self.deviation))?;
        st.serialize_field("tolerance", &written(self.tolerance))?;
        st.serialize_field("passed", &self.passed)?;
        st.serialize_field("skipped", &self.skipped)?;
        st.serialize_field("note", &self.note)?;
        if bad.is_empty() {
            st.skip_field("not_finite")?;
        } else {
            st.serialize_field(
                "not_finite",
                &format!(
                    "{} (the check failed: the measured quantity diverged)",
                    bad.join(", ")
                ),
            )?;
        }
        st.end()
    }
}

impl Check {
    /// `value` against an independent `reference`, relative.
    pub fn against(name: impl Into<String>, value: f64, reference: f64, tolerance: f64) -> Check {
        let deviation = if reference == 0.0 {
            value.abs()
        } else {
            ((value - reference) / reference).abs()
        };
        Check {
            name: name.into(),
            value,
            reference: Some(reference),
            deviation,
            tolerance,
            passed: deviation <= tolerance,
            skipped: false,
            note: String::new(),
        }
    }

    /// A deviation measured directly (0 for a perfect law or code).
    pub fn measured(
        name: impl Into<String>,
        deviation: f64,
        tolerance: f64,
        note: impl Into<String>,
    ) -> Check {
        Check {
            name: name.into(),
            value: deviation,
            reference: None,
            deviation,
            tolerance,
            passed: deviation.is_finite() && deviation <= tolerance,
            skipped: false,
            note: note.into(),
        }
    }

    /// A check that does not apply here, and why.
    pub fn skipped(name: impl Into<String>, why: impl Into<String>) -> Check {
        Check {
            name: name.into(),
            value: 0.0,
            reference: None,
            deviation: 0.0,
            tolerance: 0.0,
            passed: true,
            skipped: true,
            note: format!("skipped: {}", why.into()),
        }
    }

    /// The same check with `note`.
    pub fn with_note(mut self, note: impl Into<String>) -> Check {
        self.note = note.into();
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deviations_decide_and_nan_never_passes() {
        assert!(Check::against("a", 1.001, 1.0, 2e-3).passed);
        assert!(!Check::against("a", 1.003, 1.0, 2e-3).passed);
        assert!(!Check::against("a", f64::NAN, 1.0, 2e-3).passed);
        assert_eq!(Check::against("a", 0.5, 0.0, 1.0).deviation, 0.5);
        assert!(!Check::measured("b", f64::NAN, 1.0, "").passed);
        assert!(!Check::measured("b", f64::INFINITY, f64::INFINITY, "").passed);
        let s = Check::skipped("c", "why");
        assert!(s.passed && s.skipped && s.note == "skipped: why");
    }
}
