//! The root element, `<application>`: its name and safety settings, and the check that each
//! child is an element the file format knows (each is then loaded by its own module).

use easyrobots_core::model::Safety;
use easyrobots_core::text::did_you_mean;

use super::KINDS;
use crate::raw::Element;
use crate::reader::{Cx, Reader};

/// What the root element itself says.
pub(super) struct RootDecl {
    pub name: Option<String>,
    /// `None` when a safety setting is invalid (reported).
    pub safety: Option<Safety>,
}

/// Reads the root's attributes and reports children that are no application element.
pub(super) fn root(cx: &mut Cx, root: &Element) -> RootDecl {
    let mut r = Reader::new(root, cx);
    let name = r.text_opt("name").map(|n| n.value.clone());
    let defaults = Safety::default();
    let stale_after = r.duration_or(cx, "staleAfter", defaults.stale_after, true);
    let command_timeout = r.duration_or(cx, "commandTimeout", defaults.command_timeout, true);
    // Children are dispatched through KINDS below, not through the reader.
    let unknown: Vec<&Element> = root
        .children
        .iter()
        .filter(|c| {
            !KINDS
                .iter()
                .any(|k| k.element.eq_ignore_ascii_case(&c.name))
        })
        .collect();
    for c in unknown {
        let mut names: Vec<&str> = KINDS.iter().map(|k| k.element).collect();
        names.dedup();
        cx.error(
            c.name_span.clone(),
            format!("unknown element <{}>", c.name),
            "not an application element",
        )
        .help = Some(did_you_mean(&c.name, names, "element"));
    }
    r.finish_attributes_only(cx);
    RootDecl {
        name,
        safety: (|| {
            Some(Safety {
                stale_after: stale_after?,
                command_timeout: command_timeout?,
            })
        })(),
    }
}
