//! The three outputs of `imubench score`: text (one line per check), JSON and JUnit XML.

use super::{Scorecard, Tally};
use crate::validate::Part;
use crate::xml::escape as xml_escape;

/// A number as people read it: six significant digits, plain where that is short.
fn num(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let mag = x.abs().log10().floor();
    if (-3.0..6.0).contains(&mag) {
        let decimals = (5.0 - mag).max(0.0) as usize;
        let s = format!("{x:.decimals$}");
        if s.contains('.') {
            s.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            s
        }
    } else {
        format!("{x:.5e}")
    }
}

fn with_unit(x: f64, unit: &str) -> String {
    if unit.is_empty() {
        num(x)
    } else {
        format!("{} {unit}", num(x))
    }
}

/// How the run's confidence is split, as the outputs state it.
fn split_statement(card: &Scorecard) -> String {
    format!(
        "run confidence {} split by Sidak over the {} check families this dataset can be scored on (each family {:.6}), then within each family over its checks made",
        card.confidence,
        (card.confidence.ln() / card.family_confidence.ln()).round(),
        card.family_confidence
    )
}

impl Scorecard {
    /// How the run's confidence is split (Sidak over families, then within family).
    pub fn confidence_statement(&self) -> String {
        split_statement(self)
    }

    /// One line per check: `pass|FAIL NAME: estimate E UNIT truth T tolerance D` (then
    /// hints and warnings), or `skip NAME: reason`.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        for (c, d) in self.checks.iter().zip(&self.details) {
            match (Tally::of(&c.status), c.measured) {
                (Tally::Skipped, _) | (_, None) => {
                    s.push_str(&format!("skip {}: {}\n", c.check, c.note))
                }
                (tally, Some(m)) => {
                    let estimate = match d.as_written {
                        Some(w) => format!(
                            "{} (compared as its equivalent {})",
                            with_unit(w, d.unit),
                            num(m.estimate)
                        ),
                        None => with_unit(m.estimate, d.unit),
                    };
                    s.push_str(&format!(
                        "{} {}: estimate {estimate} truth {} tolerance {}",
                        if tally == Tally::Pass { "pass" } else { "FAIL" },
                        c.check,
                        with_unit(m.truth, d.unit),
                        with_unit(m.tolerance, d.unit),
                    ));
                    for h in &d.hints {
                        s.push_str(&format!(" -- hint: {h}"));
                    }
                    if let Some(w) = &d.warning {
                        s.push_str(&format!(" -- warning: {w}"));
                    }
                    s.push('\n');
                }
            }
        }
        s
    }

    /// `{confidence, family_confidence, confidence_split, families, passed, checks:
    /// [{check, status, estimate, as_written, unit, truth, tolerance, note, hints,
    /// warning}]}`, pretty-printed.
    pub fn to_json(&self) -> String {
        let checks: Vec<serde_json::Value> = self
            .checks
            .iter()
            .zip(&self.details)
            .map(|(c, d)| {
                serde_json::json!({
                    "check": c.check,
                    "status": Tally::of(&c.status),
                    "estimate": c.measured.map(|m| m.estimate),
                    "as_written": d.as_written,
                    "unit": d.unit,
                    "truth": c.measured.map(|m| m.truth),
                    "tolerance": c.measured.map(|m| m.tolerance),
                    "note": c.note,
                    "hints": d.hints,
                    "warning": d.warning,
                })
            })
            .collect();
        let v = serde_json::json!({
            "confidence": self.confidence,
            "family_confidence": self.family_confidence,
            "confidence_split": split_statement(self),
            "families": self.families,
            "passed": self.passed(),
            "checks": checks,
        });
        let mut s = serde_json::to_string_pretty(&v).unwrap_or_default();
        s.push('\n');
        s
    }

    /// JUnit XML: one `<testsuite>` named `suite`; one `<testcase>` per check (classname
    /// the sensor), except per-pose checks, which are one test case per family naming
    /// the worst pose (the full list is in the JSON); `<failure>` for a failed check,
    /// `<skipped/>` for a skipped one.
    pub fn to_junit(&self, suite: &str) -> String {
        let cases = self.junit_cases();
        let n = cases.len();
        let fail = cases.iter().filter(|c| c.tally == Tally::Fail).count();
        let skip = cases.iter().filter(|c| c.tally == Tally::Skipped).count();
        let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        s.push_str(&format!(
            "<testsuites name=\"imubench score\" tests=\"{n}\" failures=\"{fail}\" errors=\"0\" skipped=\"{skip}\">\n"
        ));
        s.push_str(&format!(
            "  <testsuite name=\"{}\" tests=\"{n}\" failures=\"{fail}\" errors=\"0\" skipped=\"{skip}\">\n",
            xml_escape(suite)
        ));
        s.push_str(&format!(
            "    <properties>\n      <property name=\"confidence\" value=\"{}\"/>\n      <property name=\"family_confidence\" value=\"{}\"/>\n      <property name=\"confidence_split\" value=\"{}\"/>\n",
            self.confidence,
            self.family_confidence,
            xml_escape(&split_statement(self))
        ));
        for f in &self.families {
            s.push_str(&format!(
                "      <property name=\"per_check_confidence.{}\" value=\"{}\"/>\n",
                xml_escape(&f.family.to_string()),
                f.per_check_confidence
            ));
        }
        s.push_str("    </properties>\n");
        for c in cases {
            s.push_str(&format!(
                "    <testcase classname=\"imubench.{}\" name=\"{}\"",
                xml_escape(c.sensor),
                xml_escape(&c.name)
            ));
            match c.tally {
                Tally::Pass => s.push_str(&format!(
                    ">\n      <system-out>{}</system-out>\n    </testcase>\n",
                    xml_escape(&format!("{}\n{}", c.detail, c.note))
                )),
                Tally::Fail => s.push_str(&format!(
                    ">\n      <failure message=\"{}\" type=\"tolerance\">{}</failure>\n    </testcase>\n",
                    xml_escape(&c.detail),
                    xml_escape(&c.note)
                )),
                Tally::Skipped => s.push_str(&format!(
                    ">\n      <skipped message=\"{}\"/>\n    </testcase>\n",
                    xml_escape(&c.note)
                )),
            }
        }
        s.push_str("  </testsuite>\n</testsuites>\n");
        s
    }

    fn junit_cases(&self) -> Vec<Case> {
        let mut out: Vec<Case> = Vec::new();
        let mut grouped: Vec<(String, Vec<usize>)> = Vec::new();
        for (i, c) in self.checks.iter().enumerate() {
            if matches!(c.check.part, Part::Pose { .. }) {
                let family = c.check.with(Part::Whole).to_string();
                match grouped.iter_mut().find(|(f, _)| *f == family) {
                    Some((_, v)) => v.push(i),
                    None => {
                        // A placeholder keeps the family where its first pose was.
                        grouped.push((family.clone(), vec![i]));
                        out.push(Case {
                            sensor: c.check.sensor.key(),
                            name: family,
                            tally: Tally::Skipped,
                            detail: String::new(),
                            note: String::new(),
                        });
                    }
                }
                continue;
            }
            let d = &self.details[i];
            out.push(Case {
                sensor: c.check.sensor.key(),
                name: c.check.to_string(),
                tally: Tally::of(&c.status),
                detail: c.measured.map_or(String::new(), |m| {
                    format!(
                        "estimate {}, truth {}, |difference| {}, tolerance {}",
                        with_unit(d.as_written.unwrap_or(m.estimate), d.unit),
                        with_unit(m.truth, d.unit),
                        with_unit((m.estimate - m.truth).abs(), d.unit),
                        with_unit(m.tolerance, d.unit)
                    )
                }),
                note: [c.note.clone()]
                    .into_iter()
                    .chain(d.hints.iter().map(|h| format!("hint: {h}")))
                    .chain(d.warning.iter().map(|w| format!("warning: {w}")))
                    .collect::<Vec<_>>()
                    .join("\n"),
            });
        }
        for (family, idx) in grouped {
            let made: Vec<usize> = idx
                .iter()
                .copied()
                .filter(|&i| self.checks[i].measured.is_some())
                .collect();
            let failed = made.iter().filter(|&&i| self.checks[i].failed()).count();
            let ratio = |i: usize| {
                let m = self.checks[i].numbers();
                (m.estimate - m.truth).abs() / m.tolerance
            };
            let worst = made
                .iter()
                .copied()
                .max_by(|&a, &b| ratio(a).total_cmp(&ratio(b)));
            let Some(case) = out.iter_mut().find(|c| c.name == family) else {
                continue;
            };
            let not_made = idx.len() - made.len();
            case.note = format!(
                "{} per-pose checks made ({failed} failed), {not_made} not made; every pose is listed in --format json",
                made.len()
            );
            match worst {
                None => {
                    case.tally = Tally::Skipped;
                    case.note = format!("no per-pose check made: {}", self.checks[idx[0]].note);
                }
                Some(w) => {
                    let (c, d, m) = (&self.checks[w], &self.details[w], self.checks[w].numbers());
                    case.tally = if failed > 0 { Tally::Fail } else { Tally::Pass };
                    case.detail = format!(
                        "{failed} of {} failed; worst {}: estimate {}, truth {}, |difference| {} = {:.3} tolerances ({})",
                        made.len(),
                        c.check,
                        with_unit(d.as_written.unwrap_or(m.estimate), d.unit),
                        with_unit(m.truth, d.unit),
                        with_unit((m.estimate - m.truth).abs(), d.unit),
                        ratio(w),
                        with_unit(m.tolerance, d.unit)
                    );
                    if !d.hints.is_empty() {
                        case.note
                            .push_str(&format!("\nworst pose: hint: {}", d.hints.join("; ")));
                    }
                }
            }
        }
        out
    }
}

/// One JUnit test case: a check, or a family of per-pose checks.
struct Case {
    sensor: &'static str,
    name: String,
    tally: Tally,
    detail: String,
    note: String,
}
