//! The live dashboard of `tscx demo`.
//!
//! A deliberately small HTTP/1.1 server on the standard library: it serves the embedded
//! page (no CDN, no external asset), the spec as JSON, the history of the run, and a
//! Server-Sent Events stream of frames and events. The simulation publishes through a
//! [`Hub`] that never blocks: each client has a bounded queue; a frame that does not fit
//! is dropped for that client, and a client too slow to take an event is disconnected
//! (its browser reconnects and reloads the history).
//!
//! Nothing a client does can lock the others out. A request's head must arrive whole
//! within [`HEAD_DEADLINE`]; at most [`MAX_THREADS`] connections hold a thread, and a new
//! one beyond that closes the oldest connection still sending its head (a slow client, or
//! slowloris); a new event stream beyond [`MAX_CLIENTS`] closes the oldest stream (an idle
//! client whose kernel buffers absorb the stream looks alive for ever otherwise). The
//! `Host` header must name this server by address or `localhost` (or a name it is told),
//! so that a web page under another name cannot read it through DNS rebinding.

use std::collections::VecDeque;
use std::io::{Read, Write};
use std::net::{Shutdown, TcpListener, TcpStream};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{sync_channel, Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The page.
pub const INDEX_HTML: &str = include_str!("../assets/index.html");
/// The page's script: the bird's-eye view, the explanation, the timeline.
pub const APP_JS: &str = include_str!("../assets/app.js");
/// The page's style sheet.
pub const STYLE_CSS: &str = include_str!("../assets/style.css");

/// Messages queued per client before frames are dropped for it.
const QUEUE: usize = 256;
/// Events kept for clients that join late.
const HISTORY: usize = 20_000;
/// At most this many event streams at once; a new one closes the oldest.
pub const MAX_CLIENTS: usize = 64;
/// At most this many connections hold a thread at once.
pub const MAX_THREADS: usize = 160;
/// The whole request head (request line and headers) must arrive within this.
pub const HEAD_DEADLINE: Duration = Duration::from_secs(5);
/// The longest request head read.
const HEAD_LIMIT: usize = 16 * 1024;

struct Client {
    tx: SyncSender<Arc<str>>,
}

#[derive(Default)]
struct State {
    clients: Vec<Client>,
    history: Vec<Arc<str>>,
    spec: String,
    /// Sequence number of the last event: pages replaying the history skip what they have.
    seq: u64,
    /// A time a page asked the replay to jump to (`/api/seek?t=…`), not yet taken.
    seek: Option<f64>,
    /// Files made while the drive runs (spoken explanations): path, type, bytes; the
    /// oldest go first beyond [`ASSETS`].
    assets: VecDeque<(String, &'static str, Arc<[u8]>)>,
}

/// At most this many assets are kept.
const ASSETS: usize = 128;

/// Where the simulation publishes; cheap to clone.
#[derive(Clone, Default)]
pub struct Hub {
    state: Arc<Mutex<State>>,
}

impl Hub {
    /// A hub whose `/api/spec` answers `spec_json`.
    pub fn new(spec_json: String) -> Hub {
        let hub = Hub::default();
        if let Ok(mut s) = hub.state.lock() {
            s.spec = spec_json;
        }
        hub
    }

    fn sse(kind: &str, json: &str) -> Arc<str> {
        Arc::from(format!("event: {kind}\ndata: {json}\n\n"))
    }

    /// A frame of the bird's-eye view: dropped for clients whose queue is full.
    pub fn frame(&self, json: &str) {
        let msg = Self::sse("frame", json);
        if let Ok(mut s) = self.state.lock() {
            s.clients.retain(|c| {
                !matches!(
                    c.tx.try_send(msg.clone()),
                    Err(TrySendError::Disconnected(_))
                )
            });
        }
    }

    /// An event (a JSON object): numbered, kept in the history; a client that cannot take
    /// it is disconnected, and its page reloads the history when it reconnects.
    pub fn event(&self, json: &str) {
        if let Ok(mut s) = self.state.lock() {
            s.seq += 1;
            let numbered = match json.strip_prefix('{') {
                Some(rest) if rest.trim_start().starts_with('}') => {
                    format!("{{\"seq\":{}}}", s.seq)
                }
                Some(rest) => format!("{{\"seq\":{},{rest}", s.seq),
                None => json.to_string(),
            };
            let msg = Self::sse("tscx", &numbered);
            if s.history.len() >= HISTORY {
                s.history.remove(0);
            }
            s.history.push(Arc::from(numbered.as_str()));
            s.clients.retain(|c| c.tx.try_send(msg.clone()).is_ok());
        }
    }

    /// The run starts again: clients clear their timeline.
    pub fn reset(&self, json: &str) {
        let msg = Self::sse("reset", json);
        if let Ok(mut s) = self.state.lock() {
            s.history.clear();
            s.clients.retain(|c| c.tx.try_send(msg.clone()).is_ok());
        }
    }

    /// The time a page asked to jump to, once: the replay takes it and starts over there.
    /// Serve `bytes` at `path` from now on.
    pub fn put_asset(&self, path: &str, content_type: &'static str, bytes: Vec<u8>) {
        if let Ok(mut s) = self.state.lock() {
            s.assets.retain(|(p, _, _)| p != path);
            if s.assets.len() == ASSETS {
                s.assets.pop_front();
            }
            s.assets
                .push_back((path.to_string(), content_type, Arc::from(bytes)));
        }
    }

    /// Whether an asset is served at `path`.
    pub fn has_asset(&self, path: &str) -> bool {
        self.asset(path).is_some()
    }

    fn asset(&self, path: &str) -> Option<(&'static str, Arc<[u8]>)> {
        let s = self.state.lock().ok()?;
        s.assets
            .iter()
            .find(|(p, _, _)| p == path)
            .map(|(_, t, b)| (*t, b.clone()))
    }

    /// Take the time a page asked to jump to.
    pub fn take_seek(&self) -> Option<f64> {
        self.state.lock().ok().and_then(|mut s| s.seek.take())
    }

    fn seek(&self, t: f64) {
        if let Ok(mut s) = self.state.lock() {
            s.seek = Some(t);
        }
    }

    /// How many event streams are open.
    pub fn clients(&self) -> usize {
        self.state.lock().map_or(0, |s| s.clients.len())
    }

    fn subscribe(&self) -> Option<Receiver<Arc<str>>> {
        let mut s = self.state.lock().ok()?;
        if s.clients.len() >= MAX_CLIENTS {
            // The oldest stream gives way: its sender dropped, its thread ends and closes
            // it; a live page reconnects and reloads the history.
            s.clients.remove(0);
        }
        let (tx, rx) = sync_channel(QUEUE);
        s.clients.push(Client { tx });
        Some(rx)
    }

    fn history_json(&self) -> String {
        let s = match self.state.lock() {
            Ok(s) => s,
            Err(_) => return "[]".into(),
        };
        let mut out = String::from("[");
        for (i, e) in s.history.iter().enumerate() {
            if i > 0 {
                out.push(',');
            }
            out.push_str(e);
        }
        out.push(']');
        out
    }

    fn spec_json(&self) -> String {
        self.state
            .lock()
            .map_or_else(|_| "{}".into(), |s| s.spec.clone())
    }
}

/// Which `Host` headers the server answers: its own address and `localhost` always,
/// and the names given (the `--bind` name, when it is one).
#[derive(Clone, Debug, Default)]
pub struct Hosts {
    /// Names besides addresses and `localhost` that a request's `Host` may give.
    pub names: Vec<String>,
}

impl Hosts {
    /// Whether a `Host` header value (with or without port) names this server.
    pub fn allows(&self, host: &str) -> bool {
        let host = host.trim();
        let name = if let Some(rest) = host.strip_prefix('[') {
            // [::1]:8080
            rest.split(']').next().unwrap_or("")
        } else if host.matches(':').count() == 1 {
            host.split(':').next().unwrap_or("")
        } else {
            host
        };
        name.eq_ignore_ascii_case("localhost")
            || name.parse::<std::net::IpAddr>().is_ok()
            || self.names.iter().any(|n| n.eq_ignore_ascii_case(name))
    }
}

/// Connections still sending their head, oldest first, so that the oldest can be closed.
#[derive(Default)]
struct Pending {
    next: AtomicU64,
    list: Mutex<VecDeque<(u64, TcpStream)>>,
}

impl Pending {
    fn add(&self, s: &TcpStream) -> Option<u64> {
        let id = self.next.fetch_add(1, Ordering::Relaxed);
        let clone = s.try_clone().ok()?;
        self.list.lock().ok()?.push_back((id, clone));
        Some(id)
    }

    fn remove(&self, id: Option<u64>) {
        if let (Some(id), Ok(mut l)) = (id, self.list.lock()) {
            l.retain(|(i, _)| *i != id);
        }
    }

    /// Close the oldest connection still sending its head; false if there is none.
    fn close_oldest(&self) -> bool {
        let oldest = self.list.lock().ok().and_then(|mut l| l.pop_front());
        match oldest {
            Some((_, s)) => {
                let _ = s.shutdown(Shutdown::Both);
                true
            }
            None => false,
        }
    }
}

/// Counts a connection's thread while it lives.
struct Slot(Arc<AtomicUsize>);

impl Drop for Slot {
    fn drop(&mut self) {
        self.0.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Serve on `listener` until the process ends: a thread per connection, at most
/// [`MAX_THREADS`] of them.
pub fn serve(listener: TcpListener, hub: Hub, hosts: Hosts) {
    let active = Arc::new(AtomicUsize::new(0));
    let pending = Arc::new(Pending::default());
    for stream in listener.incoming() {
        let Ok(mut stream) = stream else { continue };
        if active.load(Ordering::SeqCst) >= MAX_THREADS && !pending.close_oldest() {
            // Every thread serves a page or a stream: this one is told to come back.
            let _ = stream.set_write_timeout(Some(Duration::from_millis(200)));
            let _ = respond(
                &mut stream,
                "503 Service Unavailable",
                "text/plain",
                b"busy\n",
                true,
            );
            continue;
        }
        active.fetch_add(1, Ordering::SeqCst);
        let slot = Slot(active.clone());
        let (hub, hosts, pending) = (hub.clone(), hosts.clone(), pending.clone());
        std::thread::spawn(move || {
            let _slot = slot;
            let id = pending.add(&stream);
            let head = read_head(&mut stream);
            pending.remove(id);
            if let Ok(head) = head {
                let _ = handle(stream, &head, &hub, &hosts);
            }
        });
    }
}

/// The request head, whole within [`HEAD_DEADLINE`] and at most [`HEAD_LIMIT`] bytes.
fn read_head(stream: &mut TcpStream) -> std::io::Result<String> {
    let deadline = Instant::now() + HEAD_DEADLINE;
    let mut head = Vec::new();
    let mut buf = [0u8; 2048];
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        if left.is_zero() {
            return Err(std::io::ErrorKind::TimedOut.into());
        }
        stream.set_read_timeout(Some(left))?;
        let n = stream.read(&mut buf)?;
        if n == 0 {
            return Err(std::io::ErrorKind::UnexpectedEof.into());
        }
        head.extend_from_slice(&buf[..n]);
        if let Some(end) = find_end(&head) {
            head.truncate(end);
            return Ok(String::from_utf8_lossy(&head).into_owned());
        }
        if head.len() > HEAD_LIMIT {
            return Err(std::io::ErrorKind::InvalidData.into());
        }
    }
}

fn find_end(head: &[u8]) -> Option<usize> {
    head.windows(4)
        .position(|w| w == b"\r\n\r\n")
        .or_else(|| head.windows(2).position(|w| w == b"\n\n"))
}

/// A whole response; `body` is left out when `with_body` is false (a `HEAD`).
fn respond(
    stream: &mut TcpStream,
    status: &str,
    ctype: &str,
    body: &[u8],
    with_body: bool,
) -> std::io::Result<()> {
    let head = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {ctype}\r\nContent-Length: {}\r\nCache-Control: no-cache\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n",
        body.len()
    );
    stream.write_all(head.as_bytes())?;
    if with_body {
        stream.write_all(body)?;
    }
    stream.flush()
}

fn handle(mut stream: TcpStream, head: &str, hub: &Hub, hosts: &Hosts) -> std::io::Result<()> {
    stream.set_write_timeout(Some(Duration::from_secs(5)))?;
    let mut lines = head.lines();
    let request = lines.next().unwrap_or("");
    let host = lines
        .filter_map(|l| l.split_once(':'))
        .find(|(k, _)| k.trim().eq_ignore_ascii_case("host"))
        .map(|(_, v)| v.trim().to_string());
    let mut parts = request.split_whitespace();
    let (method, path) = (parts.next().unwrap_or(""), parts.next().unwrap_or(""));
    let body = method != "HEAD";
    if method != "GET" && method != "HEAD" {
        return respond(
            &mut stream,
            "405 Method Not Allowed",
            "text/plain",
            b"only GET and HEAD\n",
            true,
        );
    }
    if !host.as_deref().is_some_and(|h| hosts.allows(h)) {
        return respond(
            &mut stream,
            "421 Misdirected Request",
            "text/plain",
            b"this server answers to its address, localhost, or the name it was started with\n",
            body,
        );
    }
    let respond = |stream: &mut TcpStream, status: &str, ctype: &str, data: &[u8]| {
        respond(stream, status, ctype, data, body)
    };
    let (path, query) = path.split_once('?').unwrap_or((path, ""));
    match path {
        "/api/seek" => {
            let t = query
                .split('&')
                .find_map(|kv| kv.strip_prefix("t="))
                .and_then(|v| v.parse::<f64>().ok())
                .filter(|t| t.is_finite() && *t >= 0.0);
            match t {
                Some(t) => {
                    hub.seek(t);
                    respond(&mut stream, "204 No Content", "text/plain", b"")
                }
                None => respond(
                    &mut stream,
                    "400 Bad Request",
                    "text/plain",
                    b"seek takes t=SECONDS\n",
                ),
            }
        }
        "/" | "/index.html" => respond(
            &mut stream,
            "200 OK",
            "text/html; charset=utf-8",
            INDEX_HTML.as_bytes(),
        ),
        "/app.js" => respond(
            &mut stream,
            "200 OK",
            "text/javascript; charset=utf-8",
            APP_JS.as_bytes(),
        ),
        "/style.css" => respond(
            &mut stream,
            "200 OK",
            "text/css; charset=utf-8",
            STYLE_CSS.as_bytes(),
        ),
        "/favicon.ico" => respond(&mut stream, "204 No Content", "image/x-icon", b""),
        "/api/spec" => respond(
            &mut stream,
            "200 OK",
            "application/json",
            hub.spec_json().as_bytes(),
        ),
        "/api/history" => respond(
            &mut stream,
            "200 OK",
            "application/json",
            hub.history_json().as_bytes(),
        ),
        "/events" if body => stream_events(stream, hub),
        "/events" => respond(&mut stream, "200 OK", "text/event-stream", b""),
        p => match hub.asset(p) {
            Some((ty, bytes)) => respond(&mut stream, "200 OK", ty, &bytes),
            None => respond(&mut stream, "404 Not Found", "text/plain", b"not found\n"),
        },
    }
}

fn stream_events(mut stream: TcpStream, hub: &Hub) -> std::io::Result<()> {
    let Some(rx) = hub.subscribe() else {
        return respond(
            &mut stream,
            "503 Service Unavailable",
            "text/plain",
            b"the server is stopping\n",
            true,
        );
    };
    stream.write_all(b"HTTP/1.1 200 OK\r\nContent-Type: text/event-stream\r\nCache-Control: no-cache\r\nConnection: keep-alive\r\n\r\nretry: 1000\n\n")?;
    stream.flush()?;
    stream.set_write_timeout(Some(Duration::from_secs(5)))?;
    loop {
        match rx.recv_timeout(Duration::from_secs(15)) {
            Ok(msg) => stream.write_all(msg.as_bytes())?,
            Err(RecvTimeoutError::Timeout) => stream.write_all(b": keep-alive\n\n")?,
            // The hub dropped this client (too slow): end; the browser reconnects.
            Err(RecvTimeoutError::Disconnected) => return Ok(()),
        }
        stream.flush()?;
    }
}
