//! The accept loop of both listeners: a cap on open connections (in all, and per client
//! address), the TLS handshake (in its own task, under `limits.header_read_timeout_ms`), and
//! connections that close themselves when idle.
//!
//! A [`Conn`] counts the requests in flight on it (each request holds an [`InFlight`] until
//! its response body is dropped, see [`Guarded`]); when none has been in flight for
//! `limits.idle_timeout_ms` its reads end (EOF), so the HTTP/1 or HTTP/2 server on it closes
//! the connection. HTTP/2 pings do not count as activity.

use std::collections::HashMap;
use std::future::Future;
use std::io;
use std::net::{IpAddr, SocketAddr};
use std::pin::Pin;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::task::{Context, Poll};
use std::time::{Duration, Instant};

use tokio::io::{AsyncRead, AsyncWrite, ReadBuf};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::{Semaphore, mpsc, watch};
use tokio_rustls::server::TlsStream;

use super::tls::Reloader;

/// What the accept loop needs to know.
#[derive(Debug, Clone)]
pub struct ListenOptions {
    /// "http" or "grpc", for logs and metrics.
    pub name: &'static str,
    /// Open connections at most.
    pub max_connections: usize,
    /// Open connections from one client address (IP) at most.
    pub max_per_address: usize,
    /// Time for the TLS handshake.
    pub handshake_timeout: Duration,
    /// A connection without a request in flight for this long is closed.
    pub idle_timeout: Duration,
    /// A connection whose writes make no progress for this long is closed.
    pub write_timeout: Duration,
}

/// Who is on the other end of a connection; in every request's extensions (both listeners).
#[derive(Debug, Clone)]
pub struct PeerInfo {
    /// The client's address.
    pub remote: Option<SocketAddr>,
    /// Whether the connection is TLS.
    pub tls: bool,
    activity: Arc<Activity>,
}

impl PeerInfo {
    /// Marks a request in flight until the returned guard is dropped.
    pub fn begin(&self) -> InFlight {
        self.activity.inflight.fetch_add(1, Ordering::AcqRel);
        InFlight(self.activity.clone())
    }
}

/// Requests in flight on a connection, and when the last one ended.
#[derive(Debug)]
struct Activity {
    inflight: AtomicUsize,
    /// ms since `epoch` of the last request's end (or the connection's start).
    last_ms: AtomicU64,
    /// Response bodies that gave the transport data and have not been asked for more since:
    /// the connection waits for its client to take what it has (not for a computation).
    client_waits: AtomicUsize,
    /// ms since `epoch` of the last write that took bytes (or the connection's start).
    last_write_ms: AtomicU64,
    epoch: Instant,
}

impl Activity {
    fn now_ms(&self) -> u64 {
        self.epoch.elapsed().as_millis() as u64
    }

    fn touch(&self) {
        self.last_ms.store(self.now_ms(), Ordering::Release);
    }

    /// How long the connection has waited for its client to take bytes, when it does.
    fn waiting_for_client(&self) -> Option<Duration> {
        (self.client_waits.load(Ordering::Acquire) > 0).then(|| {
            Duration::from_millis(self.now_ms().saturating_sub(self.last_write_ms.load(Ordering::Acquire)))
        })
    }
}

/// A request in flight; see [`PeerInfo::begin`].
#[derive(Debug)]
pub struct InFlight(Arc<Activity>);

impl Drop for InFlight {
    fn drop(&mut self) {
        self.0.touch();
        self.0.inflight.fetch_sub(1, Ordering::AcqRel);
    }
}

enum Io {
    Plain(TcpStream),
    Tls(Box<TlsStream<TcpStream>>),
}

/// An accepted connection (cleartext or TLS) that holds its place under the listener's cap
/// and ends its reads once idle.
pub struct Conn {
    io: Io,
    peer: PeerInfo,
    idle: Duration,
    timer: Pin<Box<tokio::time::Sleep>>,
    closed: bool,
    write_timeout: Duration,
    /// Armed while a write waits for the client to take bytes.
    write_timer: Option<Pin<Box<tokio::time::Sleep>>>,
    _permit: tokio::sync::OwnedSemaphorePermit,
    _slot: AddressSlot,
}

/// Open connections per client address.
type PerAddress = Arc<Mutex<HashMap<IpAddr, usize>>>;

/// A connection's place under the per-address cap; given back on drop.
struct AddressSlot {
    counts: PerAddress,
    ip: IpAddr,
}

impl AddressSlot {
    /// A slot for `ip`, or None when it has `max` open already.
    fn take(counts: &PerAddress, ip: IpAddr, max: usize) -> Option<Self> {
        let mut map = counts.lock().unwrap_or_else(|e| e.into_inner());
        let n = map.entry(ip).or_insert(0);
        if *n >= max {
            return None;
        }
        *n += 1;
        Some(Self { counts: counts.clone(), ip })
    }
}

impl Drop for AddressSlot {
    fn drop(&mut self) {
        let mut map = self.counts.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(n) = map.get_mut(&self.ip) {
            *n -= 1;
            if *n == 0 {
                map.remove(&self.ip);
            }
        }
    }
}

impl std::fmt::Debug for Conn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Conn").field("peer", &self.peer).finish_non_exhaustive()
    }
}

impl Conn {
    /// The peer of this connection.
    pub fn peer(&self) -> &PeerInfo {
        &self.peer
    }

    /// Whether the idle timer has run out (then the read side reports EOF).
    fn idle_expired(&mut self, cx: &mut Context<'_>) -> bool {
        loop {
            if self.timer.as_mut().poll(cx).is_pending() {
                return false;
            }
            let a = &self.peer.activity;
            let now = tokio::time::Instant::now();
            if a.inflight.load(Ordering::Acquire) > 0 {
                // Answers in flight: the connection stays open unless its client has taken
                // nothing of them for the write timeout (an HTTP/2 client that grants no
                // flow-control window keeps the socket writable but takes nothing).
                match a.waiting_for_client() {
                    Some(waited) if waited >= self.write_timeout => {
                        metrics::counter!("hexaslide_write_timeouts_total").increment(1);
                        tracing::info!(
                            remote = ?self.peer.remote,
                            timeout_ms = self.write_timeout.as_millis() as u64,
                            "closing a connection whose client took none of its answers in time (limits.write_timeout_ms)"
                        );
                        return true;
                    }
                    Some(waited) => {
                        self.timer.as_mut().reset(now + (self.write_timeout - waited).min(self.idle))
                    }
                    None => self.timer.as_mut().reset(now + self.idle.min(self.write_timeout)),
                }
                continue;
            }
            let since =
                a.epoch.elapsed().saturating_sub(Duration::from_millis(a.last_ms.load(Ordering::Acquire)));
            if since >= self.idle {
                return true;
            }
            self.timer.as_mut().reset(now + (self.idle - since));
        }
    }
}

impl AsyncRead for Conn {
    fn poll_read(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        buf: &mut ReadBuf<'_>,
    ) -> Poll<io::Result<()>> {
        if self.closed {
            return Poll::Ready(Ok(()));
        }
        let r = match &mut self.io {
            Io::Plain(s) => Pin::new(s).poll_read(cx, buf),
            Io::Tls(s) => Pin::new(s.as_mut()).poll_read(cx, buf),
        };
        if r.is_pending() && self.idle_expired(cx) {
            tracing::debug!(listener = "conn", remote = ?self.peer.remote, "closing an idle connection");
            self.closed = true;
            return Poll::Ready(Ok(()));
        }
        r
    }
}

impl Conn {
    /// `r`, a write's outcome; while writes wait (`Pending`) for longer than the write
    /// timeout, an error instead, which makes the HTTP/1, HTTP/2 or gRPC server close the
    /// connection and drop its answers (their producers then stop).
    fn write_progress<T>(&mut self, cx: &mut Context<'_>, r: Poll<io::Result<T>>) -> Poll<io::Result<T>> {
        if r.is_ready() {
            self.write_timer = None;
            let a = &self.peer.activity;
            a.last_write_ms.store(a.now_ms(), Ordering::Release);
            return r;
        }
        let timeout = self.write_timeout;
        let timer = self.write_timer.get_or_insert_with(|| Box::pin(tokio::time::sleep(timeout)));
        if timer.as_mut().poll(cx).is_ready() {
            self.write_timer = None;
            metrics::counter!("hexaslide_write_timeouts_total").increment(1);
            tracing::info!(
                remote = ?self.peer.remote,
                timeout_ms = timeout.as_millis() as u64,
                "closing a connection whose client read nothing in time (limits.write_timeout_ms)"
            );
            return Poll::Ready(Err(io::Error::new(
                io::ErrorKind::TimedOut,
                "the client read nothing within limits.write_timeout_ms",
            )));
        }
        Poll::Pending
    }
}

impl AsyncWrite for Conn {
    fn poll_write(mut self: Pin<&mut Self>, cx: &mut Context<'_>, buf: &[u8]) -> Poll<io::Result<usize>> {
        let r = match &mut self.io {
            Io::Plain(s) => Pin::new(s).poll_write(cx, buf),
            Io::Tls(s) => Pin::new(s.as_mut()).poll_write(cx, buf),
        };
        self.write_progress(cx, r)
    }

    fn poll_flush(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let r = match &mut self.io {
            Io::Plain(s) => Pin::new(s).poll_flush(cx),
            Io::Tls(s) => Pin::new(s.as_mut()).poll_flush(cx),
        };
        self.write_progress(cx, r)
    }

    fn poll_shutdown(mut self: Pin<&mut Self>, cx: &mut Context<'_>) -> Poll<io::Result<()>> {
        let r = match &mut self.io {
            Io::Plain(s) => Pin::new(s).poll_shutdown(cx),
            Io::Tls(s) => Pin::new(s.as_mut()).poll_shutdown(cx),
        };
        self.write_progress(cx, r)
    }

    fn poll_write_vectored(
        mut self: Pin<&mut Self>,
        cx: &mut Context<'_>,
        bufs: &[io::IoSlice<'_>],
    ) -> Poll<io::Result<usize>> {
        let r = match &mut self.io {
            Io::Plain(s) => Pin::new(s).poll_write_vectored(cx, bufs),
            Io::Tls(s) => Pin::new(s.as_mut()).poll_write_vectored(cx, bufs),
        };
        self.write_progress(cx, r)
    }

    fn is_write_vectored(&self) -> bool {
        match &self.io {
            Io::Plain(s) => s.is_write_vectored(),
            Io::Tls(s) => s.is_write_vectored(),
        }
    }
}

impl tonic::transport::server::Connected for Conn {
    type ConnectInfo = PeerInfo;

    fn connect_info(&self) -> PeerInfo {
        self.peer.clone()
    }
}

/// Accepts on `listener` until `stop` turns true: at most `max_connections` open at once, and
/// `max_per_address` from one IP address (a connection beyond either is closed at once, with
/// a warning at most every 10 s), TLS when
/// `tls` is given (the gRPC or HTTP configuration of the current set, per handshake).
pub fn accept(
    listener: TcpListener,
    tls: Option<(Arc<Reloader>, bool)>,
    opts: ListenOptions,
    mut stop: watch::Receiver<bool>,
) -> mpsc::Receiver<Conn> {
    let (tx, rx) = mpsc::channel::<Conn>(64);
    let permits = Arc::new(Semaphore::new(opts.max_connections));
    let per_address: PerAddress = Arc::default();
    tokio::spawn(async move {
        let mut last_warning: Option<Instant> = None;
        let mut refused_since_warning = 0u64;
        loop {
            let accepted = tokio::select! {
                a = listener.accept() => a,
                () = stopped_on(&mut stop) => break,
            };
            let (tcp, remote) = match accepted {
                Ok(a) => a,
                Err(e) => {
                    // Out of file descriptors and the like: wait a little, do not spin.
                    tracing::warn!(listener = opts.name, error = %e, "accept failed");
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    continue;
                }
            };
            // The per-address cap first: one address at its cap takes no global slot.
            let slot = AddressSlot::take(&per_address, remote.ip(), opts.max_per_address);
            let permit = slot.as_ref().and_then(|_| permits.clone().try_acquire_owned().ok());
            let (Some(slot), Some(permit)) = (slot, permit) else {
                let (reason, setting, max) = if permits.available_permits() == 0 {
                    ("total", "limits.max_connections", opts.max_connections)
                } else {
                    ("per_address", "limits.max_connections_per_address", opts.max_per_address)
                };
                refused_since_warning += 1;
                metrics::counter!(
                    "hexaslide_connections_refused_total",
                    "listener" => opts.name, "reason" => reason
                )
                .increment(1);
                if last_warning.is_none_or(|t| t.elapsed() >= Duration::from_secs(10)) {
                    tracing::warn!(
                        listener = opts.name,
                        limit = setting,
                        max,
                        %remote,
                        refused = refused_since_warning,
                        "connection limit reached ({setting}): new connections are closed at once"
                    );
                    last_warning = Some(Instant::now());
                    refused_since_warning = 0;
                }
                drop(tcp);
                continue;
            };
            let _ = tcp.set_nodelay(true);
            let activity = Arc::new(Activity {
                inflight: AtomicUsize::new(0),
                last_ms: AtomicU64::new(0),
                client_waits: AtomicUsize::new(0),
                last_write_ms: AtomicU64::new(0),
                epoch: Instant::now(),
            });
            let (idle, write_timeout) = (opts.idle_timeout, opts.write_timeout);
            let make = move |io: Io, tls: bool| Conn {
                io,
                peer: PeerInfo { remote: Some(remote), tls, activity },
                idle,
                timer: Box::pin(tokio::time::sleep(idle)),
                closed: false,
                write_timeout,
                write_timer: None,
                _permit: permit,
                _slot: slot,
            };
            match &tls {
                None => {
                    if tx.send(make(Io::Plain(tcp), false)).await.is_err() {
                        break;
                    }
                }
                Some((reloader, grpc)) => {
                    let configs = reloader.current();
                    let config = if *grpc { configs.grpc } else { configs.http };
                    let acceptor = tokio_rustls::TlsAcceptor::from(config);
                    let tx = tx.clone();
                    let (name, timeout) = (opts.name, opts.handshake_timeout);
                    tokio::spawn(async move {
                        match tokio::time::timeout(timeout, acceptor.accept(tcp)).await {
                            Ok(Ok(tls)) => {
                                let _ = tx.send(make(Io::Tls(Box::new(tls)), true)).await;
                            }
                            Ok(Err(e)) => {
                                metrics::counter!("hexaslide_tls_handshake_failures_total", "listener" => name)
                                    .increment(1);
                                tracing::info!(listener = name, %remote, error = %e, "TLS handshake failed");
                            }
                            Err(_) => {
                                metrics::counter!("hexaslide_tls_handshake_failures_total", "listener" => name)
                                    .increment(1);
                                tracing::info!(
                                    listener = name,
                                    %remote,
                                    timeout_ms = timeout.as_millis() as u64,
                                    "TLS handshake timed out (limits.header_read_timeout_ms)"
                                );
                            }
                        }
                    });
                }
            }
        }
    });
    rx
}

/// Resolves once `stop` is true (or its sender is gone).
pub async fn stopped_on(stop: &mut watch::Receiver<bool>) {
    let _ = stop.wait_for(|s| *s).await;
}

pin_project_lite::pin_project! {
    /// A response body that keeps its request counted as in flight, and its room in the
    /// answer memory, until it is dropped.
    pub struct Guarded<B> {
        #[pin]
        inner: B,
        guard: Option<InFlight>,
        held: Option<super::memory::Held>,
        // Counted in the connection's `client_waits` (its last poll gave data).
        waiting: bool,
    }

    impl<B> PinnedDrop for Guarded<B> {
        fn drop(this: Pin<&mut Self>) {
            let this = this.project();
            if *this.waiting
                && let Some(g) = this.guard.as_ref()
            {
                g.0.client_waits.fetch_sub(1, Ordering::AcqRel);
            }
        }
    }
}

impl<B> Guarded<B> {
    /// Wraps `inner`.
    pub fn new(inner: B, guard: Option<InFlight>) -> Self {
        Self { inner, guard, held: None, waiting: false }
    }

    /// Wraps the body of `res`, with the room its extensions hold ([`super::memory::Held`]).
    pub fn response(res: axum::http::Response<B>, guard: Option<InFlight>) -> axum::http::Response<Self> {
        let (mut parts, inner) = res.into_parts();
        let held = parts.extensions.remove::<super::memory::Held>();
        axum::http::Response::from_parts(parts, Self { inner, guard, held, waiting: false })
    }
}

impl<B: http_body::Body> http_body::Body for Guarded<B> {
    type Data = B::Data;
    type Error = B::Error;

    fn poll_frame(
        self: Pin<&mut Self>,
        cx: &mut Context<'_>,
    ) -> Poll<Option<Result<http_body::Frame<Self::Data>, Self::Error>>> {
        let this = self.project();
        let r = this.inner.poll_frame(cx);
        // Data given: until the transport asks again, the answer waits for its client.
        let waiting = matches!(r, Poll::Ready(Some(Ok(_))));
        if waiting != *this.waiting {
            if let Some(g) = this.guard.as_ref() {
                if waiting {
                    g.0.client_waits.fetch_add(1, Ordering::AcqRel);
                } else {
                    g.0.client_waits.fetch_sub(1, Ordering::AcqRel);
                }
            }
            *this.waiting = waiting;
        }
        r
    }

    fn is_end_stream(&self) -> bool {
        self.inner.is_end_stream()
    }

    fn size_hint(&self) -> http_body::SizeHint {
        self.inner.size_hint()
    }
}
