//! The real binary: SIGKILL and restart on the same database lose nothing
//! that was acknowledged; SIGTERM shuts down cleanly. One file: every test
//! starts, kills and restarts the binary with the same few helpers.

use std::io::Read;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use implicit_goals_testkit::fixtures::{grid, heavy, museum};
use implicit_goals_testkit::free_port;
use implicit_goals_testkit::server::{Load, Server};
use serde_json::{json, Value};

/// The binary under test.
const BINARY: &str = env!("CARGO_BIN_EXE_implicit-goals");

#[test]
fn sigkill_after_an_answer_loses_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let database = dir.path().join("sessions.db");
    let port = free_port();
    let server = Server::start(BINARY, &database, port);
    let (status, created) = server.request("POST", "/v1/sessions", Some(&museum()));
    assert_eq!(status, 202);
    let id = created["id"].as_str().unwrap().to_owned();
    let computed = server.wait_computed(&id, Duration::from_secs(30));
    let asked = computed["next_query"]["state"].as_str().unwrap().to_owned();
    let (status, answered) = server.request(
        "POST",
        &format!("/v1/sessions/{id}/answers"),
        Some(&json!({"state": asked, "is_subgoal": true})),
    );
    assert_eq!(status, 200);
    server.kill();

    let server = Server::start(BINARY, &database, port);
    let (status, session) = server.request("GET", &format!("/v1/sessions/{id}"), None);
    assert_eq!(status, 200);
    assert_eq!(session, answered, "the session is exactly as acknowledged");
    // Carry on to the outcome.
    let mut session = session;
    while session["status"] == "awaiting_answer" {
        let state = session["next_query"]["state"].as_str().unwrap().to_owned();
        let (status, next) = server.request(
            "POST",
            &format!("/v1/sessions/{id}/answers"),
            Some(&json!({"state": state, "is_subgoal": false})),
        );
        assert_eq!(status, 200);
        session = next;
    }
    assert_eq!(session["status"], "finished");
    let (status, outcome) = server.request("GET", &format!("/v1/sessions/{id}/policy"), None);
    assert_eq!(status, 200);
    assert_eq!(outcome["kind"], "achievable");
    assert!(outcome["subgoals"]
        .as_array()
        .unwrap()
        .contains(&json!(asked)));
}

#[test]
fn sigkill_during_a_computation_computes_it_after_restart() {
    let dir = tempfile::tempdir().unwrap();
    let database = dir.path().join("sessions.db");
    let port = free_port();
    let server = Server::start(BINARY, &database, port);
    // A queue of computations, so that one is running whenever the
    // process is killed, however fast each is on this machine.
    let ids: Vec<String> = (0..24)
        .map(|_| {
            let (status, created) = server.request("POST", "/v1/sessions", Some(&heavy(20)));
            assert_eq!(status, 202);
            created["id"].as_str().unwrap().to_owned()
        })
        .collect();
    let deadline = Instant::now() + Duration::from_secs(60);
    let mut running = None;
    while running.is_none() && Instant::now() < deadline {
        running = ids.iter().find(|id| {
            let (_, session) = server.request("GET", &format!("/v1/sessions/{id}"), None);
            session["status"] == "computing"
        });
    }
    let id = running.expect("a computation was seen running").clone();
    server.kill();

    let server = Server::start(BINARY, &database, port);
    let session = server.wait_computed(&id, Duration::from_secs(300));
    assert_eq!(session["status"], "finished", "{session}");
    assert_eq!(session["candidates"].as_array().unwrap().len(), 37);
    assert_eq!(session["outcome"]["kind"], "achievable");
}

#[test]
fn sigterm_shuts_down_cleanly() {
    let dir = tempfile::tempdir().unwrap();
    let database = dir.path().join("sessions.db");
    let mut server = Server::start(BINARY, &database, free_port());
    let (status, _) = server.request("POST", "/v1/sessions", Some(&museum()));
    assert_eq!(status, 202);
    let pid = server.child.as_ref().unwrap().id().to_string();
    assert!(Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .unwrap()
        .success());
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        if let Some(status) = server.child.as_mut().unwrap().try_wait().unwrap() {
            assert!(status.success(), "exit status {status}");
            break;
        }
        assert!(Instant::now() < deadline, "still running after SIGTERM");
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The contents of the README's ```sh blocks marked `<!-- test: {name} -->`
/// (the line before the block), in order.
fn readme_blocks(name: &str) -> Vec<String> {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"))
        .expect("README.md is readable");
    let marker = format!("<!-- test: {name} -->");
    let mut lines = readme.lines();
    let mut blocks = Vec::new();
    while let Some(line) = lines.next() {
        if line != marker {
            continue;
        }
        assert_eq!(
            lines.next(),
            Some("```sh"),
            "{marker} must precede a ```sh block"
        );
        let mut block = String::new();
        for line in lines.by_ref().take_while(|line| *line != "```") {
            block.push_str(line);
            block.push('\n');
        }
        blocks.push(block);
    }
    assert!(!blocks.is_empty(), "README.md has no block marked {marker}");
    blocks
}

/// Runs `bash -c script` from the repository root, stdin closed; kills it
/// after `limit`. Its exit status, standard output and standard error.
fn run_bash(script: &str, limit: Duration) -> (std::process::ExitStatus, String, String) {
    let dir = tempfile::tempdir().unwrap();
    let (out, err) = (dir.path().join("stdout"), dir.path().join("stderr"));
    let mut child = Command::new("bash")
        .args(["-c", script])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdin(Stdio::null())
        .stdout(std::fs::File::create(&out).unwrap())
        .stderr(std::fs::File::create(&err).unwrap())
        .spawn()
        .unwrap();
    let deadline = Instant::now() + limit;
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if Instant::now() > deadline {
            child.kill().unwrap();
            let _ = child.wait();
            panic!(
                "still running after {limit:?}: {script}\n{}",
                std::fs::read_to_string(&out).unwrap_or_default()
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let read = |path| std::fs::read_to_string(path).unwrap();
    (status, read(&out), read(&err))
}

/// The README's curl walk-through ("A session with curl"), as the reader
/// runs it: its blocks, run from the repository root in order against the
/// real binary (on a free port in place of localhost:8080), and
/// `examples/walkthrough.sh` is the same commands word for word.
#[test]
fn the_readme_walkthrough_works() {
    if Command::new("curl").arg("--version").output().is_err() {
        panic!("the walk-through needs curl");
    }
    let commands = readme_blocks("walkthrough").join("\n");
    let script = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/walkthrough.sh"
    ))
    .unwrap();
    assert!(
        script.ends_with(&commands),
        "examples/walkthrough.sh must end with the README's walk-through blocks, word for word:\n{commands}"
    );
    assert!(commands.contains("localhost:8080"), "{commands}");
    let dir = tempfile::tempdir().unwrap();
    let server = Server::start(BINARY, &dir.path().join("sessions.db"), free_port());
    let commands = commands.replace("localhost:8080", &format!("127.0.0.1:{}", server.port));
    let (status, stdout, stderr) = run_bash(
        &format!("set -euo pipefail\n{commands}"),
        Duration::from_secs(120),
    );
    assert!(status.success(), "{stdout}\n{stderr}");
    let lines: Vec<&str> = stdout.lines().collect();
    let json_line = |prefix: &str| -> Value {
        let line = lines
            .iter()
            .find(|line| line.starts_with(prefix))
            .unwrap_or_else(|| panic!("no line starting with {prefix} in:\n{stdout}"));
        serde_json::from_str(line).unwrap()
    };
    let created = json_line(r#"{"id":"#);
    assert_eq!(created["status"], "queued", "{created}");
    // The script itself, aimed at this server by the variable it reads.
    let script = Command::new("bash")
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/examples/walkthrough.sh"
        ))
        .env("IMPLICIT_GOALS_ADDR", format!("127.0.0.1:{}", server.port))
        .output()
        .unwrap();
    let said = String::from_utf8_lossy(&script.stdout);
    assert!(
        script.status.success(),
        "{said}\n{}",
        String::from_utf8_lossy(&script.stderr)
    );
    assert!(said.contains(r#""kind":"achievable""#), "{said}");
    let query = json_line(r#"{"state":"#);
    assert_eq!(query["state"], "centre", "the README's first question");
    assert_eq!(
        query["question"],
        "Do you want the route to pass through the city centre?"
    );
    let policy = json_line(r#"{"kind":"#);
    assert_eq!(policy["kind"], "achievable");
    assert_eq!(policy["subgoals"], json!(["street", "bridge", "square"]));
    // What the README says the outcome reads as.
    assert_eq!(policy["reach_probability"], 1.0);
    assert_eq!(policy["expected_steps"], 4.0);
    let route: Vec<&str> = (policy["route"].as_array().unwrap().iter())
        .map(|step| step["state"].as_str().unwrap())
        .collect();
    assert_eq!(route, ["hotel", "street", "bridge", "square", "museum"]);
    // The events of the finished session: one `outcome`, then the end.
    let events = stdout.split("event: ").skip(1).collect::<Vec<_>>();
    assert_eq!(events.len(), 1, "{stdout}");
    assert!(events[0].starts_with("outcome\n"), "{stdout}");
}

/// The README's commands without a server ("Without a server", "Models
/// from other tools"): every line of the blocks marked `test: cli`, run as
/// written from the repository root, with the debug binary for
/// `cargo run --release --`; and the grid figures the README quotes.
#[test]
fn the_readme_commands_without_a_server_work() {
    let prefix = "cargo run --release -- ";
    let mut grid = None;
    let mut ran = 0;
    for block in readme_blocks("cli") {
        for line in block
            .lines()
            .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
        {
            assert!(!line.ends_with('\\'), "one command per line: {line}");
            let args = line
                .strip_prefix(prefix)
                .unwrap_or_else(|| panic!("a `test: cli` command starts with `{prefix}`: {line}"));
            let (status, stdout, stderr) =
                run_bash(&format!("'{BINARY}' {args}"), Duration::from_secs(120));
            assert!(status.success(), "{line}\n{stderr}");
            let body: Value = serde_json::from_str(&stdout)
                .unwrap_or_else(|e| panic!("{line} prints JSON: {e}\n{stdout}"));
            assert!(body["candidates"].is_array(), "{line}: {body}");
            if args.starts_with("solve examples/grid/") {
                grid = Some(body);
            }
            ran += 1;
        }
    }
    assert!(ran >= 5, "{ran} commands");
    // "`solve --subgoals r0c2` asks 7 questions … and returns the policy for
    // the top route; the expected cost over all answers is 3.91 questions
    // against 8.78".
    let grid = grid.expect("the README solves the grid example");
    assert_eq!(grid["queries"].as_array().unwrap().len(), 7, "{grid}");
    assert_eq!(grid["outcome"]["kind"], "achievable");
    let cost = |key: &str| grid["expected_cost"][key].as_f64().unwrap();
    assert_eq!(format!("{:.2}", cost("strategy")), "3.91");
    assert_eq!(format!("{:.2}", cost("query_all")), "8.78");
}

/// Runs `implicit-goals bench ARGS --json` and parses its report.
fn bench_json(args: &[&str]) -> Value {
    let output = Command::new(BINARY)
        .arg("bench")
        .args(args)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    serde_json::from_slice(&output.stdout).unwrap()
}

#[test]
fn bench_json_has_the_documented_rows() {
    let small = [
        "--sizes", "4", "--humans", "3", "--trials", "2", "--seed", "5",
    ];
    let report = bench_json(&small);
    let rows = report["rows"].as_array().unwrap();
    let domains: Vec<&str> = rows.iter().map(|r| r["domain"].as_str().unwrap()).collect();
    assert_eq!(domains, ["maze", "four_rooms", "puddle", "rocks"]);
    for row in rows {
        for key in [
            "size",
            "humans",
            "trials",
            "candidates_mean",
            "unachievable_mean",
            "maximal_sets_mean",
            "queries_optimal_mean",
            "queries_optimal_sd",
            "queries_query_all_mean",
            "queries_query_all_sd",
            "reduction_pct",
            "failed",
            "values_exact_pct",
        ] {
            assert!(row[key].is_number(), "{key} in {row}");
        }
        for key in ["bottlenecks", "achievability", "strategy", "total"] {
            assert!(row["ms"][key].is_number(), "ms.{key} in {row}");
            let worst = row["ms_max"][key].as_f64().expect("ms_max has ms's keys");
            assert!(worst >= row["ms"][key].as_f64().unwrap(), "{row}");
        }
        assert_eq!(row["failed"], 0, "{row}");
        let exact = row["values_exact_pct"].as_f64().unwrap();
        assert!((0.0..=100.0).contains(&exact), "{row}");
        assert_eq!(row["size"], 4);
        assert_eq!(row["trials"], 2);
        let optimal = row["queries_optimal_mean"].as_f64().unwrap();
        assert!(
            optimal <= row["queries_query_all_mean"].as_f64().unwrap() + 1e-9,
            "{row}"
        );
        assert!(
            row.get("baseline_ms").is_none(),
            "no baseline keys without --baseline"
        );
    }
    // With the baseline every row adds its times and the speed ratio.
    let with_baseline = bench_json(&[
        "--domains",
        "rocks",
        "--sizes",
        "4",
        "--humans",
        "3",
        "--trials",
        "2",
        "--baseline",
    ]);
    let row = &with_baseline["rows"][0];
    assert!(row["baseline_ms"]["total"].is_number(), "{row}");
    assert!(row["speedup"].is_number(), "{row}");
    // The same seed gives the same instances.
    let again = bench_json(&small);
    for (a, b) in rows.iter().zip(again["rows"].as_array().unwrap()) {
        assert_eq!(a["candidates_mean"], b["candidates_mean"]);
        assert_eq!(a["queries_optimal_mean"], b["queries_optimal_mean"]);
    }
}

#[test]
fn a_second_process_on_the_same_database_fails_at_start() {
    let dir = tempfile::tempdir().unwrap();
    let database = dir.path().join("sessions.db");
    let _first = Server::start(BINARY, &database, free_port());
    let output = Command::new(BINARY)
        .args(["serve", "--addr", &format!("127.0.0.1:{}", free_port())])
        .arg("--database")
        .arg(format!("sqlite://{}", database.display()))
        .output()
        .unwrap();
    assert!(!output.status.success());
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("in use by another implicit-goals process"),
        "{stderr}"
    );
}

#[test]
fn serve_beyond_loopback_needs_a_token() {
    let dir = tempfile::tempdir().unwrap();
    let database = dir.path().join("sessions.db");
    let addr = format!("0.0.0.0:{}", free_port());
    let serve = || {
        let mut command = Command::new(BINARY);
        command
            .args(["serve", "--addr", &addr])
            .arg("--database")
            .arg(format!("sqlite://{}", database.display()))
            .env_remove("IMPLICIT_GOALS_API_TOKEN")
            .env_remove("IMPLICIT_GOALS_ADDR");
        command
    };
    let refused = serve().output().unwrap();
    assert!(!refused.status.success());
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(
        stderr.contains(&format!(
            "refusing to listen on {addr} without an API token"
        )) && stderr.contains("--api-token")
            && stderr.contains("IMPLICIT_GOALS_API_TOKEN"),
        "{stderr}"
    );
    assert!(!database.exists(), "it stops before it opens the database");
    // With a token it listens there.
    let mut child = serve()
        .env("IMPLICIT_GOALS_API_TOKEN", "a-token-for-this-test")
        .stdout(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let listening = std::io::BufRead::lines(std::io::BufReader::new(stdout))
        .map_while(Result::ok)
        .any(|line| line.contains("listening"));
    let _ = child.kill();
    let _ = child.wait();
    assert!(listening, "with a token, serve listens on {addr}");
}

/// Concurrent clients create sessions and answer while the server is
/// SIGKILLed and restarted: afterwards every acknowledged session and
/// answer is there, every computation finished, and SQLite's integrity
/// check passes.
#[test]
fn nothing_acknowledged_is_lost_across_kills_under_load() {
    const KILLS: usize = 3;
    let dir = tempfile::tempdir().unwrap();
    let database = dir.path().join("sessions.db");
    let port = free_port();
    let mut server = Server::start(BINARY, &database, port);
    let load = Load::start(6, &[port]);
    for _ in 0..KILLS {
        std::thread::sleep(Duration::from_millis(1500));
        server.kill();
        server = Server::start(BINARY, &database, port);
    }
    std::thread::sleep(Duration::from_millis(1000));
    let acknowledged = load.stop();
    let found = acknowledged.check(&[port]);
    server.kill();
    let integrity: String = tokio::runtime::Runtime::new().unwrap().block_on(async {
        let url = format!("sqlite://{}", database.display());
        let pool = sqlx::SqlitePool::connect(&url).await.unwrap();
        sqlx::query_scalar("PRAGMA integrity_check")
            .fetch_one(&pool)
            .await
            .unwrap()
    });
    assert_eq!(integrity, "ok");
    println!(
        "requests sent {}, kills survived {KILLS}, sessions acknowledged {} (all found, all computed), \
         answers acknowledged {} / found {found}, integrity_check {integrity}",
        acknowledged.requests,
        acknowledged.sessions.len(),
        acknowledged.answers.len()
    );
}

#[test]
fn backup_copies_a_live_database() {
    let dir = tempfile::tempdir().unwrap();
    let database = dir.path().join("sessions.db");
    let server = Server::start(BINARY, &database, free_port());
    let (_, created) = server.request("POST", "/v1/sessions", Some(&museum()));
    let id = created["id"].as_str().unwrap().to_owned();
    let computed = server.wait_computed(&id, Duration::from_secs(30));
    let copy = dir.path().join("copy.db");
    let status = Command::new(BINARY)
        .arg("backup")
        .arg("--database")
        .arg(format!("sqlite://{}", database.display()))
        .arg(&copy)
        .status()
        .unwrap();
    assert!(status.success());
    server.kill();
    // The copy serves the same session.
    let restored = Server::start(BINARY, &copy, free_port());
    let (status, session) = restored.request("GET", &format!("/v1/sessions/{id}"), None);
    assert_eq!(status, 200);
    assert_eq!(session, computed);
}

/// Keys and the token never reach the log, even at its most verbose: a
/// whole study's requests with them, and refused ones, leave none of them
/// in what the service wrote.
#[test]
fn keys_and_the_token_are_never_logged() {
    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    let log = dir.path().join("serve.log");
    let token = "the-operator-token-0123456789";
    let mut child = Command::new(BINARY)
        .args([
            "serve",
            "--addr",
            &format!("127.0.0.1:{port}"),
            "--api-token",
            token,
        ])
        .args(["--log-format", "json"])
        .arg("--database")
        .arg(format!(
            "sqlite://{}",
            dir.path().join("db.sqlite").display()
        ))
        .env("RUST_LOG", "trace")
        .stdout(std::fs::File::create(&log).unwrap())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let client = Server::client(port);
    let call = |method: &str, path: &str, body: Option<&Value>, key: &str| {
        let bearer = format!("Bearer {key}");
        for _ in 0..100 {
            if let Ok((status, _, body)) =
                client.try_exchange(method, path, body, &[("Authorization", &bearer)])
            {
                return (status, body);
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        panic!("the server did not answer");
    };
    let (status, scenario) = call("POST", "/v1/scenarios", Some(&museum()), token);
    assert_eq!(status, 202, "{scenario}");
    let id = scenario["id"].as_str().unwrap().to_owned();
    let join_key = scenario["join_key"].as_str().unwrap().to_owned();
    call("GET", &format!("/v1/scenarios/{id}?wait=25"), None, token);
    let join = json!({"scenario": id, "participant": "PID-1"});
    let (status, joined) = call("POST", "/v1/sessions", Some(&join), &join_key);
    assert_eq!(status, 201, "{joined}");
    let session = joined["id"].as_str().unwrap().to_owned();
    let session_key = joined["session_key"].as_str().unwrap().to_owned();
    let state = joined["next_query"]["state"].clone();
    let answer = json!({"state": state, "is_subgoal": false, "response_ms": 900});
    let path = format!("/v1/sessions/{session}/answers");
    assert_eq!(call("POST", &path, Some(&answer), &session_key).0, 200);
    // Refused ones too: a key for something else, and one that opens nothing.
    let study = format!("/v1/scenarios/{id}/sessions");
    assert_eq!(call("GET", &study, None, &session_key).0, 403);
    assert_eq!(
        call("GET", &study, None, "not-a-key-at-all-0123456789").0,
        401
    );
    let (status, replaced) = call("POST", &format!("/v1/scenarios/{id}/join-key"), None, token);
    assert_eq!(status, 200);
    let new_key = replaced["join_key"].as_str().unwrap().to_owned();
    let _ = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    let _ = child.wait();
    let written = std::fs::read_to_string(&log).unwrap();
    assert!(
        written.lines().count() > 10,
        "the log is verbose: {written}"
    );
    assert!(written.contains(&session), "the requests are in the log");
    for secret in [token, &join_key, &session_key, &new_key] {
        assert!(!written.contains(secret), "a secret is in the log");
    }
}

#[test]
fn json_logs_are_json_lines() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(BINARY)
        .args([
            "--addr",
            &format!("127.0.0.1:{}", free_port()),
            "--log-format",
            "json",
        ])
        .arg("--database")
        .arg(format!(
            "sqlite://{}",
            dir.path().join("db.sqlite").display()
        ))
        .env("RUST_LOG", "info")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let mut logs = std::io::BufReader::new(child.stdout.take().unwrap());
    // A watchdog so a silent server cannot hang the test.
    let pid = child.id().to_string();
    std::thread::spawn(move || {
        std::thread::sleep(Duration::from_secs(20));
        let _ = Command::new("kill").args(["-KILL", &pid]).status();
    });
    let mut line = String::new();
    std::io::BufRead::read_line(&mut logs, &mut line).unwrap();
    let _ = child.kill();
    let _ = child.wait();
    let entry: Value = serde_json::from_str(&line).unwrap_or_else(|e| panic!("{e}: {line}"));
    assert_eq!(entry["fields"]["message"], "listening", "{entry}");
    let addr = entry["fields"]["addr"].as_str().unwrap();
    assert_eq!(
        entry["fields"]["page"],
        format!("http://{addr}/"),
        "{entry}"
    );
}

/// `analyze` and the service give the same body for the same request, an
/// ordered policy's set included (the grid example at a small product
/// budget), apart from what belongs to one stored session.
#[test]
fn the_cli_and_the_service_give_the_same_bodies() {
    let dir = tempfile::tempdir().unwrap();
    let port = free_port();
    for budget in [None, Some("30")] {
        let database = dir
            .path()
            .join(format!("same-{}.db", budget.unwrap_or("default")));
        let mut serve = Command::new(BINARY);
        serve
            .args(["serve", "--addr", &format!("127.0.0.1:{port}")])
            .arg("--database")
            .arg(format!("sqlite://{}", database.display()))
            .env("RUST_LOG", "warn")
            .stdout(Stdio::null())
            .stderr(Stdio::null());
        let mut analyze = Command::new(BINARY);
        analyze.args([
            "analyze",
            "examples/grid/robot.json",
            "examples/grid/humans.json",
        ]);
        if let Some(states) = budget {
            serve.env("IMPLICIT_GOALS_MAX_PRODUCT_STATES", states);
            analyze.env("IMPLICIT_GOALS_MAX_PRODUCT_STATES", states);
        }
        let child = serve.spawn().expect("the binary starts");
        let server = Server {
            child: Some(child),
            port,
        };
        let deadline = Instant::now() + Duration::from_secs(30);
        while server.try_request("GET", "/healthz", None).is_err() {
            assert!(Instant::now() < deadline, "the server did not come up");
            std::thread::sleep(Duration::from_millis(50));
        }
        let (status, created) = server.request("POST", "/v1/sessions", Some(&grid()));
        assert_eq!(status, 202, "{created}");
        let served = server.wait_computed(created["id"].as_str().unwrap(), Duration::from_secs(30));
        let output = analyze.output().expect("analyze runs");
        assert!(
            output.status.success(),
            "{}",
            String::from_utf8_lossy(&output.stderr)
        );
        let printed: Value = serde_json::from_slice(&output.stdout).unwrap();
        for field in [
            "status",
            "options",
            "candidates",
            "unachievable",
            "maximal_sets",
            "expected_cost",
            "answers",
            "next_query",
            "outcome",
            "failure",
            "warnings",
        ] {
            assert_eq!(
                printed[field], served[field],
                "{field} with budget {budget:?}"
            );
        }
        let exact: Vec<&Value> = served["maximal_sets"]
            .as_array()
            .unwrap()
            .iter()
            .map(|set| &set["value_exact"])
            .collect();
        match budget {
            None => assert!(exact.iter().all(|e| **e == true), "{served}"),
            Some(_) => assert!(exact.iter().any(|e| **e == false), "{served}"),
        }
    }
}

/// `analyze … | head` closes the pipe early: the command ends quietly,
/// without a panic.
#[test]
fn a_closed_output_pipe_ends_the_cli_quietly() {
    // An open 60 x 60 grid and a human who sees it the same: no question,
    // and a policy of 3,600 rules, far more than a pipe holds.
    let dir = tempfile::tempdir().unwrap();
    let mut rows = vec![".".repeat(60); 60];
    rows[0].replace_range(0..1, "S");
    rows[59].replace_range(59..60, "G");
    let grid = json!({"grid": {"rows": rows}});
    let (robot, humans) = (
        dir.path().join("robot.json"),
        dir.path().join("humans.json"),
    );
    std::fs::write(&robot, grid.to_string()).unwrap();
    std::fs::write(&humans, json!([grid]).to_string()).unwrap();
    let mut child = Command::new(BINARY)
        .arg("analyze")
        .args([&robot, &humans])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    // Like `head -c 1`: read one byte, then close the pipe.
    let mut stdout = child.stdout.take().unwrap();
    let mut first = [0u8; 1];
    stdout.read_exact(&mut first).unwrap();
    drop(stdout);
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(output.status.success(), "{:?}: {stderr}", output.status);
}

#[test]
fn backup_of_a_postgresql_database_points_at_pg_dump() {
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("copy.db");
    let output = Command::new(BINARY)
        .args(["backup", "--database", "postgres://app@db.invalid/sessions"])
        .arg(&copy)
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let said = String::from_utf8_lossy(&output.stderr);
    assert!(said.contains("pg_dump --format=custom"), "{said}");
    assert!(!copy.exists());
}

#[test]
fn a_backup_never_writes_over_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let copy = dir.path().join("copy.db");
    std::fs::write(&copy, b"kept").unwrap();
    let output = Command::new(BINARY)
        .args(["backup", "--database"])
        .arg(format!("sqlite://{}", dir.path().join("live.db").display()))
        .arg(&copy)
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let said = String::from_utf8_lossy(&output.stderr);
    assert!(
        said.contains("already exists") && said.contains("choose another path"),
        "{said}"
    );
    assert_eq!(std::fs::read(&copy).unwrap(), b"kept");
}
