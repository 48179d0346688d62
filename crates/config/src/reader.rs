//! Reading one raw element: typed attribute and child access that records errors as it goes.
//!
//! Sub-loaders ask for what they need by name (case-insensitively); whatever they never asked
//! for is reported at the end by [`Reader::finish`], as an error with a did-you-mean: an
//! unknown attribute, child element or stray text is almost always a typo, and a misspelt
//! optional attribute (`minWidht`) would otherwise change a robot's behaviour in silence.

use std::ops::Range;
use std::path::Path;
use std::time::Duration;

use crate::build::Want;
use crate::diagnostic::{self, Diagnostic, Severity, MAX_REPORTED};
use crate::raw::{Attr, Element, Spanned};
use easyrobots_core::text::did_you_mean;

use crate::values::{self, Bound};

/// Where diagnostics go, with what they need to be located.
///
/// Only the first [`MAX_REPORTED`] errors and warnings in file order are kept, the rest
/// counted: `diagnostics` is cut back to them whenever it grows to a few times that, so a file
/// with a million mistakes costs memory for a few hundred, and time O(n log n) in sorting.
/// Lines and columns are found at the end ([`Cx::finish`]), for the kept ones only, in one pass.
pub(crate) struct Cx<'s> {
    pub file: &'s str,
    pub source: &'s str,
    pub base_dir: Option<&'s Path>,
    /// A superset of the first [`MAX_REPORTED`] of each severity; the last one is the one
    /// recorded last (so `last_mut` after a push is that diagnostic).
    pub diagnostics: Vec<Diagnostic>,
    /// Every reference read, with what it must name, so that references inside elements that
    /// failed to load are still checked.
    pub refs: Vec<(Spanned, Want, &'static str)>,
    /// Errors and warnings recorded, kept or not.
    errors: usize,
    warnings: usize,
}

/// What a load found: the first [`MAX_REPORTED`] errors and warnings, located, in file order,
/// and how many more of each there were.
pub(crate) struct Found {
    pub errors: Vec<Diagnostic>,
    pub warnings: Vec<Diagnostic>,
    pub more_errors: usize,
    pub more_warnings: usize,
}

/// The order diagnostics are reported in: by position, an error before a warning at the same
/// place, and otherwise as recorded (the sorts are stable).
fn report_order(d: &Diagnostic) -> (usize, bool) {
    (d.span.start, d.severity == Severity::Warning)
}

impl<'s> Cx<'s> {
    /// A context with nothing recorded yet.
    pub fn new(file: &'s str, source: &'s str, base_dir: Option<&'s Path>) -> Cx<'s> {
        Cx {
            file,
            source,
            base_dir,
            diagnostics: Vec::new(),
            refs: Vec::new(),
            errors: 0,
            warnings: 0,
        }
    }

    /// Keeps only the first [`MAX_REPORTED`] of each severity, in report order.
    fn prune(&mut self) {
        self.diagnostics.sort_by_key(report_order);
        let (mut errors, mut warnings) = (0, 0);
        self.diagnostics.retain(|d| {
            let n = match d.severity {
                Severity::Error => &mut errors,
                Severity::Warning => &mut warnings,
            };
            *n += 1;
            *n <= MAX_REPORTED
        });
    }

    /// The diagnostics to report, located, and the counts of those left out.
    pub fn finish(mut self) -> Found {
        self.prune();
        diagnostic::locate(self.source, &mut self.diagnostics);
        let (errors, warnings): (Vec<_>, Vec<_>) = self
            .diagnostics
            .into_iter()
            .partition(|d| d.severity == Severity::Error);
        Found {
            more_errors: self.errors - errors.len(),
            more_warnings: self.warnings - warnings.len(),
            errors,
            warnings,
        }
    }

    /// Records an error and returns it for optional help or related spans.
    pub fn error(
        &mut self,
        span: Range<usize>,
        message: impl Into<String>,
        label: impl Into<String>,
    ) -> &mut Diagnostic {
        self.push(Severity::Error, span, message, label)
    }

    /// Records a warning and returns it for optional help or related spans.
    pub fn warning(
        &mut self,
        span: Range<usize>,
        message: impl Into<String>,
        label: impl Into<String>,
    ) -> &mut Diagnostic {
        self.push(Severity::Warning, span, message, label)
    }

    fn push(
        &mut self,
        severity: Severity,
        span: Range<usize>,
        message: impl Into<String>,
        label: impl Into<String>,
    ) -> &mut Diagnostic {
        // Before the push, never after: the caller edits the one it gets back.
        if self.diagnostics.len() >= 4 * MAX_REPORTED {
            self.prune();
        }
        match severity {
            Severity::Error => self.errors += 1,
            Severity::Warning => self.warnings += 1,
        }
        let d = Diagnostic::unlocated(severity, self.file, self.source, span, message, label);
        self.diagnostics.push(d);
        self.diagnostics.last_mut().expect("just pushed")
    }

    /// True once any error has been recorded.
    pub fn has_errors(&self) -> bool {
        self.errors > 0
    }
}

/// Typed access to one element's attributes and children.
pub(crate) struct Reader<'e> {
    pub el: &'e Element,
    used: Vec<bool>,
    children_asked: Vec<&'static str>,
    attrs_asked: Vec<&'static str>,
}

impl<'e> Reader<'e> {
    /// A reader over `el`; attribute names given twice (in any case) are reported here.
    pub fn new(el: &'e Element, cx: &mut Cx) -> Reader<'e> {
        for (i, a) in el.attrs.iter().enumerate() {
            if let Some(first) = el.attrs[..i]
                .iter()
                .find(|b| b.name.eq_ignore_ascii_case(&a.name))
            {
                cx.error(
                    a.name_span.clone(),
                    format!("attribute `{}` is given twice on <{}>", a.name, el.name),
                    "second definition",
                )
                .related
                .push((first.name_span.clone(), "first given here".into()));
            }
        }
        Reader {
            el,
            used: vec![false; el.attrs.len()],
            children_asked: Vec::new(),
            attrs_asked: Vec::new(),
        }
    }

    /// Span to point at when something is missing from the element: its name.
    pub fn here(&self) -> Range<usize> {
        self.el.name_span.clone()
    }

    /// The attribute named `name`, in any case.
    pub fn attr(&mut self, name: &'static str) -> Option<&'e Attr> {
        self.attrs_asked.push(name);
        let i = self
            .el
            .attrs
            .iter()
            .position(|a| a.name.eq_ignore_ascii_case(name))?;
        self.used[i] = true;
        Some(&self.el.attrs[i])
    }

    /// An optional string attribute.
    pub fn text_opt(&mut self, name: &'static str) -> Option<&'e Spanned> {
        self.attr(name).map(|a| &a.value)
    }

    /// A required string attribute; an error if it is absent.
    pub fn text(&mut self, cx: &mut Cx, name: &'static str) -> Option<&'e Spanned> {
        let v = self.text_opt(name);
        if v.is_none() {
            self.missing(cx, name);
        }
        v
    }

    /// A required, non-blank id-like attribute (an id or a reference to one).
    pub fn id(&mut self, cx: &mut Cx, name: &'static str) -> Option<Spanned> {
        let v = self.text(cx, name)?;
        if v.value.trim().is_empty() {
            cx.error(
                v.span.clone(),
                format!("`{name}` of <{}> is empty", self.el.name),
                "empty id",
            );
            return None;
        }
        Some(Spanned {
            value: v.value.trim().to_owned(),
            span: v.span.clone(),
        })
    }

    /// A required attribute that names another element, recorded for linking.
    pub fn reference(&mut self, cx: &mut Cx, name: &'static str, want: Want) -> Option<Spanned> {
        let v = self.id(cx, name)?;
        cx.refs.push((v.clone(), want, name));
        Some(v)
    }

    /// The child elements named `name` that each name another element, recorded for linking.
    pub fn reference_children(
        &mut self,
        cx: &mut Cx,
        name: &'static str,
        want: Want,
    ) -> Vec<Option<&'e Spanned>> {
        let refs = self.text_children(cx, name);
        for r in refs.iter().flatten() {
            cx.refs.push(((*r).clone(), want, name));
        }
        refs
    }

    fn missing(&self, cx: &mut Cx, name: &str) {
        cx.error(
            self.here(),
            format!(
                "<{}> is missing the required attribute `{name}`",
                self.el.name
            ),
            format!("needs `{name}`"),
        );
    }

    /// A required number in `bound`.
    pub fn number(&mut self, cx: &mut Cx, name: &'static str, bound: Bound) -> Option<f64> {
        let v = self.text(cx, name)?;
        parse_number(cx, v, name, bound)
    }

    /// An optional number in `bound`: `Some(default)` when absent, `None` when invalid.
    pub fn number_or(
        &mut self,
        cx: &mut Cx,
        name: &'static str,
        bound: Bound,
        default: f64,
    ) -> Option<f64> {
        match self.text_opt(name) {
            None => Some(default),
            Some(v) => parse_number(cx, v, name, bound),
        }
    }

    /// An optional duration: `Some(default)` when absent, `None` when invalid. A bare number
    /// under a millisecond draws a warning suggesting a unit suffix.
    pub fn duration_or(
        &mut self,
        cx: &mut Cx,
        name: &'static str,
        default: Duration,
        positive: bool,
    ) -> Option<Duration> {
        match self.text_opt(name) {
            None => Some(default),
            Some(v) => parse_duration(cx, v, name, positive),
        }
    }

    /// A required duration.
    pub fn duration(
        &mut self,
        cx: &mut Cx,
        name: &'static str,
        positive: bool,
    ) -> Option<Duration> {
        let v = self.text(cx, name)?;
        parse_duration(cx, v, name, positive)
    }

    /// Child elements named `name` (any case), in order.
    pub fn children(&mut self, name: &'static str) -> Vec<&'e Element> {
        self.children_asked.push(name);
        self.el
            .children
            .iter()
            .filter(|c| c.name.eq_ignore_ascii_case(name))
            .collect()
    }

    /// The text of each child element named `name`; an empty one is an error, and so is
    /// anything else in it (a text element has no attributes and no children).
    pub fn text_children(&mut self, cx: &mut Cx, name: &'static str) -> Vec<Option<&'e Spanned>> {
        self.children(name)
            .into_iter()
            .map(|c| {
                for a in &c.attrs {
                    cx.error(
                        a.name_span.clone(),
                        format!("unknown attribute `{}` on <{}>", a.name, c.name),
                        "unknown attribute",
                    )
                    .help = Some(format!(
                        "<{}> takes no attributes: write its value between the tags",
                        c.name
                    ));
                }
                for g in &c.children {
                    cx.error(
                        g.name_span.clone(),
                        format!("unexpected element <{}> inside <{}>", g.name, c.name),
                        "not allowed here",
                    )
                    .help = Some(format!(
                        "<{}> holds only text: write its value between the tags",
                        c.name
                    ));
                }
                if c.text.is_none() {
                    cx.error(
                        c.span.clone(),
                        format!("<{}> is empty", c.name),
                        "expected a value between the tags",
                    );
                }
                c.text.as_ref()
            })
            .collect()
    }

    /// Reports, as errors, what was never asked for: unknown attributes, unknown child
    /// elements and text where none belongs.
    pub fn finish(self, cx: &mut Cx) {
        self.finish_with(cx, true)
    }

    /// Like [`Reader::finish`] for attributes and text only, for elements whose children are
    /// checked elsewhere.
    pub fn finish_attributes_only(self, cx: &mut Cx) {
        self.finish_with(cx, false)
    }

    /// Like [`Reader::finish`] for an element whose text is its value (a
    /// `<fusionedSensorId noise="…">id</fusionedSensorId>`): only attributes and child
    /// elements never asked for are reported.
    pub fn finish_value(self, cx: &mut Cx) {
        self.finish_inner(cx, true, false)
    }

    fn finish_with(self, cx: &mut Cx, children: bool) {
        self.finish_inner(cx, children, true)
    }

    fn finish_inner(self, cx: &mut Cx, children: bool, text: bool) {
        let mut known: Vec<&str> = Vec::new();
        for a in &self.attrs_asked {
            if !known.contains(a) {
                known.push(a);
            }
        }
        for (a, used) in self.el.attrs.iter().zip(&self.used) {
            if *used {
                continue;
            }
            let help = if known.is_empty() {
                format!("<{}> takes no attributes", self.el.name)
            } else {
                did_you_mean(&a.name, known.iter().copied(), "attribute")
            };
            cx.error(
                a.name_span.clone(),
                format!("unknown attribute `{}` on <{}>", a.name, self.el.name),
                "unknown attribute",
            )
            .help = Some(help);
        }
        if let Some(t) = self.el.text.as_ref().filter(|_| text) {
            let shown: String = t.value.chars().take(40).collect();
            let more = if t.value.chars().count() > 40 {
                "…"
            } else {
                ""
            };
            cx.error(
                t.span.clone(),
                format!("unexpected text `{shown}{more}` inside <{}>", self.el.name),
                "not allowed here",
            )
            .help = Some(format!(
                "<{}> holds attributes and elements, not text; remove it or make it a comment (<!-- … -->)",
                self.el.name
            ));
        }
        for c in self.el.children.iter().filter(|_| children) {
            if self
                .children_asked
                .iter()
                .any(|k| k.eq_ignore_ascii_case(&c.name))
            {
                continue;
            }
            let help = if self.children_asked.is_empty() {
                format!("<{}> takes no child elements here", self.el.name)
            } else {
                did_you_mean(
                    &c.name,
                    self.children_asked.iter().copied(),
                    "child element",
                )
            };
            cx.error(
                c.name_span.clone(),
                format!("unexpected element <{}> inside <{}>", c.name, self.el.name),
                "not allowed here",
            )
            .help = Some(help);
        }
    }
}

/// Parses a number from a value, reporting a failure at the value.
pub(crate) fn parse_number(cx: &mut Cx, v: &Spanned, name: &str, bound: Bound) -> Option<f64> {
    match values::number(&v.value, bound) {
        Ok(x) => Some(x),
        Err(bad) => {
            cx.error(
                v.span.clone(),
                format!("invalid `{name}`: `{}`", v.value.trim()),
                bad.label,
            )
            .help = bad.help;
            None
        }
    }
}

fn parse_duration(cx: &mut Cx, v: &Spanned, name: &str, positive: bool) -> Option<Duration> {
    match values::duration(&v.value) {
        Ok((d, _)) if positive && d.is_zero() => {
            cx.error(
                v.span.clone(),
                format!("invalid `{name}`: `{}`", v.value.trim()),
                "must be greater than zero",
            )
            .help = Some("write a positive duration such as `16` (milliseconds) or `0.1s`".into());
            None
        }
        Ok((d, bare)) => {
            if bare && !d.is_zero() && d < Duration::from_millis(1) {
                let t = v.value.trim();
                cx.warning(
                    v.span.clone(),
                    format!("`{name}` = {t} means {t} milliseconds"),
                    "bare numbers are milliseconds",
                )
                .help = Some(format!(
                    "did you mean `{t}s` ({} ms)? write `{t}ms` to keep {t} milliseconds and silence this warning",
                    easyrobots_core::text::significant(d.as_nanos() as f64 / 1e3, 6)
                ));
            }
            Some(d)
        }
        Err(bad) => {
            cx.error(
                v.span.clone(),
                format!("invalid `{name}`: `{}`", v.value.trim()),
                bad.label,
            )
            .help = bad.help;
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 17: recording 10,000 errors, last position first, holds at most a few hundred at
    /// any time, and what is left is the first 100 by position, located.
    #[test]
    fn at_most_a_few_hundred_diagnostics_are_held_however_many_are_recorded() {
        let src = "x".repeat(10_000);
        let mut cx = Cx::new("f.xml", &src, None);
        let mut most = 0;
        for i in (0..10_000).rev() {
            cx.error(i..i + 1, "m", "l");
            most = most.max(cx.diagnostics.len());
        }
        cx.warning(5..6, "w", "l");
        assert!(most <= 4 * MAX_REPORTED + 1, "{most} held");
        let found = cx.finish();
        assert_eq!(found.errors.len(), MAX_REPORTED);
        assert_eq!(found.more_errors, 10_000 - MAX_REPORTED);
        let starts: Vec<usize> = found.errors.iter().map(|d| d.span.start).collect();
        assert_eq!(starts, (0..MAX_REPORTED).collect::<Vec<_>>());
        assert_eq!((found.errors[99].line, found.errors[99].column), (1, 100));
        assert_eq!(found.warnings.len(), 1);
        assert_eq!(found.more_warnings, 0);
    }
}
