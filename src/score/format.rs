//! The three outputs of `imubench score`: text (one line per check), JSON and JUnit XML.

use super::{Scorecard, Tally};
use crate::xml::escape as xml_escape;

impl Scorecard {
    /// One line per check: `pass|FAIL NAME: estimate E truth T tolerance D` or
    /// `skip NAME: reason`.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        for c in &self.checks {
            match (Tally::of(&c.status), c.measured) {
                (Tally::Skipped, _) | (_, None) => {
                    s.push_str(&format!("skip {}: {}\n", c.check, c.note))
                }
                (tally, Some(m)) => s.push_str(&format!(
                    "{} {}: estimate {:.6e} truth {:.6e} tolerance {:.3e}\n",
                    if tally == Tally::Pass { "pass" } else { "FAIL" },
                    c.check,
                    m.estimate,
                    m.truth,
                    m.tolerance
                )),
            }
        }
        s
    }

    /// `{confidence, per_check_confidence, passed, checks: [{check, status, estimate,
    /// truth, tolerance, note}]}`, pretty-printed.
    pub fn to_json(&self) -> String {
        let mut v = serde_json::to_value(self).unwrap_or(serde_json::Value::Null);
        if let Some(map) = v.as_object_mut() {
            map.insert("passed".into(), self.passed().into());
        }
        let mut s = serde_json::to_string_pretty(&v).unwrap_or_default();
        s.push('\n');
        s
    }

    /// JUnit XML: one `<testsuite>` named `suite`, one `<testcase>` per check (classname
    /// the sensor), `<failure>` for a failed check, `<skipped/>` for a skipped one.
    pub fn to_junit(&self, suite: &str) -> String {
        let (fail, skip) = (self.count(Tally::Fail), self.count(Tally::Skipped));
        let n = self.checks.len();
        let mut s = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        s.push_str(&format!(
            "<testsuites name=\"imubench score\" tests=\"{n}\" failures=\"{fail}\" errors=\"0\" skipped=\"{skip}\">\n"
        ));
        s.push_str(&format!(
            "  <testsuite name=\"{}\" tests=\"{n}\" failures=\"{fail}\" errors=\"0\" skipped=\"{skip}\">\n",
            xml_escape(suite)
        ));
        s.push_str(&format!(
            "    <properties>\n      <property name=\"confidence\" value=\"{}\"/>\n      <property name=\"per_check_confidence\" value=\"{}\"/>\n    </properties>\n",
            self.confidence, self.per_check_confidence
        ));
        for c in &self.checks {
            s.push_str(&format!(
                "    <testcase classname=\"imubench.{}\" name=\"{}\"",
                xml_escape(c.check.sensor.key()),
                xml_escape(&c.check.to_string())
            ));
            let detail = match c.measured {
                Some(m) => format!(
                    "estimate {:e}, truth {:e}, |difference| {:e}, tolerance {:e}",
                    m.estimate,
                    m.truth,
                    (m.estimate - m.truth).abs(),
                    m.tolerance
                ),
                None => String::new(),
            };
            match Tally::of(&c.status) {
                Tally::Pass => s.push_str(&format!(
                    ">\n      <system-out>{}</system-out>\n    </testcase>\n",
                    xml_escape(&format!("{detail}\n{}", c.note))
                )),
                Tally::Fail => s.push_str(&format!(
                    ">\n      <failure message=\"{}\" type=\"tolerance\">{}</failure>\n    </testcase>\n",
                    xml_escape(&detail),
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
}
