//! The service as deployed, in real processes (README, "Several processes"), all figures of
//! one run so that they compare:
//!
//! - answers per second through one process on SQLite and on PostgreSQL;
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

/// Sessions answered in the answers run.
const ANSWERED_SESSIONS: usize = 300;
/// Concurrent clients of the answers run.
const CLIENTS: usize = 16;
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

/// Answers per second: `CLIENTS` threads answer computed museum sessions
/// (always "no") until every one is finished.
fn answers_per_second(database: &str) -> f64 {
    let server = Server::start_on(BINARY, database, free_port(), &[]);
    let bodies = vec![museum(); ANSWERED_SESSIONS];
    let ids = create(std::slice::from_ref(&server), &bodies);
    for id in &ids {
        server.wait_computed(id, Duration::from_secs(120));
    }
    let ids = Arc::new(ids);
    let next = Arc::new(AtomicUsize::new(0));
    let answered = Arc::new(AtomicUsize::new(0));
    let port = server.port;
    let started = Instant::now();
    let clients: Vec<_> = (0..CLIENTS)
        .map(|_| {
            let (ids, next, answered) = (ids.clone(), next.clone(), answered.clone());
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
    for client in clients {
        client.join().unwrap();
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
    let sqlite = format!("sqlite://{}", dir.path().join("bench.db").display());
    let pg = postgres::fresh_database_blocking().unwrap();
    println!(
        "answers per second, one process, {CLIENTS} clients, {ANSWERED_SESSIONS} museum sessions:"
    );
    let on_sqlite = answers_per_second(&sqlite);
    let on_pg = answers_per_second(&pg);
    println!("  SQLite      {on_sqlite:8.0} /s");
    println!(
        "  PostgreSQL  {on_pg:8.0} /s   ({:.2}x SQLite)",
        on_pg / on_sqlite
    );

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
