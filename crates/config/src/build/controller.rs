//! Sub-loader for `<physicalController>`: how wheel speeds leave the program.

use std::time::Duration;

use easyrobots_core::model::ControllerKind;

use super::Decl;
use crate::reader::{Cx, Reader};
use crate::values::{is_host, Bound};

pub(super) fn nxt_controller(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let host = r.text(cx, "ipServer");
    if let Some(h) = host {
        if !is_host(h.value.trim()) {
            cx.error(
                h.span.clone(),
                format!("invalid `ipServer`: `{}`", h.value),
                "not an IP address or host name",
            )
            .help = Some(
                "write an address such as `127.0.0.1` or a host name such as `comm-server.local`"
                    .into(),
            );
        }
    }
    let port = r.number(cx, "portServer", Bound::FINITE);
    let port = port.and_then(|p| {
        if p.fract() == 0.0 && (1.0..=65535.0).contains(&p) {
            Some(p as u16)
        } else {
            let v = r.text_opt("portServer").expect("just read");
            cx.error(
                v.span.clone(),
                format!("invalid `portServer`: `{}`", v.value.trim()),
                "not a port number",
            )
            .help = Some("a port is a whole number from 1 to 65535".into());
            None
        }
    });
    let period = r.duration_or(cx, "period", NXT_DEFAULT_PERIOD, true);
    let host = host.filter(|h| is_host(h.value.trim()))?;
    Some(Decl::Controller(ControllerKind::Nxt {
        host: host.value.trim().to_owned(),
        port: port?,
        period: period?,
    }))
}

/// How often an `NXTController` sends wheel speeds when its `period` is not given: 20 Hz,
/// about what a Bluetooth link to a few bricks sustains.
pub(crate) const NXT_DEFAULT_PERIOD: Duration = Duration::from_millis(50);
