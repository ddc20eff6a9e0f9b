//! A small MJCF element tree: the world is assembled from typed parts, then written once.

use std::fmt::{Display, Write};

/// One MJCF (XML) element with ordered attributes and children.
#[derive(Clone, Debug, PartialEq)]
pub struct Element {
    tag: String,
    attrs: Vec<(String, String)>,
    children: Vec<Element>,
}

impl Element {
    /// An empty `<tag/>`.
    pub fn new(tag: &str) -> Element {
        Element {
            tag: tag.to_string(),
            attrs: Vec::new(),
            children: Vec::new(),
        }
    }

    /// Sets attribute `key` (replacing an earlier value).
    pub fn attr(mut self, key: &str, value: impl Display) -> Element {
        self.set(key, value);
        self
    }

    /// Sets a vector-valued attribute, written space-separated.
    pub fn attr_vec(self, key: &str, values: &[f64]) -> Element {
        self.attr(key, join(values))
    }

    /// Sets attribute `key` in place.
    pub fn set(&mut self, key: &str, value: impl Display) {
        let value = value.to_string();
        match self.attrs.iter_mut().find(|(k, _)| k == key) {
            Some(slot) => slot.1 = value,
            None => self.attrs.push((key.to_string(), value)),
        }
    }

    /// Appends a child and returns self.
    pub fn child(mut self, child: Element) -> Element {
        self.children.push(child);
        self
    }

    /// Appends a child in place.
    pub fn push(&mut self, child: Element) {
        self.children.push(child);
    }

    /// The tag name.
    pub fn tag(&self) -> &str {
        &self.tag
    }

    /// The value of attribute `key`, if set.
    pub fn get(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    /// The children, in order.
    pub fn children(&self) -> &[Element] {
        &self.children
    }

    /// Writes the element as indented XML.
    pub fn write_to(&self, out: &mut String, depth: usize) {
        let indent = "  ".repeat(depth);
        let _ = write!(out, "{indent}<{}", self.tag);
        for (k, v) in &self.attrs {
            let _ = write!(out, " {k}=\"{}\"", escape(v));
        }
        if self.children.is_empty() {
            out.push_str("/>\n");
            return;
        }
        out.push_str(">\n");
        for c in &self.children {
            c.write_to(out, depth + 1);
        }
        let _ = writeln!(out, "{indent}</{}>", self.tag);
    }
}

/// Space-separated numbers in Rust's shortest round-trip form (deterministic).
pub fn join(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| format!("{v}"))
        .collect::<Vec<_>>()
        .join(" ")
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_nested_elements_with_escaped_attributes() {
        let e = Element::new("body")
            .attr("name", "a\"b")
            .attr_vec("pos", &[0.5, 0.0, 1.25])
            .child(Element::new("geom").attr("type", "sphere"));
        let mut out = String::new();
        e.write_to(&mut out, 0);
        assert_eq!(
            out,
            "<body name=\"a&quot;b\" pos=\"0.5 0 1.25\">\n  <geom type=\"sphere\"/>\n</body>\n"
        );
    }

    #[test]
    fn set_replaces_an_attribute() {
        let e = Element::new("geom")
            .attr("rgba", "1 0 0 1")
            .attr("rgba", "0 1 0 1");
        assert_eq!(e.get("rgba"), Some("0 1 0 1"));
    }
}
