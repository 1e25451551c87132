//! The service as deployed, in real processes (README, "Several processes"), all figures of
//! one run so that they compare:
//!
//! - answers per second at 16 and 64 clients through one process on
//!   SQLite, through one process on one PostgreSQL database over loopback
//!   TCP, and through one, two and three processes on one over its Unix
//!   socket (as processes on the database's own host reach it), the
//!   one-process figures the median of five rounds in which the stores
//!   take turns to go first;
//! - sessions computed per second by one, two and three processes on one
//!   PostgreSQL database, on a CPU-heavy mix (four-rooms 8x8, 10 models).
//!
//! `cargo bench --bench processes`. PostgreSQL is a throwaway cluster
//! (fsync on, as deployed), reached over TCP and over its socket.
//!
//! With `BASELINE_BINARY=path/to/implicit-goals` it is instead a same-run
//! A/B: answers per second at 16 clients through one process of this build
//! and of that one, on SQLite and on PostgreSQL's socket, the builds taking
//! turns to go first, with the median of each and their ratio.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use implicit_goals::experiment::domains::{instance, Domain};
use implicit_goals_core::input::ModelInput;
use implicit_goals_testkit::fixtures::museum;
use implicit_goals_testkit::server::Server;
use implicit_goals_testkit::{free_port, postgres};
use serde_json::{json, Value};

/// The binary under measure.
const BINARY: &str = env!("CARGO_BIN_EXE_implicit-goals");

/// Sessions answered in each answers run.
const ANSWERED_SESSIONS: usize = 3_000;
/// Concurrent clients of the answers runs.
const CLIENTS: [usize; 2] = [16, 64];
/// Runs of each store through one process, for their median.
const ROUNDS: usize = 5;
/// Sessions computed in each computation run.
const COMPUTED_SESSIONS: usize = 200;

fn grid_json(model: &ModelInput) -> Value {
    let grid = model.grid.as_ref().expect("benchmark domains are grids");
    json!({"grid": {"rows": grid.rows, "slip": grid.slip, "puddle_slip": grid.puddle_slip}})
}

fn four_rooms(seed: u64) -> Value {
    let drawn = instance(Domain::FourRooms, 8, 10, 0.1, seed);
    json!({
        "robot": grid_json(&drawn.robot),
        "humans": drawn.humans.iter().map(grid_json).collect::<Vec<_>>(),
    })
}

fn median(mut rates: Vec<f64>) -> f64 {
    rates.sort_by(f64::total_cmp);
    rates[rates.len() / 2]
}

/// Creates `bodies` on `servers` in turn; their ids.
fn create(servers: &[Server], bodies: &[Value]) -> Vec<String> {
    bodies
        .iter()
        .enumerate()
        .map(|(i, body)| {
            let (status, created) =
                servers[i % servers.len()].request("POST", "/v1/sessions", Some(body));
            assert_eq!(status, 202, "{created}");
            created["id"].as_str().unwrap().to_owned()
        })
        .collect()
}

/// Answers per second: `clients` threads, spread over `processes`
/// processes on `database`, answer computed museum sessions (always "no")
/// until every one is finished.
fn answers_per_second(database: &str, processes: usize, clients: usize) -> f64 {
    answers_per_second_of(BINARY, database, processes, clients)
}

/// [`answers_per_second`] through `binary`.
fn answers_per_second_of(binary: &str, database: &str, processes: usize, clients: usize) -> f64 {
    let servers: Vec<Server> = (0..processes)
        .map(|_| Server::start_on(binary, database, free_port(), &[]))
        .collect();
    let bodies = vec![museum(); ANSWERED_SESSIONS];
    let ids = create(&servers, &bodies);
    for (i, id) in ids.iter().enumerate() {
        servers[i % processes].wait_computed(id, Duration::from_secs(120));
    }
    let ids = Arc::new(ids);
    let next = Arc::new(AtomicUsize::new(0));
    let answered = Arc::new(AtomicUsize::new(0));
    let started = Instant::now();
    let threads: Vec<_> = (0..clients)
        .map(|c| {
            let (ids, next, answered) = (ids.clone(), next.clone(), answered.clone());
            let port = servers[c % processes].port;
            std::thread::spawn(move || {
                let client = Server::client(port);
                loop {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(id) = ids.get(i) else { return };
                    let (_, mut session) =
                        client.request("GET", &format!("/v1/sessions/{id}"), None);
                    while session["status"] == "awaiting_answer" {
                        let state = session["next_query"]["state"].clone();
                        let (status, next) = client.request(
                            "POST",
                            &format!("/v1/sessions/{id}/answers"),
                            Some(&json!({"state": state, "is_subgoal": false})),
                        );
                        assert_eq!(status, 200, "{next}");
                        answered.fetch_add(1, Ordering::Relaxed);
                        session = next;
                    }
                }
            })
        })
        .collect();
    for thread in threads {
        thread.join().unwrap();
    }
    answered.load(Ordering::Relaxed) as f64 / started.elapsed().as_secs_f64()
}

/// Sessions computed per second by `processes` processes (one worker
/// each) on a fresh PostgreSQL database: from the first creation (spread
/// over the processes) until the last session is computed.
fn sessions_per_second(processes: usize, bodies: &[Value]) -> f64 {
    let database = postgres::fresh_database_blocking().expect("a PostgreSQL server");
    let servers: Vec<Server> = (0..processes)
        .map(|_| Server::start_on(BINARY, &database, free_port(), &[]))
        .collect();
    let started = Instant::now();
    let ids = create(&servers, bodies);
    for (i, id) in ids.iter().enumerate() {
        let session = servers[i % processes].wait_computed(id, Duration::from_secs(600));
        assert_ne!(session["status"], "failed", "{}", session["failure"]);
    }
    ids.len() as f64 / started.elapsed().as_secs_f64()
}

/// Answers per second of this build against `baseline`'s, same run.
fn compare(baseline: &str, cluster: &postgres::Cluster, dir: &std::path::Path) {
    const CLIENTS: usize = 16;
    println!(
        "answers per second, {ANSWERED_SESSIONS} museum sessions answered until finished by \
         {CLIENTS} clients through one process, the median of {ROUNDS} rounds, the builds \
         taking turns to go first:"
    );
    println!("  store        baseline      this   this / baseline");
    for store in ["SQLite", "PostgreSQL"] {
        let mut rates: [Vec<f64>; 2] = Default::default();
        for round in 0..ROUNDS {
            for turn in 0..2 {
                let build = (round + turn) % 2;
                let database = if store == "SQLite" {
                    let file = dir.join(format!("ab-{round}-{build}.db"));
                    format!("sqlite://{}", file.display())
                } else {
                    let tcp = postgres::fresh_database_blocking().unwrap();
                    cluster.socket_url(tcp.rsplit('/').next().expect("a database name"))
                };
                let binary = if build == 0 { baseline } else { BINARY };
                rates[build].push(answers_per_second_of(binary, &database, 1, CLIENTS));
            }
        }
        let [before, after] = rates.map(median);
        println!(
            "  {store:10} {before:10.0} {after:9.0}   {:.2}x",
            after / before
        );
    }
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return; // `cargo bench -- --list` and `cargo test --benches` ask for names
    }
    let Some(cluster) = postgres::Cluster::start_durable() else {
        eprintln!("the processes benchmark needs PostgreSQL (initdb, pg_ctl)");
        return;
    };
    std::env::set_var("TEST_DATABASE_URL", cluster.url("postgres"));
    let dir = tempfile::tempdir().unwrap();
    if let Ok(baseline) = std::env::var("BASELINE_BINARY") {
        compare(&baseline, &cluster, dir.path());
        return;
    }
    println!(
        "answers per second, {ANSWERED_SESSIONS} museum sessions answered until finished, \
         each run on a fresh database; through one process the median of {ROUNDS} rounds, \
         the stores taking turns to go first:"
    );
    println!(
        "  clients  SQLite x1  PostgreSQL TCP x1  socket x1     x2     x3   \
         (PostgreSQL x1 / SQLite: TCP, socket)"
    );
    let fresh_socket_database = || {
        let tcp = postgres::fresh_database_blocking().unwrap();
        cluster.socket_url(tcp.rsplit('/').next().expect("a database name"))
    };
    let mut sqlite_files = 0;
    let mut fresh_sqlite_database = || {
        sqlite_files += 1;
        let file = dir.path().join(format!("bench{sqlite_files}.db"));
        format!("sqlite://{}", file.display())
    };
    for clients in CLIENTS {
        // SQLite, PostgreSQL over TCP, PostgreSQL over its socket.
        let mut rates: [Vec<f64>; 3] = Default::default();
        for round in 0..ROUNDS {
            for turn in 0..3 {
                let store = (round + turn) % 3;
                let database = match store {
                    0 => fresh_sqlite_database(),
                    1 => postgres::fresh_database_blocking().unwrap(),
                    _ => fresh_socket_database(),
                };
                rates[store].push(answers_per_second(&database, 1, clients));
            }
        }
        let [on_sqlite, on_tcp, on_socket] = rates.map(median);
        let more: Vec<f64> = (2..=3)
            .map(|processes| answers_per_second(&fresh_socket_database(), processes, clients))
            .collect();
        println!(
            "  {clients:7}  {on_sqlite:9.0}  {on_tcp:17.0}  {on_socket:9.0} {:6.0} {:6.0}   \
             ({:.2}x, {:.2}x)",
            more[0],
            more[1],
            on_tcp / on_sqlite,
            on_socket / on_sqlite
        );
    }

    let bodies: Vec<Value> = (0..COMPUTED_SESSIONS as u64)
        .map(|s| four_rooms(s + 2))
        .collect();
    println!(
        "sessions computed per second on PostgreSQL, {COMPUTED_SESSIONS} four-rooms 8x8 sessions \
         with 10 models, one worker per process ({} cores here):",
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    let one = sessions_per_second(1, &bodies);
    println!("  1 process   {one:8.1} /s");
    for processes in [2, 3] {
        let rate = sessions_per_second(processes, &bodies);
        println!(
            "  {processes} processes {rate:8.1} /s   ({:.2}x one)",
            rate / one
        );
    }
    drop(cluster);
}
