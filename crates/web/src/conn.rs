//! Connections: our own accept loop in front of hyper, because axum's `serve` gives a client
//! all the time in the world.
//!
//! Four limits keep a client from holding the server's memory or its sockets without a
//! request to show for it. A cap on connections open at once (WebSocket clients included):
//! past it, a connection is answered 503 and closed at once, without reading it. A header
//! timeout (hyper's own): a request's head must arrive within it, and a kept-alive connection
//! that sends no next request within it is closed, so idle and slowloris connections end. A
//! write timeout ([`Stall`]): a client that stops reading — its answers, or a WebSocket's
//! stream — is closed once nothing could be written to it for that long, so it cannot keep its
//! place under the cap. The body timeout and the immediate 413 are the router's
//! (`guard::body`), since they need the request's head.

use std::future::Future;
use std::net::SocketAddr;
use std::pin::Pin;
use std::sync::Arc;
use std::task::{Context, Poll};
use std::time::Duration;

use axum::Router;
use hyper::body::Incoming;
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::service::TowerToHyperService;
use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{OwnedSemaphorePermit, Semaphore};
use tokio::time::Sleep;

use crate::json as j;

/// One accepted connection's place under the cap, held by its task, by each of its requests
/// and, after an upgrade, by its WebSocket writer: the place frees when the last goes.
#[derive(Debug)]
pub(crate) struct Slot {
    /// The address the client reached us at (this end of the connection).
    pub(crate) local: SocketAddr,
    _permit: OwnedSemaphorePermit,
}

/// The connection limits (from [`crate::Config`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Limits {
    pub(crate) header_timeout: Duration,
    pub(crate) write_timeout: Duration,
    pub(crate) max_connections: usize,
}

/// How long the end waits for connections still answering a request before it drops them: the
/// end of a run (Ctrl-C) is over within a second, this and the WebSocket goodbyes together.
pub(crate) const DRAIN: Duration = Duration::from_millis(400);

/// A connection whose writes time out: once the socket has taken nothing for `limit` while
/// there was something to write, writing fails (`TimedOut`) and hyper closes the connection.
/// Reading is untouched (the header and body timeouts see to it).
struct Stall {
    tcp: TcpStream,
    limit: Duration,
    /// Since when a write has waited, as a timer.
    waiting: Option<Pin<Box<Sleep>>>,
}

impl Stall {
    fn poll_progress<T>(
        &mut self,
        cx: &mut Context<'_>,
        r: Poll<std::io::Result<T>>,
    ) -> Poll<std::io::Result<T>> {
        match r {
            Poll::Ready(r) => {
                self.waiting = None;
                Poll::Ready(r)
            }
            Poll::Pending => {
                let limit = self.limit;
                let timer = self
                    .waiting
                    .get_or_insert_with(|| Box::pin(tokio::time::sleep(limit)));
                match timer.as_mut().poll(cx) {
                    Poll::Ready(()) => Poll::Ready(Err(std::io::Error::new(
                        std::io::ErrorKind::TimedOut,
                        "the client read nothing for the write timeout",
                    ))),
                    Poll::Pending => Poll::Pending,
                }
            }
        }
    }
}

impl AsyncRead for Stall {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<std::io::Result<()>> {
        Pin::new(&mut self.tcp).poll_read(cx, buf)
    }
}

impl AsyncWrite for Stall {
    fn poll_write(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &[u8],
    ) -> Poll<std::io::Result<usize>> {
        let r = Pin::new(&mut self.tcp).poll_write(cx, buf);
        self.poll_progress(cx, r)
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        let r = Pin::new(&mut self.tcp).poll_flush(cx);
        self.poll_progress(cx, r)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<std::io::Result<()>> {
        Pin::new(&mut self.tcp).poll_shutdown(cx)
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[std::io::IoSlice<'_>],
    ) -> Poll<std::io::Result<usize>> {
        let r = Pin::new(&mut self.tcp).poll_write_vectored(cx, bufs);
        self.poll_progress(cx, r)
    }

    fn is_write_vectored(&self) -> bool {
        self.tcp.is_write_vectored()
    }
}

/// Serves `app` on `listener` until `stopped`, then lets each connection finish the request
/// it is answering (at most [`DRAIN`]); what is left is dropped.
pub(crate) async fn run(
    listener: TcpListener,
    app: Router,
    limits: Limits,
    stopped: impl Future<Output = ()>,
) {
    let slots = Arc::new(Semaphore::new(limits.max_connections.max(1)));
    let mut tasks = tokio::task::JoinSet::new();
    let (stop, stopping) = tokio::sync::watch::channel(false);
    // Each connection task holds a sender; all gone means every connection has ended.
    let (open, mut all_closed) = tokio::sync::mpsc::channel::<()>(1);
    let mut http = hyper::server::conn::http1::Builder::new();
    http.timer(TokioTimer::new())
        .header_read_timeout(limits.header_timeout);
    tokio::pin!(stopped);
    loop {
        // Finished connections' tasks, reaped as we go.
        while tasks.try_join_next().is_some() {}
        let (tcp, _) = tokio::select! {
            () = &mut stopped => break,
            accepted = listener.accept() => match accepted {
                Ok(a) => a,
                // Out of file descriptors or the like: a pause, not a busy loop.
                Err(_) => {
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    continue;
                }
            },
        };
        // A small send buffer: a WebSocket client that stops reading ties up little kernel
        // memory and shows as lagging in seconds, not minutes of stale state.
        let _ = socket2::SockRef::from(&tcp).set_send_buffer_size(crate::SEND_BUFFER);
        let Ok(permit) = slots.clone().try_acquire_owned() else {
            refuse(&tcp, limits.max_connections);
            continue;
        };
        let Ok(local) = tcp.local_addr() else {
            continue;
        };
        let slot = Arc::new(Slot {
            local,
            _permit: permit,
        });
        let service = TowerToHyperService::new(app.clone());
        let service = hyper::service::service_fn(move |mut req: hyper::Request<Incoming>| {
            req.extensions_mut().insert(slot.clone());
            hyper::service::Service::call(&service, req)
        });
        let io = Stall {
            tcp,
            limit: limits.write_timeout,
            waiting: None,
        };
        let connection = http.serve_connection(TokioIo::new(io), service);
        let mut stopping = stopping.clone();
        let open = open.clone();
        tasks.spawn(async move {
            let _open = open;
            let connection = connection.with_upgrades();
            tokio::pin!(connection);
            tokio::select! {
                _ = connection.as_mut() => {}
                _ = stopping.changed() => {
                    connection.as_mut().graceful_shutdown();
                    let _ = connection.await;
                }
            }
        });
    }
    let _ = stop.send(true);
    drop(open);
    let _ = tokio::time::timeout(DRAIN, all_closed.recv()).await;
    // Past the drain: what still holds a connection (a request waiting for a control loop
    // that has stopped, a client that reads nothing) is dropped, which closes it.
    tasks.abort_all();
}

/// Past the cap: a 503 that says why, written only if the socket takes it now, then closed.
fn refuse(tcp: &TcpStream, cap: usize) {
    let body = j::error(
        "unavailable",
        &format!("the API already has {cap} connections open, its limit"),
        Some("close idle connections, or try again when one has ended"),
    )
    .to_string();
    let reply = format!(
        "HTTP/1.1 503 Service Unavailable\r\ncontent-type: application/json\r\n\
         content-length: {}\r\nconnection: close\r\n\r\n{body}",
        body.len()
    );
    let _ = tcp.try_write(reply.as_bytes());
}
