//! The live dashboard of `tscx demo`.
//!
//! A deliberately small HTTP/1.1 server on the standard library: it serves the embedded
//! page (no CDN, no external asset), the spec as JSON, the history of the run, and a
//! Server-Sent Events stream of frames and events. The simulation publishes through a
//! [`Hub`] that never blocks: each client has a bounded queue; a frame that does not fit
//! is dropped for that client, and a client too slow to take an event is disconnected
//! (its browser reconnects and reloads the history).

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::sync::mpsc::{sync_channel, Receiver, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::time::Duration;

pub const INDEX_HTML: &str = include_str!("../assets/index.html");
pub const APP_JS: &str = include_str!("../assets/app.js");
pub const STYLE_CSS: &str = include_str!("../assets/style.css");

/// Messages queued per client before frames are dropped for it.
const QUEUE: usize = 256;
/// Events kept for clients that join late.
const HISTORY: usize = 20_000;
/// At most this many clients at once; more are refused with 503.
const MAX_CLIENTS: usize = 64;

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
}

/// Where the simulation publishes; cheap to clone.
#[derive(Clone, Default)]
pub struct Hub {
    state: Arc<Mutex<State>>,
}

impl Hub {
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
    pub fn take_seek(&self) -> Option<f64> {
        self.state.lock().ok().and_then(|mut s| s.seek.take())
    }

    fn seek(&self, t: f64) {
        if let Ok(mut s) = self.state.lock() {
            s.seek = Some(t);
        }
    }

    pub fn clients(&self) -> usize {
        self.state.lock().map_or(0, |s| s.clients.len())
    }

    fn subscribe(&self) -> Option<Receiver<Arc<str>>> {
        let mut s = self.state.lock().ok()?;
        if s.clients.len() >= MAX_CLIENTS {
            return None;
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

/// Serve on `listener` until the process ends: one thread per connection.
pub fn serve(listener: TcpListener, hub: Hub) {
    for stream in listener.incoming() {
        let Ok(stream) = stream else { continue };
        let hub = hub.clone();
        std::thread::spawn(move || {
            let _ = handle(stream, &hub);
        });
    }
}

fn respond(stream: &mut TcpStream, status: &str, ctype: &str, body: &[u8]) -> std::io::Result<()> {
    let head = format!(
        "HTTP/1.1 {status}\r\nContent-Type: {ctype}\r\nContent-Length: {}\r\nCache-Control: no-cache\r\nX-Content-Type-Options: nosniff\r\nConnection: close\r\n\r\n",
        body.len()
    );
    stream.write_all(head.as_bytes())?;
    stream.write_all(body)?;
    stream.flush()
}

fn handle(mut stream: TcpStream, hub: &Hub) -> std::io::Result<()> {
    stream.set_read_timeout(Some(Duration::from_secs(10)))?;
    let mut reader = BufReader::new(stream.try_clone()?.take(16 * 1024));
    let mut request = String::new();
    reader.read_line(&mut request)?;
    // Skip the headers; nothing in them matters here.
    loop {
        let mut line = String::new();
        if reader.read_line(&mut line)? == 0 || line == "\r\n" || line == "\n" {
            break;
        }
    }
    let mut parts = request.split_whitespace();
    let (method, path) = (parts.next().unwrap_or(""), parts.next().unwrap_or(""));
    if method != "GET" {
        return respond(
            &mut stream,
            "405 Method Not Allowed",
            "text/plain",
            b"only GET\n",
        );
    }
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
        "/events" => stream_events(stream, hub),
        _ => respond(&mut stream, "404 Not Found", "text/plain", b"not found\n"),
    }
}

fn stream_events(mut stream: TcpStream, hub: &Hub) -> std::io::Result<()> {
    let Some(rx) = hub.subscribe() else {
        return respond(
            &mut stream,
            "503 Service Unavailable",
            "text/plain",
            b"too many clients\n",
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
