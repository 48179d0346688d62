//! EasyRobots' network I/O. For now only the pure decoders of the vision wire formats: each
//! works on one datagram's bytes and returns checked detections in metres and radians, or a
//! typed error; none opens a socket, starts a thread or reads a clock. The receivers that feed
//! them from UDP, and map the sender's clock onto ours, come with the real-time driver.
//!
//! - [`ssl`]: SSL-Vision `SSL_WrapperPacket` (protobuf), the primary network vision input, and
//!   the merge of several cameras' frames.
//! - [`doraemon`]: Doraemon's ASCII datagrams, with the grammar docs/protocols.md defines.
#![deny(missing_docs)]

pub mod doraemon;
pub mod realtime;
pub mod ssl;

pub use realtime::RealTime;
