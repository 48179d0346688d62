//! Sub-loader for `<physicalController>`: how wheel speeds leave the program.

use std::time::Duration;

use easyrobots_core::model::{ControllerKind, GrSimProtocol};
use easyrobots_core::text::{closest, list};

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

pub(super) fn grsim_controller(r: &mut Reader, cx: &mut Cx) -> Option<Decl> {
    let address = match r.text_opt("address") {
        None => Some("127.0.0.1".to_owned()),
        Some(v) if is_host(v.value.trim()) => Some(v.value.trim().to_owned()),
        Some(v) => {
            cx.error(
                v.span.clone(),
                format!("invalid `address`: `{}`", v.value),
                "not an IP address or host name",
            )
            .help = Some(
                "write the simulator's address, such as `127.0.0.1` (the default), or its host name"
                    .into(),
            );
            None
        }
    };
    let port = match r.text_opt("port") {
        None => Some(None),
        Some(v) => match v.value.trim().parse::<u64>() {
            Ok(p @ 1..=65535) => Some(Some(p as u16)),
            _ => {
                cx.error(
                    v.span.clone(),
                    format!("invalid `port`: `{}`", v.value.trim()),
                    "not a port number",
                )
                .help = Some("a port is a whole number from 1 to 65535; leave it out for the protocol's default (grsim: 20011; simulation: 10301 blue, 10302 yellow)".into());
                None
            }
        },
    };
    let protocol = keyword(
        r,
        cx,
        "protocol",
        &[
            ("grsim", GrSimProtocol::GrSim),
            ("simulation", GrSimProtocol::Simulation),
        ],
        Some(GrSimProtocol::GrSim),
    );
    Some(Decl::Controller(ControllerKind::GrSim {
        address: address?,
        port: port?,
        protocol: protocol?,
    }))
}

/// An attribute that is one of a few words (any case), with `default` when absent (`None`:
/// required). An unknown word is an error naming the closest.
pub(super) fn keyword<T: Copy>(
    r: &mut Reader,
    cx: &mut Cx,
    name: &'static str,
    words: &[(&'static str, T)],
    default: Option<T>,
) -> Option<T> {
    let v = match (r.text_opt(name), default) {
        (None, Some(d)) => return Some(d),
        (None, None) => return r.text(cx, name).and(None),
        (Some(v), _) => v,
    };
    let given = v.value.trim();
    if let Some((_, t)) = words.iter().find(|(w, _)| w.eq_ignore_ascii_case(given)) {
        return Some(*t);
    }
    let known = words.iter().map(|(w, _)| *w);
    let list = list(known.clone().map(|w| format!("`{w}`")), 8);
    cx.error(
        v.span.clone(),
        format!("unknown `{name}`: `{given}`"),
        format!("not one of {list}"),
    )
    .help = Some(match closest(given, known) {
        Some(s) => format!("did you mean `{s}`?"),
        None => format!("`{name}` is one of {list}"),
    });
    None
}
