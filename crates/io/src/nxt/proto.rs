//! The NXT bridge protocol (docs/protocols.md, "NXT communication server"): a hello, then
//! length-prefixed frames, little-endian, over TCP. Pure: a [`Decoder`] over a growing buffer
//! turns whatever bytes arrived, cut anywhere, into [`Event`]s; [`Frame::encode`] writes one.

use easyrobots_core::model::MacAddress;
use thiserror::Error;

/// The hello's first four bytes.
pub const MAGIC: [u8; 4] = *b"ERNX";
/// The protocol version this build speaks.
pub const VERSION: u16 = 1;
/// Bytes in a hello: magic, version (u16), reserved (u16, zero).
pub const HELLO_BYTES: usize = 8;
/// Bytes in a frame's length prefix (u16).
pub const HEADER_BYTES: usize = 2;
/// Largest frame body (after the length prefix) a peer accepts.
pub const MAX_FRAME_BYTES: usize = 1024;
/// Most robots in one speeds frame.
pub const MAX_ROBOTS: usize = 16;
/// Most wheel speeds per robot.
pub const MAX_WHEELS: usize = 4;
/// Longest error message, in bytes of UTF-8 (longer ones are cut at a character boundary).
pub const MAX_MESSAGE_BYTES: usize = 512;

/// Frame kinds: the body's first byte.
const KIND_SPEEDS: u8 = 1;
const KIND_ERROR: u8 = 2;
/// A speeds body before its robots: kind, seq (u32), time (u64), count (u8).
const SPEEDS_HEAD: usize = 1 + 4 + 8 + 1;

/// The hello each side sends first.
pub fn hello() -> [u8; HELLO_BYTES] {
    let v = VERSION.to_le_bytes();
    [MAGIC[0], MAGIC[1], MAGIC[2], MAGIC[3], v[0], v[1], 0, 0]
}

/// One robot's wheel speeds in a speeds frame.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotSpeeds {
    /// The brick's Bluetooth address.
    pub mac: MacAddress,
    /// Wheel speeds, rad/s, the robot's wheel order (finite, at most [`MAX_WHEELS`]).
    pub wheels: Vec<f32>,
}

/// A frame after the hello.
#[derive(Debug, Clone, PartialEq)]
pub enum Frame {
    /// Client → bridge: the latest wheel speeds of some robots.
    Speeds {
        /// Counts the client's frames on this connection, from 0, wrapping.
        seq: u32,
        /// The client's clock when it sent the frame, µs.
        time_us: u64,
        /// At most [`MAX_ROBOTS`].
        robots: Vec<RobotSpeeds>,
    },
    /// Either way: why the sender is about to close the connection.
    Error(String),
}

/// What a [`Decoder`] yields.
#[derive(Debug, Clone, PartialEq)]
pub enum Event {
    /// The peer's hello, with the version it speaks (perhaps not ours: the caller decides).
    Hello(u16),
    /// A frame.
    Frame(Frame),
}

/// Why bytes are not the protocol. After one, the connection cannot be trusted.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ProtoError {
    /// The first bytes are not the hello's magic: they are given up to the first wrong one.
    #[error("not an NXT bridge peer (it began with {})", hex(.0))]
    NotOurs(Vec<u8>),
    /// A frame's length is zero or over the limit.
    #[error("a frame of {0} bytes (1 to {MAX_FRAME_BYTES} allowed)")]
    Length(usize),
    /// An unknown frame kind.
    #[error("unknown frame kind {0}")]
    Kind(u8),
    /// A frame's body does not match its declared contents.
    #[error("a {kind} frame of {len} bytes does not hold what it declares")]
    Size {
        /// "speeds" or "error".
        kind: &'static str,
        /// The body's length.
        len: usize,
    },
    /// Too many robots in a speeds frame.
    #[error("{0} robots in one frame (at most {MAX_ROBOTS})")]
    Robots(usize),
    /// Too many wheels for a robot.
    #[error("{wheels} wheel speeds for {mac} (at most {MAX_WHEELS})")]
    Wheels {
        /// The robot.
        mac: MacAddress,
        /// Its wheel count.
        wheels: usize,
    },
    /// A speed that is NaN or infinite.
    #[error("wheel {wheel} of {mac} has speed {value}")]
    NotFinite {
        /// The robot.
        mac: MacAddress,
        /// 1-based wheel number.
        wheel: usize,
        /// The value.
        value: f32,
    },
    /// An error frame whose text is not UTF-8.
    #[error("an error frame whose message is not UTF-8")]
    Utf8,
}

fn hex(b: &[u8]) -> String {
    let parts: Vec<String> = b.iter().map(|x| format!("{x:02x}")).collect();
    parts.join(" ")
}

impl Frame {
    /// Appends the frame, length prefix included, to `out`. A speeds frame beyond the limits
    /// is the caller's bug: robots past [`MAX_ROBOTS`] and wheels past [`MAX_WHEELS`] are left
    /// out, and an error message is cut to [`MAX_MESSAGE_BYTES`], so what is written always
    /// parses.
    pub fn encode(&self, out: &mut Vec<u8>) {
        let start = out.len();
        out.extend_from_slice(&[0, 0]);
        match self {
            Frame::Speeds {
                seq,
                time_us,
                robots,
            } => {
                out.push(KIND_SPEEDS);
                out.extend_from_slice(&seq.to_le_bytes());
                out.extend_from_slice(&time_us.to_le_bytes());
                let robots = &robots[..robots.len().min(MAX_ROBOTS)];
                out.push(robots.len() as u8);
                for r in robots {
                    out.extend_from_slice(&r.mac.0);
                    let wheels = &r.wheels[..r.wheels.len().min(MAX_WHEELS)];
                    out.push(wheels.len() as u8);
                    for w in wheels {
                        out.extend_from_slice(&w.to_le_bytes());
                    }
                }
            }
            Frame::Error(message) => {
                out.push(KIND_ERROR);
                let mut end = message.len().min(MAX_MESSAGE_BYTES);
                while !message.is_char_boundary(end) {
                    end -= 1;
                }
                out.extend_from_slice(&message.as_bytes()[..end]);
            }
        }
        let len = (out.len() - start - HEADER_BYTES) as u16;
        out[start..start + 2].copy_from_slice(&len.to_le_bytes());
    }

    /// Parses one frame body (without its length prefix).
    pub fn parse_body(body: &[u8]) -> Result<Frame, ProtoError> {
        let len = body.len();
        match body.first() {
            None => Err(ProtoError::Length(0)),
            Some(&KIND_SPEEDS) => {
                let size = || ProtoError::Size {
                    kind: "speeds",
                    len,
                };
                if len < SPEEDS_HEAD {
                    return Err(size());
                }
                let seq = u32::from_le_bytes(body[1..5].try_into().expect("4 bytes"));
                let time_us = u64::from_le_bytes(body[5..13].try_into().expect("8 bytes"));
                let count = usize::from(body[13]);
                if count > MAX_ROBOTS {
                    return Err(ProtoError::Robots(count));
                }
                let mut rest = &body[SPEEDS_HEAD..];
                let mut robots = Vec::with_capacity(count);
                for _ in 0..count {
                    if rest.len() < 7 {
                        return Err(size());
                    }
                    let mac = MacAddress(rest[..6].try_into().expect("6 bytes"));
                    let wheels = usize::from(rest[6]);
                    if wheels > MAX_WHEELS {
                        return Err(ProtoError::Wheels { mac, wheels });
                    }
                    rest = &rest[7..];
                    if rest.len() < 4 * wheels {
                        return Err(size());
                    }
                    let mut speeds = Vec::with_capacity(wheels);
                    for (i, c) in rest[..4 * wheels].chunks_exact(4).enumerate() {
                        let value = f32::from_le_bytes(c.try_into().expect("4 bytes"));
                        if !value.is_finite() {
                            return Err(ProtoError::NotFinite {
                                mac,
                                wheel: i + 1,
                                value,
                            });
                        }
                        speeds.push(value);
                    }
                    rest = &rest[4 * wheels..];
                    robots.push(RobotSpeeds {
                        mac,
                        wheels: speeds,
                    });
                }
                if !rest.is_empty() {
                    return Err(size());
                }
                Ok(Frame::Speeds {
                    seq,
                    time_us,
                    robots,
                })
            }
            Some(&KIND_ERROR) => {
                if len - 1 > MAX_MESSAGE_BYTES {
                    return Err(ProtoError::Size { kind: "error", len });
                }
                std::str::from_utf8(&body[1..])
                    .map(|s| Frame::Error(s.to_owned()))
                    .map_err(|_| ProtoError::Utf8)
            }
            Some(&k) => Err(ProtoError::Kind(k)),
        }
    }
}

/// Bytes in, events out: the hello first, then frames, whatever the reads' sizes. Holds at
/// most one incomplete frame beyond what the caller last pushed, so its memory is bounded by
/// the caller's read size plus [`MAX_FRAME_BYTES`].
#[derive(Debug, Default)]
pub struct Decoder {
    buf: Vec<u8>,
    /// Consumed bytes at the front of `buf`, dropped on the next push.
    start: usize,
    hello: bool,
}

impl Decoder {
    /// A decoder that expects a hello first.
    pub fn new() -> Decoder {
        Decoder::default()
    }

    /// Appends bytes read from the peer.
    pub fn push(&mut self, data: &[u8]) {
        if self.start > 0 {
            self.buf.drain(..self.start);
            self.start = 0;
        }
        self.buf.extend_from_slice(data);
    }

    /// The next complete event, `None` when more bytes are needed. After an error the stream
    /// is not ours to read further: the caller closes it.
    pub fn next_event(&mut self) -> Result<Option<Event>, ProtoError> {
        let buf = &self.buf[self.start..];
        if !self.hello {
            // The magic is checked byte by byte as it comes, so a stranger is refused at its
            // first wrong byte (and the error is the same however the bytes were cut).
            let n = buf.len().min(MAGIC.len());
            if let Some(i) = (0..n).find(|&i| buf[i] != MAGIC[i]) {
                return Err(ProtoError::NotOurs(buf[..=i].to_vec()));
            }
            if buf.len() < HELLO_BYTES {
                return Ok(None);
            }
            let version = u16::from_le_bytes([buf[4], buf[5]]);
            self.hello = true;
            self.start += HELLO_BYTES;
            return Ok(Some(Event::Hello(version)));
        }
        if buf.len() < HEADER_BYTES {
            return Ok(None);
        }
        let len = usize::from(u16::from_le_bytes([buf[0], buf[1]]));
        if len == 0 || len > MAX_FRAME_BYTES {
            return Err(ProtoError::Length(len));
        }
        if buf.len() < HEADER_BYTES + len {
            return Ok(None);
        }
        let frame = Frame::parse_body(&buf[HEADER_BYTES..HEADER_BYTES + len])?;
        self.start += HEADER_BYTES + len;
        Ok(Some(Event::Frame(frame)))
    }

    /// Bytes held and not yet consumed.
    pub fn pending(&self) -> usize {
        self.buf.len() - self.start
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_encoded_speeds_frame_has_the_documented_layout() {
        let mut out = Vec::new();
        Frame::Speeds {
            seq: 0x0102_0304,
            time_us: 5,
            robots: vec![RobotSpeeds {
                mac: MacAddress([0, 0x16, 0x53, 1, 0x4e, 0x3b]),
                wheels: vec![1.0, -2.5],
            }],
        }
        .encode(&mut out);
        let mut want = vec![29, 0, 1, 4, 3, 2, 1, 5, 0, 0, 0, 0, 0, 0, 0, 1];
        want.extend_from_slice(&[0, 0x16, 0x53, 1, 0x4e, 0x3b, 2]);
        want.extend_from_slice(&[0x00, 0x00, 0x80, 0x3f]); // 1.0f32
        want.extend_from_slice(&[0x00, 0x00, 0x20, 0xc0]); // -2.5f32
        assert_eq!(out, want);
    }
}
