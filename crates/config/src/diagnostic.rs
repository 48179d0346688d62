//! What the loader tells a user: located, labelled messages rendered like a compiler's.
//!
//! A [`Diagnostic`] is plain data (the CLI turns its fields into JSON), and rendering goes
//! through miette's graphical handler so that every message looks the same: the file, line and
//! column, the source line, a label under the offending value and a help line.

use std::fmt;
use std::ops::Range;
use std::path::PathBuf;

use miette::{GraphicalReportHandler, GraphicalTheme, LabeledSpan, NamedSource, SourceCode};

/// How bad a diagnostic is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Severity {
    /// The file does not load.
    Error,
    /// The file loads, but something in it is probably not what was meant.
    Warning,
}

impl fmt::Display for Severity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Severity::Error => "error",
            Severity::Warning => "warning",
        })
    }
}

/// One located message about an application file.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostic {
    /// Error or warning.
    pub severity: Severity,
    /// What is wrong, in one sentence.
    pub message: String,
    /// The file's name as given ([`Origin::name`](crate::Origin::name)).
    pub file: String,
    /// 1-based line of the start of `span`.
    pub line: usize,
    /// 1-based column (in characters) of the start of `span`.
    pub column: usize,
    /// Byte range of the offending text in the source.
    pub span: Range<usize>,
    /// Short text shown under the span.
    pub label: String,
    /// How to fix it, when there is something to say.
    pub help: Option<String>,
    /// Other places that explain this one, e.g. "first defined here" for a duplicate id.
    pub related: Vec<(Range<usize>, String)>,
}

impl Diagnostic {
    /// A diagnostic at `span` of `source`; line and column are computed from the span.
    pub fn new(
        severity: Severity,
        file: &str,
        source: &str,
        span: Range<usize>,
        message: impl Into<String>,
        label: impl Into<String>,
    ) -> Diagnostic {
        let span = clamp_span(source, span);
        let (line, column) = line_column(source, span.start);
        Diagnostic {
            severity,
            message: message.into(),
            file: file.to_owned(),
            line,
            column,
            span,
            label: label.into(),
            help: None,
            related: Vec::new(),
        }
    }

    /// Renders it as compiler-style text, `color` choosing ANSI colours or plain text.
    pub fn render(&self, source: &str, color: bool) -> String {
        let view = WithSource {
            diagnostic: self,
            source: NamedSource::new(self.file.clone(), source.to_owned()),
        };
        let theme = if color {
            GraphicalTheme::unicode()
        } else {
            GraphicalTheme::unicode_nocolor()
        };
        let mut out = String::new();
        // Writing into a String cannot fail; a formatting error would only truncate the text.
        let _ = GraphicalReportHandler::new_themed(theme)
            .with_width(100)
            .with_links(false)
            .render_report(&mut out, &view);
        out
    }

    /// "file:line:column", for one-line summaries.
    pub fn location(&self) -> String {
        format!("{}:{}:{}", self.file, self.line, self.column)
    }
}

impl fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for Diagnostic {}

impl miette::Diagnostic for Diagnostic {
    fn severity(&self) -> Option<miette::Severity> {
        Some(match self.severity {
            Severity::Error => miette::Severity::Error,
            Severity::Warning => miette::Severity::Warning,
        })
    }

    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.help
            .as_ref()
            .map(|h| Box::new(h.as_str()) as Box<dyn fmt::Display>)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        let primary =
            LabeledSpan::new_primary_with_span(Some(self.label.clone()), self.span.clone());
        let related = self
            .related
            .iter()
            .map(|(span, text)| LabeledSpan::new_with_span(Some(text.clone()), span.clone()));
        Some(Box::new(std::iter::once(primary).chain(related)))
    }
}

/// A diagnostic paired with the text it points into, for miette's handler.
struct WithSource<'a> {
    diagnostic: &'a Diagnostic,
    source: NamedSource<String>,
}

impl fmt::Debug for WithSource<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        fmt::Debug::fmt(self.diagnostic, f)
    }
}

impl fmt::Display for WithSource<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // The severity word makes the plain-text rendering read like a compiler's.
        write!(
            f,
            "{}: {}",
            self.diagnostic.severity, self.diagnostic.message
        )
    }
}

impl std::error::Error for WithSource<'_> {}

impl miette::Diagnostic for WithSource<'_> {
    fn severity(&self) -> Option<miette::Severity> {
        miette::Diagnostic::severity(self.diagnostic)
    }
    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        miette::Diagnostic::help(self.diagnostic)
    }
    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        miette::Diagnostic::labels(self.diagnostic)
    }
    fn source_code(&self) -> Option<&dyn SourceCode> {
        Some(&self.source)
    }
}

/// Why an application could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("cannot read {}: {source}", path.display())]
    Io {
        /// The path as given.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// No format is registered for the file's extension.
    #[error("{}: unknown application file type {}; known: {}", path.display(), match extension { Some(e) => format!("`.{e}`"), None => "(no extension)".to_owned() }, known.join(", "))]
    UnknownFormat {
        /// The path as given.
        path: PathBuf,
        /// Its extension, if it has one.
        extension: Option<String>,
        /// The extensions that can be loaded, with their dot.
        known: Vec<String>,
    },
    /// The file was read but is not a valid application.
    #[error("{}: {} loading the application", file, plural(errors.len(), "error"))]
    Invalid {
        /// The file's name as given.
        file: String,
        /// The whole source text, which the diagnostics' spans point into.
        source_text: String,
        /// Every error found, in source order (never empty).
        errors: Vec<Diagnostic>,
        /// Warnings found along the way.
        warnings: Vec<Diagnostic>,
    },
}

impl LoadError {
    /// The errors as diagnostics (empty for I/O and format errors, which have no source).
    pub fn errors(&self) -> &[Diagnostic] {
        match self {
            LoadError::Invalid { errors, .. } => errors,
            _ => &[],
        }
    }

    /// The warnings found before loading failed.
    pub fn warnings(&self) -> &[Diagnostic] {
        match self {
            LoadError::Invalid { warnings, .. } => warnings,
            _ => &[],
        }
    }

    /// The source text the diagnostics point into, when the file was read.
    pub fn source_text(&self) -> Option<&str> {
        match self {
            LoadError::Invalid { source_text, .. } => Some(source_text),
            _ => None,
        }
    }

    /// Every error, then every warning, then a count, as compiler-style text.
    pub fn render(&self, color: bool) -> String {
        let LoadError::Invalid {
            source_text,
            errors,
            warnings,
            ..
        } = self
        else {
            return format!("error: {self}\n");
        };
        let mut out = String::new();
        for d in errors.iter().chain(warnings) {
            out.push_str(&d.render(source_text, color));
            out.push('\n');
        }
        out.push_str(&plural(errors.len(), "error"));
        if !warnings.is_empty() {
            out.push_str(", ");
            out.push_str(&plural(warnings.len(), "warning"));
        }
        out.push('\n');
        out
    }
}

impl miette::Diagnostic for LoadError {
    fn source_code(&self) -> Option<&dyn SourceCode> {
        match self {
            LoadError::Invalid { source_text, .. } => Some(source_text as &dyn SourceCode),
            _ => None,
        }
    }

    fn related<'a>(&'a self) -> Option<Box<dyn Iterator<Item = &'a dyn miette::Diagnostic> + 'a>> {
        match self {
            LoadError::Invalid {
                errors, warnings, ..
            } => Some(Box::new(
                errors
                    .iter()
                    .chain(warnings)
                    .map(|d| d as &dyn miette::Diagnostic),
            )),
            _ => None,
        }
    }
}

/// "1 error", "3 errors".
pub(crate) fn plural(n: usize, noun: &str) -> String {
    if n == 1 {
        format!("1 {noun}")
    } else {
        format!("{n} {noun}s")
    }
}

/// 1-based line and character column of a byte offset.
pub(crate) fn line_column(source: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(source.len());
    let before = &source[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

/// The span shrunk to the source and moved to character boundaries, so rendering never fails.
fn clamp_span(source: &str, span: Range<usize>) -> Range<usize> {
    let floor = |mut i: usize| {
        i = i.min(source.len());
        while !source.is_char_boundary(i) {
            i -= 1;
        }
        i
    };
    let start = floor(span.start);
    let end = floor(span.end.max(span.start));
    start..end
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_are_one_based_and_count_characters() {
        let src = "ab\ncé d";
        assert_eq!(line_column(src, 0), (1, 1));
        assert_eq!(line_column(src, 3), (2, 1));
        // "é" is two bytes but one column.
        assert_eq!(line_column(src, 6), (2, 3));
    }

    #[test]
    fn spans_are_clamped_to_char_boundaries() {
        assert_eq!(clamp_span("é", 1..9), 0..2);
    }

    #[test]
    fn plain_rendering_shows_location_label_and_help() {
        let src = "<a>\n  <b x=\"oops\"/>\n</a>\n";
        let start = src.find("oops").unwrap();
        let mut d = Diagnostic::new(
            Severity::Error,
            "f.xml",
            src,
            start..start + 4,
            "bad value",
            "not a number",
        );
        d.help = Some("write a number".into());
        let text = d.render(src, false);
        assert!(text.contains("error: bad value"), "{text}");
        assert!(text.contains("[f.xml:2:9]"), "{text}");
        assert!(text.contains("not a number"), "{text}");
        assert!(text.contains("help: write a number"), "{text}");
    }
}
