//! The JUnit XML report, written by hand: one `testsuite` per file, one `testcase` per case.

use super::Outcome;
use super::directives::Case;
use super::pool::CaseResult;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;
use std::time::Duration;

pub(super) fn escape_xml(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            '\n' | '\t' | '\r' => out.push(c),
            c if (c as u32) < 0x20 => {}
            c => out.push(c),
        }
    }
    out
}

/// The JUnit XML report: one `testsuite` per file, one `testcase` per case.
pub(super) fn junit(cases: &[Case], results: &[CaseResult], wall: Duration) -> String {
    let mut by_file: BTreeMap<&Path, Vec<usize>> = BTreeMap::new();
    for (index, case) in cases.iter().enumerate() {
        by_file.entry(case.file.as_path()).or_default().push(index);
    }
    let count =
        |indices: &[usize], outcome: Outcome| indices.iter().filter(|&&i| results[i].outcome == outcome).count();
    let all: Vec<usize> = (0..cases.len()).collect();
    let mut xml = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let _ = writeln!(
        xml,
        "<testsuites name=\"aml test\" tests=\"{}\" failures=\"{}\" errors=\"{}\" time=\"{:.3}\">",
        cases.len(),
        count(&all, Outcome::Fail),
        count(&all, Outcome::Error),
        wall.as_secs_f64()
    );
    for (file, indices) in &by_file {
        let name = escape_xml(&file.display().to_string());
        let time: f64 = indices.iter().map(|&i| results[i].wall.as_secs_f64()).sum();
        let _ = writeln!(
            xml,
            "  <testsuite name=\"{name}\" tests=\"{}\" failures=\"{}\" errors=\"{}\" time=\"{time:.3}\">",
            indices.len(),
            count(indices, Outcome::Fail),
            count(indices, Outcome::Error)
        );
        for &i in indices {
            let (case, result) = (&cases[i], &results[i]);
            let _ = write!(
                xml,
                "    <testcase classname=\"{name}\" name=\"{}\" time=\"{:.3}\"",
                escape_xml(&case.title()),
                result.wall.as_secs_f64()
            );
            if result.outcome == Outcome::Pass && result.output.is_empty() {
                xml.push_str("/>\n");
                continue;
            }
            xml.push_str(">\n");
            let headline = result.message.lines().next().unwrap_or("");
            match result.outcome {
                Outcome::Pass => {}
                Outcome::Fail | Outcome::Error => {
                    let tag = if result.outcome == Outcome::Fail { "failure" } else { "error" };
                    let _ = writeln!(
                        xml,
                        "      <{tag} type=\"{}\" message=\"{}\">{}</{tag}>",
                        escape_xml(&result.kind),
                        escape_xml(headline),
                        escape_xml(&result.message)
                    );
                }
            }
            if !result.output.is_empty() {
                let _ = writeln!(xml, "      <system-out>{}</system-out>", escape_xml(&result.output));
            }
            if let Some(trace) = &result.trace {
                let _ =
                    writeln!(xml, "      <system-err>trace: {}</system-err>", escape_xml(&trace.display().to_string()));
            }
            xml.push_str("    </testcase>\n");
        }
        xml.push_str("  </testsuite>\n");
    }
    xml.push_str("</testsuites>\n");
    xml
}
