//! Text escaped for XML: the HTML page, the SVG figures and `score`'s JUnit file all
//! use this one function.

/// Text escaped for XML 1.0 (and HTML) element content and attribute values. The
/// apostrophe is written `&#39;`, which HTML 4 reads too (`&apos;` it does not). The
/// control characters XML 1.0 forbids, even as references, become spaces, so a stray one
/// in a scenario's text cannot make a page, a figure or a JUnit file malformed.
pub fn escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&#39;"),
            c if (c as u32) < 0x20 && !matches!(c, '\t' | '\n' | '\r') => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn escapes_markup_and_control_characters() {
        assert_eq!(
            escape("a<b & \"c\" 'd'>\u{1}\t\n"),
            "a&lt;b &amp; &quot;c&quot; &#39;d&#39;&gt; \t\n"
        );
    }
}
