//! EasyRobots' network I/O: the vision wire formats, the receivers that read them off UDP,
//! the SSL-Vision sender, and the driver's wall-clock plant.
//!
//! Pure, with time passed in (no socket, thread or clock):
//! - [`ssl`]: SSL-Vision `SSL_WrapperPacket` (protobuf), the primary network vision input, and
//!   the merge of several cameras' frames; [`ssl::server`] sends them (`sim --vision-out`).
//! - [`doraemon`]: Doraemon's ASCII datagrams, with the grammar docs/protocols.md defines.
//! - [`clock`]: a sender's clock mapped onto ours.
//! - [`feed`]: one datagram to measurements of entities on our clock, with counters.
//! - [`check`]: the decoders' promises as checks, shared by the fuzz targets and the tests.
//!
//! At the edge: [`net`], one receiver thread per network sensor, from a socket to a closure;
//! [`ssl::server`], the sender of `sim --vision-out`; [`realtime`], the driver's plant on the
//! wall clock; [`actuate`], the slots between the driver's sink and each controller's thread;
//! [`grsim`], the controller that drives an SSL simulator (grSim or the SSL simulation
//! protocol) over UDP; [`nxt`], the NXTController's thread and the NXT communication server (TCP in, serial out).
#![deny(missing_docs)]

pub mod actuate;
pub mod check;
pub mod clock;
pub mod doraemon;
pub mod feed;
pub mod grsim;
pub mod net;
pub mod nxt;
pub mod realtime;
pub mod ssl;

#[cfg(test)]
mod proto_text;

pub use easyrobots_runtime::driver::SourceCounts;
pub use net::{spawn, Delivery, LocalClock, Receiver};
pub use realtime::{Listener, RealTime};
