//! Checks every response of the API tests against `openapi.yaml`: its
//! status is declared for the operation and its body fits the declared
//! schema.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use axum::http::{Method, StatusCode};
use implicit_goals::api::{OPENAPI_YAML, ROUTES};
use serde_json::{json, Value};

use crate::harness::TestResponse;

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
pub fn check_against_spec(method: &Method, path: &str, response: &TestResponse) {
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
