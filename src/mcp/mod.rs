//! The Model Context Protocol face (README, "From an assistant"): the five session tools for
//! assistant back ends, over standard input and output
//! (`implicit-goals mcp`) or streamable HTTP (`/mcp` of `serve`).

mod schemas;
pub mod tools;

use std::sync::Arc;

use rmcp::handler::server::ServerHandler;
use rmcp::model::{
    CallToolRequestParams, CallToolResponse, Implementation, ListToolsResult,
    PaginatedRequestParams, ServerCapabilities, ServerConfig,
};
use rmcp::service::{RequestContext, RoleServer};
use rmcp::transport::streamable_http_server::session::never::NeverSessionManager;
use rmcp::transport::streamable_http_server::{StreamableHttpServerConfig, StreamableHttpService};
use rmcp::ErrorData;

use crate::state::AppState;

const INSTRUCTIONS: &str = "This server finds out what a user wants but never said. Create a \
session from the agent's model of the task and the ways the user might see it, then ask the \
user each question `next_question` gives, in its own words, and record each yes, no or not sure \
with `answer`, until the session is finished; `get_policy` then gives a plan that honours every \
place the user wants passed, or says which of them cannot all be honoured. When the user takes an \
answer back or changes it, `change_answer` records that, and the session goes on from there.";

/// The MCP server over the service's state: one per connection, cheap to
/// make.
#[derive(Clone)]
pub struct Assistant {
    state: AppState,
}

impl Assistant {
    /// A server over `state`.
    pub fn new(state: AppState) -> Self {
        Assistant { state }
    }
}

impl ServerHandler for Assistant {
    fn get_info(&self) -> ServerConfig {
        ServerConfig::new(ServerCapabilities::builder().enable_tools().build())
            .with_server_info(Implementation::new(
                env!("CARGO_PKG_NAME"),
                env!("CARGO_PKG_VERSION"),
            ))
            .with_instructions(INSTRUCTIONS)
    }

    async fn list_tools(
        &self,
        _request: Option<PaginatedRequestParams>,
        _context: RequestContext<RoleServer>,
    ) -> Result<ListToolsResult, ErrorData> {
        Ok(ListToolsResult::with_all_items(tools::list().to_vec()))
    }

    async fn call_tool(
        &self,
        request: CallToolRequestParams,
        _context: RequestContext<RoleServer>,
    ) -> Result<CallToolResponse, ErrorData> {
        let arguments = request.arguments.unwrap_or_default();
        Ok(tools::call(&self.state, &request.name, &arguments)
            .await
            .into())
    }
}

/// `/mcp`: streamable HTTP without MCP sessions (every request stands
/// alone and is answered with JSON), so that any process behind a load
/// balancer can answer it.
pub fn http_service(state: &AppState) -> StreamableHttpService<Assistant, NeverSessionManager> {
    let mut config = StreamableHttpServerConfig::default()
        .with_legacy_session_mode(false)
        .with_json_response(true)
        .with_max_request_body_bytes(state.settings.body_limit)
        .with_cancellation_token(state.shutdown.child_token());
    if state.settings.api_token.is_some() {
        // The token guards the route; the loopback-only `Host` check that
        // guards a tokenless local server against DNS rebinding would only
        // lock out a deployment's own host names.
        config = config.disable_allowed_hosts();
    }
    let state = state.clone();
    StreamableHttpService::new(
        move || Ok(Assistant::new(state.clone())),
        Arc::new(NeverSessionManager::default()),
        config,
    )
}
