//! Several real `serve` processes on one PostgreSQL database (README, "Several processes"):
//! any process answers for any session, waits wake across processes, a
//! killed process's computation is taken over once its lease runs out
//! (and a live one's never is), and nothing acknowledged is lost under
//! load while processes are killed and PostgreSQL restarts; and the stats
//! two processes keep of one scenario are a recount of its sessions.

use std::time::{Duration, Instant};

use implicit_goals_testkit::fixtures::museum;
use implicit_goals_testkit::server::{Load, Server};
use implicit_goals_testkit::{free_port, postgres, recount};
use serde_json::{json, Value};

/// The binary under test.
const BINARY: &str = env!("CARGO_BIN_EXE_implicit-goals");

/// Three processes on `database`, each with `args`.
fn three(database: &str, args: &[&str]) -> Vec<Server> {
    (0..3)
        .map(|_| Server::start_on(BINARY, database, free_port(), args))
        .collect()
}

/// An open n x n grid and `walls` human models that each see one wall
/// across it with one door: a door per model to ask about, and seconds of
/// computation at n = 150.
fn walled(n: usize, walls: usize) -> Value {
    let rows = |grid: &Vec<Vec<char>>| {
        grid.iter()
            .map(|r| r.iter().collect::<String>())
            .collect::<Vec<_>>()
    };
    let mut robot = vec![vec!['.'; n]; n];
    robot[0][0] = 'S';
    robot[n - 1][n - 1] = 'G';
    let humans: Vec<Value> = (0..walls)
        .map(|i| {
            let mut human = robot.clone();
            let column = (i + 1) * n / (walls + 1);
            for row in human.iter_mut() {
                row[column] = '#';
            }
            human[(i * 37 + 11) % n][column] = '.';
            json!({"grid": {"rows": rows(&human)}})
        })
        .collect();
    json!({"robot": {"grid": {"rows": rows(&robot), "slip": 0.1}}, "humans": humans})
}

/// `(status, attempts, lease owner)` of a session, read from the database.
fn stored(database: &str, id: &str) -> (String, i32, Option<String>) {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
        .block_on(async {
            let pool = sqlx::PgPool::connect(database).await.unwrap();
            let row =
                sqlx::query_as("SELECT status, attempts, lease_owner FROM sessions WHERE id = $1")
                    .bind(id)
                    .fetch_one(&pool)
                    .await
                    .unwrap();
            pool.close().await;
            row
        })
}

fn session_path(id: &str) -> String {
    format!("/v1/sessions/{id}")
}

#[test]
fn three_processes_serve_one_session_together() {
    let Some(database) = postgres::fresh_database_blocking() else {
        return;
    };
    let servers = three(&database, &[]);
    let (status, created) = servers[0].request("POST", "/v1/sessions", Some(&museum()));
    assert_eq!(status, 202, "{created}");
    let id = created["id"].as_str().unwrap().to_owned();
    // Waited for on the second process, whichever computes it.
    let (status, computed) =
        servers[1].request("GET", &format!("{}?wait=25", session_path(&id)), None);
    assert_eq!(status, 200);
    assert_eq!(computed["status"], "awaiting_answer", "{computed}");
    let mut session = computed;
    let mut asked = 0;
    while session["status"] == "awaiting_answer" {
        // A wait on the first process for the body to change (held up to
        // 25 s, then a 304) is woken by the answer the third one takes.
        let (status, head, _) = servers[0]
            .try_exchange("GET", &session_path(&id), None, &[])
            .unwrap();
        assert_eq!(status, 200);
        let etag = Server::header(&head, "etag").expect("an ETag").to_owned();
        let (first, path) = (servers[0].port, format!("{}?wait=25", session_path(&id)));
        let waiter = std::thread::spawn(move || {
            Server::client(first)
                .try_exchange("GET", &path, None, &[("If-None-Match", &etag)])
                .unwrap()
        });
        std::thread::sleep(Duration::from_millis(300));
        let state = session["next_query"]["state"].as_str().unwrap().to_owned();
        let (status, next) = servers[2].request(
            "POST",
            &format!("{}/answers", session_path(&id)),
            Some(&json!({"state": state, "is_subgoal": asked % 2 == 0})),
        );
        assert_eq!(status, 200, "{next}");
        let (status, _, woken) = waiter.join().unwrap();
        assert_eq!(status, 200, "the wait on another process was not woken");
        assert_eq!(woken, next);
        asked += 1;
        session = next;
    }
    assert!(asked > 0);
    assert_eq!(session["status"], "finished");
    // Every process answers the same for the session.
    for server in &servers {
        let (status, body) = server.request("GET", &session_path(&id), None);
        assert_eq!(status, 200);
        assert_eq!(body, session);
        let (status, policy) =
            server.request("GET", &format!("{}/policy", session_path(&id)), None);
        assert_eq!(status, 200);
        assert_eq!(policy, session["outcome"]);
    }
}

#[test]
fn a_killed_process_s_computation_is_taken_over_after_its_lease_and_a_live_one_s_never() {
    let Some(database) = postgres::fresh_database_blocking() else {
        return;
    };
    let lease = ["--lease", "2"];
    let computing = Server::start_on(BINARY, &database, free_port(), &lease);
    let (status, created) = computing.request("POST", "/v1/sessions", Some(&walled(150, 12)));
    assert_eq!(status, 202, "{created}");
    let id = created["id"].as_str().unwrap().to_owned();
    let deadline = Instant::now() + Duration::from_secs(30);
    while stored(&database, &id).0 != "computing" {
        assert!(Instant::now() < deadline, "the computation never started");
        std::thread::sleep(Duration::from_millis(20));
    }
    let (_, _, owner) = stored(&database, &id);
    // A process started meanwhile leaves the live computation alone, past
    // a whole lease: the first one keeps renewing it.
    let other = Server::start_on(BINARY, &database, free_port(), &lease);
    std::thread::sleep(Duration::from_secs(3));
    let (status, attempts, still) = stored(&database, &id);
    assert_eq!(
        status, "computing",
        "the computation ended before the kill: make it heavier"
    );
    assert_eq!(
        (attempts, &still),
        (1, &owner),
        "a live computation was taken over"
    );
    computing.kill();
    // The other one takes it once the lease runs out, and finishes it.
    let session = other.wait_computed(&id, Duration::from_secs(120));
    assert_eq!(session["status"], "finished", "{}", session["failure"]);
    let (_, attempts, owner_after) = stored(&database, &id);
    assert_eq!(attempts, 2);
    assert_eq!(owner_after, None, "a completed computation holds no lease");
}

/// Concurrent clients create sessions and answer on random processes of
/// three while random processes are SIGKILLed and started again and, in
/// the middle, PostgreSQL restarts: afterwards every acknowledged session
/// and answer is there, on every process, and every computation finished.
/// The second process reaches the database over its Unix socket, the
/// others over TCP.
#[test]
fn nothing_acknowledged_is_lost_across_kills_and_a_database_restart() {
    const KILLS: usize = 4;
    // This test restarts its server, so it owns one.
    let Some(cluster) = postgres::Cluster::start() else {
        eprintln!("\n!!! SKIPPED: no PostgreSQL binaries to restart a server with !!!\n");
        return;
    };
    let databases = [
        cluster.url("postgres"),
        cluster.socket_url("postgres"),
        cluster.url("postgres"),
    ];
    let args = ["--lease", "2"];
    let ports: Vec<u16> = (0..3).map(|_| free_port()).collect();
    let mut servers: Vec<Option<Server>> = ports
        .iter()
        .zip(&databases)
        .map(|(&port, database)| Some(Server::start_on(BINARY, database, port, &args)))
        .collect();
    let load = Load::start(6, &ports);
    for kill in 0..KILLS {
        std::thread::sleep(Duration::from_millis(1200));
        let victim = (kill * 7 + 1) % ports.len();
        servers[victim].take().unwrap().kill();
        if kill == KILLS / 2 {
            // PostgreSQL goes away for a moment under the load.
            cluster.stop_server();
            std::thread::sleep(Duration::from_millis(700));
            cluster.start_server();
        }
        servers[victim] = Some(Server::start_on(
            BINARY,
            &databases[victim],
            ports[victim],
            &args,
        ));
    }
    std::thread::sleep(Duration::from_millis(1500));
    let acknowledged = load.stop();
    let found = acknowledged.check(&ports);
    println!(
        "requests sent {}, 503s {}, kills survived {KILLS}, database restarts 1, sessions \
         acknowledged {} (all found, all computed, the same on every process), answers \
         acknowledged {} / found {found}",
        acknowledged.requests,
        acknowledged.unavailable,
        acknowledged.sessions.len(),
        acknowledged.answers.len()
    );
    drop(servers);
    drop(cluster);
}

/// Answers to one session sent at the same moment to two processes are
/// applied one at a time: of two contradicting answers to the asked
/// candidate exactly one is taken and the other is a 409; two answers to
/// different candidates are both taken, one after the other.
#[test]
fn concurrent_answers_on_two_processes_are_applied_one_at_a_time() {
    let Some(database) = postgres::fresh_database_blocking() else {
        return;
    };
    let servers = [
        Server::start_on(BINARY, &database, free_port(), &[]),
        Server::start_on(BINARY, &database, free_port(), &[]),
    ];
    let ports = [servers[0].port, servers[1].port];
    let race = |id: &str, answers: [(String, bool); 2]| {
        let barrier = std::sync::Arc::new(std::sync::Barrier::new(2));
        let racers: Vec<_> = answers
            .into_iter()
            .zip(ports)
            .map(|((state, yes), port)| {
                let (barrier, path) = (barrier.clone(), format!("/v1/sessions/{id}/answers"));
                std::thread::spawn(move || {
                    barrier.wait();
                    Server::client(port).request(
                        "POST",
                        &path,
                        Some(&json!({"state": state, "is_subgoal": yes})),
                    )
                })
            })
            .collect();
        racers
            .into_iter()
            .map(|r| r.join().unwrap().0)
            .collect::<Vec<u16>>()
    };
    for round in 0..10 {
        let (_, created) = servers[round % 2].request("POST", "/v1/sessions", Some(&museum()));
        let id = created["id"].as_str().unwrap().to_owned();
        let computed = servers[0].wait_computed(&id, Duration::from_secs(30));
        let asked = computed["next_query"]["state"].as_str().unwrap().to_owned();
        let mut statuses = race(&id, [(asked.clone(), true), (asked.clone(), false)]);
        statuses.sort();
        assert_eq!(statuses, [200, 409], "round {round}");
        let (_, session) = servers[1].request("GET", &session_path(&id), None);
        let answers = session["answers"].as_array().unwrap();
        assert_eq!(answers.len(), 1, "{session}");
        assert_eq!(answers[0]["state"], json!(asked));
        // Two other candidates at once: both are stored, in some order.
        let others: Vec<String> = computed["candidates"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["state"].as_str().unwrap().to_owned())
            .filter(|c| *c != asked)
            .take(2)
            .collect();
        if session["status"] != "awaiting_answer" || others.len() < 2 {
            continue;
        }
        let statuses = race(
            &id,
            [(others[0].clone(), false), (others[1].clone(), false)],
        );
        let (_, session) = servers[0].request("GET", &session_path(&id), None);
        let stored: Vec<&str> = session["answers"]
            .as_array()
            .unwrap()
            .iter()
            .map(|a| a["state"].as_str().unwrap())
            .collect();
        for (status, other) in statuses.iter().zip(&others) {
            // An answer after the outcome is known is a 409; otherwise taken.
            assert!(
                (*status == 200) == stored.contains(&other.as_str()),
                "{status} for {other}: {session}"
            );
        }
        assert!(stored.len() >= 2, "{session}");
    }
}

/// A change of mind on one process is what the others serve and build on,
/// and two changes racing on two processes are applied one at a time.
#[test]
fn a_change_on_one_process_is_seen_by_the_others() {
    let Some(database) = postgres::fresh_database_blocking() else {
        return;
    };
    let servers = [
        Server::start_on(BINARY, &database, free_port(), &[]),
        Server::start_on(BINARY, &database, free_port(), &[]),
    ];
    let (_, created) = servers[0].request("POST", "/v1/sessions", Some(&museum()));
    let id = created["id"].as_str().unwrap().to_owned();
    servers[0].wait_computed(&id, Duration::from_secs(30));
    let answers = format!("/v1/sessions/{id}/answers");
    let (status, _) = servers[0].request(
        "POST",
        &answers,
        Some(&json!({"state": "bridge", "is_subgoal": true})),
    );
    assert_eq!(status, 200);
    let (status, changed) = servers[1].request(
        "PUT",
        &format!("{answers}/bridge"),
        Some(&json!({"not_sure": true})),
    );
    assert_eq!(status, 200, "{changed}");
    // The first process kept the session as its answer left it; its next
    // answer builds on the change.
    let (status, next) = servers[0].request(
        "POST",
        &answers,
        Some(&json!({"state": "street", "is_subgoal": true})),
    );
    assert_eq!(status, 200, "{next}");
    assert_eq!(
        next["answers"],
        json!([{"state": "bridge", "not_sure": true}, {"state": "street", "is_subgoal": true}])
    );
    let (_, read) = servers[1].request("GET", &session_path(&id), None);
    assert_eq!(read, next);

    for round in 0..6 {
        let barrier = std::sync::Arc::new(std::sync::Barrier::new(2));
        let racers: Vec<_> = [(servers[0].port, true), (servers[1].port, false)]
            .into_iter()
            .map(|(port, yes)| {
                let (barrier, path) = (barrier.clone(), format!("{answers}/centre"));
                std::thread::spawn(move || {
                    barrier.wait();
                    Server::client(port).request("PUT", &path, Some(&json!({"is_subgoal": yes})))
                })
            })
            .collect();
        let results: Vec<(u16, Value)> = racers.into_iter().map(|r| r.join().unwrap()).collect();
        assert!(
            results.iter().all(|(status, _)| *status == 200),
            "round {round}: {results:?}"
        );
        // The last one applied stands, on both processes.
        let (_, first) = servers[0].request("GET", &session_path(&id), None);
        let (_, second) = servers[1].request("GET", &session_path(&id), None);
        assert_eq!(first, second, "round {round}");
        let centre: Vec<&Value> = (first["answers"].as_array().unwrap().iter())
            .filter(|a| a["state"] == "centre")
            .collect();
        assert_eq!(centre.len(), 1, "round {round}: {first}");
        assert!(
            results.iter().any(|(_, body)| body == &first),
            "round {round}: the session is what one of the changes left"
        );
    }
}

#[test]
fn a_participant_joining_on_two_processes_at_once_gets_one_session() {
    let Some(database) = postgres::fresh_database_blocking() else {
        return;
    };
    let servers = [
        Server::start_on(BINARY, &database, free_port(), &[]),
        Server::start_on(BINARY, &database, free_port(), &[]),
    ];
    let (status, created) = servers[0].request("POST", "/v1/scenarios", Some(&museum()));
    assert_eq!(status, 202, "{created}");
    let id = created["id"].as_str().unwrap().to_owned();
    let key = created["join_key"].as_str().unwrap().to_owned();
    let (_, computed) = servers[1].request("GET", &format!("/v1/scenarios/{id}?wait=25"), None);
    assert_eq!(computed["status"], "awaiting_answer", "{computed}");
    let ports = [servers[0].port, servers[1].port];
    for n in 0..10 {
        let participant = format!("PROLIFIC-{n}");
        let barrier = std::sync::Arc::new(std::sync::Barrier::new(2));
        let joins: Vec<_> = ports
            .into_iter()
            .map(|port| {
                let (barrier, key) = (barrier.clone(), key.clone());
                let body = json!({"scenario": id, "participant": participant});
                std::thread::spawn(move || {
                    barrier.wait();
                    let bearer = format!("Bearer {key}");
                    let (status, _, body) = Server::client(port)
                        .try_exchange(
                            "POST",
                            "/v1/sessions",
                            Some(&body),
                            &[("Authorization", &bearer)],
                        )
                        .unwrap();
                    (status, body)
                })
            })
            .collect();
        let mut answers: Vec<(u16, Value)> = joins.into_iter().map(|j| j.join().unwrap()).collect();
        answers.sort_by_key(|(status, _)| *status);
        let statuses: Vec<u16> = answers.iter().map(|(s, _)| *s).collect();
        assert_eq!(statuses, [200, 201], "{participant}: {answers:?}");
        assert_eq!(
            answers[0].1["id"], answers[1].1["id"],
            "{participant}: one session"
        );
        assert_ne!(answers[0].1["session_key"], answers[1].1["session_key"]);
    }
    let (_, scenario) = servers[0].request("GET", &format!("/v1/scenarios/{id}"), None);
    assert_eq!(scenario["stats"]["sessions"], 10, "{scenario}");
}

/// Two processes taking joins of one scenario at once assign them from one
/// count in the database: in the order the joins committed, every block of
/// k assigns each condition once.
#[test]
fn two_processes_joining_at_once_assign_balanced_blocks() {
    let Some(database) = postgres::fresh_database_blocking() else {
        return;
    };
    let servers: Vec<Server> = (0..2)
        .map(|_| Server::start_on(BINARY, &database, free_port(), &[]))
        .collect();
    let mut body = museum();
    body["conditions"] = json!([
        {"name": "declared"},
        {"name": "asks_all", "options": {"strategy": "query_all"}},
        {"name": "sure", "options": {"priors": {"bridge": 0.9}}},
    ]);
    let (status, created) = servers[0].request("POST", "/v1/scenarios", Some(&body));
    assert_eq!(status, 202, "{created}");
    let id = created["id"].as_str().unwrap().to_owned();
    let (status, computed) =
        servers[1].request("GET", &format!("/v1/scenarios/{id}?wait=25"), None);
    assert_eq!(
        (status, &computed["status"]),
        (200, &json!("awaiting_answer"))
    );
    let joiners: Vec<_> = (servers.iter())
        .flat_map(|server| [server.port, server.port])
        .map(|port| {
            let id = id.clone();
            std::thread::spawn(move || {
                let client = Server::client(port);
                (0..15)
                    .map(|_| {
                        let (status, joined) =
                            client.request("POST", "/v1/sessions", Some(&json!({"scenario": id})));
                        assert_eq!(status, 201, "{joined}");
                        let text = |field: &str| joined[field].as_str().unwrap().to_owned();
                        (text("id"), text("condition"))
                    })
                    .collect::<Vec<_>>()
            })
        })
        .collect();
    let mut answered: Vec<(String, String)> = joiners
        .into_iter()
        .flat_map(|joiner| joiner.join().unwrap())
        .collect();
    let in_commit_order: Vec<(String, String)> = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
        .block_on(async {
            let pool = sqlx::PgPool::connect(&database).await.unwrap();
            let rows = sqlx::query_as(
                "SELECT id, condition FROM sessions WHERE scenario_id = $1 ORDER BY seq",
            )
            .bind(&id)
            .fetch_all(&pool)
            .await
            .unwrap();
            pool.close().await;
            rows
        });
    assert_eq!(in_commit_order.len(), 60);
    for (block, chunk) in in_commit_order.chunks(3).enumerate() {
        let mut sorted: Vec<&str> = chunk.iter().map(|(_, c)| c.as_str()).collect();
        sorted.sort();
        assert_eq!(sorted, ["asks_all", "declared", "sure"], "block {block}");
    }
    let mut stored = in_commit_order.clone();
    stored.sort();
    answered.sort();
    assert_eq!(
        answered, stored,
        "the joins were told the conditions they were stored in"
    );
    let (_, read) = servers[0].request("GET", &format!("/v1/scenarios/{id}"), None);
    for condition in read["stats"]["conditions"].as_array().unwrap() {
        assert_eq!(condition["sessions"], 20, "{read}");
    }
}

#[test]
fn two_processes_keep_one_scenarios_stats_as_a_recount_would() {
    let Some(database) = postgres::fresh_database_blocking() else {
        return;
    };
    let servers: Vec<Server> = (0..2)
        .map(|_| Server::start_on(BINARY, &database, free_port(), &[]))
        .collect();
    let mut body = museum();
    body["conditions"] = json!([
        {"name": "declared"},
        {"name": "asks_all", "options": {"strategy": "query_all"}},
    ]);
    body["abandon_after"] = json!(3);
    let (status, created) = servers[0].request("POST", "/v1/scenarios", Some(&body));
    assert_eq!(status, 202, "{created}");
    let id = created["id"].as_str().unwrap().to_owned();
    let (status, computed) =
        servers[1].request("GET", &format!("/v1/scenarios/{id}?wait=25"), None);
    assert_eq!(status, 200, "{computed}");
    let ids: Vec<String> = (computed["candidates"].as_array().unwrap().iter())
        .map(|c| c["state"].as_str().unwrap().to_owned())
        .collect();
    // Two people at a time on each process: they join, answer, leave or
    // are deleted through the other process.
    let ports: Vec<u16> = servers.iter().map(|s| s.port).collect();
    let people: Vec<_> = (0..4)
        .map(|thread| {
            let (id, here, there) = (id.clone(), ports[thread % 2], ports[1 - thread % 2]);
            std::thread::spawn(move || {
                let (client, other) = (Server::client(here), Server::client(there));
                for person in 0..12u64 {
                    let (status, mut now) =
                        client.request("POST", "/v1/sessions", Some(&json!({"scenario": id})));
                    assert_eq!(status, 201, "{now}");
                    let session = now["id"].as_str().unwrap().to_owned();
                    let (seed, leaves) = (thread as u64 * 100 + person, person % 4 == 3);
                    let mut i = 0;
                    while now["status"] == "awaiting_answer" && !(leaves && i == 1) {
                        let state = now["next_query"]["state"].as_str().unwrap();
                        let answer = json!({"state": state, "is_subgoal": (seed >> i) & 1 == 1,
                                            "response_ms": (seed * 37 + i * 11) % 5000});
                        let path = format!("/v1/sessions/{session}/answers");
                        let (status, next) = client.request("POST", &path, Some(&answer));
                        assert_eq!(status, 200, "{next}");
                        now = next;
                        i += 1;
                    }
                    if person % 5 == 4 {
                        let path = format!("/v1/sessions/{session}");
                        assert_eq!(other.request("DELETE", &path, None).0, 204);
                    }
                }
            })
        })
        .collect();
    for person in people {
        person.join().unwrap();
    }
    std::thread::sleep(Duration::from_millis(3100));
    let (status, read) = servers[0].request("GET", &format!("/v1/scenarios/{id}"), None);
    assert_eq!(status, 200, "{read}");
    let (status, export) = servers[1].text(&format!(
        "/v1/scenarios/{id}/sessions?status=all&limit=1000"
    ));
    assert_eq!(status, 200, "{export}");
    let rows: Vec<Value> = (export.lines())
        .filter(|l| !l.is_empty())
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert!(rows.len() >= 30, "{} sessions", rows.len());
    let names = ["declared".to_owned(), "asks_all".to_owned()];
    let recounted = recount::stats(&rows, &names, &ids);
    let mut differences = Vec::new();
    recount::differences(&read["stats"], &recounted, "stats", &mut differences);
    assert!(
        differences.is_empty(),
        "{}\nkept {}\nrecounted {recounted}",
        differences.join("\n"),
        read["stats"]
    );
}
