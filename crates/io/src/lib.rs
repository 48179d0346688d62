//! EasyRobots' network I/O. The decoders of the vision wire formats are pure: each works on
//! one datagram's bytes and returns checked detections in metres and radians, or a typed
//! error; none opens a socket, starts a thread or reads a clock. The receivers that feed them
//! from UDP, and map the sender's clock onto ours, come with the real-time driver.
//!
//! - [`ssl`]: SSL-Vision `SSL_WrapperPacket` (protobuf), the primary network vision input, and
//!   the merge of several cameras' frames; [`ssl::server`] sends them (`sim --vision-out`).
//! - [`doraemon`]: Doraemon's ASCII datagrams, with the grammar docs/protocols.md defines.
//! - [`check`]: the decoders' promises as checks, shared by the fuzz targets and the tests.
#![deny(missing_docs)]

pub mod check;
pub mod doraemon;
pub mod ssl;
