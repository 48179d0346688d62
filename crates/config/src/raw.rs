//! Stage one: the file as a tree of elements that remember where they came from.
//!
//! The raw tree knows nothing of robots or sensors; it only keeps names, attribute values, text
//! and their byte spans, so that every later error can point at the exact value. It is also the
//! seam between file formats and validation: another format would build the same tree.

use std::ops::Range;

/// A string value with the byte range it was read from.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Spanned {
    pub value: String,
    pub span: Range<usize>,
}

/// One attribute.
#[derive(Debug, Clone)]
pub(crate) struct Attr {
    /// Local name, as written.
    pub name: String,
    pub name_span: Range<usize>,
    /// Value, entities expanded, with the span of the text between the quotes.
    pub value: Spanned,
}

/// One element.
#[derive(Debug, Clone)]
pub(crate) struct Element {
    /// Local name, as written.
    pub name: String,
    /// Span of the name in the start tag.
    pub name_span: Range<usize>,
    /// Span of the whole element.
    pub span: Range<usize>,
    /// The `xsi:type` attribute, if present.
    pub xsi_type: Option<Spanned>,
    /// Other attributes, in source order (namespace declarations and attributes of the XSI
    /// namespace excluded, and so is any attribute named `type`: see `xsi_problems`).
    pub attrs: Vec<Attr>,
    /// Attributes that are a misspelt or misplaced XSI attribute, reported wherever the
    /// element is (`build::report_xsi_problems`).
    pub xsi_problems: Vec<XsiProblem>,
    /// No `xsi:type`, but an attribute that was probably meant to be one (an unknown `xsi:`
    /// name, or a `type` outside the XSI namespace): the element's kind is unknown, so its
    /// attributes and children cannot be checked.
    pub type_broken: bool,
    /// Child elements, in source order.
    pub children: Vec<Element>,
    /// The element's own text, trimmed, if it has any that is not whitespace.
    pub text: Option<Spanned>,
}

/// The XML Schema instance namespace, where `type` lives.
pub(crate) const XSI: &str = "http://www.w3.org/2001/XMLSchema-instance";

/// The attributes of the XSI namespace that an application file accepts: `type`, and the two
/// schema hints that editors and generators write (accepted and ignored). `xsi:nil` is refused:
/// no element of an application can be nil.
pub(crate) const XSI_ACCEPTED: &[&str] = &["type", "schemaLocation", "noNamespaceSchemaLocation"];

/// An attribute that is a misspelt or misplaced XSI attribute.
#[derive(Debug, Clone)]
pub(crate) struct XsiProblem {
    /// The name as written, prefix included (`xsi:typo`).
    pub qname: String,
    /// The prefix as written, if any.
    pub prefix: Option<String>,
    /// The local name (`typo`).
    pub local: String,
    /// Span of the qualified name.
    pub span: Range<usize>,
    pub kind: XsiProblemKind,
}

/// What is wrong with an [`XsiProblem`].
#[derive(Debug, Clone)]
pub(crate) enum XsiProblemKind {
    /// In the XSI namespace, but not a name it accepts (`xsi:typo`, `xsi:nil`).
    Unknown,
    /// A second `xsi:type` (in another case); the span of the first.
    Twice(Range<usize>),
    /// Named `type` but not in the XSI namespace: the namespace its prefix is bound to (`None`
    /// without a prefix).
    ForeignType(Option<String>),
}

/// Why a text did not parse as XML: a message and the byte offset where the parser stopped.
pub(crate) struct SyntaxError {
    pub message: String,
    pub offset: usize,
    /// The text ended before the document did (an element left open).
    pub at_end: bool,
    /// The text holds no element at all (it is empty, blank, or only a prolog and comments).
    pub no_root: bool,
    /// `offset` is a `--` inside a comment.
    pub comment_dash: bool,
    /// The namespace prefix that was used without being declared, if that is the problem.
    pub unknown_prefix: Option<String>,
    /// The element whose closing tag was expected where another one stood, if that is the
    /// problem.
    pub expected_close: Option<String>,
}

/// Parses XML text into the raw tree of its root element.
pub(crate) fn parse_xml(text: &str) -> Result<Element, SyntaxError> {
    let options = roxmltree::ParsingOptions {
        allow_dtd: false,
        // Far more than any application needs; bounds memory on hostile input.
        nodes_limit: 1_000_000,
        ..roxmltree::ParsingOptions::default()
    };
    match roxmltree::Document::parse_with_options(text, options) {
        Ok(doc) => element(text, doc.root_element(), 0).map_err(|offset| SyntaxError {
            message: format!("elements are nested more than {MAX_DEPTH} levels deep"),
            offset,
            at_end: false,
            no_root: false,
            comment_dash: false,
            unknown_prefix: None,
            expected_close: None,
        }),
        Err(e) => Err(syntax_error(text, &e)),
    }
}

/// Nesting deeper than this is refused, so that the recursive conversion below cannot
/// overflow the stack; an application file needs five levels.
const MAX_DEPTH: usize = 64;

fn syntax_error(text: &str, e: &roxmltree::Error) -> SyntaxError {
    let pos = e.pos();
    let full = e.to_string();
    // roxmltree puts " at ROW:COL" in its messages, mostly at the end; the diagnostic shows
    // the place itself.
    let message = full.replacen(&format!(" at {pos}"), "", 1);
    let mut offset = offset_of(text, pos.row as usize, pos.col as usize);
    // roxmltree points at the comment's start; the `--` itself is the mistake.
    let dash = match e {
        roxmltree::Error::InvalidComment(_) => double_dash(text, offset),
        _ => None,
    };
    if let Some(at) = dash {
        offset = at;
    }
    SyntaxError {
        message,
        offset,
        comment_dash: dash.is_some(),
        at_end: matches!(
            e,
            roxmltree::Error::UnclosedRootNode | roxmltree::Error::UnexpectedEndOfStream
        ),
        no_root: matches!(e, roxmltree::Error::NoRootNode),
        unknown_prefix: match e {
            roxmltree::Error::UnknownNamespace(prefix, _) => Some(prefix.clone()),
            _ => None,
        },
        expected_close: match e {
            roxmltree::Error::UnexpectedCloseTag(expected, _, _) => Some(expected.clone()),
            _ => None,
        },
    }
}

/// The first `--` inside the comment that opens at `start`, other than its closing `-->`.
fn double_dash(text: &str, start: usize) -> Option<usize> {
    let body = start + text.get(start..)?.strip_prefix("<!--").map(|_| 4)?;
    let end = text[body..].find("-->").map_or(text.len(), |i| body + i);
    match text[body..end].find("--") {
        Some(i) => Some(body + i),
        // `--->`: the dash before the closing one.
        None if end > body && text[..end].ends_with('-') => Some(end - 1),
        None => None,
    }
}

/// Byte offset of a 1-based row and character column, clamped to the text.
fn offset_of(text: &str, row: usize, col: usize) -> usize {
    let mut line_start = 0;
    for _ in 1..row.max(1) {
        match text[line_start..].find('\n') {
            Some(i) => line_start += i + 1,
            None => return text.len(),
        }
    }
    let line = &text[line_start..];
    let line_end = line.find('\n').unwrap_or(line.len());
    line[..line_end]
        .char_indices()
        .nth(col.saturating_sub(1))
        .map_or(line_start + line_end, |(i, _)| line_start + i)
}

/// Converts one element and its children; `Err` holds the offset of an element nested too deep.
fn element(text: &str, node: roxmltree::Node, depth: usize) -> Result<Element, usize> {
    let span = node.range();
    if depth > MAX_DEPTH {
        return Err(span.start);
    }
    let name = node.tag_name().name().to_owned();
    // The name starts right after '<' and, with a prefix, after "prefix:".
    let qname_end = text[span.start..]
        .find(|c: char| c.is_whitespace() || c == '>' || c == '/')
        .map_or(span.end, |i| span.start + i);
    let name_span = (qname_end - name.len()).max(span.start)..qname_end;
    let mut xsi_type: Option<Spanned> = None;
    let mut type_span: Option<Range<usize>> = None;
    let mut attrs = Vec::new();
    let mut xsi_problems = Vec::new();
    for a in node.attributes() {
        let value = Spanned {
            value: a.value().to_owned(),
            span: a.range_value(),
        };
        let span = a.range_qname();
        let qname = text.get(span.clone()).unwrap_or(a.name()).to_owned();
        let problem = |kind| XsiProblem {
            prefix: qname.split_once(':').map(|(p, _)| p.to_owned()),
            qname: qname.clone(),
            local: a.name().to_owned(),
            span: span.clone(),
            kind,
        };
        // Attribute names are case-insensitive in an application file, XSI's included.
        let is = |n: &str| a.name().eq_ignore_ascii_case(n);
        match a.namespace() {
            Some(XSI) if is("type") => match &type_span {
                Some(first) => xsi_problems.push(problem(XsiProblemKind::Twice(first.clone()))),
                None => {
                    type_span = Some(span.clone());
                    xsi_type = Some(value);
                }
            },
            Some(XSI) if XSI_ACCEPTED.iter().any(|n| is(n)) => {}
            Some(XSI) => xsi_problems.push(problem(XsiProblemKind::Unknown)),
            ns if is("type") => {
                xsi_problems.push(problem(XsiProblemKind::ForeignType(ns.map(str::to_owned))))
            }
            _ => attrs.push(Attr {
                name: a.name().to_owned(),
                name_span: span,
                value,
            }),
        }
    }
    let type_broken = xsi_type.is_none()
        && xsi_problems.iter().any(|p| match p.kind {
            XsiProblemKind::Unknown => !p.local.eq_ignore_ascii_case("nil"),
            XsiProblemKind::ForeignType(_) => true,
            XsiProblemKind::Twice(_) => false,
        });
    let children = node
        .children()
        .filter(|c| c.is_element())
        .map(|c| element(text, c, depth + 1))
        .collect::<Result<_, _>>()?;
    Ok(Element {
        name,
        name_span,
        span,
        xsi_type,
        attrs,
        xsi_problems,
        type_broken,
        children,
        text: own_text(text, node),
    })
}

/// The concatenated text children, trimmed, with the span from the first to the last
/// non-blank character in the source.
fn own_text(source: &str, node: roxmltree::Node) -> Option<Spanned> {
    let mut value = String::new();
    let mut span: Option<Range<usize>> = None;
    for t in node.children().filter(|c| c.is_text()) {
        let s = t.text().unwrap_or("");
        value.push_str(s);
        let r = t.range();
        let raw = source.get(r.clone()).unwrap_or("");
        if raw.trim().is_empty() {
            continue;
        }
        let lead = raw.len() - raw.trim_start().len();
        let trail = raw.len() - raw.trim_end().len();
        let trimmed = r.start + lead..r.end - trail;
        span = Some(match span {
            Some(s) => s.start..trimmed.end,
            None => trimmed,
        });
    }
    let value = value.trim();
    match (value.is_empty(), span) {
        (false, Some(span)) => Some(Spanned {
            value: value.to_owned(),
            span,
        }),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The offset of a `--` in a comment, found by hand in each text.
    #[test]
    fn a_double_dash_in_a_comment_is_pointed_at_itself() {
        for (src, at) in [
            ("<a><!-- x -- y --></a>", 10),
            // `--->`: the first of its three dashes.
            ("<a><!-- x ---></a>", 10),
            ("<a>\n  <!----></a>", usize::MAX),
        ] {
            match parse_xml(src) {
                Err(e) if at != usize::MAX => {
                    assert!(e.comment_dash, "{src}: {}", e.message);
                    assert_eq!(e.offset, at, "{src}");
                    assert_eq!(&src[at..at + 2], "--");
                }
                Err(e) => panic!("{src}: {}", e.message),
                Ok(_) => assert_eq!(at, usize::MAX, "{src} parsed"),
            }
        }
    }

    #[test]
    fn keeps_spans_of_names_values_and_text() {
        let src = r#"<application xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance">
  <sensor xsi:type="GlobalPositionSensor" confidence="0.7"/>
  <x:entity xmlns:x="urn:x"><id> ball </id></x:entity>
</application>"#;
        let root = parse_xml(src).ok().unwrap();
        assert_eq!(&src[root.name_span.clone()], "application");
        let sensor = &root.children[0];
        assert_eq!(&src[sensor.name_span.clone()], "sensor");
        let ty = sensor.xsi_type.as_ref().unwrap();
        assert_eq!(&src[ty.span.clone()], "GlobalPositionSensor");
        assert_eq!(sensor.attrs.len(), 1);
        assert_eq!(&src[sensor.attrs[0].value.span.clone()], "0.7");
        let entity = &root.children[1];
        assert_eq!(&src[entity.name_span.clone()], "entity");
        let text = entity.children[0].text.as_ref().unwrap();
        assert_eq!(text.value, "ball");
        assert_eq!(&src[text.span.clone()], "ball");
    }

    #[test]
    fn syntax_errors_point_where_the_parser_stopped() {
        let src = "<application>\n  <sensor id=\"a\">\n</application>";
        let e = parse_xml(src).err().unwrap();
        assert!(e.message.contains("sensor"), "{}", e.message);
        // Line 3, column 3: the name of the mismatched closing tag.
        assert_eq!(offset_of(src, 3, 3), src.rfind("application").unwrap());
        assert!(e.offset >= src.find("</application").unwrap());
    }

    #[test]
    fn deep_nesting_is_an_error_not_a_stack_overflow() {
        let depth = 200_000;
        let src = format!("{}{}", "<a>".repeat(depth), "</a>".repeat(depth));
        let e = parse_xml(&src).err().unwrap();
        assert!(e.message.contains("nested"), "{}", e.message);
        assert_eq!(e.offset, 3 * 65);
    }

    #[test]
    fn offsets_clamp_to_the_text() {
        assert_eq!(offset_of("ab", 9, 9), 2);
        assert_eq!(offset_of("ab\ncd", 2, 99), 5);
    }
}
