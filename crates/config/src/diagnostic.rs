//! What the loader tells a user: located, labelled messages rendered like a compiler's.
//!
//! A [`Diagnostic`] is plain data (the CLI turns its fields into JSON), and rendering goes
//! through miette's graphical handler so that every message looks the same: the file, line and
//! column, the source line, a label under the offending value and a help line.

use std::fmt;
use std::ops::Range;
use std::path::PathBuf;

use easyrobots_core::text::plural;
use miette::{
    GraphicalReportHandler, GraphicalTheme, LabeledSpan, MietteError, MietteSpanContents,
    SourceCode, SourceSpan, SpanContents,
};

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
        let mut d = Diagnostic::unlocated(severity, file, source, span, message, label);
        (d.line, d.column) = line_column(source, d.span.start);
        d
    }

    /// Renders it as compiler-style text, `color` choosing ANSI colours or plain text.
    ///
    /// Only the lines around the labels are given to the renderer, and a line longer than
    /// [`MAX_LINE`] bytes is cut around its labels (`…` marks what was left out); the line and
    /// column shown are still those of the original file. So a machine-written file that is
    /// one line of megabytes renders quickly and readably.
    pub fn render(&self, source: &str, color: bool) -> String {
        let excerpt = Excerpt::new(self, source);
        let view = WithSource {
            diagnostic: self,
            labels: &excerpt.labels,
            source: &excerpt,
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
            .with_context_lines(CONTEXT_LINES)
            .render_report(&mut out, &view);
        out
    }

    /// A diagnostic at `span` whose line and column are left at 0 for [`locate`] to fill: the
    /// loader records many, keeps the first [`MAX_REPORTED`] and locates those in one pass.
    pub(crate) fn unlocated(
        severity: Severity,
        file: &str,
        source: &str,
        span: Range<usize>,
        message: impl Into<String>,
        label: impl Into<String>,
    ) -> Diagnostic {
        Diagnostic {
            severity,
            message: message.into(),
            file: file.to_owned(),
            line: 0,
            column: 0,
            span: clamp_span(source, span),
            label: label.into(),
            help: None,
            related: Vec::new(),
        }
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

/// A diagnostic paired with the excerpt its labels point into, for miette's handler.
struct WithSource<'a> {
    diagnostic: &'a Diagnostic,
    /// Primary first, then related, in excerpt coordinates.
    labels: &'a [(Range<usize>, String)],
    source: &'a Excerpt,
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
            self.diagnostic.severity,
            printable(&self.diagnostic.message, false)
        )
    }
}

impl std::error::Error for WithSource<'_> {}

impl miette::Diagnostic for WithSource<'_> {
    fn severity(&self) -> Option<miette::Severity> {
        miette::Diagnostic::severity(self.diagnostic)
    }
    fn help<'a>(&'a self) -> Option<Box<dyn fmt::Display + 'a>> {
        self.diagnostic
            .help
            .as_ref()
            .map(|h| Box::new(printable(h, true)) as Box<dyn fmt::Display>)
    }
    fn labels(&self) -> Option<Box<dyn Iterator<Item = LabeledSpan> + '_>> {
        Some(Box::new(self.labels.iter().enumerate().map(
            |(i, (span, text))| {
                if i == 0 {
                    LabeledSpan::new_primary_with_span(Some(text.clone()), span.clone())
                } else {
                    LabeledSpan::new_with_span(Some(text.clone()), span.clone())
                }
            },
        )))
    }
    fn source_code(&self) -> Option<&dyn SourceCode> {
        Some(self.source)
    }
}

/// Most errors, and most warnings, a load reports: the first ones in file order. The rest are
/// counted ([`LoadError::more_errors`], [`Loaded::more_warnings`](crate::Loaded)), not kept: a
/// generated file with a mistake on every line would otherwise print (and hold in memory) one
/// diagnostic per line, and nobody reads past the first screens before fixing and rerunning.
pub const MAX_REPORTED: usize = 100;

/// Lines longer than this many bytes are cut around their labels when rendered.
pub const MAX_LINE: usize = 120;
/// Bytes kept on either side of a label on a cut line.
const PAD: usize = 30;
/// Of a label longer than twice this, only this many bytes at each end are kept.
const LABEL_END: usize = 24;
/// Lines shown before and after each label (miette's default).
const CONTEXT_LINES: usize = 1;
/// What stands for the text left out of a cut line.
const ELLIPSIS: &str = "…";

/// The lines a diagnostic shows, long ones cut, as the text the renderer reads.
///
/// The excerpt starts at line `first_line` of the source; lines between labels that are too far
/// apart to be shown are left empty. Spans are mapped into the excerpt, and the renderer is
/// told the true line and column of each label, so the `file:line:column` it prints is the
/// original file's.
struct Excerpt {
    name: String,
    text: String,
    /// 0-based source line of the excerpt's first line.
    first_line: usize,
    /// Every label in excerpt coordinates: the primary first.
    labels: Vec<(Range<usize>, String)>,
    /// For each label, its 0-based line and column in the source.
    starts: Vec<(usize, usize)>,
}

/// A kept piece of a source line: its source byte range, where it starts in the excerpt and
/// how long it is there. A piece is either text copied as is, or one control character shown
/// as a printable stand-in (see [`stand_in`]).
struct Piece {
    source: Range<usize>,
    at: usize,
    len: usize,
    copied: bool,
}

/// What a control character (other than tab) is shown as, so that a binary file cannot write
/// terminal escapes or break the excerpt's lines: the Control Pictures symbol for C0 and DEL
/// (`␁`, one column wide like the character it stands for on the line), `\u{85}` for C1.
fn stand_in(c: char) -> Option<String> {
    match c as u32 {
        0x09 => None,
        n @ 0..=0x1F => char::from_u32(0x2400 + n).map(String::from),
        0x7F => Some("\u{2421}".into()),
        n if c.is_control() => Some(format!("\\u{{{n:x}}}")),
        _ => None,
    }
}

/// A message, label or help line with its control characters shown by [`stand_in`] (line
/// breaks kept when `lines`).
fn printable(text: &str, lines: bool) -> std::borrow::Cow<'_, str> {
    if !text.chars().any(|c| stand_in(c).is_some()) {
        return text.into();
    }
    text.chars()
        .map(|c| match stand_in(c) {
            Some(s) if !(lines && c == '\n') => s,
            _ => c.to_string(),
        })
        .collect::<String>()
        .into()
}

/// Appends `source[r]` to the excerpt as pieces, control characters replaced, except a
/// carriage return that ends its line (a CRLF file's), which the renderer understands.
fn push_pieces(text: &mut String, pieces: &mut Vec<Piece>, source: &str, r: Range<usize>) {
    let mut run = r.start;
    let flush = |text: &mut String, pieces: &mut Vec<Piece>, a: usize, b: usize| {
        if a < b {
            pieces.push(Piece {
                source: a..b,
                at: text.len(),
                len: b - a,
                copied: true,
            });
            text.push_str(&source[a..b]);
        }
    };
    for (i, c) in source[r.clone()].char_indices() {
        let i = r.start + i;
        let line_end = matches!(source.as_bytes().get(i + 1), None | Some(b'\n'));
        let Some(shown) = stand_in(c).filter(|_| !(c == '\r' && line_end)) else {
            continue;
        };
        flush(text, pieces, run, i);
        pieces.push(Piece {
            source: i..i + c.len_utf8(),
            at: text.len(),
            len: shown.len(),
            copied: false,
        });
        text.push_str(&shown);
        run = i + c.len_utf8();
    }
    flush(text, pieces, run, r.end);
}

impl Excerpt {
    fn new(d: &Diagnostic, source: &str) -> Excerpt {
        let spans: Vec<(Range<usize>, &str)> = std::iter::once((d.span.clone(), d.label.as_str()))
            .chain(d.related.iter().map(|(s, t)| (s.clone(), t.as_str())))
            .map(|(s, t)| (clamp_span(source, s), t))
            .collect();
        let lines: Vec<usize> = spans
            .iter()
            .map(|(s, _)| line_index(source, s.start))
            .collect();
        // 0-based line ranges each label needs, context included.
        let needs: Vec<(usize, usize)> = spans
            .iter()
            .zip(&lines)
            .map(|((s, _), &first)| {
                let last = first + source[s.start..s.end].matches('\n').count();
                (first.saturating_sub(CONTEXT_LINES), last + CONTEXT_LINES)
            })
            .collect();
        let first_line = needs.iter().map(|n| n.0).min().unwrap_or(0);
        let last_line = needs.iter().map(|n| n.1).max().unwrap_or(0);
        // Walk back from the earliest label to the start of `first_line`.
        let (earliest, earliest_line) = spans
            .iter()
            .zip(&lines)
            .map(|((s, _), &l)| (s.start, l))
            .min()
            .unwrap_or((0, 0));
        let mut line_start = source[..earliest].rfind('\n').map_or(0, |i| i + 1);
        for _ in first_line..earliest_line {
            line_start = source[..line_start.saturating_sub(1)]
                .rfind('\n')
                .map_or(0, |i| i + 1);
        }
        let mut text = String::new();
        let mut pieces: Vec<Piece> = Vec::new();
        let mut line = first_line;
        loop {
            let line_end = source[line_start..]
                .find('\n')
                .map_or(source.len(), |i| line_start + i);
            if needs.iter().any(|&(a, b)| a <= line && line <= b) {
                let keep = keep_ranges(source, line_start..line_end, &spans);
                for (i, r) in keep.iter().enumerate() {
                    if i > 0 || r.start > line_start {
                        text.push_str(ELLIPSIS);
                    }
                    push_pieces(&mut text, &mut pieces, source, r.clone());
                }
                if keep.last().is_some_and(|r| r.end < line_end) {
                    text.push_str(ELLIPSIS);
                }
            }
            if line_end >= source.len() || line >= last_line {
                if line_end < source.len() {
                    text.push('\n');
                }
                break;
            }
            text.push('\n');
            line += 1;
            line_start = line_end + 1;
        }
        let map = |o: usize| -> usize {
            pieces
                .iter()
                .rev()
                .find(|p| p.source.start <= o)
                .map_or(0, |p| match o {
                    o if o >= p.source.end => p.at + p.len,
                    o if p.copied => p.at + (o - p.source.start),
                    _ => p.at,
                })
        };
        let labels = spans
            .iter()
            .map(|(s, t)| {
                let label = printable(t, false).into_owned();
                (map(s.start)..map(s.end).max(map(s.start)), label)
            })
            .collect();
        let starts = spans
            .iter()
            .map(|(s, _)| {
                let (l, c) = line_column(source, s.start);
                (l - 1, c - 1)
            })
            .collect();
        Excerpt {
            name: d.file.clone(),
            text,
            first_line,
            labels,
            starts,
        }
    }
}

/// The parts of one source line to keep: all of it when it is short; otherwise the labels on
/// it (a long label by its two ends) with some text either side, or its start when no label is
/// on it. Sorted, disjoint, on character boundaries.
fn keep_ranges(
    source: &str,
    line: Range<usize>,
    spans: &[(Range<usize>, &str)],
) -> Vec<Range<usize>> {
    if line.len() <= MAX_LINE {
        return vec![line];
    }
    let mut keep: Vec<Range<usize>> = Vec::new();
    for (s, _) in spans {
        if s.end < line.start || s.start > line.end {
            continue;
        }
        let (a, b) = (s.start.max(line.start), s.end.min(line.end));
        if b - a > 2 * LABEL_END {
            keep.push(a.saturating_sub(PAD)..a + LABEL_END);
            keep.push(b - LABEL_END..b + PAD);
        } else {
            keep.push(a.saturating_sub(PAD)..b + PAD);
        }
    }
    if keep.is_empty() {
        keep.push(line.start..line.start + MAX_LINE);
    }
    let floor = |mut i: usize| {
        while !source.is_char_boundary(i) {
            i -= 1;
        }
        i
    };
    let ceil = |mut i: usize| {
        while !source.is_char_boundary(i) {
            i += 1;
        }
        i
    };
    let mut keep: Vec<Range<usize>> = keep
        .into_iter()
        .map(|r| floor(r.start.max(line.start))..ceil(r.end.min(line.end)))
        .collect();
    keep.sort_by_key(|r| r.start);
    let mut merged: Vec<Range<usize>> = Vec::new();
    for r in keep {
        match merged.last_mut() {
            // Pieces closer than an ellipsis's worth of text are joined.
            Some(last) if r.start <= last.end + 8 => last.end = last.end.max(r.end),
            _ => merged.push(r),
        }
    }
    merged
}

impl SourceCode for Excerpt {
    fn read_span<'a>(
        &'a self,
        span: &SourceSpan,
        before: usize,
        after: usize,
    ) -> Result<Box<dyn SpanContents<'a> + 'a>, MietteError> {
        let inner = self.text.as_str().read_span(span, before, after)?;
        // The header's line and column: those of the label in the source, not in the excerpt.
        let label = (before == 0 && after == 0)
            .then(|| {
                self.labels
                    .iter()
                    .position(|(s, _)| s.start == span.offset() && s.len() == span.len())
            })
            .flatten();
        let (line, column) = match label {
            Some(i) => self.starts[i],
            None => (inner.line() + self.first_line, inner.column()),
        };
        Ok(Box::new(MietteSpanContents::new_named(
            self.name.clone(),
            inner.data(),
            *inner.span(),
            line,
            column,
            inner.line_count(),
        )))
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
    /// The path names a directory, not a file.
    #[error("{} is a directory, not an application file{}", path.display(), hint_files(candidates))]
    IsDirectory {
        /// The path as given.
        path: PathBuf,
        /// The application files in it (by name), for the hint.
        candidates: Vec<String>,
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
    /// The path names something that is not a regular file (a FIFO, a device, a socket):
    /// reading it could block forever or never end.
    #[error("{} is {what}, not an application file: give the path of a regular file", path.display())]
    NotAFile {
        /// The path as given.
        path: PathBuf,
        /// What it is, with its article: "a FIFO (named pipe)", "a character device", ….
        what: &'static str,
    },
    /// The file is larger than [`MAX_FILE_BYTES`](crate::MAX_FILE_BYTES).
    #[error("{} is larger than {} MiB, the most an application file may be: is it the right file?", path.display(), crate::MAX_FILE_BYTES >> 20)]
    TooLarge {
        /// The path as given.
        path: PathBuf,
    },
    /// The file was read but is not a valid application.
    #[error("{}: {} loading the application", file, plural(errors.len() + more_errors, "error"))]
    Invalid {
        /// The file's name as given.
        file: String,
        /// The whole source text, which the diagnostics' spans point into.
        source_text: String,
        /// The first [`MAX_REPORTED`] errors found, in source order (never empty).
        errors: Vec<Diagnostic>,
        /// The first [`MAX_REPORTED`] warnings found along the way.
        warnings: Vec<Diagnostic>,
        /// Errors found after the first [`MAX_REPORTED`], counted but not kept.
        more_errors: usize,
        /// Warnings found after the first [`MAX_REPORTED`], counted but not kept.
        more_warnings: usize,
    },
}

/// What kind of failure a [`LoadError`] is, for choosing an exit status.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    /// There was no application file to read: the path is missing, unreadable, a directory or
    /// of an unknown type (a usage or I/O error; exit status 2 in the CLI).
    Input,
    /// The file was read and is not a valid application (exit status 1 in the CLI).
    Invalid,
}

fn hint_files(names: &[String]) -> String {
    if names.is_empty() {
        String::new()
    } else {
        format!(
            "; it holds {}",
            easyrobots_core::text::list(names.iter().map(|n| format!("`{n}`")), 6)
        )
    }
}

impl LoadError {
    /// What kind of failure this is.
    pub fn kind(&self) -> ErrorKind {
        match self {
            LoadError::Invalid { .. } => ErrorKind::Invalid,
            LoadError::Io { .. }
            | LoadError::IsDirectory { .. }
            | LoadError::NotAFile { .. }
            | LoadError::TooLarge { .. }
            | LoadError::UnknownFormat { .. } => ErrorKind::Input,
        }
    }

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

    /// Errors past the first [`MAX_REPORTED`]: counted, not in [`LoadError::errors`].
    pub fn more_errors(&self) -> usize {
        match self {
            LoadError::Invalid { more_errors, .. } => *more_errors,
            _ => 0,
        }
    }

    /// Warnings past the first [`MAX_REPORTED`]: counted, not in [`LoadError::warnings`].
    pub fn more_warnings(&self) -> usize {
        match self {
            LoadError::Invalid { more_warnings, .. } => *more_warnings,
            _ => 0,
        }
    }

    /// The source text the diagnostics point into, when the file was read.
    pub fn source_text(&self) -> Option<&str> {
        match self {
            LoadError::Invalid { source_text, .. } => Some(source_text),
            _ => None,
        }
    }

    /// The errors kept, then the warnings kept, then what was left out and the totals, as
    /// compiler-style text.
    pub fn render(&self, color: bool) -> String {
        let LoadError::Invalid {
            source_text,
            errors,
            warnings,
            more_errors,
            more_warnings,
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
        out.push_str(&not_shown(*more_errors, *more_warnings));
        let warnings = warnings.len() + more_warnings;
        out.push_str(&plural(errors.len() + more_errors, "error"));
        if warnings > 0 {
            out.push_str(", ");
            out.push_str(&plural(warnings, "warning"));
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

/// The line saying what was left out past [`MAX_REPORTED`], if anything was; else empty.
pub(crate) fn not_shown(more_errors: usize, more_warnings: usize) -> String {
    let mut parts = Vec::new();
    for (n, noun) in [(more_errors, "error"), (more_warnings, "warning")] {
        if n > 0 {
            let noun = match n {
                1 => noun.to_owned(),
                _ => easyrobots_core::text::plural_noun(noun),
            };
            parts.push(format!("{n} more {noun}"));
        }
    }
    if parts.is_empty() {
        return String::new();
    }
    format!(
        "… and {} not shown: only the first {MAX_REPORTED} of each kind are, in file order; fix those and check again\n",
        parts.join(" and ")
    )
}

/// Fills in the line and column of each diagnostic from its span, in one pass over the
/// source: O(source length + n log n), where locating each from the start of the source
/// would cost O(source length) apiece, quadratic for a file with an error on every line.
pub(crate) fn locate(source: &str, diagnostics: &mut [Diagnostic]) {
    let mut order: Vec<usize> = (0..diagnostics.len()).collect();
    order.sort_by_key(|&i| diagnostics[i].span.start);
    let (mut at, mut line, mut column) = (0, 1, 1);
    for i in order {
        let d = &mut diagnostics[i];
        d.span = clamp_span(source, d.span.clone());
        let gap = &source[at..d.span.start];
        match gap.rfind('\n') {
            Some(nl) => {
                line += gap.matches('\n').count();
                column = gap[nl + 1..].chars().count() + 1;
            }
            None => column += gap.chars().count(),
        }
        at = d.span.start;
        d.line = line;
        d.column = column;
    }
}

/// 0-based index of the line holding a byte offset.
fn line_index(source: &str, offset: usize) -> usize {
    // `matches` on a char runs on memchr: fast even in debug builds, which the tests use.
    source[..offset.min(source.len())].matches('\n').count()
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
    fn one_pass_locates_like_line_column_in_any_order() {
        let src = "ab\ncé d\n\n\u{1F600}x\r\n  é";
        let offsets = [14, 0, 3, 6, 9, 10, 3, 17, 2, 99, 7];
        let mut ds: Vec<Diagnostic> = offsets
            .iter()
            .map(|&o| Diagnostic::unlocated(Severity::Error, "f", src, o..o, "m", "l"))
            .collect();
        locate(src, &mut ds);
        for (d, &o) in ds.iter().zip(&offsets) {
            assert_eq!((d.line, d.column), line_column(src, o), "offset {o}");
        }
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
