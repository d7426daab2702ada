//! `fmu-pack show`: the interface of any FMI 2.0 FMU, read from its
//! `modelDescription.xml` with a small, tolerant scan of start tags and
//! their attributes. It does not validate (fmpy does that); it only has to
//! read well-formed files from any exporter, so it skips comments,
//! processing instructions, CDATA and end tags, and accepts either quote.

/// One start (or empty-element) tag.
#[derive(Debug, PartialEq)]
pub struct Tag {
    pub name: String,
    pub attributes: Vec<(String, String)>,
}

impl Tag {
    pub fn get(&self, attribute: &str) -> Option<&str> {
        self.attributes.iter().find(|(k, _)| k == attribute).map(|(_, v)| v.as_str())
    }
}

/// Replaces the five predefined entities and character references (XML 1.0
/// sections 4.1 and 4.6); an unknown entity is kept as it is.
pub fn unescape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(amp) = rest.find('&') {
        out.push_str(&rest[..amp]);
        let after = &rest[amp + 1..];
        let Some(semi) = after.find(';').filter(|&s| s <= 10) else {
            out.push('&');
            rest = after;
            continue;
        };
        let entity = &after[..semi];
        let decoded = match entity {
            "amp" => Some('&'),
            "lt" => Some('<'),
            "gt" => Some('>'),
            "quot" => Some('"'),
            "apos" => Some('\''),
            _ => entity
                .strip_prefix("#x")
                .map(|hex| u32::from_str_radix(hex, 16))
                .or_else(|| entity.strip_prefix('#').map(str::parse::<u32>))
                .and_then(Result::ok)
                .and_then(char::from_u32),
        };
        match decoded {
            Some(c) => {
                out.push(c);
                rest = &after[semi + 1..];
            }
            None => {
                out.push('&');
                rest = after;
            }
        }
    }
    out.push_str(rest);
    out
}

/// Every start tag of `xml`, in document order.
pub fn tags(xml: &str) -> Vec<Tag> {
    let mut out = Vec::new();
    let mut rest = xml;
    while let Some(open) = rest.find('<') {
        rest = &rest[open..];
        // Markup that is not a start tag: skip to its end.
        if rest.starts_with("<!--") {
            rest = &rest[rest.find("-->").map_or(rest.len(), |i| i + 3)..];
            continue;
        }
        if rest.starts_with("<![CDATA[") {
            rest = &rest[rest.find("]]>").map_or(rest.len(), |i| i + 3)..];
            continue;
        }
        if rest.starts_with("<?") || rest.starts_with("<!") || rest.starts_with("</") {
            rest = &rest[rest.find('>').map_or(rest.len(), |i| i + 1)..];
            continue;
        }
        let (tag, after) = scan_tag(&rest[1..]);
        out.extend(tag);
        rest = after;
    }
    out
}

/// Reads a tag's name and attributes up to its `>`; returns what follows.
fn scan_tag(text: &str) -> (Option<Tag>, &str) {
    let name_end = text.find(|c: char| c.is_whitespace() || c == '>' || c == '/').unwrap_or(text.len());
    let name = text[..name_end].to_string();
    let mut rest = &text[name_end..];
    let mut attributes = Vec::new();
    loop {
        rest = rest.trim_start();
        if rest.is_empty() {
            break;
        }
        if let Some(after) = rest.strip_prefix("/>").or_else(|| rest.strip_prefix('>')) {
            rest = after;
            break;
        }
        let Some(eq) = rest.find('=') else {
            rest = "";
            break;
        };
        let key = rest[..eq].trim().to_string();
        let value_part = rest[eq + 1..].trim_start();
        let Some(quote) = value_part.chars().next().filter(|c| *c == '"' || *c == '\'') else {
            // Not XML; give up on this tag but keep scanning the document.
            rest = value_part;
            break;
        };
        let body = &value_part[1..];
        let end = body.find(quote).unwrap_or(body.len());
        attributes.push((key, unescape(&body[..end])));
        rest = body.get(end + 1..).unwrap_or("");
    }
    let tag = (!name.is_empty()).then_some(Tag { name, attributes });
    (tag, rest)
}

/// One `ScalarVariable` with its type element.
#[derive(Debug, Default, PartialEq)]
pub struct Interface {
    pub name: String,
    pub value_reference: String,
    pub causality: String,
    pub variability: String,
    pub type_name: String,
    pub unit: String,
    pub start: String,
}

/// The model's name, GUID and variables, as a printable report.
pub fn describe(xml: &str) -> String {
    let tags = tags(xml);
    let mut report = String::new();
    let attribute =
        |tag: &str, key: &str| tags.iter().find(|t| t.name == tag).and_then(|t| t.get(key)).unwrap_or("").to_string();
    let line =
        |label: &str, value: String| if value.is_empty() { String::new() } else { format!("{label:<17}{value}\n") };
    report += &line("model", attribute("fmiModelDescription", "modelName"));
    report += &line("FMI version", attribute("fmiModelDescription", "fmiVersion"));
    report += &line("GUID", attribute("fmiModelDescription", "guid"));
    report += &line("description", attribute("fmiModelDescription", "description"));
    report += &line("generation tool", attribute("fmiModelDescription", "generationTool"));
    report += &line("co-simulation", attribute("CoSimulation", "modelIdentifier"));
    report += &line("model exchange", attribute("ModelExchange", "modelIdentifier"));
    let experiment = ["startTime", "stopTime", "stepSize"]
        .iter()
        .map(|k| format!("{k}={}", attribute("DefaultExperiment", k)))
        .collect::<Vec<_>>()
        .join(" ");
    if tags.iter().any(|t| t.name == "DefaultExperiment") {
        report += &line("experiment", experiment);
    }

    let variables = interface(&tags);
    report += &format!("\n{} variables\n", variables.len());
    let header = ["name", "vr", "causality", "variability", "type", "unit", "start"];
    let rows: Vec<[&str; 7]> = variables
        .iter()
        .map(|v| [&*v.name, &*v.value_reference, &*v.causality, &*v.variability, &*v.type_name, &*v.unit, &*v.start])
        .collect();
    let mut widths = header.map(str::len);
    for row in &rows {
        for (w, cell) in widths.iter_mut().zip(row) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let format_row = |cells: &[&str; 7]| {
        let mut text = String::new();
        for (i, (cell, width)) in cells.iter().zip(widths).enumerate() {
            if i + 1 == cells.len() {
                text.push_str(cell);
            } else {
                text.push_str(&format!("{cell:<width$}  "));
            }
        }
        text.trim_end().to_string() + "\n"
    };
    report += &format_row(&header);
    for row in &rows {
        report += &format_row(row);
    }
    report
}

/// The variables, pairing each `ScalarVariable` with the type element
/// (`Real`, `Integer`, ...) that follows it. FMI 2.0 defaults apply where
/// an attribute is absent (section 2.2.7: causality local, variability
/// continuous).
pub fn interface(tags: &[Tag]) -> Vec<Interface> {
    let mut out: Vec<Interface> = Vec::new();
    let mut in_variables = false;
    for tag in tags {
        match tag.name.as_str() {
            "ModelVariables" => in_variables = true,
            "ModelStructure" => in_variables = false,
            "ScalarVariable" if in_variables => out.push(Interface {
                name: tag.get("name").unwrap_or("?").to_string(),
                value_reference: tag.get("valueReference").unwrap_or("?").to_string(),
                causality: tag.get("causality").unwrap_or("local").to_string(),
                variability: tag.get("variability").unwrap_or("continuous").to_string(),
                ..Interface::default()
            }),
            "Real" | "Integer" | "Boolean" | "String" | "Enumeration" if in_variables => {
                if let Some(v) = out.last_mut().filter(|v| v.type_name.is_empty()) {
                    v.type_name = tag.name.clone();
                    v.unit = tag.get("unit").unwrap_or("").to_string();
                    v.start = tag.get("start").unwrap_or("").to_string();
                }
            }
            _ => {}
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unescapes_entities_and_references() {
        assert_eq!(unescape("a &lt;b&gt; &amp; &quot;c&quot; &apos;d&apos; &#65;&#x42;"), "a <b> & \"c\" 'd' AB");
        assert_eq!(unescape("R&D; &unknown; & x"), "R&D; &unknown; & x");
    }

    #[test]
    fn scans_tags_tolerantly() {
        let xml = "<?xml version='1.0'?><!-- <Fake a=\"1\"/> --><a x = '1' y=\"&lt;2&gt;\"><b/></a><![CDATA[<c/>]]>";
        let t = tags(xml);
        assert_eq!(t.len(), 2);
        assert_eq!(t[0].name, "a");
        assert_eq!(t[0].get("x"), Some("1"));
        assert_eq!(t[0].get("y"), Some("<2>"));
        assert_eq!(t[1], Tag { name: "b".into(), attributes: vec![] });
    }

    #[test]
    fn reads_the_interface_of_a_generated_description() {
        let xml = crate::xml::model_description(&crate::test_block::info()).unwrap();
        let variables = interface(&tags(&xml));
        assert_eq!(variables.len(), 12);
        assert_eq!(
            variables[0],
            Interface {
                name: "u".into(),
                value_reference: "0".into(),
                causality: "input".into(),
                variability: "continuous".into(),
                type_name: "Real".into(),
                unit: "1".into(),
                start: "0.5".into(),
            }
        );
        assert_eq!(variables[4].start, "map's.csv");
        let report = describe(&xml);
        assert!(report.contains("model            TwoLags\n"), "{report}");
        assert!(report.contains("12 variables"));
        assert!(report.lines().any(|l| l.starts_with("der(y1)") && l.contains("rad/s2")), "{report}");
    }
}
