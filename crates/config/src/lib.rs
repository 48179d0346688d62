//! EasyRobots' application file loader: from the text of an application file to a validated,
//! linked [`Application`], or to every error in the file, each located and explained.
//!
//! [`parse_str`] is pure (apart from checking that a `JavaStrategy`'s source file exists when
//! the origin has a directory); [`load`] reads a file and picks the format from its extension.
//! Loading has two stages: the text becomes a raw tree that keeps the byte span of every name,
//! value and text (`raw`), and the raw tree becomes the model, with every id resolved to a typed
//! handle (`build`). A file that loads is consistent: the runtime never looks an id up again
//! and never meets a robot whose wheels cannot drive it.
//!
//! The contract is SPEC §3–§6 and §12; `docs/application-file.md` is the user's reference.
#![deny(missing_docs)]

mod build;
mod diagnostic;
mod raw;
mod reader;
mod values;

use std::path::{Path, PathBuf};

use easyrobots_core::model::Application;

pub use diagnostic::{Diagnostic, LoadError, Severity};

/// Where a text came from: the name shown in diagnostics and the directory relative paths in
/// it are resolved against.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Origin {
    /// Shown in diagnostics, e.g. the path as the user gave it.
    pub name: String,
    /// The directory of the application file. When `Some`, files the application names (a
    /// `JavaStrategy`'s `filePath`) are resolved against it and must exist.
    pub base_dir: Option<PathBuf>,
}

impl Origin {
    /// An origin with a name only: relative paths are kept as written and not checked.
    pub fn named(name: impl Into<String>) -> Origin {
        Origin {
            name: name.into(),
            base_dir: None,
        }
    }

    /// The origin of a file on disk: its path as given, and its directory.
    pub fn file(path: &Path) -> Origin {
        let dir = path.parent().map(|p| {
            if p.as_os_str().is_empty() {
                PathBuf::from(".")
            } else {
                p.to_path_buf()
            }
        });
        Origin {
            name: path.display().to_string(),
            base_dir: dir,
        }
    }
}

/// A successfully loaded application, with the warnings found on the way.
#[derive(Debug, Clone)]
pub struct Loaded {
    /// The validated, linked application.
    pub app: Application,
    /// Things that load but are probably not what was meant (unknown attributes, periods
    /// written without a unit that look like seconds, …).
    pub warnings: Vec<Diagnostic>,
}

/// An application file format: how a text becomes an [`Application`].
///
/// XML is the one format today; another (say, TOML) would implement this trait and be added
/// to [`formats`], and [`load`] would pick it by extension.
pub trait Format: Sync {
    /// A short name, e.g. "XML".
    fn name(&self) -> &'static str;
    /// File extensions, without the dot, lowercase.
    fn extensions(&self) -> &'static [&'static str];
    /// Parses and validates a text.
    fn parse(&self, text: &str, origin: &Origin) -> Result<Loaded, LoadError>;
}

/// The XML application file format of the seed (§7).
#[derive(Debug, Clone, Copy, Default)]
pub struct Xml;

impl Format for Xml {
    fn name(&self) -> &'static str {
        "XML"
    }

    fn extensions(&self) -> &'static [&'static str] {
        &["xml"]
    }

    fn parse(&self, text: &str, origin: &Origin) -> Result<Loaded, LoadError> {
        parse_str(text, origin)
    }
}

/// Every registered format.
pub fn formats() -> &'static [&'static dyn Format] {
    &[&Xml]
}

/// The format registered for a path's extension (case-insensitive).
pub fn format_for(path: &Path) -> Option<&'static dyn Format> {
    let ext = path.extension()?.to_str()?.to_ascii_lowercase();
    formats()
        .iter()
        .copied()
        .find(|f| f.extensions().contains(&ext.as_str()))
}

/// Reads an application file and loads it with the format its extension names.
pub fn load(path: &Path) -> Result<Loaded, LoadError> {
    let Some(format) = format_for(path) else {
        return Err(LoadError::UnknownFormat {
            path: path.to_path_buf(),
            extension: path.extension().map(|e| e.to_string_lossy().into_owned()),
            known: formats()
                .iter()
                .flat_map(|f| f.extensions())
                .map(|e| format!(".{e}"))
                .collect(),
        });
    };
    let bytes = std::fs::read(path).map_err(|source| LoadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let origin = Origin::file(path);
    let text = match String::from_utf8(bytes) {
        Ok(text) => text,
        Err(e) => return Err(not_utf8(&origin.name, e)),
    };
    let mut loaded = format.parse(&text, &origin)?;
    loaded.app.origin = Some(path.to_path_buf());
    Ok(loaded)
}

/// A file that is not UTF-8: located at the first byte that is not, like any other error.
fn not_utf8(file: &str, e: std::string::FromUtf8Error) -> LoadError {
    let at = e.utf8_error().valid_up_to();
    let bad = e.utf8_error().error_len().unwrap_or(1);
    let source_text = String::from_utf8_lossy(e.as_bytes()).into_owned();
    // The lossy text agrees with the bytes up to `at`; the bad bytes became one U+FFFD.
    let span = at..at + '\u{FFFD}'.len_utf8();
    let mut d = Diagnostic::new(
        Severity::Error,
        file,
        &source_text,
        span,
        format!(
            "the file is not UTF-8 text: byte 0x{:02X} at offset {at}",
            e.as_bytes()[at]
        ),
        format!("{bad} invalid byte{}", if bad == 1 { "" } else { "s" }),
    );
    d.help = Some(
        "save the file as UTF-8 (the encoding XML files use unless they declare another)".into(),
    );
    LoadError::Invalid {
        file: file.to_owned(),
        source_text,
        errors: vec![d],
        warnings: Vec::new(),
    }
}

/// Parses and validates the text of an XML application file.
///
/// Reports every error it finds, sorted by position; never panics, whatever the text.
pub fn parse_str(text: &str, origin: &Origin) -> Result<Loaded, LoadError> {
    let mut cx = reader::Cx {
        file: &origin.name,
        source: text,
        base_dir: origin.base_dir.as_deref(),
        diagnostics: Vec::new(),
        refs: Vec::new(),
    };
    let app = match parse_tolerating_undeclared_xsi(text) {
        Ok((root, patched)) => {
            if patched {
                cx.warning(
                    root.name_span.clone(),
                    "the `xsi` namespace prefix is used but not declared",
                    "declare xmlns:xsi here",
                )
                .help = Some(format!("add xmlns:xsi=\"{}\" to <{}>", raw::XSI, root.name));
            }
            build::build(&mut cx, &root)
        }
        Err(e) => {
            let end = text[e.offset..]
                .chars()
                .next()
                .map_or(e.offset, |c| e.offset + c.len_utf8());
            let d = cx.error(
                e.offset..end,
                format!("malformed XML: {}", e.message),
                "the parser stopped here",
            );
            d.help = Some(
                "fix the XML syntax first; nothing else is checked until the file parses".into(),
            );
            if let Some((open, name)) = unclosed_start_tag(text, &e.message, e.offset) {
                d.related
                    .push((open, format!("<{name}> opened here is never closed")));
                d.help = Some(format!(
                    "close it with `/>` or `</{name}>`; nothing else is checked until the file parses"
                ));
            }
            None
        }
    };
    let mut diagnostics = cx.diagnostics;
    diagnostics.sort_by_key(|d| (d.span.start, d.severity == Severity::Warning));
    let (errors, warnings): (Vec<_>, Vec<_>) = diagnostics
        .into_iter()
        .partition(|d| d.severity == Severity::Error);
    match app {
        Some(app) if errors.is_empty() => Ok(Loaded { app, warnings }),
        _ => Err(LoadError::Invalid {
            file: origin.name.clone(),
            source_text: text.to_owned(),
            errors,
            warnings,
        }),
    }
}

/// Parses XML; if the only problem is an undeclared `xsi` prefix, declares it on the root
/// element and parses again, mapping spans back to the original text. The flag says whether
/// that happened.
fn parse_tolerating_undeclared_xsi(text: &str) -> Result<(raw::Element, bool), raw::SyntaxError> {
    let first = match raw::parse_xml(text) {
        Ok(root) => return Ok((root, false)),
        Err(e) => e,
    };
    if !first.message.contains("unknown namespace prefix 'xsi'") {
        return Err(first);
    }
    let Some(at) = root_name_end(text) else {
        return Err(first);
    };
    let decl = format!(" xmlns:xsi=\"{}\"", raw::XSI);
    let patched = format!("{}{decl}{}", &text[..at], &text[at..]);
    match raw::parse_xml(&patched) {
        Ok(mut root) => {
            unshift(&mut root, at, decl.len());
            Ok((root, true))
        }
        Err(_) => Err(first),
    }
}

/// For a mismatched closing tag ("expected 'NAME' tag, …"), the most recent `<NAME` start tag
/// before `offset` that is neither self-closed nor closed later: where the unclosed element
/// began.
fn unclosed_start_tag(
    text: &str,
    message: &str,
    offset: usize,
) -> Option<(std::ops::Range<usize>, String)> {
    let name = message.strip_prefix("expected '")?.split('\'').next()?;
    let before = text.get(..offset)?;
    let open = format!("<{name}");
    let close = format!("</{name}");
    let mut end = before.len();
    while let Some(i) = before[..end].rfind(&open) {
        end = i;
        let after = &before[i + open.len()..];
        if !after.starts_with(|c: char| c.is_whitespace() || c == '>') {
            continue;
        }
        let tag_end = after.find('>').map_or(after.len(), |j| j + 1);
        if after[..tag_end].ends_with("/>") || after[tag_end..].contains(&close) {
            continue;
        }
        return Some((i + 1..i + 1 + name.len(), name.to_owned()));
    }
    None
}

/// Byte offset just after the root element's name, skipping the prolog.
fn root_name_end(text: &str) -> Option<usize> {
    let mut i = 0;
    loop {
        let rest = &text[i..];
        let skip = rest.len() - rest.trim_start().len();
        i += skip;
        let rest = &text[i..];
        if rest.starts_with("<?") {
            i += rest.find("?>")? + 2;
        } else if rest.starts_with("<!--") {
            i += rest.find("-->")? + 3;
        } else if let Some(tag) = rest.strip_prefix('<') {
            let name_len = tag.find(|c: char| c.is_whitespace() || c == '>' || c == '/')?;
            return Some(i + 1 + name_len);
        } else {
            return None;
        }
    }
}

/// Moves spans after `at` back by `len` bytes, undoing an insertion.
fn unshift(el: &mut raw::Element, at: usize, len: usize) {
    let fix = |r: &mut std::ops::Range<usize>| {
        let f = |x: usize| if x >= at + len { x - len } else { x.min(at) };
        *r = f(r.start)..f(r.end);
    };
    fix(&mut el.name_span);
    fix(&mut el.span);
    if let Some(t) = &mut el.xsi_type {
        fix(&mut t.span);
    }
    if let Some(t) = &mut el.text {
        fix(&mut t.span);
    }
    for a in &mut el.attrs {
        fix(&mut a.name_span);
        fix(&mut a.value.span);
    }
    for c in &mut el.children {
        unshift(c, at, len);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_undeclared_xsi_prefix_is_tolerated_with_a_warning() {
        let src = "<application>\n  <sensor xsi:type=\"GlobalPositionSensor\" id=\"s\" period=\"bad\"/>\n</application>\n";
        let err = parse_str(src, &Origin::named("a.xml")).unwrap_err();
        let e = &err.errors()[0];
        // The span still points into the original text.
        assert_eq!(&src[e.span.clone()], "bad");
        assert_eq!((e.line, e.column), (2, 58));
        assert!(err.warnings()[0].message.contains("xsi"));
    }

    #[test]
    fn formats_are_chosen_by_extension() {
        assert!(format_for(Path::new("a/app.XML")).is_some());
        assert!(format_for(Path::new("app.toml")).is_none());
        let e = load(Path::new("nowhere/app.toml")).unwrap_err();
        assert!(e.to_string().contains(".xml"), "{e}");
    }

    #[test]
    fn a_missing_file_is_an_io_error() {
        let e = load(Path::new("/definitely/not/here.xml")).unwrap_err();
        assert!(matches!(e, LoadError::Io { .. }));
        assert!(e.render(false).starts_with("error: cannot read"));
    }
}
