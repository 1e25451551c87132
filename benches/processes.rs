//! The service as deployed, in real processes (README, "Several processes"), all figures of
//! one run so that they compare:
//!
//! - answers per second at 16 and 64 clients through one process on
//!   SQLite and through one, two and three processes on one PostgreSQL
//!   database;
//! - sessions computed per second by one, two and three processes on one
//!   PostgreSQL database, on a CPU-heavy mix (four-rooms 8x8, 10 models).
//!
//! `cargo bench --bench processes`. PostgreSQL is a throwaway cluster
//! (fsync on, as deployed), or `TEST_DATABASE_URL`.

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
const ANSWERED_SESSIONS: usize = 1_000;
/// Concurrent clients of the answers runs.
const CLIENTS: [usize; 2] = [16, 64];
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
    let servers: Vec<Server> = (0..processes)
        .map(|_| Server::start_on(BINARY, database, free_port(), &[]))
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
    println!(
        "answers per second, {ANSWERED_SESSIONS} museum sessions answered until finished, \
         each run on a fresh database:"
    );
    println!("  clients  SQLite x1  PostgreSQL x1     x2     x3   (PostgreSQL x1 / SQLite)");
    for (run, clients) in CLIENTS.into_iter().enumerate() {
        let sqlite = format!(
            "sqlite://{}",
            dir.path().join(format!("bench{run}.db")).display()
        );
        let on_sqlite = answers_per_second(&sqlite, 1, clients);
        let on_pg: Vec<f64> = (1..=3)
            .map(|processes| {
                let pg = postgres::fresh_database_blocking().unwrap();
                answers_per_second(&pg, processes, clients)
            })
            .collect();
        println!(
            "  {clients:7}  {on_sqlite:9.0}  {:13.0} {:6.0} {:6.0}   ({:.2}x)",
            on_pg[0],
            on_pg[1],
            on_pg[2],
            on_pg[0] / on_sqlite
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
