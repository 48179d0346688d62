//! What a request must be before any route sees it: for this server (Host), from no web page
//! but its own (Origin), and with a body of bounded size that arrives in bounded time.
//!
//! A loopback API without a token is reachable by every page in the user's browser: a form
//! or `fetch` to `http://127.0.0.1:8080/api/stop` needs no permission, and a DNS name that a
//! page's author rebinds to 127.0.0.1 makes the page same-origin with us in the browser's
//! eyes. Browsers always say who is asking: the `Host` they meant and, on anything but a
//! plain navigation, the page's `Origin`. So a Host that is not a loopback name nor our own
//! address is refused (rebinding), and so is an Origin other than the one the Host makes (a
//! foreign page); requests without an Origin (curl, scripts) are not from a page.

use std::net::{IpAddr, SocketAddr};
use std::pin::Pin;
use std::sync::Arc;

use axum::body::{Body, HttpBody};
use axum::extract::{Request, State};
use axum::http::{header, HeaderMap, Method, StatusCode, Version};
use axum::middleware::Next;
use axum::response::Response;

use crate::conn::Slot;
use crate::routes::{error, Shared};

/// A host and its port, as in a `Host` header or an origin; the host lowercased, IPv6
/// without its brackets.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Authority {
    pub(crate) host: String,
    pub(crate) port: Option<u16>,
}

/// `host`, `host:port`, `[v6]` or `[v6]:port`; `None` for anything else.
pub(crate) fn authority(text: &str) -> Option<Authority> {
    let (host, port) = if let Some(rest) = text.strip_prefix('[') {
        let (v6, after) = rest.split_once(']')?;
        v6.parse::<std::net::Ipv6Addr>().ok()?;
        match after {
            "" => (v6, None),
            p => (v6, Some(p.strip_prefix(':')?)),
        }
    } else {
        match text.rsplit_once(':') {
            Some((h, p)) => (h, Some(p)),
            None => (text, None),
        }
    };
    let port = match port {
        Some(p) => Some(p.parse::<u16>().ok()?),
        None => None,
    };
    let ok = |c: char| c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | ':' | '_');
    if host.is_empty() || !host.chars().all(ok) {
        return None;
    }
    Some(Authority {
        host: host.to_ascii_lowercase(),
        port,
    })
}

/// `localhost`, 127.0.0.0/8 or ::1: names that only ever mean this machine.
fn loopback(host: &str) -> bool {
    host == "localhost" || host.parse::<IpAddr>().is_ok_and(|ip| ip.is_loopback())
}

/// Whether `host` names this server: a loopback name (any port), the address the connection
/// came in on or the one we listen on (that port), or one of the extra `names` (any port).
pub(crate) fn host_allowed(
    host: &Authority,
    local: SocketAddr,
    listen: SocketAddr,
    names: &[String],
) -> bool {
    if loopback(&host.host) || names.iter().any(|n| n.eq_ignore_ascii_case(&host.host)) {
        return true;
    }
    let Ok(ip) = host.host.parse::<IpAddr>() else {
        return false;
    };
    // Without a port the browser meant 80. An IPv4 client of a dual-stack listener arrives at
    // [::ffff:a.b.c.d]: the same address.
    let canonical = |a: SocketAddr| (a.ip().to_canonical(), a.port());
    let at = (ip.to_canonical(), host.port.unwrap_or(80));
    at == canonical(local) || at == canonical(listen)
}

/// Whether `origin` (the header's text) is the page origin that `host` makes: `http://` or
/// `https://` (a TLS proxy in front) and the same host and port. `null` (a sandboxed or
/// local page) is never ours.
pub(crate) fn own_origin(origin: &str, host: &Authority) -> bool {
    let (scheme, rest) = match origin.split_once("://") {
        Some(("http", rest)) => (80, rest),
        Some(("https", rest)) => (443, rest),
        _ => return false,
    };
    let Some(o) = authority(rest) else {
        return false;
    };
    o.host == host.host && o.port.unwrap_or(scheme) == host.port.unwrap_or(scheme)
}

/// Refuses a request for another host (DNS rebinding) and one from a foreign page: on every
/// `/api/` route and every request that is not a GET or HEAD. The dashboard's page and
/// assets hold no data, so other pages may still link to them.
pub(crate) async fn origin(State(s): State<Arc<Shared>>, req: Request, next: Next) -> Response {
    let forbidden =
        |message: &str, help: &str| error(StatusCode::FORBIDDEN, "forbidden", message, Some(help));
    let local = req
        .extensions()
        .get::<Arc<Slot>>()
        .map_or(s.listen, |slot| slot.local);
    if req.headers().get_all(header::HOST).iter().count() > 1 {
        return error(
            StatusCode::BAD_REQUEST,
            "bad_request",
            "the request has more than one Host header",
            Some("send one `Host: ADDRESS`"),
        );
    }
    // A request line in absolute form (`GET http://host/…`) names its host there.
    let named = req
        .uri()
        .authority()
        .map(|a| a.as_str().to_owned())
        .or_else(|| {
            req.headers()
                .get(header::HOST)
                .map(|h| h.to_str().unwrap_or("").to_owned())
        });
    let Some(text) = named else {
        if req.version() == Version::HTTP_10 || req.version() == Version::HTTP_09 {
            // HTTP/1.0 may name no host: it meant the address it reached, and an Origin it
            // sends is still checked against that.
            let host = Authority {
                host: local.ip().to_string(),
                port: Some(local.port()),
            };
            return check_origin(req, next, &host).await;
        }
        return error(
            StatusCode::BAD_REQUEST,
            "bad_request",
            "the request has no Host header",
            Some("an HTTP/1.1 request names the host it is for: send `Host: ADDRESS`"),
        );
    };
    let text = text.as_str();
    let host = authority(text).filter(|h| host_allowed(h, local, s.listen, &s.hosts));
    let Some(host) = host else {
        return forbidden(
            &format!(
                "Host {text:?} is neither this server's address nor a loopback name: refused, \
                 so that no web page reaches the API through a name that points here"
            ),
            &format!(
                "reach the API as http://{local}/ or http://localhost:{}/",
                local.port()
            ),
        );
    };
    check_origin(req, next, &host).await
}

/// The Origin rule of [`origin`], for a request to `host`.
async fn check_origin(req: Request, next: Next, host: &Authority) -> Response {
    let forbidden =
        |message: &str, help: &str| error(StatusCode::FORBIDDEN, "forbidden", message, Some(help));
    let api = req.uri().path().starts_with("/api/");
    // A cross-site request that carries no Origin (an `<img>` or `<script>` of a foreign page
    // pointing at /api/…) says so in Sec-Fetch-Site: it is not served either.
    let cross_site = req
        .headers()
        .get("sec-fetch-site")
        .is_some_and(|v| v.as_bytes().eq_ignore_ascii_case(b"cross-site"));
    if api && cross_site {
        return forbidden(
            "requests from other web pages are refused: this one is cross-site (Sec-Fetch-Site)",
            "use the dashboard this server serves, or a client that sends no Origin \
             (curl, a script)",
        );
    }
    let checked = api || !matches!(*req.method(), Method::GET | Method::HEAD);
    if let (true, Some(o)) = (checked, req.headers().get(header::ORIGIN)) {
        let o = o.to_str().unwrap_or("");
        if !own_origin(o, host) {
            let own = match host.port {
                Some(p) if host.host.contains(':') => format!("http://[{}]:{p}", host.host),
                Some(p) => format!("http://{}:{p}", host.host),
                None => format!("http://{}", host.host),
            };
            return forbidden(
                &format!(
                    "requests from other web pages are refused: Origin {o:?} is not this \
                     server's ({own})"
                ),
                "use the dashboard this server serves, or a client that sends no Origin \
                 (curl, a script)",
            );
        }
    }
    next.run(req).await
}

/// Headers on every answer: no page may frame ours (a framed dashboard would act with our own
/// Origin on a foreign page's clicks), nothing is sniffed into another type; and a refusal
/// closes its connection, so that a client refused once does not keep its place under the
/// connection cap by asking again on it.
pub(crate) async fn harden(req: Request, next: Next) -> Response {
    let mut r = next.run(req).await;
    let h = r.headers_mut();
    h.insert(header::X_FRAME_OPTIONS, "DENY".parse().expect("static"));
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        "frame-ancestors 'none'".parse().expect("static"),
    );
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        "nosniff".parse().expect("static"),
    );
    if matches!(
        r.status(),
        StatusCode::BAD_REQUEST
            | StatusCode::UNAUTHORIZED
            | StatusCode::FORBIDDEN
            | StatusCode::REQUEST_TIMEOUT
            | StatusCode::PAYLOAD_TOO_LARGE
    ) {
        r.headers_mut()
            .insert(header::CONNECTION, "close".parse().expect("static"));
    }
    r
}

/// The declared body length, when there is one that parses.
fn content_length(headers: &HeaderMap) -> Option<u64> {
    headers
        .get(header::CONTENT_LENGTH)?
        .to_str()
        .ok()?
        .trim()
        .parse()
        .ok()
}

/// A too-large body: 413, said once for both the declared and the streamed case.
pub(crate) fn too_large() -> Response {
    error(
        StatusCode::PAYLOAD_TOO_LARGE,
        "too_large",
        &format!(
            "the request body is larger than {} bytes",
            crate::BODY_LIMIT
        ),
        None,
    )
}

/// Reads the body before the route does: a declared length over [`crate::BODY_LIMIT`] is 413
/// at once, without reading a byte of it; a body that takes longer than the body timeout to
/// arrive is 408; one that grows past the limit as it streams is 413.
pub(crate) async fn body(State(s): State<Arc<Shared>>, req: Request, next: Next) -> Response {
    if content_length(req.headers()).is_some_and(|n| n > crate::BODY_LIMIT as u64) {
        return too_large();
    }
    let (parts, mut body) = req.into_parts();
    let read = async {
        let mut bytes = Vec::new();
        while let Some(frame) = std::future::poll_fn(|cx| Pin::new(&mut body).poll_frame(cx)).await
        {
            let Ok(frame) = frame else {
                return Err(error(
                    StatusCode::BAD_REQUEST,
                    "bad_request",
                    "cannot read the request body: the connection failed or sent bad framing",
                    None,
                ));
            };
            if let Ok(data) = frame.into_data() {
                if bytes.len() + data.len() > crate::BODY_LIMIT {
                    return Err(too_large());
                }
                bytes.extend_from_slice(&data);
            }
        }
        Ok(bytes)
    };
    match tokio::time::timeout(s.body_timeout, read).await {
        Ok(Ok(bytes)) => {
            next.run(Request::from_parts(parts, Body::from(bytes)))
                .await
        }
        Ok(Err(r)) => r,
        Err(_) => {
            let mut r = error(
                StatusCode::REQUEST_TIMEOUT,
                "timeout",
                &format!(
                    "the request body did not arrive within {}",
                    easyrobots_core::text::human_duration(s.body_timeout)
                ),
                Some("send the whole body at once, right after the head"),
            );
            r.headers_mut()
                .insert(header::CONNECTION, "close".parse().expect("static"));
            r
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn a(text: &str) -> Authority {
        authority(text).unwrap_or_else(|| panic!("{text:?} does not parse"))
    }

    #[test]
    fn hosts_parse_with_and_without_ports_and_brackets() {
        assert_eq!(
            a("LocalHost:8080"),
            Authority {
                host: "localhost".into(),
                port: Some(8080)
            }
        );
        assert_eq!(a("[::1]:80").host, "::1");
        assert_eq!(a("[::1]").port, None);
        assert_eq!(a("10.0.0.2").port, None);
        for bad in [
            "", ":80", "a b:1", "x:99999", "[::1", "[nope]:1", "h:p", "a/b",
        ] {
            assert_eq!(authority(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn loopback_names_any_port_and_our_own_address_are_this_server() {
        let here: SocketAddr = "10.1.2.3:8080".parse().unwrap();
        let listen: SocketAddr = "0.0.0.0:8080".parse().unwrap();
        let names = ["robots.lab".to_owned()];
        let ok = |h: &str| authority(h).is_some_and(|h| host_allowed(&h, here, listen, &names));
        for h in [
            "localhost:1",
            "127.0.0.1:8080",
            "127.9.9.9",
            "[::1]:8080",
            "10.1.2.3:8080",
            "ROBOTS.lab:9",
        ] {
            assert!(ok(h), "{h}");
        }
        for h in [
            "evil.example:8080",
            "10.1.2.3:8081",
            "10.1.2.3",
            "localhost.evil.example",
            "127.0.0.1.evil.example:8080",
            "10.1.2.3:8080x",
        ] {
            assert!(!ok(h), "{h}");
        }
    }

    #[test]
    fn only_the_origin_the_host_makes_is_ours() {
        let host = a("127.0.0.1:8080");
        assert!(own_origin("http://127.0.0.1:8080", &host));
        assert!(own_origin("https://127.0.0.1:8080", &host));
        for foreign in [
            "http://evil.example",
            "http://127.0.0.1:8081",
            "http://localhost:8080",
            "null",
            "",
            "file://",
            "http://127.0.0.1:8080.evil.example",
        ] {
            assert!(!own_origin(foreign, &host), "{foreign}");
        }
        // Default ports: `Host: localhost` is port 80 to the browser that sent it.
        assert!(own_origin("http://localhost", &a("localhost")));
        assert!(own_origin("http://localhost:80", &a("localhost")));
        assert!(own_origin("http://[::1]:9", &a("[::1]:9")));
    }
}
