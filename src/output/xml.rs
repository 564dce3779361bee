//! Just enough XML for the files the .vtu and .pvd writers produce:
//! escaping for the writers, and a strict parser into a small tree for the
//! readers. The parser checks well-formedness (one root, properly nested and
//! matching tags, quoted unique attributes, known entities) and supports
//! comments, but no DTD, CDATA or processing instructions besides the
//! `<?xml ...?>` declaration, which it requires.

use std::io;

/// An error of malformed input (a file this crate did not write).
pub(crate) fn bad(msg: impl Into<String>) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, msg.into())
}

/// An element with its attributes (in file order), child elements and the
/// concatenated text directly inside it.
#[derive(Debug)]
pub(crate) struct Element {
    pub name: String,
    pub attrs: Vec<(String, String)>,
    pub children: Vec<Element>,
    pub text: String,
}

impl Element {
    pub fn attr(&self, key: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == key)
            .map(|(_, v)| v.as_str())
    }

    pub fn require(&self, key: &str) -> io::Result<&str> {
        self.attr(key)
            .ok_or_else(|| bad(format!("<{}> lacks attribute `{key}`", self.name)))
    }

    /// Fails on any attribute not in `allowed`.
    pub fn check_attrs(&self, allowed: &[&str]) -> io::Result<()> {
        match self
            .attrs
            .iter()
            .find(|(k, _)| !allowed.contains(&k.as_str()))
        {
            Some((k, _)) => Err(bad(format!(
                "unexpected attribute `{k}` on <{}>",
                self.name
            ))),
            None => Ok(()),
        }
    }

    pub fn expect_name(&self, name: &str) -> io::Result<()> {
        if self.name == name {
            Ok(())
        } else {
            Err(bad(format!("expected <{name}>, found <{}>", self.name)))
        }
    }

    /// Fails unless the text inside is only whitespace (structural
    /// elements carry no text).
    pub fn no_text(&self) -> io::Result<()> {
        if self.text.trim_ascii().is_empty() {
            Ok(())
        } else {
            Err(bad(format!("unexpected text in <{}>", self.name)))
        }
    }

    /// The single child, which must be called `name`, of an element
    /// without text.
    pub fn only_child(&self, name: &str) -> io::Result<&Element> {
        self.no_text()?;
        match self.children.as_slice() {
            [c] => {
                c.expect_name(name)?;
                Ok(c)
            }
            _ => Err(bad(format!(
                "<{}> must hold exactly one <{name}>",
                self.name
            ))),
        }
    }
}

/// Checks that `s` can be written as XML text or attribute value: XML 1.0
/// cannot carry control characters other than tab, line feed and carriage
/// return, not even as character references.
pub(crate) fn check_text(s: &str) -> io::Result<()> {
    match s
        .chars()
        .find(|&c| c < ' ' && !matches!(c, '\t' | '\n' | '\r'))
    {
        Some(c) => Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{s:?}: control character {c:?} cannot be written to XML"),
        )),
        None => Ok(()),
    }
}

/// Appends `s` escaped for use inside a double-quoted attribute (and so
/// also as text). Tab and line breaks become character references so that
/// attribute-value normalisation does not turn them into spaces.
pub(crate) fn escape_into(out: &mut Vec<u8>, s: &str) {
    for &b in s.as_bytes() {
        match b {
            b'&' => out.extend_from_slice(b"&amp;"),
            b'<' => out.extend_from_slice(b"&lt;"),
            b'>' => out.extend_from_slice(b"&gt;"),
            b'"' => out.extend_from_slice(b"&quot;"),
            b'\'' => out.extend_from_slice(b"&apos;"),
            b'\t' => out.extend_from_slice(b"&#9;"),
            b'\n' => out.extend_from_slice(b"&#10;"),
            b'\r' => out.extend_from_slice(b"&#13;"),
            _ => out.push(b),
        }
    }
}

/// Parses a whole document into its root element.
pub(crate) fn parse(src: &str) -> io::Result<Element> {
    let mut p = Parser { s: src, pos: 0 };
    if !p.rest().starts_with("<?xml") {
        return Err(bad("missing <?xml ...?> declaration at the start"));
    }
    let end = p
        .find("?>")
        .ok_or_else(|| bad("unterminated XML declaration"))?;
    p.pos = end + 2;
    p.skip_misc()?;
    let root = p.elements()?;
    p.skip_misc()?;
    if p.pos != src.len() {
        return Err(p.err("content after the root element"));
    }
    Ok(root)
}

struct Parser<'a> {
    s: &'a str,
    pos: usize,
}

impl<'a> Parser<'a> {
    fn rest(&self) -> &'a str {
        &self.s[self.pos..]
    }

    /// Absolute position of the next `pat`.
    fn find(&self, pat: &str) -> Option<usize> {
        self.rest().find(pat).map(|i| self.pos + i)
    }

    fn err(&self, what: &str) -> io::Error {
        let line = self.s[..self.pos].bytes().filter(|&b| b == b'\n').count() + 1;
        bad(format!("XML: {what} (line {line})"))
    }

    fn skip_ws(&mut self) {
        let r = self.rest();
        self.pos += r.len() - r.trim_ascii_start().len();
    }

    /// Whitespace and comments outside the root element.
    fn skip_misc(&mut self) -> io::Result<()> {
        loop {
            self.skip_ws();
            if self.rest().starts_with("<!--") {
                self.comment()?;
            } else {
                return Ok(());
            }
        }
    }

    fn comment(&mut self) -> io::Result<()> {
        let end = self.s[self.pos + 4..]
            .find("-->")
            .ok_or_else(|| self.err("unterminated comment"))?;
        self.pos += 4 + end + 3;
        Ok(())
    }

    /// Parses one element and everything inside it. Iterative (an explicit
    /// stack) so that a deeply nested file cannot overflow the call stack.
    fn elements(&mut self) -> io::Result<Element> {
        let mut stack: Vec<Element> = Vec::new();
        loop {
            let r = self.rest();
            if r.is_empty() {
                return Err(self.err(match stack.last() {
                    Some(_) => "unexpected end of document: unclosed element",
                    None => "missing root element",
                }));
            }
            if r.starts_with("<!--") && !stack.is_empty() {
                self.comment()?;
            } else if let Some(after) = r.strip_prefix("</") {
                let len = name_len(after);
                let name = &after[..len];
                self.pos += 2 + len;
                self.skip_ws();
                if !self.rest().starts_with('>') {
                    return Err(self.err("malformed end tag"));
                }
                self.pos += 1;
                let Some(done) = stack.pop() else {
                    return Err(self.err("end tag without start tag"));
                };
                if done.name != name {
                    return Err(
                        self.err(&format!("end tag </{name}> does not match <{}>", done.name))
                    );
                }
                match stack.last_mut() {
                    Some(parent) => parent.children.push(done),
                    None => return Ok(done),
                }
            } else if r.starts_with("<?") || r.starts_with("<!") {
                return Err(self.err("unsupported markup (DTD, CDATA or processing instruction)"));
            } else if r.starts_with('<') {
                let (el, closed) = self.start_tag()?;
                if !closed {
                    stack.push(el);
                } else {
                    match stack.last_mut() {
                        Some(parent) => parent.children.push(el),
                        None => return Ok(el),
                    }
                }
            } else {
                let Some(top) = stack.last_mut() else {
                    return Err(self.err("text outside the root element"));
                };
                let len = r.find('<').unwrap_or(r.len());
                let raw = &r[..len];
                decode_into(raw, &mut top.text, false).map_err(|e| self.err(&e))?;
                self.pos += len;
            }
        }
    }

    /// Parses `<name attr="v" ...>` or `<name .../>`; returns the element
    /// and whether it was self-closing.
    fn start_tag(&mut self) -> io::Result<(Element, bool)> {
        self.pos += 1;
        let len = name_len(self.rest());
        if len == 0 {
            return Err(self.err("missing element name"));
        }
        let mut el = Element {
            name: self.rest()[..len].to_string(),
            attrs: Vec::new(),
            children: Vec::new(),
            text: String::new(),
        };
        self.pos += len;
        loop {
            let before = self.pos;
            self.skip_ws();
            let r = self.rest();
            if r.starts_with("/>") {
                self.pos += 2;
                return Ok((el, true));
            }
            if r.starts_with('>') {
                self.pos += 1;
                return Ok((el, false));
            }
            if self.pos == before {
                return Err(self.err("expected whitespace, `>` or `/>` in tag"));
            }
            let len = name_len(r);
            if len == 0 {
                return Err(self.err("malformed attribute"));
            }
            let key = r[..len].to_string();
            self.pos += len;
            self.skip_ws();
            if !self.rest().starts_with('=') {
                return Err(self.err("attribute without `=`"));
            }
            self.pos += 1;
            self.skip_ws();
            let quote = match self.rest().chars().next() {
                Some(q @ ('"' | '\'')) => q,
                _ => return Err(self.err("unquoted attribute value")),
            };
            self.pos += 1;
            let end = self
                .rest()
                .find(quote)
                .ok_or_else(|| self.err("unterminated attribute value"))?;
            let raw = &self.rest()[..end];
            let mut value = String::new();
            decode_into(raw, &mut value, true).map_err(|e| self.err(&e))?;
            if el.attrs.iter().any(|(k, _)| *k == key) {
                return Err(self.err(&format!("duplicate attribute `{key}`")));
            }
            el.attrs.push((key, value));
            self.pos += end + 1;
        }
    }
}

/// Length of the XML name at the start of `s` (0 if none). Only ASCII
/// names are accepted: every name in these formats is ASCII.
fn name_len(s: &str) -> usize {
    let b = s.as_bytes();
    if !b
        .first()
        .is_some_and(|&c| c.is_ascii_alphabetic() || c == b'_' || c == b':')
    {
        return 0;
    }
    b.iter()
        .position(|&c| !(c.is_ascii_alphanumeric() || matches!(c, b'_' | b':' | b'-' | b'.')))
        .unwrap_or(b.len())
}

/// Appends `raw` with entity and character references resolved. In an
/// attribute value (`attr`), literal tab and line breaks become spaces
/// as XML prescribes, and `<` is an error.
fn decode_into(raw: &str, out: &mut String, attr: bool) -> Result<(), String> {
    // The common case, a long run of numbers or base64, has no
    // references: copy it as is.
    let needs_work = raw.contains('&') || (attr && raw.contains(['<', '\t', '\n', '\r']));
    if !needs_work {
        out.push_str(raw);
        return Ok(());
    }
    let mut rest = raw;
    while let Some(c) = rest.chars().next() {
        match c {
            '&' => {
                let end = rest.find(';').ok_or("unterminated reference")?;
                let name = &rest[1..end];
                let ch = match name {
                    "amp" => '&',
                    "lt" => '<',
                    "gt" => '>',
                    "quot" => '"',
                    "apos" => '\'',
                    _ => {
                        let code = if let Some(h) = name.strip_prefix("#x") {
                            u32::from_str_radix(h, 16).ok()
                        } else if let Some(d) = name.strip_prefix('#') {
                            d.parse().ok()
                        } else {
                            None
                        };
                        code.and_then(char::from_u32)
                            .filter(|&c| c >= ' ' || matches!(c, '\t' | '\n' | '\r'))
                            .ok_or_else(|| format!("unknown reference `&{name};`"))?
                    }
                };
                out.push(ch);
                rest = &rest[end + 1..];
                continue;
            }
            '<' if attr => return Err("`<` in attribute value".into()),
            '\t' | '\n' | '\r' if attr => out.push(' '),
            c => out.push(c),
        }
        rest = &rest[c.len_utf8()..];
    }
    Ok(())
}
