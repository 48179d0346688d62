//! Editing an application file in place: the scene's start poses written into its
//! `<simulation>`, every other byte kept (comments, order, indentation, quoting).
//!
//! The raw tree knows the byte span of every element and attribute value, so an edit replaces
//! exactly the text of `x`, `y` and `theta` of each `<place>`, adds the attributes a place
//! lacks after its last one, and adds the places (or the whole `<simulation>`) that are
//! missing before the closing tag, indented like their neighbours.

use std::ops::Range;

use easyrobots_core::Pose;

use crate::raw::{parse_xml, Element};

/// Why a file could not be edited.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum EditError {
    /// The text is not well-formed XML (it no longer loads).
    #[error("the file is not well-formed XML: {0}")]
    Syntax(String),
    /// An element to edit is written so that it cannot be edited in place.
    #[error("{0}")]
    Unsupported(String),
}

/// A number as the file gets it: at most four decimals (0.1 mm, 0.006°), no trailing zeros,
/// never `-0`.
pub fn number(v: f64) -> String {
    let s = format!("{v:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".to_owned()
    } else {
        s.to_owned()
    }
}

/// `text` with each entity's `<place entity=ID x= y= theta=>` in `<simulation>` set to its
/// pose in `poses`, creating the places and the `<simulation>` that are missing. Everything
/// else is kept byte for byte.
pub fn place_entities(text: &str, poses: &[(String, Pose)]) -> Result<String, EditError> {
    let root = parse_xml(text).map_err(|e| EditError::Syntax(e.message))?;
    let mut edits: Vec<(Range<usize>, String)> = Vec::new();
    let nl = if text.contains("\r\n") { "\r\n" } else { "\n" };
    let unit = indent_unit(text, &root);
    let sim = root.children.iter().find(|c| c.name == "simulation");
    let Some(sim) = sim else {
        // A new `<simulation>` at the end of the application, indented as its other children.
        let inner = format!("{}{unit}", child_indent(text, &root, &unit));
        let outer = child_indent(text, &root, &unit);
        let mut block = format!("{outer}<simulation>{nl}");
        for (id, pose) in poses {
            block.push_str(&format!("{inner}{}{nl}", place_tag(id, *pose)));
        }
        block.push_str(&format!("{outer}</simulation>{nl}"));
        insert_before_close(text, &root, block, nl, &mut edits)?;
        return Ok(apply(text, edits));
    };
    let inner = child_indent(text, sim, &unit);
    let mut missing = String::new();
    for (id, pose) in poses {
        let place = sim.children.iter().find(|p| {
            p.name == "place"
                && p.attrs
                    .iter()
                    .any(|a| a.name == "entity" && a.value.value == *id)
        });
        let Some(place) = place else {
            missing.push_str(&format!("{inner}{}{nl}", place_tag(id, *pose)));
            continue;
        };
        let values = [
            ("x", number(pose.x)),
            ("y", number(pose.y)),
            ("theta", number(pose.theta)),
        ];
        let mut added = String::new();
        for (name, value) in values {
            match place.attrs.iter().find(|a| a.name == name) {
                Some(a) => edits.push((a.value.span.clone(), value)),
                None => added.push_str(&format!(" {name}=\"{value}\"")),
            }
        }
        if !added.is_empty() {
            let at = end_of_attributes(text, place)?;
            edits.push((at..at, added));
        }
    }
    if !missing.is_empty() {
        insert_before_close(text, sim, missing, nl, &mut edits)?;
    }
    Ok(apply(text, edits))
}

fn place_tag(id: &str, pose: Pose) -> String {
    format!(
        "<place entity=\"{}\" x=\"{}\" y=\"{}\" theta=\"{}\" />",
        escape(id),
        number(pose.x),
        number(pose.y),
        number(pose.theta)
    )
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
}

/// The whitespace before `el` on its line, if only whitespace precedes it there.
fn line_indent<'t>(text: &'t str, el: &Element) -> Option<&'t str> {
    let start = el.span.start;
    let line = text[..start].rfind('\n').map_or(0, |i| i + 1);
    let before = &text[line..start];
    before
        .chars()
        .all(|c| c == ' ' || c == '\t')
        .then_some(before)
}

/// One level of indentation: what the root's first child is indented by, or two spaces.
fn indent_unit(text: &str, root: &Element) -> String {
    root.children
        .first()
        .and_then(|c| line_indent(text, c))
        .filter(|s| !s.is_empty())
        .unwrap_or("  ")
        .to_owned()
}

/// The indentation of `parent`'s children: its last child's, or its own plus one level.
fn child_indent(text: &str, parent: &Element, unit: &str) -> String {
    if let Some(i) = parent.children.last().and_then(|c| line_indent(text, c)) {
        return i.to_owned();
    }
    format!("{}{unit}", line_indent(text, parent).unwrap_or(""))
}

/// Where a start tag's attributes end: before its `>` or `/>`.
fn end_of_attributes(text: &str, el: &Element) -> Result<usize, EditError> {
    let after = el
        .attrs
        .iter()
        .map(|a| a.value.span.end + 1)
        .chain([el.name_span.end])
        .max()
        .unwrap_or(el.name_span.end);
    let rest = &text[after..el.span.end];
    let gt = rest.find('>').ok_or_else(|| {
        EditError::Unsupported(format!("the start tag of <{}> has no end", el.name))
    })?;
    let close = if rest[..gt].ends_with('/') {
        gt - 1
    } else {
        gt
    };
    // Keep the space before `/>` where there is one: `<place … />` stays spaced.
    let trimmed = rest[..close].trim_end().len();
    Ok(after + trimmed)
}

/// Inserts `block` (whole lines) before `el`'s closing tag, opening a self-closed element.
fn insert_before_close(
    text: &str,
    el: &Element,
    block: String,
    nl: &str,
    edits: &mut Vec<(Range<usize>, String)>,
) -> Result<(), EditError> {
    let body = &text[el.span.clone()];
    let own = line_indent(text, el).unwrap_or("");
    if body.ends_with("/>") {
        // `<simulation seed="2" />` becomes `<simulation seed="2">…</simulation>`.
        let at = end_of_attributes(text, el)?;
        edits.push((at..el.span.end, format!(">{nl}{block}{own}</{}>", el.name)));
        return Ok(());
    }
    let close = body
        .rfind("</")
        .map(|i| el.span.start + i)
        .ok_or_else(|| EditError::Unsupported(format!("<{}> has no closing tag", el.name)))?;
    // At the start of the closing tag's line when only its indentation precedes it there, so
    // the block is whole lines; else on a line of its own.
    let line = text[..close].rfind('\n').map_or(0, |i| i + 1);
    if text[line..close].chars().all(|c| c == ' ' || c == '\t') {
        edits.push((line..line, block));
    } else {
        edits.push((close..close, format!("{nl}{block}{own}")));
    }
    Ok(())
}

fn apply(text: &str, mut edits: Vec<(Range<usize>, String)>) -> String {
    edits.sort_by_key(|(r, _)| std::cmp::Reverse(r.start));
    let mut out = text.to_owned();
    for (range, with) in edits {
        out.replace_range(range, &with);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(x: f64, y: f64, t: f64) -> Pose {
        Pose::new(x, y, t)
    }

    #[test]
    fn numbers_are_short_and_never_negative_zero() {
        assert_eq!(number(1.5), "1.5");
        assert_eq!(number(0.0), "0");
        assert_eq!(number(-0.00001), "0");
        assert_eq!(number(-1.23456), "-1.2346");
        assert_eq!(number(3.0), "3");
    }

    #[test]
    fn existing_attributes_change_in_place_and_nothing_else_does() {
        let text = "<application>\n  <!-- keep -->\n  <simulation seed='2'>\n    <place   entity=\"a\" x='1.0'  y=\"2\" radius=\"0.1\"/>\n  </simulation>\n</application>\n";
        let out = place_entities(text, &[("a".into(), p(-0.5, 0.25, 1.0))]).unwrap();
        assert_eq!(
            out,
            "<application>\n  <!-- keep -->\n  <simulation seed='2'>\n    <place   entity=\"a\" x='-0.5'  y=\"0.25\" radius=\"0.1\" theta=\"1\"/>\n  </simulation>\n</application>\n"
        );
    }

    #[test]
    fn missing_places_and_a_missing_simulation_are_added_indented() {
        let text = "<application>\n\t<sensor id=\"cam\" />\n</application>";
        let out = place_entities(text, &[("a".into(), p(1.0, 2.0, 0.0))]).unwrap();
        assert_eq!(
            out,
            "<application>\n\t<sensor id=\"cam\" />\n\t<simulation>\n\t\t<place entity=\"a\" x=\"1\" y=\"2\" theta=\"0\" />\n\t</simulation>\n</application>"
        );
        let text =
            "<application>\n  <sensor id=\"cam\" />\n  <simulation seed=\"2\" />\n</application>\n";
        let out = place_entities(text, &[("b".into(), p(0.0, 0.0, 0.5))]).unwrap();
        assert_eq!(
            out,
            "<application>\n  <sensor id=\"cam\" />\n  <simulation seed=\"2\">\n    <place entity=\"b\" x=\"0\" y=\"0\" theta=\"0.5\" />\n  </simulation>\n</application>\n"
        );
    }

    #[test]
    fn broken_xml_is_an_error_not_a_guess() {
        assert!(matches!(
            place_entities("<application>", &[]),
            Err(EditError::Syntax(_))
        ));
    }
}
