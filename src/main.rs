//! The `implicit-goals` binary: boots the service or runs a CLI command.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

use implicit_goals::cli;
use implicit_goals::experiment::{self, BenchConfig};
use implicit_goals::flags::{BudgetConfig, ServeConfig, ServiceConfig};
use implicit_goals::runtime::startup::ServeError;
use implicit_goals::server;
use implicit_goals::settings::{DEFAULT_DATABASE, DEFAULT_LEASE_SECS};
use implicit_goals::store::{self, Store, StoreOptions};

// Every request allocates and frees rows, JSON and bodies on several
// threads; glibc's allocator spent about a seventh of an answer's CPU.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// What the top-level help says below the commands.
const AFTER_HELP: &str = "\
With no command, implicit-goals serves, as `implicit-goals serve` does, and takes
the same flags (address, database, budgets, ...). They are listed by

  implicit-goals serve --help

Each command's own --help says more. The words of the flags and of the answers
(candidate, product states, ordered policy, declared approximation, ...) are
explained in docs/glossary.md.";

#[derive(Parser)]
#[command(
    name = "implicit-goals",
    version,
    about,
    override_usage = "implicit-goals <COMMAND> [ARGS]...\n       \
                      implicit-goals [SERVE FLAGS]...   (the same as `implicit-goals serve`)",
    after_help = AFTER_HELP,
    args_conflicts_with_subcommands = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// With no subcommand, the service runs with these options (hidden
    /// from this help: `serve --help` lists them).
    #[command(flatten)]
    serve: ServeConfig,
}

#[derive(Subcommand)]
enum Command {
    /// Serves the HTTP API, the web page and MCP at /mcp (the default).
    ///
    /// Listens on --addr, keeps sessions in --database, and logs one line
    /// when it listens; SIGINT or SIGTERM stop it cleanly. Every flag can
    /// also come from the environment variable shown beside it. The words
    /// of the budget flags (product states, ordered policy, knowledge
    /// states, declared approximation) are explained in docs/glossary.md.
    Serve(ServeConfig),
    /// Serves the MCP tools on standard input and output, for assistant back ends.
    ///
    /// Standard output carries the protocol; the logs go to standard error.
    /// The flags are those of `serve` without --addr, --api-token and
    /// --cors-origins.
    Mcp(ServiceConfig),
    /// Prints what a session computes before its first question; no server.
    ///
    /// The session body as `GET /v1/sessions/{id}` gives it right after the
    /// computation: the candidates, the unachievable ones, the maximal
    /// achievable sets, the expected costs and the first question. Asks
    /// nothing. Bad input is reported with the field's pointer in the
    /// API's body (`/robot/...`, `/humans/2/...`) and exit status 2.
    Analyze {
        /// The robot's model: one JSON object.
        robot: PathBuf,
        /// The human models: a JSON array of models, even for one.
        humans: PathBuf,
        /// The `options` object of the API (JSON).
        #[arg(long)]
        options: Option<PathBuf>,
        /// Budgets, as for `serve`.
        #[command(flatten)]
        budget: BudgetConfig,
    },
    /// Asks the questions on the terminal, then prints the finished session; no server.
    ///
    /// Without --subgoals, each question is written to standard error with
    /// the reason it is asked, and read back as y, n or ? (not sure) from standard input,
    /// until the session is finished. Standard input must then be a
    /// terminal: otherwise (a pipe, a file, /dev/null) `solve` asks nothing
    /// and stops with exit status 2, saying to pass --subgoals. With
    /// --subgoals, nothing is asked: each question is answered yes exactly
    /// when its state is listed.
    ///
    /// Prints the finished session body as JSON on standard output, with
    /// `queries`: the states asked, in order.
    Solve {
        /// The robot's model: one JSON object.
        robot: PathBuf,
        /// The human models: a JSON array of models, even for one.
        humans: PathBuf,
        /// The `options` object of the API (JSON).
        #[arg(long)]
        options: Option<PathBuf>,
        /// Answer for a user whose true implicit subgoals are these state
        /// ids (comma-separated), instead of asking on the terminal.
        #[arg(long, value_name = "ID,ID,...")]
        subgoals: Option<String>,
        /// Budgets, as for `serve`.
        #[command(flatten)]
        budget: BudgetConfig,
    },
    /// Writes a consistent copy of the SQLite database, safe while the service runs.
    Backup {
        /// SQLite database URL to copy.
        #[arg(long, env = "DATABASE_URL", default_value = DEFAULT_DATABASE)]
        database: String,
        /// The copy's path; it must not exist yet.
        destination: PathBuf,
    },
    /// Runs the paper's experiment on the benchmark domains (see docs/method.md).
    Bench {
        /// What to run.
        #[command(flatten)]
        config: BenchConfig,
        /// Print `{"rows": [...]}` instead of a table.
        #[arg(long)]
        json: bool,
    },
}

/// Writes a command's result to standard output as pretty JSON, straight
/// from the value (a long corridor's body is tens of megabytes), or its
/// error to standard error.
fn print(result: Result<impl serde::Serialize, cli::CliError>) -> ExitCode {
    use std::io::Write;
    let value = match result {
        Ok(value) => value,
        Err(error) => {
            eprintln!("error: {error}");
            return ExitCode::from(2);
        }
    };
    let mut out = std::io::BufWriter::with_capacity(1 << 16, std::io::stdout().lock());
    let written = serde_json::to_writer_pretty(&mut out, &value)
        .map_err(std::io::Error::from)
        .and_then(|()| out.write_all(b"\n"))
        .and_then(|()| out.flush());
    write_result(written)
}

/// Writes `text` to standard output. A reader that closed the pipe early
/// (`… | head`) has what it wanted: that ends the command quietly, where
/// `println!` would panic.
fn write_out(text: &str) -> ExitCode {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    write_result(out.write_all(text.as_bytes()).and_then(|()| out.flush()))
}

/// The exit status of writing the output.
fn write_result(written: std::io::Result<()>) -> ExitCode {
    match written {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: cannot write the output: {e}");
            ExitCode::from(1)
        }
    }
}

/// The command line. The top level takes `serve`'s flags (it serves when
/// no command is given) but its help shows only the commands.
fn parse() -> Cli {
    let command = Cli::command().mut_args(|arg| arg.hide(true));
    let matches = command.get_matches();
    Cli::from_arg_matches(&matches).unwrap_or_else(|error| error.exit())
}

fn main() -> ExitCode {
    let args = parse();
    match args.command {
        Some(Command::Analyze {
            robot,
            humans,
            options,
            budget,
        }) => print(cli::analyze(
            &robot,
            &humans,
            options.as_deref(),
            budget.budget(),
        )),
        Some(Command::Solve {
            robot,
            humans,
            options,
            subgoals,
            budget,
        }) => print(cli::solve(
            &robot,
            &humans,
            options.as_deref(),
            subgoals.as_deref(),
            budget.budget(),
        )),
        Some(Command::Serve(config)) => serve(config),
        Some(Command::Mcp(config)) => run(server::run_mcp(config)),
        Some(Command::Backup {
            database,
            destination,
        }) => backup(&database, &destination),
        Some(Command::Bench { config, json }) => {
            let report = match experiment::run(&config, &mut experiment::progress_bar()) {
                Ok(report) => report,
                Err(error) => {
                    eprintln!("error: {error}");
                    return ExitCode::from(1);
                }
            };
            if json {
                write_out(&format!(
                    "{}\n",
                    serde_json::to_string_pretty(&report).expect("the report serializes")
                ))
            } else {
                write_out(&experiment::report::table(&report))
            }
        }
        None => serve(args.serve),
    }
}

fn serve(config: ServeConfig) -> ExitCode {
    run(server::run(config))
}

/// Runs a face of the service to its end on a fresh runtime.
fn run(face: impl std::future::Future<Output = Result<(), ServeError>>) -> ExitCode {
    let runtime = match tokio::runtime::Runtime::new() {
        Ok(runtime) => runtime,
        Err(error) => {
            eprintln!("error: cannot start the runtime: {error}");
            return ExitCode::from(1);
        }
    };
    match runtime.block_on(face) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error}");
            ExitCode::from(1)
        }
    }
}

fn backup(database: &str, destination: &std::path::Path) -> ExitCode {
    if store::is_postgres_url(database) {
        eprintln!("error: {}", store::PG_BACKUP);
        return ExitCode::from(2);
    }
    // SQLite refuses to write over a file; say so in our words, before
    // connecting.
    if destination.exists() {
        eprintln!(
            "error: {} already exists: a backup is written to a new file; choose another path or remove it",
            destination.display()
        );
        return ExitCode::from(2);
    }
    let copy = async {
        let options = StoreOptions {
            lease: std::time::Duration::from_secs(DEFAULT_LEASE_SECS),
        };
        let store = Store::connect(database, options).await?;
        store.backup(&destination.to_string_lossy()).await?;
        store.close().await;
        Ok::<(), implicit_goals::store::StoreError>(())
    };
    let result = tokio::runtime::Runtime::new().map(|runtime| runtime.block_on(copy));
    match result {
        Ok(Ok(())) => {
            eprintln!("backed up {database} to {}", destination.display());
            ExitCode::SUCCESS
        }
        Ok(Err(error)) => {
            eprintln!("error: backup failed: {error}");
            ExitCode::from(1)
        }
        Err(error) => {
            eprintln!("error: cannot start the runtime: {error}");
            ExitCode::from(1)
        }
    }
}
