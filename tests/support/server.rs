//! The real binary as a server for the process tests: start, request,
//! wait, SIGKILL.

#![allow(dead_code)]

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use serde_json::{json, Value};

pub struct Server {
    /// `None` for a client of a server started elsewhere.
    pub child: Option<Child>,
    pub port: u16,
}

pub fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port()
}

impl Server {
    /// `serve` on a SQLite file.
    pub fn start(database: &Path, port: u16) -> Server {
        Server::start_on(&format!("sqlite://{}", database.display()), port, &[])
    }

    /// `serve` on a database URL with one worker and more arguments;
    /// its log goes nowhere.
    pub fn start_on(database: &str, port: u16, args: &[&str]) -> Server {
        Server::start_logging(database, port, args, Stdio::null())
    }

    /// Like [`Server::start_on`], logging JSON lines to `log`.
    pub fn start_logging(database: &str, port: u16, args: &[&str], log: Stdio) -> Server {
        let child = Command::new(env!("CARGO_BIN_EXE_implicit-goals"))
            .args(["serve", "--addr", &format!("127.0.0.1:{port}")])
            .args(["--database", database])
            .args(["--workers", "1", "--log-format", "json"])
            .args(args)
            .env("RUST_LOG", "info")
            .stdout(log)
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

pub fn museum() -> Value {
    let robot: Value =
        serde_json::from_str(include_str!("../../examples/museum/robot.json")).unwrap();
    let humans: Value =
        serde_json::from_str(include_str!("../../examples/museum/humans.json")).unwrap();
    json!({"robot": robot, "humans": humans})
}

/// An open n x n grid whose one human model believes in a single route
/// along the top row and the right column: 2n - 3 jointly achievable
/// candidates, a few seconds of product search at n = 9.
pub fn heavy(n: usize) -> Value {
    let mut robot = vec![vec!['.'; n]; n];
    robot[0][0] = 'S';
    robot[n - 1][n - 1] = 'G';
    let mut human = vec![vec!['#'; n]; n];
    human[0].iter_mut().for_each(|cell| *cell = '.');
    for row in human.iter_mut() {
        row[n - 1] = '.';
    }
    human[0][0] = 'S';
    human[n - 1][n - 1] = 'G';
    let rows = |g: &Vec<Vec<char>>| {
        g.iter()
            .map(|r| r.iter().collect::<String>())
            .collect::<Vec<_>>()
    };
    json!({
        "robot": {"grid": {"rows": rows(&robot), "slip": 0.1}},
        "humans": [{"grid": {"rows": rows(&human)}}]
    })
}
