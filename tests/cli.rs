//! The command line a newcomer meets, through the real binary: the help,
//! the plain-text logs of a service whose output is not a terminal, and
//! what `analyze` and `solve` say about files in the wrong place.

use std::io::{BufRead, BufReader, Write};
use std::path::Path;
use std::process::{Command, Output, Stdio};

use implicit_goals_testkit::free_port;

fn binary() -> Command {
    Command::new(env!("CARGO_BIN_EXE_implicit-goals"))
}

/// Runs the binary with `args` and standard input closed.
fn run(args: &[&str]) -> Output {
    binary()
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdin(Stdio::null())
        .output()
        .expect("the binary runs")
}

fn stdout(output: &Output) -> String {
    String::from_utf8(output.stdout.clone()).unwrap()
}

fn stderr(output: &Output) -> String {
    String::from_utf8(output.stderr.clone()).unwrap()
}

#[test]
fn the_top_level_help_lists_the_commands_and_points_at_serve() {
    let output = run(&["--help"]);
    assert!(output.status.success());
    let help = stdout(&output);
    assert!(help.lines().count() <= 30, "{help}");
    for command in ["serve", "mcp", "analyze", "solve", "backup", "bench"] {
        assert!(
            help.lines()
                .any(|line| line.trim_start().starts_with(&format!("{command} "))),
            "{command} is not listed: {help}"
        );
    }
    assert!(help.contains("implicit-goals serve --help"), "{help}");
    assert!(help.contains("docs/glossary.md"), "{help}");
    assert!(!help.contains("--max-product-states"), "{help}");
    assert!(!help.contains("--database"), "{help}");
}

#[test]
fn the_budget_flags_say_what_happens_at_their_limit() {
    let help = stdout(&run(&["serve", "--help"]));
    assert!(help.contains("docs/glossary.md"), "{help}");
    let section = |flag: &str| {
        let start = help
            .find(&format!("      {flag} <"))
            .unwrap_or_else(|| panic!("{flag}"));
        let rest = &help[start + flag.len() + 6..];
        let end = rest.find("\n      --").unwrap_or(rest.len());
        rest[..end].split_whitespace().collect::<Vec<_>>().join(" ")
    };
    let product = section("--max-product-states");
    for words in [
        "robot states",
        "ordered policy",
        "fixed order",
        "value_exact: false",
    ] {
        assert!(product.contains(words), "{words:?} not in {product}");
    }
    let knowledge = section("--max-knowledge-states");
    for words in [
        "yes and no answers",
        "declared approximation",
        "upper bound",
        "warnings",
    ] {
        assert!(knowledge.contains(words), "{words:?} not in {knowledge}");
    }
    let candidates = section("--max-exact-candidates");
    assert!(
        candidates.contains("declared approximation"),
        "{candidates}"
    );
    let memory = section("--max-computation-memory");
    assert!(
        memory.contains("bytes") && memory.contains("failure"),
        "{memory}"
    );
    // `analyze` and `solve` take the same budgets with the same words.
    assert!(stdout(&run(&["analyze", "--help"])).contains("value_exact: false"));
}

#[test]
fn solve_says_it_asks_on_the_terminal_and_what_happens_without_one() {
    let help = stdout(&run(&["solve", "--help"]));
    let help = help.split_whitespace().collect::<Vec<_>>().join(" ");
    for words in [
        "on the terminal",
        "standard input must then be a terminal",
        "--subgoals",
    ] {
        assert!(
            help.to_lowercase().contains(&words.to_lowercase()),
            "{words:?} not in {help}"
        );
    }
    let output = run(&[
        "solve",
        "examples/museum/robot.json",
        "examples/museum/humans.json",
    ]);
    assert_eq!(output.status.code(), Some(2));
    assert!(output.stdout.is_empty());
    assert!(
        stderr(&output).contains("pass --subgoals"),
        "{}",
        stderr(&output)
    );
}

#[test]
fn files_in_the_wrong_place_say_which_shape_was_expected() {
    let (robot, humans) = ("examples/museum/robot.json", "examples/museum/humans.json");
    let swapped = run(&["analyze", humans, robot]);
    assert_eq!(swapped.status.code(), Some(2));
    let message = stderr(&swapped);
    assert!(
        message.contains("/robot: expected a model (an object with"),
        "{message}"
    );
    assert!(message.contains("got an array"), "{message}");
    assert!(
        message.contains("ROBOT and HUMANS look swapped"),
        "{message}"
    );
    assert!(!message.contains("/robot/0"), "{message}");

    let one_human = run(&["analyze", robot, robot]);
    assert_eq!(one_human.status.code(), Some(2));
    let message = stderr(&one_human);
    assert!(
        message.contains("/humans: expected an array of models, got an object"),
        "{message}"
    );
    assert!(message.contains("even for one model"), "{message}");
}

/// The first line of `log` that has `words`, within a few lines.
fn line_with(log: impl std::io::Read, words: &str) -> String {
    let mut lines = BufReader::new(log).lines();
    for _ in 0..20 {
        let line = lines.next().expect("a log line").expect("UTF-8 logs");
        if line.contains(words) {
            return line;
        }
    }
    panic!("no log line with {words:?}");
}

fn database(dir: &Path) -> String {
    format!("sqlite://{}", dir.join("sessions.db").display())
}

#[test]
fn text_logs_to_a_pipe_have_no_colour_codes() {
    let dir = tempfile::tempdir().unwrap();
    // No subcommand: the top level serves, with `serve`'s flags.
    let mut child = binary()
        .args(["--addr", &format!("127.0.0.1:{}", free_port())])
        .args(["--database", &database(dir.path())])
        .args(["--log-format", "text"])
        .env("RUST_LOG", "info")
        .env_remove("NO_COLOR")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let line = line_with(child.stdout.take().unwrap(), "listening");
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!line.contains("\x1b["), "{line:?}");
    assert!(line.contains("INFO"), "{line:?}");
}

#[test]
fn mcp_text_logs_to_a_pipe_have_no_colour_codes() {
    let dir = tempfile::tempdir().unwrap();
    // Standard output carries the protocol; the logs go to standard error.
    let mut child = binary()
        .args(["mcp", "--database", &database(dir.path())])
        .env("RUST_LOG", "info")
        .env_remove("NO_COLOR")
        .stdin(Stdio::piped())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // It says it serves once a client has introduced itself.
    let initialize = r#"{"jsonrpc": "2.0", "id": 1, "method": "initialize", "params":
        {"protocolVersion": "2025-06-18", "capabilities": {},
         "clientInfo": {"name": "test", "version": "0"}}}"#;
    let mut stdin = child.stdin.take().unwrap();
    writeln!(stdin, "{}", initialize.replace('\n', " ")).unwrap();
    stdin.flush().unwrap();
    let line = line_with(child.stderr.take().unwrap(), "serving MCP");
    drop(stdin);
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!line.contains("\x1b["), "{line:?}");
}
