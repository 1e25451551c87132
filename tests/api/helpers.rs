//! `spawn_app()`: the real router over a fresh database (a SQLite file, or
//! a PostgreSQL database of its own), with typed helpers. Every response
//! is checked against `openapi.yaml`.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};
use std::time::Duration;

use axum::body::Body;
use axum::http::{Method, Request, StatusCode};
use axum::Router;
use http_body_util::BodyExt;
use implicit_goals::api::{router, OPENAPI_YAML, ROUTES};
use implicit_goals::app::{AppState, Settings};
use implicit_goals::server::prepare;
use implicit_goals::worker::{run_once, RunOnce};
use serde_json::{json, Value};
use tokio::task::JoinHandle;
use tower::ServiceExt;

/// The parsed OpenAPI document.
pub fn spec() -> &'static Value {
    static SPEC: OnceLock<Value> = OnceLock::new();
    SPEC.get_or_init(|| serde_yaml::from_str(OPENAPI_YAML).expect("openapi.yaml parses"))
}

/// Validates `instance` against the component schema at `reference`.
pub fn validate(reference: &str, instance: &Value) -> Result<(), String> {
    static VALIDATORS: OnceLock<Mutex<HashMap<String, Arc<jsonschema::Validator>>>> =
        OnceLock::new();
    let cache = VALIDATORS.get_or_init(Default::default);
    let cached = cache.lock().unwrap().get(reference).cloned();
    let validator = match cached {
        Some(validator) => validator,
        None => {
            let schema = json!({
                "$schema": "https://json-schema.org/draft/2020-12/schema",
                "$ref": reference,
                "components": spec()["components"],
            });
            let validator = Arc::new(
                jsonschema::validator_for(&schema).map_err(|e| format!("bad schema: {e}"))?,
            );
            cache
                .lock()
                .unwrap()
                .insert(reference.to_owned(), validator.clone());
            validator
        }
    };
    let errors: Vec<String> = validator
        .iter_errors(instance)
        .map(|e| format!("{} at {}", e, e.instance_path()))
        .collect();
    if errors.is_empty() {
        Ok(())
    } else {
        Err(errors.join("; "))
    }
}

/// The OpenAPI path template a concrete path matches, if any.
pub fn template_of(path: &str) -> Option<&'static str> {
    let path = path.split('?').next().unwrap_or(path);
    let segments: Vec<&str> = path.split('/').collect();
    ROUTES.iter().map(|(_, t)| *t).find(|template| {
        let parts: Vec<&str> = template.split('/').collect();
        parts.len() == segments.len()
            && parts
                .iter()
                .zip(&segments)
                .all(|(p, s)| (p.starts_with('{') && !s.is_empty()) || p == s)
    })
}

/// Checks a response against the operation's declared responses.
fn check_against_spec(method: &Method, path: &str, response: &TestResponse) {
    if method == Method::OPTIONS {
        return; // CORS preflights are answered by the CORS layer, not the API.
    }
    let status = response.status.as_u16().to_string();
    let problem = response
        .content_type
        .starts_with("application/problem+json");
    if response.status.is_client_error() || response.status.is_server_error() {
        assert!(
            problem,
            "{method} {path} -> {status} is not a problem body: {:?}",
            response.text
        );
        let reference = if response.status == StatusCode::UNPROCESSABLE_ENTITY {
            "#/components/schemas/ValidationProblem"
        } else {
            "#/components/schemas/Problem"
        };
        let body = response.json.as_ref().expect("problem bodies are JSON");
        validate(reference, body).unwrap_or_else(|e| panic!("{method} {path} -> {status}: {e}"));
        assert_eq!(body["status"], response.status.as_u16());
    }
    let Some(template) = template_of(path) else {
        assert_eq!(
            response.status,
            StatusCode::NOT_FOUND,
            "{method} {path} has no route"
        );
        return;
    };
    let operation = &spec()["paths"][template][method.as_str().to_ascii_lowercase()];
    if operation.is_null() {
        assert_eq!(
            response.status,
            StatusCode::METHOD_NOT_ALLOWED,
            "{method} {template}"
        );
        return;
    }
    let mut declared = operation["responses"][&status].clone();
    assert!(
        !declared.is_null(),
        "{method} {template} answered {status}, which openapi.yaml does not declare"
    );
    if let Some(reference) = declared["$ref"].as_str() {
        let name = reference.rsplit('/').next().unwrap();
        declared = spec()["components"]["responses"][name].clone();
    }
    let content = &declared["content"];
    if content.is_null() {
        assert!(
            response.body.is_empty(),
            "{method} {template} -> {status} should have no body"
        );
        return;
    }
    let media = response
        .content_type
        .split(';')
        .next()
        .unwrap_or("")
        .trim()
        .to_owned();
    let schema = &content[&media]["schema"];
    assert!(
        !schema.is_null(),
        "{method} {template} -> {status} sent undeclared {media}"
    );
    if let (Some(reference), Some(body)) = (schema["$ref"].as_str(), response.json.as_ref()) {
        validate(reference, body)
            .unwrap_or_else(|e| panic!("{method} {template} -> {status}: {e}\n{body}"));
    }
}

/// A response, read whole.
#[derive(Debug)]
pub struct TestResponse {
    pub status: StatusCode,
    pub content_type: String,
    pub headers: axum::http::HeaderMap,
    pub body: Vec<u8>,
    pub text: String,
    pub json: Option<Value>,
}

impl TestResponse {
    pub fn json(&self) -> &Value {
        self.json
            .as_ref()
            .unwrap_or_else(|| panic!("not JSON: {}", self.text))
    }
}

/// The app under test.
pub struct TestApp {
    pub router: Router,
    pub state: AppState,
    pub database: String,
    worker: Option<JoinHandle<()>>,
    _dir: Option<tempfile::TempDir>,
}

impl Drop for TestApp {
    fn drop(&mut self) {
        self.state.shutdown.cancel();
        if let Some(worker) = self.worker.take() {
            worker.abort();
        }
    }
}

/// Logs only with `TEST_LOG` set.
fn init_test_logging() {
    static INIT: OnceLock<()> = OnceLock::new();
    INIT.get_or_init(|| {
        if std::env::var_os("TEST_LOG").is_some() {
            implicit_goals::server::init_logging(
                implicit_goals::server::LogFormat::Text,
                implicit_goals::server::LogOutput::Stdout,
            );
        }
    });
}

/// A fresh app with default settings and no background worker: tests
/// compute queued sessions with [`TestApp::wait_computed`].
pub async fn spawn_app() -> TestApp {
    spawn_app_with(Settings::default(), false).await
}

/// The store a test binary runs on (each binary names one).
#[allow(dead_code)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StoreKind {
    Sqlite,
    Postgres,
}

/// A fresh app over a new database: a file, or on PostgreSQL a database of
/// its own (on SQLite, said loudly, when no PostgreSQL server is here).
pub async fn spawn_app_with(settings: Settings, worker: bool) -> TestApp {
    if crate::STORE == StoreKind::Postgres {
        if let Some(database) = crate::postgres::fresh_database().await {
            return open_app(settings, &database, worker).await;
        }
        static SAID: OnceLock<()> = OnceLock::new();
        SAID.get_or_init(|| {
            eprintln!("\n!!! NO POSTGRESQL: the PostgreSQL API tests run on SQLite instead !!!\n")
        });
    }
    let dir = tempfile::tempdir().expect("a temporary directory");
    let database = format!("sqlite://{}", dir.path().join("test.db").display());
    let mut app = open_app(settings, &database, worker).await;
    app._dir = Some(dir);
    app
}

/// An app over an existing database (a restart).
pub async fn open_app(settings: Settings, database: &str, worker: bool) -> TestApp {
    init_test_logging();
    let state = prepare(settings, database).await.expect("the app starts");
    let worker = worker.then(|| tokio::spawn(implicit_goals::worker::run(state.clone())));
    TestApp {
        router: router(state.clone()),
        state,
        database: database.to_owned(),
        worker,
        _dir: None,
    }
}

/// Opens an app over a database another app in this process just dropped,
/// waiting for its worker to let go of the file lock.
pub async fn reopen_app(settings: Settings, database: &str) -> TestApp {
    for _ in 0..200 {
        match prepare(settings.clone(), database).await {
            Ok(state) => {
                return TestApp {
                    router: router(state.clone()),
                    state,
                    database: database.to_owned(),
                    worker: None,
                    _dir: None,
                };
            }
            Err(implicit_goals::server::ServeError::InUse { .. }) => {
                tokio::time::sleep(Duration::from_millis(10)).await;
            }
            Err(e) => panic!("{e}"),
        }
    }
    panic!("the database stayed locked");
}

impl TestApp {
    /// How many rows a table of the app's database holds.
    pub async fn count_rows(&self, table: &str) -> i64 {
        let query = format!("SELECT COUNT(*) FROM {table}");
        if implicit_goals::store::is_postgres_url(&self.database) {
            let db = sqlx::PgPool::connect(&self.database).await.unwrap();
            let count = sqlx::query_scalar(&query).fetch_one(&db).await.unwrap();
            db.close().await;
            count
        } else {
            let db = sqlx::SqlitePool::connect(&self.database).await.unwrap();
            let count = sqlx::query_scalar(&query).fetch_one(&db).await.unwrap();
            db.close().await;
            count
        }
    }

    /// Takes ownership of the database's directory, so it outlives the app.
    pub fn take_dir(&mut self) -> Option<tempfile::TempDir> {
        self._dir.take()
    }

    /// Starts the worker of an app spawned without one.
    pub fn start_worker(&mut self) {
        if self.worker.is_none() {
            self.worker = Some(tokio::spawn(implicit_goals::worker::run(
                self.state.clone(),
            )));
        }
    }

    /// Sends a request through the real router and checks the response
    /// against openapi.yaml.
    pub async fn send(
        &self,
        method: Method,
        path: &str,
        content_type: Option<&str>,
        body: Vec<u8>,
    ) -> TestResponse {
        let headers: Vec<(&str, &str)> = content_type
            .map(|ct| ("content-type", ct))
            .into_iter()
            .collect();
        self.send_with(method, path, &headers, body).await
    }

    /// Sends a request with the given headers.
    pub async fn send_with(
        &self,
        method: Method,
        path: &str,
        headers: &[(&str, &str)],
        body: Vec<u8>,
    ) -> TestResponse {
        let mut request = Request::builder().method(method.clone()).uri(path);
        for (name, value) in headers {
            request = request.header(*name, *value);
        }
        let response = self
            .router
            .clone()
            .oneshot(request.body(Body::from(body)).unwrap())
            .await
            .expect("the router answers");
        let status = response.status();
        let headers = response.headers().clone();
        let content_type = headers
            .get("content-type")
            .and_then(|v| v.to_str().ok())
            .unwrap_or("")
            .to_owned();
        let body = response
            .into_body()
            .collect()
            .await
            .unwrap()
            .to_bytes()
            .to_vec();
        let text = String::from_utf8_lossy(&body).into_owned();
        let json = serde_json::from_slice(&body).ok();
        let response = TestResponse {
            status,
            content_type,
            headers,
            body,
            text,
            json,
        };
        check_against_spec(&method, path, &response);
        response
    }

    pub async fn get(&self, path: &str) -> TestResponse {
        self.send(Method::GET, path, None, Vec::new()).await
    }

    pub async fn delete(&self, path: &str) -> TestResponse {
        self.send(Method::DELETE, path, None, Vec::new()).await
    }

    pub async fn post(&self, path: &str, body: &Value) -> TestResponse {
        self.send(
            Method::POST,
            path,
            Some("application/json"),
            serde_json::to_vec(body).unwrap(),
        )
        .await
    }

    /// Creates a session; returns its id.
    pub async fn create(&self, body: &Value) -> String {
        let response = self.post("/v1/sessions", body).await;
        assert_eq!(response.status, StatusCode::ACCEPTED, "{}", response.text);
        response.json()["id"].as_str().unwrap().to_owned()
    }

    /// The session once it is no longer queued or computing. Without a
    /// background worker the queued sessions are computed here, one
    /// `worker::run_once` at a time; with one, this polls.
    pub async fn wait_computed(&self, id: &str) -> Value {
        if self.worker.is_none() {
            while let RunOnce::Computed(_) = run_once(&self.state).await.expect("the store works") {
            }
        }
        for _ in 0..3000 {
            let response = self.get(&format!("/v1/sessions/{id}")).await;
            assert_eq!(response.status, StatusCode::OK, "{}", response.text);
            let status = response.json()["status"].as_str().unwrap().to_owned();
            if status != "queued" && status != "computing" {
                return response.json().clone();
            }
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
        panic!("session {id} was not computed in time");
    }

    pub async fn answer(&self, id: &str, state: &str, is_subgoal: bool) -> TestResponse {
        self.post(
            &format!("/v1/sessions/{id}/answers"),
            &json!({"state": state, "is_subgoal": is_subgoal}),
        )
        .await
    }
}

/// The museum example of `examples/museum` as a request body.
pub fn museum() -> Value {
    let robot: Value =
        serde_json::from_str(include_str!("../../examples/museum/robot.json")).unwrap();
    let humans: Value =
        serde_json::from_str(include_str!("../../examples/museum/humans.json")).unwrap();
    json!({"robot": robot, "humans": humans})
}

/// The grid example of `examples/grid` as a request body.
pub fn grid() -> Value {
    let robot: Value =
        serde_json::from_str(include_str!("../../examples/grid/robot.json")).unwrap();
    let humans: Value =
        serde_json::from_str(include_str!("../../examples/grid/humans.json")).unwrap();
    json!({"robot": robot, "humans": humans})
}
