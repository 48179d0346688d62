//! Finding the JDK and compiling a JavaStrategy's file with `javac` into a cache directory.
//!
//! The cache is keyed by a hash of everything that goes into the classes: the user's file (name
//! and content) and the support classes we ship. A changed file has a new key, so it is
//! recompiled; an unchanged one is not, even across runs. A compile goes to a private temporary
//! directory that is renamed into place when javac succeeds, so a half-written or failed
//! compile is never mistaken for a good one, and two processes compiling the same file at once
//! both end up with a complete directory.

use std::ffi::OsStr;
use std::hash::{DefaultHasher, Hash, Hasher};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicU64, Ordering};
use std::{env, fs};

use super::error::{javac_errors, JavaError};
use super::protocol::VERSION;

/// The support classes, compiled with every user file: `(path under the source root, text)`.
const SUPPORT: [(&str, &str); 2] = [
    (
        "com/easyRobots/engine/strategy/AbstractStrategy.java",
        include_str!("../../java/com/easyRobots/engine/strategy/AbstractStrategy.java"),
    ),
    (
        "com/easyRobots/engine/strategy/EasyRobotsHost.java",
        include_str!("../../java/com/easyRobots/engine/strategy/EasyRobotsHost.java"),
    ),
];

/// The host program's main class.
pub(super) const HOST_CLASS: &str = "com.easyRobots.engine.strategy.EasyRobotsHost";

/// The JDK's two programs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Jdk {
    /// The compiler.
    pub javac: PathBuf,
    /// The launcher.
    pub java: PathBuf,
}

impl Jdk {
    /// The JDK in `$JAVA_HOME/bin`, else the one on `PATH`.
    pub fn find() -> Result<Jdk, JavaError> {
        Jdk::find_in(
            env::var_os("JAVA_HOME").as_deref(),
            env::var_os("PATH").as_deref(),
        )
    }

    /// [`Jdk::find`] with the two variables given: `java_home` if set (its `bin` must hold both
    /// tools), else the first directory of `path` that holds both `javac` and `java`, so the two
    /// always come from one installation (a `javac` of one JDK and a `java` of an older one would
    /// fail with a class-version error).
    pub fn find_in(java_home: Option<&OsStr>, path: Option<&OsStr>) -> Result<Jdk, JavaError> {
        let both = |dir: &Path| {
            let (javac, java) = (dir.join("javac"), dir.join("java"));
            (is_executable(&javac) && is_executable(&java)).then_some(Jdk { javac, java })
        };
        if let Some(home) = java_home.filter(|h| !h.is_empty()) {
            return both(&Path::new(home).join("bin")).ok_or_else(|| JavaError::NotAJdk {
                home: PathBuf::from(home),
            });
        }
        let dirs: Vec<PathBuf> = path.map(env::split_paths).into_iter().flatten().collect();
        if let Some(jdk) = dirs.iter().find_map(|d| both(d)) {
            return Ok(jdk);
        }
        // Say which one is missing: a JRE has `java` but no `javac`.
        let has = |name: &str| dirs.iter().any(|d| is_executable(&d.join(name)));
        Err(JavaError::NoJdk {
            missing: if has("javac") { "java" } else { "javac" },
        })
    }
}

fn is_executable(p: &Path) -> bool {
    use std::os::unix::fs::PermissionsExt;
    fs::metadata(p).is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
}

/// A compiled JavaStrategy, ready to run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Compiled {
    /// The JDK that compiled it, whose `java` runs it.
    pub jdk: Jdk,
    /// The class path: the user's classes and the support classes.
    pub classes: PathBuf,
    /// The user's class, fully qualified.
    pub class: String,
    /// The user's file.
    pub source: PathBuf,
    /// True when javac ran for this call, false when the cache had it.
    pub compiled_now: bool,
}

/// Where compiled classes are kept: `$XDG_CACHE_HOME/easyrobots/java`, else
/// `~/.cache/easyrobots/java`, else (no home, or it cannot be written) the temporary directory.
pub fn cache_root() -> PathBuf {
    let home = env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .filter(|p| p.is_absolute())
        .or_else(|| {
            env::var_os("HOME")
                .map(PathBuf::from)
                .filter(|p| p.is_absolute())
                .map(|h| h.join(".cache"))
        })
        .map(|c| c.join("easyrobots/java"));
    match home {
        Some(dir) if fs::create_dir_all(&dir).is_ok() => dir,
        _ => env::temp_dir().join("easyrobots-java"),
    }
}

/// Compiles `java_file` with the JDK found by [`Jdk::find`] into [`cache_root`], or finds it
/// there already compiled.
pub fn compile(java_file: &Path) -> Result<Compiled, JavaError> {
    compile_with(&Jdk::find()?, java_file, &cache_root())
}

/// [`compile`] with the JDK and the cache directory given.
pub fn compile_with(jdk: &Jdk, java_file: &Path, cache: &Path) -> Result<Compiled, JavaError> {
    let bad_name = |why: &str| JavaError::BadName {
        file: java_file.to_owned(),
        why: why.to_owned(),
    };
    if java_file.extension() != Some(OsStr::new("java")) {
        return Err(bad_name(
            "a JavaStrategy's filePath must name a `.java` file",
        ));
    }
    let stem = java_file
        .file_stem()
        .and_then(OsStr::to_str)
        .unwrap_or_default();
    if !is_java_identifier(stem) {
        return Err(bad_name(&format!(
            "`{stem}` cannot be a Java class name, and the class is named after its file \
             (class MyStrategy in MyStrategy.java)"
        )));
    }
    let text = fs::read_to_string(java_file).map_err(|source| JavaError::Read {
        file: java_file.to_owned(),
        source,
    })?;
    let class = match package(&text) {
        Some(p) => format!("{p}.{stem}"),
        None => stem.to_owned(),
    };

    let mut h = DefaultHasher::new();
    (VERSION, SUPPORT, stem, &text).hash(&mut h);
    let dir = cache.join(format!("{:016x}", h.finish()));
    let classes = dir.join("classes");
    let compiled = |compiled_now| Compiled {
        jdk: jdk.clone(),
        classes: classes.clone(),
        class: class.clone(),
        source: java_file.to_owned(),
        compiled_now,
    };
    if classes.is_dir() {
        return Ok(compiled(false));
    }

    let io = |what: String| move |source| JavaError::Io { what, source };
    fs::create_dir_all(cache).map_err(io(format!(
        "cannot create the cache directory {}",
        cache.display()
    )))?;
    let tmp = TempDir::new(cache, &dir)?;
    let src = tmp.0.join("src");
    let mut args = Vec::new();
    for (path, text) in SUPPORT {
        let p = src.join(path);
        let write = || {
            fs::create_dir_all(p.parent().expect("support paths have a parent"))?;
            fs::write(&p, text)
        };
        write().map_err(io(format!("cannot write {}", p.display())))?;
        args.push(p);
    }
    // The user's file by the path the application gives, so that javac's messages name it.
    args.push(java_file.to_owned());
    let out = Command::new(&jdk.javac)
        .args(["-J-Duser.language=en", "-J-Duser.country=US"])
        .args(["-encoding", "UTF-8", "-nowarn", "-Xmaxerrs", "50"])
        .arg("-d")
        .arg(tmp.0.join("classes"))
        // Only our sources and classes: not `.` (javac's default class path).
        .arg("-cp")
        .arg(tmp.0.join("classes"))
        .arg("-sourcepath")
        .arg(&src)
        .args(&args)
        .output()
        .map_err(io(format!("cannot run {}", jdk.javac.display())))?;
    if !out.status.success() {
        let mut output = String::from_utf8_lossy(&out.stderr).into_owned();
        output.push_str(&String::from_utf8_lossy(&out.stdout));
        return Err(JavaError::Compile {
            file: java_file.to_owned(),
            errors: javac_errors(&output),
            output,
        });
    }
    // Renamed into place whole; when another process got there first, its copy is as good.
    if fs::rename(&tmp.0, &dir).is_err() && !classes.is_dir() {
        return Err(JavaError::Io {
            what: format!("cannot move the compiled classes to {}", dir.display()),
            source: std::io::Error::other("rename failed"),
        });
    }
    Ok(compiled(true))
}

/// A directory removed on drop (after a successful rename, there is nothing left to remove).
struct TempDir(PathBuf);

impl TempDir {
    fn new(cache: &Path, dir: &Path) -> Result<TempDir, JavaError> {
        static N: AtomicU64 = AtomicU64::new(0);
        let name = format!(
            "{}.tmp-{}-{}",
            dir.file_name().and_then(OsStr::to_str).unwrap_or("x"),
            std::process::id(),
            N.fetch_add(1, Ordering::Relaxed)
        );
        let p = cache.join(name);
        fs::create_dir(&p).map_err(|source| JavaError::Io {
            what: format!("cannot create {}", p.display()),
            source,
        })?;
        Ok(TempDir(p))
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

/// Java identifier rules, ASCII-strict at the start and letters or digits after: enough to turn
/// a file name that cannot be a class into a clear error instead of javac's.
fn is_java_identifier(s: &str) -> bool {
    let mut c = s.chars();
    c.next()
        .is_some_and(|f| f.is_alphabetic() || f == '_' || f == '$')
        && c.all(|x| x.is_alphanumeric() || x == '_' || x == '$')
        && s != "_"
}

/// The `package` a Java source declares, if any: the first token after comments and blank
/// space. (A source that declares one puts its class under that package.)
fn package(text: &str) -> Option<String> {
    let mut rest = text.trim_start_matches('\u{feff}');
    // Bounded: every turn consumes at least one comment.
    loop {
        rest = rest.trim_start();
        if let Some(r) = rest.strip_prefix("//") {
            rest = r.split_once('\n').map_or("", |(_, r)| r);
        } else if let Some(r) = rest.strip_prefix("/*") {
            rest = r.split_once("*/").map_or("", |(_, r)| r);
        } else {
            break;
        }
    }
    let r = rest.strip_prefix("package")?;
    if !r.starts_with(char::is_whitespace) {
        return None;
    }
    let (name, _) = r.split_once(';')?;
    let name: String = name.chars().filter(|c| !c.is_whitespace()).collect();
    (!name.is_empty()).then_some(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn packages_are_read_past_comments() {
        assert_eq!(package("class A {}"), None);
        assert_eq!(
            package("// x\n/* y */\n package  my.pkg ;\nclass A {}").as_deref(),
            Some("my.pkg")
        );
        assert_eq!(package("packagex;"), None);
        assert_eq!(package("/* never closed"), None);
    }

    #[test]
    fn class_names() {
        assert!(is_java_identifier("Clase"));
        assert!(is_java_identifier("Ñandú_2"));
        assert!(!is_java_identifier("my-strategy"));
        assert!(!is_java_identifier("2fast"));
        assert!(!is_java_identifier(""));
    }

    #[test]
    fn no_jdk_on_an_empty_path() {
        let empty = env::temp_dir();
        let e = Jdk::find_in(None, Some(empty.as_os_str())).unwrap_err();
        assert!(matches!(e, JavaError::NoJdk { missing: "javac" }), "{e}");
        assert!(matches!(
            Jdk::find_in(Some(OsStr::new("")), None),
            Err(JavaError::NoJdk { .. })
        ));
    }

    /// Two tools from one place: a JAVA_HOME that is not a JDK is refused (not silently
    /// replaced by PATH's), and on PATH the first directory that has both wins, even when an
    /// earlier one has only `java` (a JRE).
    #[test]
    fn javac_and_java_come_from_one_installation() {
        let root = env::temp_dir().join(format!("easyrobots-jdk-test-{}", std::process::id()));
        let (jre, jdk) = (root.join("jre/bin"), root.join("jdk/bin"));
        for (dir, tools) in [(&jre, &["java"][..]), (&jdk, &["java", "javac"][..])] {
            fs::create_dir_all(dir).unwrap();
            for t in tools {
                let p = dir.join(t);
                fs::write(&p, "#!/bin/sh\n").unwrap();
                use std::os::unix::fs::PermissionsExt;
                fs::set_permissions(&p, fs::Permissions::from_mode(0o755)).unwrap();
            }
        }
        let path = env::join_paths([&jre, &jdk]).unwrap();
        let found = Jdk::find_in(None, Some(&path)).unwrap();
        assert_eq!(
            (found.javac, found.java),
            (jdk.join("javac"), jdk.join("java"))
        );
        let e = Jdk::find_in(Some(root.join("jre").as_os_str()), Some(&path)).unwrap_err();
        assert!(matches!(e, JavaError::NotAJdk { .. }), "{e}");
        assert!(e.to_string().contains("is not a JDK"), "{e}");
        // Only a JRE on PATH: `javac` is what is missing.
        let only_jre = env::join_paths([&jre]).unwrap();
        let e = Jdk::find_in(None, Some(&only_jre)).unwrap_err();
        assert!(matches!(e, JavaError::NoJdk { missing: "javac" }), "{e}");
        let _ = fs::remove_dir_all(&root);
    }
}
