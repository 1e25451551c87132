//! The real binary as a server for the process tests and benches: start,
//! request, wait, SIGKILL; and a load of clients that remembers what was
//! acknowledged to it.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{json, Value};

use crate::fixtures::museum;

/// A `serve` process of the real binary on 127.0.0.1, killed when dropped,
/// or a client of one started elsewhere.
pub struct Server {
    /// `None` for a client of a server started elsewhere.
    pub child: Option<Child>,
    pub port: u16,
}

impl Server {
    /// `binary serve` on a SQLite file.
    pub fn start(binary: &str, database: &Path, port: u16) -> Server {
        let database = format!("sqlite://{}", database.display());
        Server::start_on(binary, &database, port, &[])
    }

    /// `binary serve` on a database URL with one worker and more
    /// arguments; its log goes nowhere.
    pub fn start_on(binary: &str, database: &str, port: u16, args: &[&str]) -> Server {
        let child = Command::new(binary)
            .args(["serve", "--addr", &format!("127.0.0.1:{port}")])
            .args(["--database", database])
            .args(["--workers", "1"])
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("the binary starts");
        let server = Server {
            child: Some(child),
            port,
        };
        let deadline = Instant::now() + Duration::from_secs(30);
        while Instant::now() < deadline {
            if let Ok((200, _)) = server.try_request("GET", "/healthz", None) {
                return server;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        panic!("the server did not come up");
    }

    /// A GET whose body is not JSON: its status and its text (a chunked
    /// body decoded).
    pub fn text(&self, path: &str) -> (u16, String) {
        let mut stream = TcpStream::connect(("127.0.0.1", self.port)).expect("the server answers");
        write!(
            stream,
            "GET {path} HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n"
        )
        .unwrap();
        let mut response = Vec::new();
        stream.read_to_end(&mut response).unwrap();
        let text = String::from_utf8_lossy(&response).into_owned();
        let status = (text.split_whitespace().nth(1))
            .and_then(|s| s.parse().ok())
            .expect("a status line");
        let (head, mut body) = text.split_once("\r\n\r\n").unwrap_or((&text, ""));
        if Self::header(head, "transfer-encoding") != Some("chunked") {
            return (status, body.to_owned());
        }
        let mut decoded = String::new();
        while let Some((size, rest)) = body.split_once("\r\n") {
            let size = usize::from_str_radix(size.trim(), 16).unwrap_or(0);
            if size == 0 {
                break;
            }
            decoded.push_str(&rest[..size]);
            body = rest[size..].trim_start_matches("\r\n");
        }
        (status, decoded)
    }

    pub fn try_request(
        &self,
        method: &str,
        path: &str,
        body: Option<&Value>,
    ) -> std::io::Result<(u16, Value)> {
        self.try_exchange(method, path, body, &[])
            .map(|(status, _, body)| (status, body))
    }

    /// A request with extra headers; the status, the response's head and
    /// its JSON body (`null` when it has none).
    pub fn try_exchange(
        &self,
        method: &str,
        path: &str,
        body: Option<&Value>,
        headers: &[(&str, &str)],
    ) -> std::io::Result<(u16, String, Value)> {
        let mut stream = TcpStream::connect(("127.0.0.1", self.port))?;
        stream.set_read_timeout(Some(Duration::from_secs(40)))?;
        let body = body
            .map(|b| serde_json::to_vec(b).unwrap())
            .unwrap_or_default();
        let extra: String = headers
            .iter()
            .map(|(name, value)| format!("{name}: {value}\r\n"))
            .collect();
        write!(
            stream,
            "{method} {path} HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\nContent-Type: application/json\r\n{extra}Content-Length: {}\r\n\r\n",
            body.len()
        )?;
        stream.write_all(&body)?;
        let mut response = Vec::new();
        stream.read_to_end(&mut response)?;
        let text = String::from_utf8_lossy(&response);
        let status: u16 = text
            .split_whitespace()
            .nth(1)
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| std::io::Error::other("no status line"))?;
        let (head, body) = text.split_once("\r\n\r\n").unwrap_or((&text, ""));
        Ok((
            status,
            head.to_owned(),
            serde_json::from_str(body).unwrap_or(Value::Null),
        ))
    }

    /// A response header's value.
    pub fn header<'a>(head: &'a str, name: &str) -> Option<&'a str> {
        head.lines().find_map(|line| {
            let (key, value) = line.split_once(':')?;
            key.eq_ignore_ascii_case(name).then(|| value.trim())
        })
    }

    pub fn request(&self, method: &str, path: &str, body: Option<&Value>) -> (u16, Value) {
        self.try_request(method, path, body)
            .expect("the server answers")
    }

    pub fn wait_computed(&self, id: &str, limit: Duration) -> Value {
        let deadline = Instant::now() + limit;
        loop {
            let (status, session) = self.request("GET", &format!("/v1/sessions/{id}"), None);
            assert_eq!(status, 200);
            if session["status"] != "queued" && session["status"] != "computing" {
                return session;
            }
            assert!(Instant::now() < deadline, "not computed in time: {session}");
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    /// A client of the server on `port`, owning no process.
    pub fn client(port: u16) -> Server {
        Server { child: None, port }
    }

    pub fn kill(mut self) {
        let mut child = self.child.take().expect("a started server");
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        if let Some(child) = self.child.as_mut() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// Clients that create museum sessions and answer them, each request to
/// the next of `ports` in turn, riding out refused connections and 503s,
/// and remembering what was acknowledged.
pub struct Load {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    clients: Vec<std::thread::JoinHandle<Acknowledged>>,
}

/// What the load's clients sent and what was acknowledged to them.
#[derive(Debug, Default)]
pub struct Acknowledged {
    pub requests: usize,
    /// Requests answered 503 (the database away for a moment).
    pub unavailable: usize,
    /// Sessions whose creation was answered 202.
    pub sessions: Vec<String>,
    /// `(session, state, is_subgoal)` of answers answered 200.
    pub answers: Vec<(String, String, bool)>,
}

impl Load {
    pub fn start(clients: usize, ports: &[u16]) -> Load {
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let clients = (0..clients)
            .map(|c| {
                let (stop, ports) = (stop.clone(), ports.to_vec());
                std::thread::spawn(move || load_client(c, &ports, &stop))
            })
            .collect();
        Load { stop, clients }
    }

    /// Stops the clients; what they were acknowledged, all together.
    pub fn stop(self) -> Acknowledged {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        let mut all = Acknowledged::default();
        for client in self.clients {
            let one = client.join().unwrap();
            all.requests += one.requests;
            all.unavailable += one.unavailable;
            all.sessions.extend(one.sessions);
            all.answers.extend(one.answers);
        }
        all
    }
}

fn load_client(c: usize, ports: &[u16], stop: &std::sync::atomic::AtomicBool) -> Acknowledged {
    let mut seen = Acknowledged::default();
    let mut turn = c;
    let mut send = |seen: &mut Acknowledged, method: &str, path: &str, body: Option<&Value>| {
        turn += 1;
        let result = Server::client(ports[turn % ports.len()]).try_request(method, path, body);
        seen.requests += 1;
        if matches!(result, Ok((503, _))) {
            seen.unavailable += 1;
        }
        result
    };
    let mut round = 0usize;
    while !stop.load(std::sync::atomic::Ordering::Relaxed) {
        round += 1;
        let Ok((202, created)) = send(&mut seen, "POST", "/v1/sessions", Some(&museum())) else {
            std::thread::sleep(Duration::from_millis(50));
            continue;
        };
        let id = created["id"].as_str().unwrap().to_owned();
        seen.sessions.push(id.clone());
        let mut step = 0usize;
        while !stop.load(std::sync::atomic::Ordering::Relaxed) && step < 40 {
            step += 1;
            match send(&mut seen, "GET", &format!("/v1/sessions/{id}/query"), None) {
                Ok((200, query)) => {
                    let state = query["state"].as_str().unwrap().to_owned();
                    let yes = (c + round + step).is_multiple_of(2);
                    let body = json!({"state": state, "is_subgoal": yes});
                    let path = format!("/v1/sessions/{id}/answers");
                    if let Ok((200, _)) = send(&mut seen, "POST", &path, Some(&body)) {
                        seen.answers.push((id.clone(), state, yes));
                    }
                }
                Ok((409, _)) => break,
                _ => std::thread::sleep(Duration::from_millis(30)),
            }
        }
    }
    seen
}

impl Acknowledged {
    /// Checks that every acknowledged session is there and computed (not
    /// failed) with every acknowledged answer, and that every one of
    /// `ports` gives the same body for it; how many answers were found.
    pub fn check(&self, ports: &[u16]) -> usize {
        let mut found = 0;
        for (i, id) in self.sessions.iter().enumerate() {
            let probe = Server::client(ports[i % ports.len()]);
            let session = probe.wait_computed(id, Duration::from_secs(120));
            assert_ne!(session["status"], "failed", "{session}");
            let stored = session["answers"].as_array().unwrap();
            for (_, state, yes) in self.answers.iter().filter(|(s, _, _)| s == id) {
                assert!(
                    stored.contains(&json!({"state": state, "is_subgoal": yes})),
                    "acknowledged answer {state}={yes} missing from {id}: {session}"
                );
                found += 1;
            }
            for &port in ports {
                let (status, body) =
                    Server::client(port).request("GET", &format!("/v1/sessions/{id}"), None);
                assert_eq!((status, &body), (200, &session), "port {port}");
            }
        }
        assert_eq!(found, self.answers.len());
        assert!(
            self.answers.len() > 10,
            "too little load: {} answers",
            self.answers.len()
        );
        found
    }
}
