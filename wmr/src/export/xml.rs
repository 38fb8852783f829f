//! Small pieces of XML text shared by the export formats.

use std::fmt::Write;

/// `text` made safe inside a double-quoted attribute value or element text.
pub fn escape(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}

/// Numbers separated by spaces, each in Rust's shortest round-trip form (deterministic).
pub fn numbers(values: &[f64]) -> String {
    let mut out = String::new();
    for (k, v) in values.iter().enumerate() {
        if k > 0 {
            out.push(' ');
        }
        // -0 prints as "-0": write it as 0 so that output does not depend on a sign of zero.
        let v = if *v == 0.0 { 0.0 } else { *v };
        let _ = write!(out, "{v}");
    }
    out
}

/// An XML comment holding `lines`, one per line, indented by `indent`; `--` (not allowed
/// in a comment) is broken up.
pub fn comment(lines: &[String], indent: &str) -> String {
    let mut out = format!("{indent}<!--\n");
    for line in lines {
        let line = line.replace("--", "- -");
        if line.is_empty() {
            out.push('\n');
        } else {
            let _ = writeln!(out, "{indent}  {line}");
        }
    }
    let _ = writeln!(out, "{indent}-->");
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup_and_breaks_up_double_dashes() {
        assert_eq!(escape(r#"a<b>&"c'"#), "a&lt;b&gt;&amp;&quot;c&apos;");
        assert_eq!(
            numbers(&[0.1, -0.0, 5.0, 1e-20]),
            "0.1 0 5 0.00000000000000000001"
        );
        let c = comment(&["x -- y".into()], "");
        assert!(!c[4..c.len() - 4].contains("--"), "{c}");
    }
}
