//! Turns the schemas of `openapi.yaml` into JSON at build time, so that the
//! MCP tools describe their arguments and results with the very schemas
//! the HTTP API publishes (one source, kept in step with the code by the
//! OpenAPI tests).

use std::path::Path;

fn main() {
    println!("cargo:rerun-if-changed=openapi.yaml");
    // The migrations are embedded by `sqlx::migrate!`, which does not
    // tell cargo to watch them.
    println!("cargo:rerun-if-changed=migrations");
    let text = std::fs::read_to_string("openapi.yaml").expect("openapi.yaml is readable");
    let document: serde_json::Value =
        serde_yaml::from_str(&text).expect("openapi.yaml is valid YAML");
    let schemas = document
        .pointer("/components/schemas")
        .expect("openapi.yaml has components.schemas");
    let out = std::env::var("OUT_DIR").expect("cargo sets OUT_DIR");
    std::fs::write(
        Path::new(&out).join("openapi_schemas.json"),
        serde_json::to_string(schemas).expect("schemas serialize"),
    )
    .expect("OUT_DIR is writable");
}
