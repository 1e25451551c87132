//! A real PostgreSQL server for the tests: `TEST_DATABASE_URL` when set,
//! else a throwaway cluster made with Debian's `initdb` and `pg_ctl` (run
//! as the `postgres` user when the tests run as root, since `initdb`
//! refuses root), else nothing, said in one loud line.
//!
//! Every test gets a database of its own (`fresh_database`). A cluster
//! started here is stopped and removed by a watchdog once the test process
//! has exited, or by `Drop` for a cluster a test owns.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// A PostgreSQL cluster this process started.
pub struct Cluster {
    bin: PathBuf,
    dir: PathBuf,
    pub port: u16,
    /// Whether it syncs its writes to disk (off for tests, on for benchmarks).
    fsync: bool,
    /// Whether dropping it stops it (a shared one is left to its watchdog).
    owned: bool,
}

fn bin_dir() -> Option<PathBuf> {
    let mut versions: Vec<PathBuf> = std::fs::read_dir("/usr/lib/postgresql")
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path().join("bin")))
        .filter(|bin| bin.join("initdb").exists() && bin.join("pg_ctl").exists())
        .collect();
    versions.sort_by_key(|p| {
        p.parent()
            .and_then(|v| v.file_name())
            .and_then(|v| v.to_str())
            .and_then(|v| v.parse::<u32>().ok())
            .unwrap_or(0)
    });
    versions.pop()
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false)
}

/// `program` as the `postgres` user when we are root.
fn as_postgres(program: &Path) -> Command {
    if is_root() {
        let mut command = Command::new("setpriv");
        command
            .args(["--reuid=postgres", "--regid=postgres", "--init-groups"])
            .arg(program);
        command
    } else {
        Command::new(program)
    }
}

fn run(mut command: Command, what: &str) {
    let output = command
        .stdin(Stdio::null())
        .output()
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    assert!(
        output.status.success(),
        "{what} failed: {}{}",
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
}

impl Cluster {
    /// Makes and starts a cluster on a free port, or `None` without
    /// PostgreSQL's binaries. fsync is off: the tests kill processes, not
    /// the machine, and a killed process's writes survive in the page cache.
    pub fn start() -> Option<Cluster> {
        Cluster::make(false)
    }

    /// A cluster that syncs its writes as deployed ones do (benchmarks).
    pub fn start_durable() -> Option<Cluster> {
        Cluster::make(true)
    }

    fn make(fsync: bool) -> Option<Cluster> {
        let bin = bin_dir()?;
        let dir = tempfile::Builder::new()
            .prefix("implicit-goals-pg-")
            .tempdir()
            .expect("a temporary directory")
            .keep();
        if is_root() {
            run(
                {
                    let mut c = Command::new("chown");
                    c.arg("postgres:postgres").arg(&dir);
                    c
                },
                "chown",
            );
        }
        let mut initdb = as_postgres(&bin.join("initdb"));
        initdb.arg("-D").arg(dir.join("data")).args([
            "-A",
            "trust",
            "-U",
            "postgres",
            "-E",
            "UTF8",
            "--no-sync",
        ]);
        run(initdb, "initdb");
        let cluster = Cluster {
            bin,
            dir,
            port: crate::free_port(),
            fsync,
            owned: true,
        };
        cluster.start_server();
        Some(cluster)
    }

    /// Starts the server (again), waiting until it takes connections.
    pub fn start_server(&self) {
        let options = format!(
            "-p {} -k {} -c listen_addresses=127.0.0.1 -c fsync={} -c max_connections=400",
            self.port,
            self.dir.display(),
            if self.fsync { "on" } else { "off" }
        );
        let mut pg_ctl = as_postgres(&self.bin.join("pg_ctl"));
        pg_ctl
            .arg("-D")
            .arg(self.dir.join("data"))
            .args(["-o", &options, "-l"])
            .arg(self.dir.join("log"))
            .args(["-w", "-t", "60", "start"])
            .stdout(Stdio::null());
        run(pg_ctl, "pg_ctl start");
    }

    /// Stops the server (`fast`: clients are disconnected, what is
    /// committed stays).
    pub fn stop_server(&self) {
        let mut pg_ctl = as_postgres(&self.bin.join("pg_ctl"));
        pg_ctl
            .arg("-D")
            .arg(self.dir.join("data"))
            .args(["-m", "fast", "-w", "stop"])
            .stdout(Stdio::null());
        run(pg_ctl, "pg_ctl stop");
    }

    /// The URL of database `name` on this server, over loopback TCP.
    pub fn url(&self, name: &str) -> String {
        format!("postgres://postgres@127.0.0.1:{}/{name}", self.port)
    }

    /// The URL of database `name` on this server, over its Unix socket
    /// (how a process on the database's own host reaches it).
    pub fn socket_url(&self, name: &str) -> String {
        format!(
            "postgres://postgres@localhost:{}/{name}?host={}",
            self.port,
            self.dir.display()
        )
    }

    /// Leaves the server running until this test process exits.
    fn detach(mut self) -> String {
        self.owned = false;
        let script = format!(
            "while kill -0 {pid} 2>/dev/null; do sleep 0.5; done; \
             {setpriv} {pg_ctl} -D {data} -m immediate stop >/dev/null 2>&1; rm -rf {dir}",
            pid = std::process::id(),
            setpriv = if is_root() {
                "setpriv --reuid=postgres --regid=postgres --init-groups"
            } else {
                ""
            },
            pg_ctl = self.bin.join("pg_ctl").display(),
            data = self.dir.join("data").display(),
            dir = self.dir.display(),
        );
        // `setsid --fork` returns at once, leaving the watchdog running in
        // a session of its own.
        let started = Command::new("setsid")
            .args(["--fork", "sh", "-c", &script])
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .expect("the cluster's watchdog starts");
        assert!(started.success(), "the cluster's watchdog did not start");
        self.url("postgres")
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        if self.owned {
            let _ = as_postgres(&self.bin.join("pg_ctl"))
                .arg("-D")
                .arg(self.dir.join("data"))
                .args(["-m", "immediate", "stop"])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status();
            let _ = std::fs::remove_dir_all(&self.dir);
        }
    }
}

/// The server the tests share (an admin URL), if there is one.
fn server() -> Option<&'static str> {
    static SERVER: OnceLock<Option<String>> = OnceLock::new();
    SERVER
        .get_or_init(|| {
            if let Ok(url) = std::env::var("TEST_DATABASE_URL") {
                return Some(url);
            }
            match Cluster::start() {
                Some(cluster) => Some(cluster.detach()),
                None if std::env::var_os("CI").is_some() => {
                    panic!("CI must not skip the PostgreSQL tests: install postgresql")
                }
                None => {
                    // Straight to the process's stderr: the test harness
                    // captures `eprintln!` of a passing test.
                    let _ = writeln!(
                        std::io::stderr(),
                        "\n!!! SKIPPED: the PostgreSQL tests need TEST_DATABASE_URL or Debian's \
                         postgresql package (initdb, pg_ctl); neither is here !!!\n"
                    );
                    None
                }
            }
        })
        .as_deref()
}

/// Whether a PostgreSQL server is here for the tests (when not, the first
/// call says so in one loud line, or panics under CI).
pub fn available() -> bool {
    server().is_some()
}

/// Replaces the database name of a PostgreSQL URL.
fn with_database(url: &str, name: &str) -> String {
    let (base, query) = match url.split_once('?') {
        Some((base, query)) => (base, Some(query)),
        None => (url, None),
    };
    let (scheme, rest) = base.split_once("://").expect("a URL");
    let host = rest.split('/').next().unwrap_or(rest);
    let mut out = format!("{scheme}://{host}/{name}");
    if let Some(query) = query {
        out.push('?');
        out.push_str(query);
    }
    out
}

/// A new, empty database on the shared server (`None`: no server here,
/// and the test is skipped).
pub async fn fresh_database() -> Option<String> {
    use sqlx::Connection;
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let admin = server()?;
    let name = format!(
        "ig_test_{}_{}_{}",
        std::process::id(),
        COUNTER.fetch_add(1, Ordering::Relaxed),
        uuid::Uuid::new_v4().simple()
    );
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut connection = loop {
        match sqlx::PgConnection::connect(admin).await {
            Ok(connection) => break connection,
            Err(e) if Instant::now() < deadline => {
                let _ = e;
                tokio::time::sleep(Duration::from_millis(100)).await;
            }
            Err(e) => panic!("cannot reach the test PostgreSQL server: {e}"),
        }
    };
    sqlx::query(&format!("CREATE DATABASE {name}"))
        .execute(&mut connection)
        .await
        .expect("CREATE DATABASE");
    let _ = connection.close().await;
    Some(with_database(admin, &name))
}

/// [`fresh_database`] outside a runtime.
pub fn fresh_database_blocking() -> Option<String> {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
        .block_on(fresh_database())
}
