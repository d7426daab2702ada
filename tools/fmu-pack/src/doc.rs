//! `documentation/index.html`, rendered from `fmu-templates/documentation.html`
//! and a block's declaration. FMI 2.0 section 2.1.6 names
//! `documentation/index.html` as the entry point of an FMU's documentation.

use std::fmt::Write;

use fmu_runtime::ModelInfo;
use fmu_runtime::variables::{Causality, VarType};

use crate::view::{Model, Start, Variable};
use crate::xml;

/// The template, built into the tool so that the binary needs no source
/// tree at run time; cargo rebuilds the tool when the template changes.
pub const TEMPLATE: &str = include_str!("../../../fmu-templates/documentation.html");

/// Escapes text for HTML element content and quoted attribute values.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c => out.push(c),
        }
    }
    out
}

/// Prose as HTML paragraphs: a blank line separates paragraphs.
fn paragraphs(text: &str) -> String {
    let mut out = String::new();
    for paragraph in text.split("\n\n").map(xml::one_line).filter(|p| !p.is_empty()) {
        let _ = writeln!(out, "<p>{}</p>", escape(&paragraph));
    }
    if out.is_empty() {
        out.push_str("<p>-</p>\n");
    }
    out
}

/// Replaces every `{{name}}` of `template` with its value. A placeholder
/// without a value, or a value whose placeholder the template lacks, is an
/// error: either would silently drop part of the documentation.
pub fn fill(template: &str, values: &[(&str, String)]) -> Result<String, String> {
    let mut out = String::with_capacity(template.len() * 2);
    let mut used = vec![false; values.len()];
    let mut rest = template;
    while let Some(open) = rest.find("{{") {
        out.push_str(&rest[..open]);
        let after = &rest[open + 2..];
        let close = after.find("}}").ok_or("documentation template: \"{{\" without \"}}\"")?;
        let name = after[..close].trim();
        let position = values
            .iter()
            .position(|(key, _)| *key == name)
            .ok_or_else(|| format!("documentation template: unknown placeholder {{{{{name}}}}}"))?;
        used[position] = true;
        out.push_str(&values[position].1);
        rest = &after[close + 2..];
    }
    out.push_str(rest);
    if let Some(missing) = values.iter().zip(&used).find(|(_, u)| !**u) {
        return Err(format!("documentation template has no {{{{{}}}}} placeholder", missing.0.0));
    }
    Ok(out)
}

/// A float as a Python literal: always with a point or an exponent, so
/// that it is a `float`, not an `int`.
fn python_float(x: f64) -> String {
    if !x.is_finite() {
        return format!(
            "float('{}')",
            if x.is_nan() {
                "nan"
            } else if x > 0.0 {
                "inf"
            } else {
                "-inf"
            }
        );
    }
    let text = xml::real(x);
    if text.contains(['.', 'e']) { text } else { format!("{text}.0") }
}

/// A string as a single-quoted Python literal.
fn python_string(s: &str) -> String {
    let mut out = String::from("'");
    for c in s.chars() {
        match c {
            '\\' => out.push_str("\\\\"),
            '\'' => out.push_str("\\'"),
            '\n' => out.push_str("\\n"),
            c => out.push(c),
        }
    }
    out.push('\'');
    out
}

fn python_value(start: &Start<'_>) -> String {
    match start {
        Start::Real(x) => python_float(*x),
        Start::Integer(i) => i.to_string(),
        Start::Boolean(b) => if *b { "True" } else { "False" }.to_string(),
        Start::String(s) => python_string(s),
    }
}

/// An fmpy call that simulates the FMU with every parameter and input at
/// its default, written out so a user sees the names to change, and
/// records every output.
pub fn fmpy_example(info: &Model<'_>, fmu_name: &str) -> String {
    let mut py = String::new();
    py.push_str("from fmpy import simulate_fmu\n\n");
    let _ = writeln!(py, "r = simulate_fmu(\n    {},", python_string(&format!("{fmu_name}.fmu")));
    let _ = writeln!(py, "    stop_time={},", python_float(info.default_experiment.stop_time));
    let _ = writeln!(py, "    output_interval={},", python_float(info.default_experiment.step_size));
    let settable: Vec<&Variable<'_>> = info
        .variables
        .iter()
        .filter(|v| matches!(v.spec.causality, Causality::Parameter | Causality::Input))
        .filter(|v| v.start.is_some())
        .collect();
    py.push_str("    start_values={\n");
    for v in settable {
        let value = python_value(v.start.as_ref().expect("filtered on start"));
        let unit = if v.var_type == VarType::Real && v.spec.unit != "1" { v.spec.unit } else { "" };
        let comment = if unit.is_empty() { String::new() } else { format!("  # {unit}") };
        let _ = writeln!(py, "        {}: {value},{comment}", python_string(v.spec.name));
    }
    py.push_str("    },\n");
    let outputs: Vec<String> = info
        .variables
        .iter()
        .filter(|v| v.spec.causality == Causality::Output)
        .map(|v| python_string(v.spec.name))
        .collect();
    let _ = writeln!(py, "    output=[{}],", outputs.join(", "));
    py.push_str(")\n");
    if let Some(first) = outputs.first() {
        let _ = writeln!(py, "print(r['time'][-1], r[{first}][-1])");
    }
    py
}

fn optional_real(x: f64) -> String {
    if x.is_finite() { xml::real(x) } else { String::new() }
}

fn variable_row(info: &Model<'_>, v: &Variable<'_>) -> String {
    let start = v.start.as_ref().map(xml::start_text).unwrap_or_default();
    let (min, max) = match v.var_type {
        VarType::Real | VarType::Integer => (optional_real(v.spec.min), optional_real(v.spec.max)),
        VarType::Boolean | VarType::String => (String::new(), String::new()),
    };
    let causality = match (v.spec.causality, v.initial) {
        (Causality::Input, _) | (_, None) => v.spec.causality.xml_name().to_string(),
        (c, Some(initial)) => format!("{} ({})", c.xml_name(), initial.xml_name()),
    };
    let mut description = xml::one_line(v.spec.description);
    if let Some(state) = v.derivative_of {
        let _ = write!(description, " (derivative of the state {})", info.variables[state as usize].spec.name);
    }
    format!(
        "  <tr><td><code>{}</code></td><td class=\"num\">{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
         <td>{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td class=\"num\">{}</td><td>{}</td></tr>\n",
        escape(v.spec.name),
        v.value_reference,
        escape(&causality),
        v.variability.xml_name(),
        v.var_type.xml_name(),
        escape(v.spec.unit),
        escape(v.spec.display_unit),
        escape(&start),
        escape(&min),
        escape(&max),
        escape(description.trim())
    )
}

/// `documentation/index.html` for one block of library `library`: the FMU
/// is named after its model identifier and has both interfaces.
pub fn render(info: &ModelInfo, library: &str) -> Result<String, String> {
    render_as(&Model::of(info), library, info.identifier, "Co-Simulation and Model Exchange")
}

/// The page of an FMU named `fmu_name` (`<fmu_name>.fmu`) whose model
/// identifier may differ (a system in fmpy's container), offering
/// `interfaces`.
pub fn render_as(info: &Model<'_>, library: &str, fmu_name: &str, interfaces: &str) -> Result<String, String> {
    let mut equations = String::new();
    for e in info.documentation.equations {
        let _ = writeln!(
            equations,
            "  <tr><td><pre>{}</pre></td><td>{}</td></tr>",
            escape(e.text.trim()),
            escape(&xml::one_line(e.source))
        );
    }
    if equations.is_empty() {
        equations
            .push_str("  <tr><td colspan=\"2\">No equations: the block is a pure mapping of its inputs.</td></tr>\n");
    }
    let variables: String = info.variables.iter().map(|v| variable_row(info, v)).collect();
    let resources = if info.resources.is_empty() {
        "<p>None: the block needs no data file.</p>\n".to_string()
    } else {
        let mut list = String::from(
            "<p>Data files in the FMU's <code>resources/</code> folder. A String parameter naming one \
             may name another file instead (relative to <code>resources/</code>, or absolute).</p>\n<ul>\n",
        );
        for r in info.resources {
            let _ = writeln!(list, "  <li><code>{}</code> ({} bytes)</li>", escape(r.file_name), r.contents.len());
        }
        list.push_str("</ul>\n");
        list
    };
    let e = &info.default_experiment;
    let values = [
        ("identifier", escape(fmu_name)),
        ("model_identifier", escape(info.identifier)),
        ("interfaces", escape(interfaces)),
        ("description", escape(&xml::one_line(info.description))),
        ("impact_name", escape(&xml::one_line(info.documentation.impact_name))),
        ("library", escape(library)),
        ("guid", escape(info.guid)),
        (
            "default_experiment",
            escape(&format!(
                "start {} s, stop {} s, communication step {} s",
                xml::real(e.start_time),
                xml::real(e.stop_time),
                xml::real(e.step_size)
            )),
        ),
        ("generation_tool", escape(xml::GENERATION_TOOL)),
        ("purpose", paragraphs(info.documentation.purpose).trim_end().to_string()),
        ("equations", equations.trim_end().to_string()),
        ("default_data", paragraphs(info.documentation.default_data).trim_end().to_string()),
        ("limitations", paragraphs(info.documentation.limitations).trim_end().to_string()),
        ("variables", variables.trim_end().to_string()),
        ("resources", resources.trim_end().to_string()),
        ("fmpy_example", escape(&fmpy_example(info, fmu_name))),
    ];
    fill(TEMPLATE, &values).map_err(|e| format!("{}: {e}", info.identifier))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_block;

    #[test]
    fn escapes_html() {
        assert_eq!(escape("<b>\"x\" & 'y'</b>"), "&lt;b&gt;&quot;x&quot; &amp; &#39;y&#39;&lt;/b&gt;");
    }

    #[test]
    fn fill_refuses_unknown_and_unused_placeholders() {
        assert_eq!(fill("a {{x}} b", &[("x", "1".into())]).unwrap(), "a 1 b");
        assert!(fill("a {{y}}", &[("x", "1".into())]).unwrap_err().contains("unknown placeholder {{y}}"));
        assert!(fill("a", &[("x", "1".into())]).unwrap_err().contains("no {{x}}"));
        assert!(fill("a {{x", &[("x", "1".into())]).is_err());
    }

    #[test]
    fn the_test_block_s_page_has_every_part_escaped() {
        let html = render(&test_block::info(), "testlib").unwrap();
        assert!(!html.contains("{{"), "unfilled placeholder");
        assert!(html.contains("<h1>TwoLags</h1>"));
        assert!(html.contains("Test &lt;block&gt;"));
        assert!(html.contains("<p>Tests the packaging tool.</p>\n<p>Second paragraph.</p>"));
        assert!(html.contains("<pre>dy/dt = (u - y) / T</pre></td><td>definition</td>"));
        assert!(html.contains("None &amp; none."));
        assert!(html.contains("Input &lt;signal&gt; &amp; &quot;drive&quot;"));
        assert!(html.contains("<td><code>timeConstant</code></td><td class=\"num\">2</td><td>parameter (exact)</td>"));
        assert!(html.contains("<td class=\"num\">1e-9</td><td class=\"num\">1000</td>"));
        assert!(html.contains("<code>map.csv</code> (8 bytes)"));
        // The example uses the block's own names, escaped for HTML.
        assert!(html.contains("simulate_fmu(\n    &#39;TwoLags.fmu&#39;,"));
        assert!(html.contains("&#39;timeConstant&#39;: 0.25,  # s"));
        assert!(html.contains("&#39;enable&#39;: True,"));
        assert!(html.contains("&#39;tableFile&#39;: &#39;map\\&#39;s.csv&#39;,"));
        assert!(html.contains("output=[&#39;y1&#39;, &#39;y2&#39;, &#39;count&#39;, &#39;lag.state&#39;]"));
    }

    #[test]
    fn python_floats_stay_floats() {
        assert_eq!(python_float(1.0), "1.0");
        assert_eq!(python_float(3.6e9), "3600000000.0");
        assert_eq!(python_float(1e-9), "1e-9");
        assert_eq!(python_float(0.25), "0.25");
    }
}
