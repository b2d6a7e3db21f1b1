//! The server on loopback under the load that used to lock pages out: idle event
//! streams, thousands of slow connections, foreign `Host` names. Bounded loops only.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::time::{Duration, Instant};

use tscx_dashboard::{serve, Hosts, Hub, MAX_CLIENTS, MAX_THREADS};

fn start() -> (Hub, u16) {
    let listener = TcpListener::bind("127.0.0.1:0").expect("a loopback port");
    let port = listener.local_addr().expect("address").port();
    let hub = Hub::new("{}".into());
    let h = hub.clone();
    std::thread::spawn(move || serve(listener, h, Hosts::default()));
    (hub, port)
}

/// One request with this `Host` (none when `None`): the whole response.
fn request(port: u16, method: &str, path: &str, host: Option<&str>) -> String {
    let mut s = TcpStream::connect(("127.0.0.1", port)).expect("connects");
    s.set_read_timeout(Some(Duration::from_secs(10)))
        .expect("timeout");
    let host = host.map_or(String::new(), |h| format!("Host: {h}\r\n"));
    write!(s, "{method} {path} HTTP/1.1\r\n{host}\r\n").expect("writes");
    let mut out = String::new();
    let _ = s.read_to_string(&mut out);
    out
}

#[test]
fn only_its_own_names_are_answered() {
    let (_, port) = start();
    let own = format!("127.0.0.1:{port}");
    assert!(request(port, "GET", "/", Some(&own)).starts_with("HTTP/1.1 200 OK"));
    assert!(request(port, "GET", "/", Some("localhost:8080")).starts_with("HTTP/1.1 200 OK"));
    assert!(request(port, "GET", "/", Some("[::1]:8080")).starts_with("HTTP/1.1 200 OK"));
    // A page under another name (DNS rebinding) and a request without Host are refused.
    let foreign = request(port, "GET", "/api/spec", Some("attacker.example"));
    assert!(foreign.starts_with("HTTP/1.1 421"), "{foreign}");
    assert!(request(port, "GET", "/", None).starts_with("HTTP/1.1 421"));
    let named = Hosts {
        names: vec!["tscx.lab".into()],
    };
    assert!(named.allows("tscx.lab:8080") && !named.allows("other.lab"));
}

#[test]
fn head_answers_the_headers_alone() {
    let (_, port) = start();
    let host = format!("127.0.0.1:{port}");
    let get = request(port, "GET", "/app.js", Some(&host));
    let head = request(port, "HEAD", "/app.js", Some(&host));
    let length = |r: &str| {
        r.lines()
            .find_map(|l| l.strip_prefix("Content-Length: "))
            .map(str::to_string)
    };
    assert!(head.starts_with("HTTP/1.1 200 OK"), "{head}");
    assert_eq!(length(&head), length(&get));
    assert!(head.ends_with("\r\n\r\n"), "no body: {head}");
    assert!(get.len() > head.len() + 1000);
    assert!(request(port, "POST", "/", Some(&host)).starts_with("HTTP/1.1 405"));
}

#[test]
fn a_new_page_is_served_while_idle_streams_and_slow_connections_are_open() {
    let (hub, port) = start();
    let host = format!("127.0.0.1:{port}");
    // Event streams that never read a byte.
    let mut idle = Vec::new();
    for _ in 0..MAX_CLIENTS {
        let mut s = TcpStream::connect(("127.0.0.1", port)).expect("connects");
        write!(s, "GET /events HTTP/1.1\r\nHost: {host}\r\n\r\n").expect("writes");
        idle.push(s);
    }
    let deadline = Instant::now() + Duration::from_secs(10);
    while hub.clients() < MAX_CLIENTS && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    assert_eq!(hub.clients(), MAX_CLIENTS);
    // Slowloris: connections that send half a request line and then nothing.
    // Opened from several threads: a loopback connect can take milliseconds here.
    let openers: Vec<_> = (0..8)
        .map(|_| {
            std::thread::spawn(move || {
                let mut mine = Vec::new();
                for _ in 0..375 {
                    let mut s = TcpStream::connect(("127.0.0.1", port)).expect("connects");
                    let _ = s.write_all(b"GET / HT");
                    mine.push(s);
                }
                mine
            })
        })
        .collect();
    let slow: Vec<TcpStream> = openers
        .into_iter()
        .flat_map(|t| t.join().expect("an opener"))
        .collect();
    assert_eq!(slow.len(), 3000);
    // The server (in this process) holds about MAX_THREADS connection threads, not one
    // per connection (3,000 and more). The slack is for this binary's other tests, which
    // run alongside with servers of their own, and for closed connections whose threads
    // are still ending.
    if let Ok(status) = std::fs::read_to_string("/proc/self/status") {
        let threads: usize = status
            .lines()
            .find_map(|l| l.strip_prefix("Threads:"))
            .and_then(|n| n.trim().parse().ok())
            .unwrap_or(0);
        assert!(threads < MAX_THREADS + 96, "{threads} threads");
    }
    // A new page loads, within a few tries (each closes the oldest slow connection).
    let mut page = String::new();
    for _ in 0..20 {
        page = request(port, "GET", "/", Some(&host));
        if page.starts_with("HTTP/1.1 200 OK") {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(
        page.starts_with("HTTP/1.1 200 OK"),
        "{}",
        &page[..page.len().min(200)]
    );
    // And its event stream gets events: the oldest idle stream made way.
    let mut s = TcpStream::connect(("127.0.0.1", port)).expect("connects");
    s.set_read_timeout(Some(Duration::from_secs(10)))
        .expect("timeout");
    write!(s, "GET /events HTTP/1.1\r\nHost: {host}\r\n\r\n").expect("writes");
    let mut got = Vec::new();
    let mut buf = [0u8; 4096];
    let deadline = Instant::now() + Duration::from_secs(10);
    while Instant::now() < deadline && !String::from_utf8_lossy(&got).contains("\"seq\"") {
        hub.event("{\"event\":\"enter\"}");
        if let Ok(n) = s.read(&mut buf) {
            got.extend_from_slice(&buf[..n]);
        }
    }
    let got = String::from_utf8_lossy(&got);
    assert!(got.starts_with("HTTP/1.1 200 OK"), "{got}");
    assert!(
        got.contains("event: tscx") && got.contains("\"seq\""),
        "{got}"
    );
    assert!(hub.clients() <= MAX_CLIENTS);
    drop((idle, slow));
}
