//! The JSON Schemas of the tools' arguments and results, built from the
//! schemas `openapi.yaml` publishes (turned into JSON by `build.rs`), so
//! that a tool takes and gives exactly what the HTTP API does.

use std::collections::BTreeSet;
use std::sync::{Arc, OnceLock};

use serde_json::{json, Map, Value};

/// `components.schemas` of `openapi.yaml`.
fn components() -> &'static Map<String, Value> {
    static SCHEMAS: OnceLock<Map<String, Value>> = OnceLock::new();
    SCHEMAS.get_or_init(|| {
        serde_json::from_str(include_str!(concat!(
            env!("OUT_DIR"),
            "/openapi_schemas.json"
        )))
        .expect("build.rs writes a JSON object")
    })
}

const COMPONENT_PREFIX: &str = "#/components/schemas/";

/// Rewrites OpenAPI references to `$defs` ones, collecting their names.
fn relocate(value: &mut Value, named: &mut Vec<String>) {
    match value {
        Value::Object(map) => {
            if let Some(Value::String(target)) = map.get_mut("$ref") {
                if let Some(name) = target.strip_prefix(COMPONENT_PREFIX) {
                    named.push(name.to_owned());
                    *target = format!("#/$defs/{name}");
                }
            }
            map.values_mut().for_each(|v| relocate(v, named));
        }
        Value::Array(items) => items.iter_mut().for_each(|v| relocate(v, named)),
        _ => {}
    }
}

/// `root` with every component it refers to (transitively) under `$defs`.
pub fn with_definitions(mut root: Value) -> Arc<Map<String, Value>> {
    let mut pending = Vec::new();
    relocate(&mut root, &mut pending);
    let mut seen = BTreeSet::new();
    let mut definitions = Map::new();
    while let Some(name) = pending.pop() {
        if !seen.insert(name.clone()) {
            continue;
        }
        let mut schema = components()
            .get(&name)
            .unwrap_or_else(|| panic!("openapi.yaml has no schema {name}"))
            .clone();
        relocate(&mut schema, &mut pending);
        definitions.insert(name, schema);
    }
    let Value::Object(mut map) = root else {
        panic!("a tool schema is an object")
    };
    if !definitions.is_empty() {
        // Sorted, so that the tool list is the same on every call.
        let sorted: Map<String, Value> = seen
            .into_iter()
            .filter_map(|name| definitions.remove(&name).map(|s| (name, s)))
            .collect();
        map.insert("$defs".into(), Value::Object(sorted));
    }
    Arc::new(map)
}

/// A reference to the OpenAPI schema `name`.
pub fn component(name: &str) -> Value {
    json!({ "$ref": format!("{COMPONENT_PREFIX}{name}") })
}

/// An object schema with these properties, `required` ones and no others.
pub fn object(properties: Value, required: &[&str]) -> Value {
    json!({
        "type": "object",
        "properties": properties,
        "required": required,
        "additionalProperties": false,
    })
}

/// `schema` with exactly one of `fields` required.
pub fn one_of(mut schema: Value, fields: &[&str]) -> Value {
    let choices: Vec<Value> = fields.iter().map(|f| json!({"required": [f]})).collect();
    schema["oneOf"] = Value::Array(choices);
    schema
}

/// The `session_id` argument.
pub fn session_id() -> Value {
    json!({
        "type": "string",
        "description": "The `id` of the session, as `create_session` returned it.",
        "minLength": 1,
        "maxLength": 64,
        "pattern": "^[A-Za-z0-9_-]+$",
    })
}
