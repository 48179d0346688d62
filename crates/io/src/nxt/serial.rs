//! A brick's serial device: opened non-blocking in raw mode, written with a deadline.

use nix::sys::termios::{self, SetArg};
use std::fs::File;
use std::io::{self, Write};
use std::os::unix::fs::OpenOptionsExt;
use std::path::Path;
use std::time::{Duration, Instant};

/// How long one write may wait for a full device buffer before the device counts as gone.
pub const WRITE_TIMEOUT: Duration = Duration::from_millis(200);

/// Opens `path` for writing and sets it to raw mode (no echo, no line editing, no `\n` →
/// `\r\n` on output: the telegrams are binary). Non-blocking, so a device that stops reading
/// cannot hang its thread ([`write_all`] waits at most [`WRITE_TIMEOUT`]). `O_NOCTTY`: the
/// device never becomes the bridge's controlling terminal. A path that is not a terminal (a
/// FIFO or a file, for a dry run) is used as it is.
pub fn open(path: &Path) -> io::Result<File> {
    let file = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .custom_flags(nix::libc::O_NOCTTY | nix::libc::O_NONBLOCK)
        .open(path)?;
    match termios::tcgetattr(&file) {
        Ok(mut t) => {
            termios::cfmakeraw(&mut t);
            termios::tcsetattr(&file, SetArg::TCSANOW, &t).map_err(io::Error::from)?;
        }
        Err(nix::errno::Errno::ENOTTY) => {}
        Err(e) => return Err(e.into()),
    }
    Ok(file)
}

/// Writes all of `data` within [`WRITE_TIMEOUT`]; a device whose buffer stays full that long
/// is an error ("timed out"), like one that fails.
pub fn write_all(file: &mut File, mut data: &[u8]) -> io::Result<()> {
    let deadline = Instant::now() + WRITE_TIMEOUT;
    while !data.is_empty() {
        match file.write(data) {
            Ok(0) => return Err(io::ErrorKind::WriteZero.into()),
            Ok(n) => data = &data[n..],
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) if e.kind() == io::ErrorKind::WouldBlock => {
                if Instant::now() >= deadline {
                    return Err(io::Error::new(
                        io::ErrorKind::TimedOut,
                        "the device took nothing for 200 ms",
                    ));
                }
                std::thread::sleep(Duration::from_millis(2));
            }
            Err(e) => return Err(e),
        }
    }
    Ok(())
}
