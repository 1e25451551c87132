//! The web page at `GET /` (docs/api.md, The web page): HTML, CSS, JavaScript modules and
//! the bundled examples, embedded in the binary. Every answer carries an
//! `ETag` (a `304` for `If-None-Match`) and a Content-Security-Policy that
//! allows nothing from elsewhere; the page talks to the public API only.

use axum::extract::Path;
use axum::http::{header, HeaderMap, HeaderValue, StatusCode};
use axum::response::{IntoResponse, Response};

use crate::entity_tags::{entity_tag, none_match};
use crate::problem::Problem;

/// Scripts, styles and connections from this origin only; no frames, no
/// plugins, no forms posted elsewhere.
pub const CONTENT_SECURITY_POLICY: &str = "default-src 'none'; script-src 'self'; \
     style-src 'self'; img-src 'self' data: blob:; connect-src 'self'; base-uri 'none'; \
     form-action 'none'; frame-ancestors 'none'";

/// The page's JavaScript modules.
const SCRIPTS: &[(&str, &[u8])] = &[
    ("app.js", include_bytes!("assets/app.js")),
    ("api.js", include_bytes!("assets/api.js")),
    ("draw.js", include_bytes!("assets/draw.js")),
    ("frame.js", include_bytes!("assets/frame.js")),
    ("participant.js", include_bytes!("assets/participant.js")),
    ("scenario.js", include_bytes!("assets/scenario.js")),
    ("charts.js", include_bytes!("assets/charts.js")),
    ("files.js", include_bytes!("assets/files.js")),
    ("words.js", include_bytes!("assets/words.js")),
    ("dom.js", include_bytes!("assets/dom.js")),
    ("palette.js", include_bytes!("assets/palette.js")),
    ("grid.js", include_bytes!("assets/grid.js")),
    ("graph.js", include_bytes!("assets/graph.js")),
    ("state.js", include_bytes!("assets/state.js")),
    ("form_errors.js", include_bytes!("assets/form_errors.js")),
    ("session_view.js", include_bytes!("assets/session_view.js")),
    ("start.js", include_bytes!("assets/start.js")),
];

/// One embedded file.
struct Asset {
    content_type: &'static str,
    body: &'static [u8],
}

fn asset(name: &str) -> Option<Asset> {
    if let Some((_, body)) = SCRIPTS.iter().find(|(script, _)| *script == name) {
        let content_type = "text/javascript; charset=utf-8";
        return Some(Asset { content_type, body });
    }
    let (content_type, body): (&str, &[u8]) = match name {
        "index.html" => (
            "text/html; charset=utf-8",
            include_bytes!("assets/index.html"),
        ),
        "style.css" => (
            "text/css; charset=utf-8",
            include_bytes!("assets/style.css"),
        ),
        "examples.json" => (
            "application/json",
            crate::examples::examples_json().as_bytes(),
        ),
        _ => return None,
    };
    Some(Asset { content_type, body })
}

fn serve(asset: Asset, request: &HeaderMap) -> Response {
    let tag = entity_tag(asset.body);
    let mut headers = HeaderMap::new();
    headers.insert(
        header::ETAG,
        HeaderValue::from_str(&tag).expect("a hex tag"),
    );
    headers.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-cache"));
    headers.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(CONTENT_SECURITY_POLICY),
    );
    headers.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    if none_match(request, &tag) {
        return (StatusCode::NOT_MODIFIED, headers).into_response();
    }
    headers.insert(
        header::CONTENT_TYPE,
        HeaderValue::from_static(asset.content_type),
    );
    (StatusCode::OK, headers, asset.body).into_response()
}

/// `GET /`: the page.
pub async fn page(request: HeaderMap) -> Response {
    serve(asset("index.html").expect("embedded"), &request)
}

/// `GET /assets/{name}`: its scripts, styles and examples.
pub async fn assets(Path(name): Path<String>, request: HeaderMap) -> Result<Response, Problem> {
    let asset = asset(&name)
        .filter(|_| name != "index.html")
        .ok_or_else(|| Problem::not_found(format!("no asset {name:?}")))?;
    Ok(serve(asset, &request))
}
