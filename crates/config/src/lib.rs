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
pub mod edit;
mod raw;
mod reader;
mod values;

use std::path::{Path, PathBuf};

use easyrobots_core::model::Application;

pub use diagnostic::{Diagnostic, ErrorKind, LoadError, Severity, MAX_LINE, MAX_REPORTED};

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
    /// Things that load but are probably not what was meant (periods written without a unit
    /// that look like seconds, …): the first [`MAX_REPORTED`], in file order.
    pub warnings: Vec<Diagnostic>,
    /// Warnings past the first [`MAX_REPORTED`], counted but not kept.
    pub more_warnings: usize,
    /// The text the warnings point into: the file as decoded (a UTF-16 file's text is not its
    /// bytes, so render from this rather than from a second read of the file).
    pub source_text: String,
}

impl Loaded {
    /// Every warning kept as compiler-style text, each followed by a blank line, then a line
    /// counting those left out, if any were.
    pub fn render_warnings(&self, color: bool) -> String {
        let mut out = String::new();
        for w in &self.warnings {
            out.push_str(&w.render(&self.source_text, color));
            out.push('\n');
        }
        out.push_str(&diagnostic::not_shown(0, self.more_warnings));
        out
    }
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

/// The largest application file [`load`] reads: 16 MiB. A 10,000-robot application of
/// three-wheel omni robots with speed limits and behaviours is about 6 MB (the `load` bench's
/// file is 600 bytes a robot), so this leaves room for more than twice that; anything larger is
/// far more likely a wrong path (a log, an image, a disk) than an application.
pub const MAX_FILE_BYTES: u64 = 16 << 20;

/// Reads an application file and loads it with the format its extension names.
///
/// The file may be UTF-8 (with or without a byte-order mark) or UTF-16 with its byte-order mark
/// (see [`decode`]). A path that is a directory or anything else that is not a regular file (a
/// FIFO, a device), a file larger than [`MAX_FILE_BYTES`], one that cannot be read or one with
/// an unknown extension is an error of [`ErrorKind::Input`]. What is not a regular file is
/// refused before it is opened for reading, so a FIFO never blocks the load.
pub fn load(path: &Path) -> Result<Loaded, LoadError> {
    let io = |source| LoadError::Io {
        path: path.to_path_buf(),
        source,
    };
    if path.is_dir() {
        return Err(LoadError::IsDirectory {
            path: path.to_path_buf(),
            candidates: application_files_in(path),
        });
    }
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
    regular_file(path, &std::fs::metadata(path).map_err(io)?)?;
    let bytes = read_capped(path)?;
    let origin = Origin::file(path);
    let text = decode(&bytes, &origin.name)?;
    let mut loaded = format.parse(&text, &origin)?;
    loaded.app.origin = Some(path.to_path_buf());
    Ok(loaded)
}

/// Refuses what `meta` says is not a regular file, or is one over [`MAX_FILE_BYTES`].
fn regular_file(path: &Path, meta: &std::fs::Metadata) -> Result<(), LoadError> {
    let kind = meta.file_type();
    if kind.is_dir() {
        return Err(LoadError::IsDirectory {
            path: path.to_path_buf(),
            candidates: application_files_in(path),
        });
    }
    if !kind.is_file() {
        return Err(LoadError::NotAFile {
            path: path.to_path_buf(),
            what: file_kind(&kind),
        });
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(LoadError::TooLarge {
            path: path.to_path_buf(),
        });
    }
    Ok(())
}

/// What a file that is neither a regular file nor a directory is, for the message.
fn file_kind(kind: &std::fs::FileType) -> &'static str {
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        if kind.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if kind.is_char_device() {
            return "a character device";
        }
        if kind.is_block_device() {
            return "a block device";
        }
        if kind.is_socket() {
            return "a socket";
        }
    }
    let _ = kind;
    "not a regular file"
}

/// The bytes of a regular file of at most [`MAX_FILE_BYTES`]. The path was checked before
/// (`regular_file`); it is opened without blocking (`O_NONBLOCK`: a FIFO put in its place since
/// opens at once instead of waiting for a writer), checked again on the open file, and read
/// through a bound, so a file that grows while it is read is refused too.
fn read_capped(path: &Path) -> Result<Vec<u8>, LoadError> {
    use std::io::Read;
    let io = |source| LoadError::Io {
        path: path.to_path_buf(),
        source,
    };
    let mut options = std::fs::OpenOptions::new();
    options.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        options.custom_flags(libc::O_NONBLOCK);
    }
    let file = options.open(path).map_err(io)?;
    regular_file(path, &file.metadata().map_err(io)?)?;
    let mut bytes = Vec::new();
    file.take(MAX_FILE_BYTES + 1)
        .read_to_end(&mut bytes)
        .map_err(io)?;
    if bytes.len() as u64 > MAX_FILE_BYTES {
        return Err(LoadError::TooLarge {
            path: path.to_path_buf(),
        });
    }
    Ok(bytes)
}

/// The pure twin of [`load`] for XML: decodes the bytes of a file (see [`decode`]) and parses
/// them with [`parse_str`].
pub fn parse_bytes(bytes: &[u8], origin: &Origin) -> Result<Loaded, LoadError> {
    parse_str(&decode(bytes, &origin.name)?, origin)
}

/// The text of a file in one of the encodings every XML processor must accept: UTF-8, with or
/// without a byte-order mark, and UTF-16 (little- or big-endian) with its byte-order mark. The
/// mark is not part of the text. UTF-16 without a mark is recognised too, by the `<` that must
/// open an XML file. Anything else is an error located at the first byte that is not UTF-8.
pub fn decode(bytes: &[u8], file: &str) -> Result<String, LoadError> {
    let utf16 = |rest: &[u8], little: bool| {
        // An odd byte at the end cannot be a whole code unit; it is reported on its own.
        let units = rest.chunks_exact(2).map(|c| match little {
            true => u16::from_le_bytes([c[0], c[1]]),
            false => u16::from_be_bytes([c[0], c[1]]),
        });
        let cut = rest.len() % 2 == 1;
        decode_utf16(units, cut, file, if little { "LE" } else { "BE" })
    };
    match bytes {
        [0xEF, 0xBB, 0xBF, rest @ ..] => utf8(rest.to_vec(), file),
        [0xFF, 0xFE, rest @ ..] => utf16(rest, true),
        [0xFE, 0xFF, rest @ ..] => utf16(rest, false),
        [b'<', 0, ..] => utf16(bytes, true),
        [0, b'<', ..] => utf16(bytes, false),
        _ => utf8(bytes.to_vec(), file),
    }
}

fn utf8(bytes: Vec<u8>, file: &str) -> Result<String, LoadError> {
    String::from_utf8(bytes).map_err(|e| not_utf8(file, e))
}

/// UTF-16 code units to text; an unpaired surrogate is located like any other error, and a
/// text `cut` after an odd number of bytes is reported at its end.
fn decode_utf16(
    units: impl Iterator<Item = u16>,
    cut: bool,
    file: &str,
    order: &str,
) -> Result<String, LoadError> {
    let mut text = String::new();
    let mut bad: Option<(usize, u16)> = None;
    for c in char::decode_utf16(units) {
        match c {
            Ok(c) => text.push(c),
            Err(e) => {
                bad.get_or_insert((text.len(), e.unpaired_surrogate()));
                text.push('\u{FFFD}');
            }
        }
    }
    let mut errors = Vec::new();
    if let Some((at, unit)) = bad {
        // A high surrogate as the last unit of a cut file is the same cut, not a second error.
        let last = at + '\u{FFFD}'.len_utf8() == text.len() && (0xD800..0xDC00).contains(&unit);
        if !(cut && last) {
            let mut d = Diagnostic::new(
                Severity::Error,
                file,
                &text,
                at..at + '\u{FFFD}'.len_utf8(),
                format!(
                    "the file is not valid UTF-16 {order} text: unpaired surrogate 0x{unit:04X}"
                ),
                "not a character",
            );
            d.help =
                Some("save the file as UTF-8, or as UTF-16 written by a tool that knows it".into());
            errors.push(d);
        }
    }
    if cut {
        // At the last visible character: a label after a final newline would not be shown.
        let end = text.trim_end().len();
        let last = text[..end].chars().next_back().map_or(0, char::len_utf8);
        let mut d = Diagnostic::new(
            Severity::Error,
            file,
            &text,
            end - last..end,
            "the file ends in the middle of a UTF-16 character (odd number of bytes)",
            "the file ends here",
        );
        d.help = Some("the file was probably cut short: save it again, whole".into());
        errors.push(d);
    }
    if errors.is_empty() {
        return Ok(text);
    }
    Err(LoadError::Invalid {
        file: file.to_owned(),
        source_text: text,
        errors,
        warnings: Vec::new(),
        more_errors: 0,
        more_warnings: 0,
    })
}

/// The application files in a directory (those of a registered format), by name, sorted: for
/// the hint when a directory or a missing file is given. Empty when it cannot be read; a huge
/// directory costs at most 10,000 entries.
pub fn application_files_in(dir: &Path) -> Vec<String> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut names: Vec<String> = entries
        .take(10_000)
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.is_file() && format_for(p).is_some())
        .filter_map(|p| p.file_name().map(|n| n.to_string_lossy().into_owned()))
        .collect();
    names.sort();
    names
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
        format!("{} invalid", easyrobots_core::text::plural(bad, "byte")),
    );
    d.help = Some(match declared_encoding(&source_text) {
        Some(enc) => format!(
            "the file declares encoding=\"{enc}\", which is not read here: save it as UTF-8 (or UTF-16)"
        ),
        None => "save the file as UTF-8 (the encoding XML files use unless they declare another)"
            .into(),
    });
    LoadError::Invalid {
        file: file.to_owned(),
        source_text,
        errors: vec![d],
        warnings: Vec::new(),
        more_errors: 0,
        more_warnings: 0,
    }
}

/// The `encoding` of an XML declaration at the start of a text, if there is one.
fn declared_encoding(text: &str) -> Option<&str> {
    let decl = text.strip_prefix("<?xml")?;
    let decl = &decl[..decl.find("?>")?];
    let rest = &decl[decl.find("encoding")? + "encoding".len()..];
    let rest = rest.trim_start().strip_prefix('=')?.trim_start();
    let quote = rest.chars().next().filter(|c| *c == '"' || *c == '\'')?;
    let rest = &rest[1..];
    Some(&rest[..rest.find(quote)?])
}

/// Parses and validates the text of an XML application file.
///
/// Reports every error it finds, sorted by position; never panics, whatever the text.
pub fn parse_str(text: &str, origin: &Origin) -> Result<Loaded, LoadError> {
    let mut cx = reader::Cx::new(&origin.name, text, origin.base_dir.as_deref());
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
            let (span, message, label, fix) = if e.comment_dash {
                (
                    e.offset..e.offset + 2,
                    "malformed XML: a comment contains `--`".to_owned(),
                    "not allowed inside <!-- … -->",
                    "XML allows `--` only in the closing `-->`: write `-` or `—` instead, or end \
                     the comment before it",
                )
            } else {
                (
                    e.offset..end,
                    format!("malformed XML: {}", e.message),
                    "the parser stopped here",
                    "fix the XML syntax first",
                )
            };
            let d = cx.error(span, message, label);
            d.help = Some(format!(
                "{fix}; nothing else is checked until the file parses"
            ));
            if e.no_root {
                // roxmltree's "the document does not have a root node" says too little.
                let blank = text.trim_start_matches('\u{FEFF}').trim().is_empty();
                d.message = if blank {
                    "the file is empty: an application file starts with <application …>"
                } else {
                    "the file holds no element: an application file starts with <application …>"
                }
                .into();
                d.label = if blank {
                    "empty file"
                } else {
                    "no <application> in the file"
                }
                .into();
                d.help = Some(format!(
                    "write <application xmlns:xsi=\"{}\"> with the robots, sensors and strategies inside, then </application>",
                    raw::XSI
                ));
            } else if e.at_end {
                if let Some((open, name)) = innermost_unclosed(text) {
                    let (line, column) = diagnostic::line_column(text, open.start - 1);
                    d.message = format!("`<{name}>` opened at {line}:{column} is never closed");
                    d.label = "opened here".into();
                    d.span = open.start - 1..open.end;
                    // At the last visible character: a label after the final newline would
                    // not be shown.
                    let end = text.trim_end().len();
                    let last = text[..end].chars().next_back().map_or(0, char::len_utf8);
                    d.related
                        .push((end - last..end, "the file ends here".into()));
                    d.help = Some(format!(
                        "close it with `</{name}>` (or end its start tag with `/>`); the file may have been cut short"
                    ));
                }
            } else if let Some((open, name)) =
                unclosed_start_tag(text, e.expected_close.as_deref(), e.offset)
            {
                d.related
                    .push((open, format!("<{name}> opened here is never closed")));
                d.help = Some(format!(
                    "close it with `/>` or `</{name}>`; nothing else is checked until the file parses"
                ));
            }
            None
        }
    };
    let found = cx.finish();
    match app {
        Some(app) if found.errors.is_empty() => Ok(Loaded {
            app,
            warnings: found.warnings,
            more_warnings: found.more_warnings,
            source_text: text.to_owned(),
        }),
        _ => Err(LoadError::Invalid {
            file: origin.name.clone(),
            source_text: text.to_owned(),
            errors: found.errors,
            warnings: found.warnings,
            more_errors: found.more_errors,
            more_warnings: found.more_warnings,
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
    if first.unknown_prefix.as_deref() != Some("xsi") {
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

/// For a mismatched closing tag where `</NAME>` was expected, the most recent `<NAME` start tag
/// before `offset` that is neither self-closed nor closed later: where the unclosed element
/// began.
fn unclosed_start_tag(
    text: &str,
    expected: Option<&str>,
    offset: usize,
) -> Option<(std::ops::Range<usize>, String)> {
    let name = expected?;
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

/// The innermost element whose start tag is open when the text ends (the byte span of its
/// name), found by a small scan that knows comments, CDATA, processing instructions and
/// quoted attribute values. `None` when every element is closed.
fn innermost_unclosed(text: &str) -> Option<(std::ops::Range<usize>, String)> {
    let mut open: Vec<std::ops::Range<usize>> = Vec::new();
    let mut i = 0;
    while let Some(lt) = text[i..].find('<') {
        let at = i + lt;
        let rest = &text[at..];
        let skip_to = |end: &str| rest.find(end).map_or(text.len(), |j| at + j + end.len());
        if rest.starts_with("<!--") {
            i = skip_to("-->");
        } else if rest.starts_with("<![CDATA[") {
            i = skip_to("]]>");
        } else if rest.starts_with("<?") {
            i = skip_to("?>");
        } else if rest.starts_with("<!") {
            i = skip_to(">");
        } else if let Some(close) = rest.strip_prefix("</") {
            let len = close
                .find(|c: char| c.is_whitespace() || c == '>')
                .unwrap_or(close.len());
            let name = &close[..len];
            if let Some(k) = open.iter().rposition(|r| &text[r.clone()] == name) {
                open.truncate(k);
            }
            i = skip_to(">");
        } else {
            let name_start = at + 1;
            let len = text[name_start..]
                .find(|c: char| c.is_whitespace() || c == '>' || c == '/')
                .unwrap_or(text.len() - name_start);
            // Past the start tag, minding quotes: a `>` inside a value does not end it.
            let mut quote = None;
            let mut end = None;
            let mut prev = ' ';
            for (j, c) in text[name_start + len..].char_indices() {
                match (quote, c) {
                    (Some(q), c) if c == q => quote = None,
                    (Some(_), _) => {}
                    (None, '"' | '\'') => quote = Some(c),
                    (None, '>') => {
                        end = Some((name_start + len + j + 1, prev == '/'));
                        break;
                    }
                    _ => {}
                }
                prev = c;
            }
            match end {
                Some((e, self_closed)) => {
                    if !self_closed && len > 0 {
                        open.push(name_start..name_start + len);
                    }
                    i = e;
                }
                None => {
                    if len > 0 {
                        open.push(name_start..name_start + len);
                    }
                    break;
                }
            }
        }
        if i >= text.len() {
            break;
        }
    }
    let r = open.pop()?;
    Some((r.clone(), text[r].to_owned()))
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
    for p in &mut el.xsi_problems {
        fix(&mut p.span);
        if let raw::XsiProblemKind::Twice(first) = &mut p.kind {
            fix(first);
        }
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
