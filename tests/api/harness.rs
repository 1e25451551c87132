//! `spawn_app(store)`: the real router over a fresh database (a SQLite
//! file, or a PostgreSQL database of its own), with typed helpers. Every
//! response is checked against `openapi.yaml` (`conformance`).
//! `on_both_stores!` turns test bodies that take a [`Store`] into one test
//! per store.

use std::sync::OnceLock;
use std::time::Duration;

use axum::body::Body;
use axum::http::{Method, Request, StatusCode};
use axum::Router;
use http_body_util::BodyExt;
use implicit_goals::api::router;
use implicit_goals::runtime::startup::prepare;
use implicit_goals::runtime::worker::{run_once, RunOnce};
use implicit_goals::settings::Settings;
use implicit_goals::state::AppState;
use implicit_goals_testkit::postgres;
use serde_json::{json, Value};
use tokio::task::JoinHandle;
use tower::ServiceExt;

use crate::conformance::check_against_spec;

/// The store a test runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Store {
    Sqlite,
    Postgres,
}

/// For each `name`, a module `name` with the tests `sqlite` and `postgres`
/// that run `async fn name(store: Store)` on that store. Without a
/// PostgreSQL server the `postgres` ones pass at once, after one loud line
/// (`implicit_goals_testkit::postgres`).
macro_rules! on_both_stores {
    ($($name:ident),* $(,)?) => {$(
        mod $name {
            #[tokio::test]
            async fn sqlite() {
                super::$name($crate::harness::Store::Sqlite).await;
            }

            #[tokio::test]
            async fn postgres() {
                if implicit_goals_testkit::postgres::available() {
                    super::$name($crate::harness::Store::Postgres).await;
                }
            }
        }
    )*};
}
pub(crate) use on_both_stores;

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
            implicit_goals::runtime::logging::init_logging(
                implicit_goals::runtime::logging::LogFormat::Text,
                implicit_goals::runtime::logging::LogOutput::Stdout,
            );
        }
    });
}

/// A fresh app on `store` with default settings and no background worker:
/// tests compute queued sessions with [`TestApp::wait_computed`].
pub async fn spawn_app(store: Store) -> TestApp {
    spawn_app_with(store, Settings::default(), false).await
}

/// A fresh app over a new database: a file, or on PostgreSQL a database of
/// its own.
pub async fn spawn_app_with(store: Store, settings: Settings, worker: bool) -> TestApp {
    if store == Store::Postgres {
        let database = postgres::fresh_database()
            .await
            .expect("on_both_stores! runs PostgreSQL tests only with a server");
        return open_app(settings, &database, worker).await;
    }
    let dir = tempfile::tempdir().expect("a temporary directory");
    let database = format!("sqlite://{}", dir.path().join("test.db").display());
    let mut app = open_app(settings, &database, worker).await;
    app._dir = Some(dir);
    app
}

/// An app over an existing database (a restart).
async fn open_app(settings: Settings, database: &str, worker: bool) -> TestApp {
    init_test_logging();
    let state = prepare(settings, database).await.expect("the app starts");
    let worker = worker.then(|| tokio::spawn(implicit_goals::runtime::worker::run(state.clone())));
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
            Err(implicit_goals::runtime::startup::ServeError::InUse { .. }) => {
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
            self.worker = Some(tokio::spawn(implicit_goals::runtime::worker::run(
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

    /// Computes the queued sessions after `delay` (for an app without a
    /// worker, so that a held request is seen to be woken by the end).
    pub async fn compute_after(&self, delay: Duration) {
        tokio::time::sleep(delay).await;
        while let RunOnce::Computed(_) = run_once(&self.state).await.expect("the store works") {}
    }

    pub async fn answer(&self, id: &str, state: &str, is_subgoal: bool) -> TestResponse {
        self.post(
            &format!("/v1/sessions/{id}/answers"),
            &json!({"state": state, "is_subgoal": is_subgoal}),
        )
        .await
    }
}
