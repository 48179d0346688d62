//! Doraemon (J. Baltes' global vision): ASCII datagrams to checked positions in metres.
//!
//! No public copy of Doraemon's exact grammar exists, so docs/protocols.md defines the one we
//! accept, from the system's published descriptions: a header line (number of objects, frame
//! number, time since the last frame), the camera's position, and one line per object (name,
//! found flag, x y z in mm, orientation in rad, velocity in mm/s). [`parse`] is lenient where
//! leniency cannot change a value (any run of spaces or tabs, LF or CRLF, blank lines, trailing
//! tokens after the known fields, optional trailing fields) and strict where it could (a count
//! that disagrees with the object lines, a flag it cannot read, a number that is not one).

use std::collections::HashMap;
use thiserror::Error;

/// Longest datagram accepted: the largest UDP payload over IPv4.
pub const MAX_DATAGRAM_BYTES: usize = 65_507;
/// Largest |x|, |y| or |z| accepted, in metres (as for SSL-Vision: far beyond any field).
pub const MAX_COORDINATE_M: f64 = 100.0;
/// Largest |orientation| accepted, in radians: one full turn either way.
pub const MAX_ORIENTATION_RAD: f64 = std::f64::consts::TAU;
/// Largest |vx| or |vy| accepted, in metres per second.
pub const MAX_SPEED_M_S: f64 = 100.0;
/// Largest time since the last frame accepted, in seconds.
pub const MAX_SINCE_LAST_S: f64 = 3600.0;

/// Why a datagram was refused. Lines are counted from 1 within the datagram.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DoraemonError {
    /// Longer than any UDP datagram.
    #[error("datagram of {len} bytes is longer than the {max}-byte limit")]
    Oversized {
        /// The datagram's length in bytes.
        len: usize,
        /// [`MAX_DATAGRAM_BYTES`].
        max: usize,
    },
    /// A byte that is neither printable ASCII nor a space, tab, CR or LF.
    #[error("line {line}: byte 0x{byte:02x} is not printable ASCII")]
    InvalidByte {
        /// Where.
        line: usize,
        /// The byte.
        byte: u8,
    },
    /// Nothing but blank lines.
    #[error("the datagram is empty (no header line)")]
    Empty,
    /// The datagram ends before a required line.
    #[error("the datagram ends before its {what} line")]
    MissingLine {
        /// `camera`.
        what: &'static str,
    },
    /// A line ends before a required field.
    #[error("line {line}: {what} is missing")]
    MissingField {
        /// Where.
        line: usize,
        /// The field, as docs/protocols.md names it.
        what: &'static str,
    },
    /// A token that should be a number and is not one.
    #[error("line {line}: {what} `{token}` is not a number")]
    BadNumber {
        /// Where.
        line: usize,
        /// The field.
        what: &'static str,
        /// The token as sent.
        token: String,
    },
    /// A number that is NaN, infinite or outside what the field can be.
    #[error("line {line}: {what} = {value}{unit} is outside [{min}, {max}]{unit}")]
    OutOfRange {
        /// Where.
        line: usize,
        /// The field.
        what: &'static str,
        /// The value as sent, in the wire's unit.
        value: f64,
        /// Smallest accepted value, in the wire's unit.
        min: f64,
        /// Largest accepted value, in the wire's unit.
        max: f64,
        /// The wire's unit with a leading space (` mm`, ` rad`, ` s`, ` mm/s`).
        unit: &'static str,
    },
    /// A found flag that is none of the accepted spellings.
    #[error(
        "line {line}: found flag `{token}` is not one of 1, 0, found, lost, true, false, yes, no"
    )]
    BadFlag {
        /// Where.
        line: usize,
        /// The token as sent.
        token: String,
    },
    /// The header's object count disagrees with the object lines (often: a truncated datagram).
    #[error("the header announces {declared} object(s) but {found} object line(s) follow")]
    CountMismatch {
        /// The header's count.
        declared: u64,
        /// Object lines present.
        found: u64,
    },
    /// Two object lines with one name.
    #[error("line {line}: object `{name}` already appeared on line {first}")]
    DuplicateName {
        /// Where the second one is.
        line: usize,
        /// The name.
        name: String,
        /// Where the first one is.
        first: usize,
    },
}

/// One decoded datagram.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Doraemon's frame counter.
    pub frame_number: u64,
    /// Seconds since the previous frame, when the header gives it.
    pub since_last_s: Option<f64>,
    /// The camera's position, metres.
    pub camera: Point3,
    /// The objects, in the order sent.
    pub objects: Vec<Object>,
}

/// A position in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point3 {
    /// Metres.
    pub x_m: f64,
    /// Metres.
    pub y_m: f64,
    /// Metres.
    pub z_m: f64,
}

/// One object line.
#[derive(Debug, Clone, PartialEq)]
pub struct Object {
    /// Its name as sent.
    pub name: String,
    /// Where it was, if the frame found it.
    pub seen: Option<Seen>,
}

/// A found object's state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Seen {
    /// Its position, metres.
    pub position: Point3,
    /// Counter-clockwise from +x, radians, as sent.
    pub orientation_rad: f64,
    /// `(vx, vy)` in metres per second, when the line gives it.
    pub velocity_m_s: Option<(f64, f64)>,
}

/// Parses one Doraemon datagram.
pub fn parse(bytes: &[u8]) -> Result<Frame, DoraemonError> {
    if bytes.len() > MAX_DATAGRAM_BYTES {
        return Err(DoraemonError::Oversized {
            len: bytes.len(),
            max: MAX_DATAGRAM_BYTES,
        });
    }
    // Numbered lines with their tokens; blank ones dropped. LF ends a line; a CR is whitespace.
    let mut lines = Vec::new();
    for (i, line) in bytes.split(|&b| b == b'\n').enumerate() {
        let n = i + 1;
        if let Some(&byte) = line
            .iter()
            .find(|&&b| !(b.is_ascii_graphic() || b" \t\r".contains(&b)))
        {
            return Err(DoraemonError::InvalidByte { line: n, byte });
        }
        // Checked above: printable ASCII and whitespace only, so this is valid UTF-8.
        let text = std::str::from_utf8(line).unwrap_or_default();
        let tokens: Vec<&str> = text.split_ascii_whitespace().collect();
        if !tokens.is_empty() {
            lines.push(Line { n, tokens, next: 0 });
        }
    }
    let mut lines = lines.into_iter();

    let mut header = lines.next().ok_or(DoraemonError::Empty)?;
    let declared = header.integer("object count")?;
    let frame_number = header.integer("frame number")?;
    let since_last_s = header.optional_number("time since last frame", SECONDS)?;

    let mut camera = lines
        .next()
        .ok_or(DoraemonError::MissingLine { what: "camera" })?;
    let camera = camera.point("camera")?;

    let mut objects = Vec::new();
    let mut first_line: HashMap<String, usize> = HashMap::new();
    for mut line in lines {
        let name = line.token("object name")?.to_owned();
        if let Some(&first) = first_line.get(&name) {
            return Err(DoraemonError::DuplicateName {
                line: line.n,
                name,
                first,
            });
        }
        first_line.insert(name.clone(), line.n);
        let flag = line.token("found flag")?;
        let found = match flag.to_ascii_lowercase().as_str() {
            "1" | "found" | "true" | "yes" => true,
            "0" | "lost" | "notfound" | "false" | "no" => false,
            _ => {
                return Err(DoraemonError::BadFlag {
                    line: line.n,
                    token: flag.to_owned(),
                })
            }
        };
        // A lost object's remaining tokens, if any, are stale values: ignored unread.
        let seen = if found {
            let position = line.point("object")?;
            let orientation_rad = line.number("orientation", RAD)?;
            let velocity_m_s = match line.optional_number("vx", MM_S)? {
                None => None,
                Some(vx) => Some((vx, line.number("vy", MM_S)?)),
            };
            Some(Seen {
                position,
                orientation_rad,
                velocity_m_s,
            })
        } else {
            None
        };
        objects.push(Object { name, seen });
    }
    if objects.len() as u64 != declared {
        return Err(DoraemonError::CountMismatch {
            declared,
            found: objects.len() as u64,
        });
    }
    Ok(Frame {
        frame_number,
        since_last_s,
        camera,
        objects,
    })
}

/// A wire unit: the accepted range in it, and the divisor to ours.
#[derive(Clone, Copy)]
struct Unit {
    min: f64,
    max: f64,
    per: f64,
    name: &'static str,
}

const MM: Unit = Unit {
    min: -MAX_COORDINATE_M * 1000.0,
    max: MAX_COORDINATE_M * 1000.0,
    per: 1000.0,
    name: " mm",
};
const MM_S: Unit = Unit {
    min: -MAX_SPEED_M_S * 1000.0,
    max: MAX_SPEED_M_S * 1000.0,
    per: 1000.0,
    name: " mm/s",
};
const RAD: Unit = Unit {
    min: -MAX_ORIENTATION_RAD,
    max: MAX_ORIENTATION_RAD,
    per: 1.0,
    name: " rad",
};
const SECONDS: Unit = Unit {
    min: 0.0,
    max: MAX_SINCE_LAST_S,
    per: 1.0,
    name: " s",
};

/// One non-blank line's tokens, read left to right.
struct Line<'a> {
    n: usize,
    tokens: Vec<&'a str>,
    next: usize,
}

impl<'a> Line<'a> {
    fn token(&mut self, what: &'static str) -> Result<&'a str, DoraemonError> {
        self.optional_token()
            .ok_or(DoraemonError::MissingField { line: self.n, what })
    }

    fn optional_token(&mut self) -> Option<&'a str> {
        let t = self.tokens.get(self.next).copied();
        self.next += 1;
        t
    }

    fn integer(&mut self, what: &'static str) -> Result<u64, DoraemonError> {
        let token = self.token(what)?;
        token.parse().map_err(|_| DoraemonError::BadNumber {
            line: self.n,
            what,
            token: token.to_owned(),
        })
    }

    /// A finite number within the unit's range, in our unit.
    fn number(&mut self, what: &'static str, unit: Unit) -> Result<f64, DoraemonError> {
        let token = self.token(what)?;
        self.checked(token, what, unit)
    }

    fn optional_number(
        &mut self,
        what: &'static str,
        unit: Unit,
    ) -> Result<Option<f64>, DoraemonError> {
        match self.optional_token() {
            None => Ok(None),
            Some(token) => self.checked(token, what, unit).map(Some),
        }
    }

    fn checked(&self, token: &str, what: &'static str, unit: Unit) -> Result<f64, DoraemonError> {
        let value: f64 = token.parse().map_err(|_| DoraemonError::BadNumber {
            line: self.n,
            what,
            token: token.to_owned(),
        })?;
        // Rust's parser accepts "NaN" and "inf": neither is finite.
        if !value.is_finite() || !(unit.min..=unit.max).contains(&value) {
            return Err(DoraemonError::OutOfRange {
                line: self.n,
                what,
                value,
                min: unit.min,
                max: unit.max,
                unit: unit.name,
            });
        }
        Ok(value / unit.per)
    }

    /// `x y z` in millimetres, to metres.
    fn point(&mut self, of: &'static str) -> Result<Point3, DoraemonError> {
        let names = match of {
            "camera" => ["camera x", "camera y", "camera z"],
            _ => ["x", "y", "z"],
        };
        Ok(Point3 {
            x_m: self.number(names[0], MM)?,
            y_m: self.number(names[1], MM)?,
            z_m: self.number(names[2], MM)?,
        })
    }
}

#[cfg(test)]
mod tests;
