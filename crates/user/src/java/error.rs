//! Why a JavaStrategy could not be compiled or started, in the words its user needs.

use std::fmt;
use std::io;
use std::path::PathBuf;

/// Why a JavaStrategy could not be compiled or started.
#[derive(Debug, thiserror::Error)]
pub enum JavaError {
    /// No `javac` or no `java`: a JDK is needed.
    #[error(
        "a JavaStrategy needs a JDK, and `{missing}` was found neither in $JAVA_HOME/bin nor on \
         PATH; install a JDK (on Debian or Ubuntu: `sudo apt-get install default-jdk-headless`) \
         or set JAVA_HOME to one"
    )]
    NoJdk {
        /// The missing program: `javac` or `java`.
        missing: &'static str,
    },
    /// `JAVA_HOME` is set, but its `bin` has no `javac` and `java`: not a JDK. Refused rather
    /// than passed over for whatever PATH has, which the user did not ask for.
    #[error(
        "JAVA_HOME is {}, but {}/bin has no `javac` and `java`: it is not a JDK; set JAVA_HOME \
         to a JDK (one whose bin has both), or unset it to use the JDK on PATH",
        home.display(),
        home.display()
    )]
    NotAJdk {
        /// The `JAVA_HOME` given.
        home: PathBuf,
    },
    /// The source file cannot be read.
    #[error("cannot read the JavaStrategy's file {}: {source}", file.display())]
    Read {
        /// The file.
        file: PathBuf,
        /// Why.
        source: io::Error,
    },
    /// The file's name cannot be a Java class's: the class is named after the file.
    #[error("{}: {why}", file.display())]
    BadName {
        /// The file.
        file: PathBuf,
        /// What is wrong with its name.
        why: String,
    },
    /// `javac` refused the file.
    #[error("{}", CompileMessage(file, output))]
    Compile {
        /// The user's file.
        file: PathBuf,
        /// javac's errors, located.
        errors: Vec<JavacError>,
        /// Everything javac printed.
        output: String,
    },
    /// A program of the JDK or the cache directory failed outside of a compile error.
    #[error("{what}: {source}")]
    Io {
        /// What was being done.
        what: String,
        /// Why it failed.
        source: io::Error,
    },
    /// The JVM started but could not load or construct the class.
    #[error("behaviour {behaviour:?}: the JVM could not start class {class}: {message}")]
    Start {
        /// The behaviour's id.
        behaviour: String,
        /// The user's class.
        class: String,
        /// What the JVM said.
        message: String,
    },
    /// `build` was given a behaviour of another kind.
    #[error("behaviour {0:?} is not a JavaStrategy")]
    NotJava(String),
}

/// One `File.java:12: error: …` line of javac's output.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JavacError {
    /// The file, as javac names it.
    pub file: PathBuf,
    /// 1-based line.
    pub line: u32,
    /// The message after `error: `.
    pub message: String,
}

struct CompileMessage<'a>(&'a PathBuf, &'a String);

impl fmt::Display for CompileMessage<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "javac cannot compile the JavaStrategy's file {}:\n{}",
            self.0.display(),
            self.1.trim_end()
        )
    }
}

/// The located errors in javac's output: lines `<file>.java:<line>: error: <message>`.
pub fn javac_errors(output: &str) -> Vec<JavacError> {
    output
        .lines()
        .filter_map(|l| {
            let (head, message) = l.split_once(": error: ")?;
            let (file, line) = head.rsplit_once(':')?;
            if !file.ends_with(".java") {
                return None;
            }
            Some(JavacError {
                file: PathBuf::from(file),
                line: line.parse().ok()?,
                message: message.to_owned(),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn javac_errors_are_located() {
        let out = "/tmp/a b/Clase.java:12: error: ';' expected\n    int x = 1\n             ^\n\
                   /tmp/a b/Clase.java:3: warning: [removal] something\n\
                   error: invalid flag: -x\n1 error\n";
        assert_eq!(
            javac_errors(out),
            vec![JavacError {
                file: PathBuf::from("/tmp/a b/Clase.java"),
                line: 12,
                message: "';' expected".into()
            }]
        );
    }

    #[test]
    fn no_jdk_names_what_to_install() {
        let e = JavaError::NoJdk { missing: "javac" }.to_string();
        assert!(e.contains("`javac` was found neither"), "{e}");
        assert!(e.contains("apt-get install default-jdk-headless"), "{e}");
    }
}
