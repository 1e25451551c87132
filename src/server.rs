//! The two ways the service runs: `serve` (the HTTP API with the page and
//! MCP at `/mcp`) and `mcp` (the MCP tools on standard input and output),
//! each with its background tasks and a graceful shutdown on SIGINT or
//! SIGTERM.

use std::future::Future;

use tokio::net::TcpListener;
use tracing::info;

use crate::flags::{ServeConfig, ServiceConfig};
use crate::mcp::Assistant;
use crate::runtime::background::Background;
use crate::runtime::logging::{init_logging, LogOutput};
use crate::runtime::signals::shutdown_signal;
use crate::runtime::startup::{check_exposure, prepare, ServeError};
use crate::state::AppState;

/// Serves on `listener` until `shutdown` resolves, then lets in-flight
/// requests finish and the worker store its state before returning.
pub async fn serve(
    state: AppState,
    listener: TcpListener,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> Result<(), ServeError> {
    let background = Background::start(&state);
    let app = crate::api::router(state.clone());
    let addr = listener.local_addr()?;
    // The page's address, for the person who just started the service: on
    // all addresses, this machine's own.
    let page = match addr.ip().is_unspecified() {
        true => std::net::SocketAddr::from((std::net::Ipv4Addr::LOCALHOST, addr.port())),
        false => addr,
    };
    info!(%addr, page = %format!("http://{page}/"), "listening");
    let token = state.shutdown.clone();
    axum::serve(listener, app)
        .with_graceful_shutdown(async move {
            shutdown.await;
            token.cancel();
        })
        .await?;
    background.stop().await;
    Ok(())
}

/// `implicit-goals serve`.
pub async fn run(config: ServeConfig) -> Result<(), ServeError> {
    init_logging(config.service.log_format, LogOutput::Stdout);
    let settings = config.settings();
    check_exposure(config.addr, settings.api_token.as_deref())?;
    let state = prepare(settings, &config.service.database).await?;
    let listener = TcpListener::bind(config.addr).await?;
    serve(state, listener, shutdown_signal()).await
}

/// `implicit-goals mcp`: the tools over standard input and output, on the
/// database `--database` names, until the client closes the connection
/// or the process is told to stop. Logs go to standard error: standard
/// output carries protocol messages only.
pub async fn run_mcp(config: ServiceConfig) -> Result<(), ServeError> {
    use rmcp::ServiceExt;
    init_logging(config.log_format, LogOutput::Stderr);
    let state = prepare(config.settings(), &config.database).await?;
    let background = Background::start(&state);
    let running = Assistant::new(state.clone())
        .serve(rmcp::transport::stdio())
        .await
        .map_err(|e| ServeError::Mcp(e.to_string()))?;
    tracing::info!("serving MCP on standard input and output");
    let cancel = running.cancellation_token();
    tokio::select! {
        _ = running.waiting() => {}
        _ = shutdown_signal() => cancel.cancel(),
    }
    background.stop().await;
    Ok(())
}
