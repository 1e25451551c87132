//! The `implicit-goals` binary: boots the service or runs a CLI command.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use implicit_goals::bench::{self, BenchConfig};
use implicit_goals::cli;
use implicit_goals::server::{self, BudgetConfig, ServeConfig, ServeError, ServiceConfig};

#[derive(Parser)]
#[command(
    name = "implicit-goals",
    version,
    about,
    args_conflicts_with_subcommands = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// With no subcommand, the service runs with these options.
    #[command(flatten)]
    serve: ServeConfig,
}

#[derive(Subcommand)]
enum Command {
    /// Serves the HTTP API (the default with no subcommand).
    Serve(ServeConfig),
    /// Serves the MCP tools on standard input and output (for assistant back ends).
    Mcp(ServiceConfig),
    /// Computes everything before the first answer and prints the session body.
    Analyze {
        /// The robot's model (JSON).
        robot: PathBuf,
        /// A JSON array of human models.
        humans: PathBuf,
        /// The `options` object of the API (JSON).
        #[arg(long)]
        options: Option<PathBuf>,
        /// Budgets, as for `serve`.
        #[command(flatten)]
        budget: BudgetConfig,
    },
    /// Asks until finished and prints the finished session body with `queries`.
    Solve {
        /// The robot's model (JSON).
        robot: PathBuf,
        /// A JSON array of human models.
        humans: PathBuf,
        /// The `options` object of the API (JSON).
        #[arg(long)]
        options: Option<PathBuf>,
        /// Answer as a user whose true implicit subgoals are these ids.
        #[arg(long, value_name = "ID,ID,...")]
        subgoals: Option<String>,
        /// Budgets, as for `serve`.
        #[command(flatten)]
        budget: BudgetConfig,
    },
    /// Writes a consistent copy of the database, safe while the service runs.
    Backup {
        /// SQLite database URL to copy.
        #[arg(
            long,
            env = "DATABASE_URL",
            default_value = "sqlite://implicit-goals.db"
        )]
        database: String,
        /// The copy's path; it must not exist yet.
        destination: PathBuf,
    },
    /// The paper's experiment on the benchmark domains (see docs/method.md).
    Bench {
        /// What to run.
        #[command(flatten)]
        config: BenchConfig,
        /// Print `{"rows": [...]}` instead of a table.
        #[arg(long)]
        json: bool,
    },
}

fn print(result: Result<serde_json::Value, cli::CliError>) -> ExitCode {
    match result {
        Ok(value) => write_out(&format!(
            "{}\n",
            serde_json::to_string_pretty(&value).expect("a JSON value serializes")
        )),
        Err(error) => {
            eprintln!("error: {error}");
            ExitCode::from(2)
        }
    }
}

/// Writes `text` to standard output. A reader that closed the pipe early
/// (`… | head`) has what it wanted: that ends the command quietly, where
/// `println!` would panic.
fn write_out(text: &str) -> ExitCode {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: cannot write the output: {e}");
            ExitCode::from(1)
        }
    }
}

fn main() -> ExitCode {
    let args = Cli::parse();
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
        Some(Command::Mcp(config)) => run(implicit_goals::mcp::run_stdio(config)),
        Some(Command::Backup {
            database,
            destination,
        }) => backup(&database, &destination),
        Some(Command::Bench { config, json }) => {
            let report = match bench::run(&config, &mut bench::progress_bar()) {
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
                write_out(&bench::table(&report))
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
    if implicit_goals::store::is_postgres_url(database) {
        eprintln!("error: {}", implicit_goals::store::PG_BACKUP);
        return ExitCode::from(2);
    }
    let copy = async {
        let options = implicit_goals::store::StoreOptions::default();
        let store = implicit_goals::store::Store::connect(database, options).await?;
        store.backup(&destination.to_string_lossy()).await?;
        store.close().await;
        Ok::<(), sqlx::Error>(())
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
