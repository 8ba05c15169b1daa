//! Text placed in XML, HTML and SVG: the one escape every writer of markup uses.

/// `s` with `&`, `<`, `>` and `"` escaped, fit for element text and for
/// double-quoted attribute values.
pub fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    #[test]
    fn escapes_the_four() {
        assert_eq!(
            super::xml_escape("a<b & \"c\">"),
            "a&lt;b &amp; &quot;c&quot;&gt;"
        );
    }
}
