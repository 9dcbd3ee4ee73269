//! The HTTP and WebSocket server: routes, the safety rules every request meets, and the operations the
//! page sends.
//!
//! Every request must name the token as the first segment of its path (`/TOKEN/…`), carry a `Host`
//! header naming this server (which defeats DNS rebinding), and, if it has an `Origin` (browsers send
//! one with every WebSocket and every POST), come from this server's own origin; requests a browser marks
//! as cross-site are refused too. Bodies and WebSocket messages are limited in size; a malformed message
//! gets an error reply and the server goes on.

use crate::frame::{Frame, View};
use crate::lab_panel::{self, LabRequest};
use crate::page;
use crate::renderer::{Frames, Job, Renderer};
use crate::session::Session;
use axum::Router;
use axum::body::{Body, Bytes};
use axum::extract::rejection::QueryRejection;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::extract::{DefaultBodyLimit, Query, Request, State};
use axum::http::{HeaderValue, StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{IntoResponse, Redirect, Response};
use axum::routing::{get, post};
use reflet::film::Display;
use serde::Deserialize;
use serde_json::{Value as Json, json};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use tokio::sync::{broadcast, mpsc};

/// The largest request body and WebSocket message the server reads.
pub const MAX_MESSAGE: usize = 64 * 1024;
/// The most WebSocket connections at once.
const MAX_CONNECTIONS: usize = 16;

/// What every request handler shares.
pub struct App {
    /// The secret every URL carries.
    pub token: String,
    /// `Host` header values that name this server.
    pub hosts: Vec<String>,
    /// Origins of this server's own pages.
    pub origins: Vec<String>,
    session: Mutex<Session>,
    renderer: Renderer,
    frames: Frames,
    /// Every change of the session, as the state message, for every connection.
    events: broadcast::Sender<Arc<String>>,
    connections: AtomicUsize,
}

impl App {
    /// The shared state, the render thread started on the session's scene.
    pub fn new(session: Session, token: String, hosts: Vec<String>, origins: Vec<String>) -> Result<Arc<App>, String> {
        let (renderer, frames) = Renderer::start()?;
        let (events, _) = broadcast::channel(64);
        let app = Arc::new(App {
            token,
            hosts,
            origins,
            session: Mutex::new(session),
            renderer,
            frames,
            events,
            connections: AtomicUsize::new(0),
        });
        app.submit(&app.lock());
        Ok(app)
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Session> {
        self.session.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Renders the session's scenes from now on.
    fn submit(&self, s: &Session) {
        let pinned = s.pinned().and_then(|p| p.scene.clone());
        self.renderer.submit(Job { version: s.version(), main: s.scene(), pinned });
    }

    /// Tells every connection the session changed.
    fn publish(&self, s: &Session) {
        let _ = self.events.send(Arc::new(s.state().to_string()));
    }
}

/// The router: the page, its API and the WebSocket under `/TOKEN/`, behind the safety rules.
pub fn router(app: Arc<App>) -> Router {
    let t = app.token.clone();
    let page = format!("/{t}/");
    Router::new()
        .route(&format!("/{t}"), get(move || async move { Redirect::permanent(&page) }))
        .route(&format!("/{t}/"), get(index))
        .route(&format!("/{t}/static/{{file}}"), get(asset))
        .route(&format!("/{t}/api/state"), get(state))
        .route(&format!("/{t}/api/schema"), get(schema))
        .route(&format!("/{t}/api/op"), post(op))
        .route(&format!("/{t}/api/image.png"), get(image_png))
        .route(&format!("/{t}/api/image.exr"), get(image_exr))
        .route(&format!("/{t}/ws"), get(ws))
        .fallback(|| async { refuse(StatusCode::NOT_FOUND, "no such page") })
        .layer(DefaultBodyLimit::max(MAX_MESSAGE))
        .layer(middleware::from_fn_with_state(app.clone(), guard))
        .with_state(app)
}

fn refuse(status: StatusCode, why: &str) -> Response {
    (status, [(header::CONTENT_TYPE, "text/plain; charset=utf-8")], format!("reflet serve: {why}\n")).into_response()
}

/// Compares without stopping at the first difference, so that timing does not tell the token.
fn same_secret(a: &[u8], b: &[u8]) -> bool {
    a.len() == b.len() && a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

/// The safety rules, before any handler; security headers on every response.
async fn guard(State(app): State<Arc<App>>, req: Request, next: Next) -> Response {
    let headers = req.headers();
    let text = |name| headers.get(name).and_then(|v: &HeaderValue| v.to_str().ok());
    let host_ok = text(header::HOST).is_some_and(|h| app.hosts.iter().any(|a| a.eq_ignore_ascii_case(h)));
    if !host_ok {
        return refuse(StatusCode::FORBIDDEN, "the Host header does not name this server");
    }
    if let Some(origin) = text(header::ORIGIN)
        && !app.origins.iter().any(|o| o.eq_ignore_ascii_case(origin))
    {
        return refuse(StatusCode::FORBIDDEN, "cross-origin requests are refused");
    }
    if let Some(site) = text(header::HeaderName::from_static("sec-fetch-site"))
        && !matches!(site, "same-origin" | "none")
    {
        return refuse(StatusCode::FORBIDDEN, "cross-site requests are refused");
    }
    let first = req.uri().path().trim_start_matches('/').split('/').next().unwrap_or("");
    if !same_secret(first.as_bytes(), app.token.as_bytes()) {
        return refuse(StatusCode::FORBIDDEN, "this URL needs the token `reflet serve` printed when it started");
    }
    let mut res = next.run(req).await;
    let h = res.headers_mut();
    h.insert(header::REFERRER_POLICY, HeaderValue::from_static("no-referrer"));
    h.insert(header::X_CONTENT_TYPE_OPTIONS, HeaderValue::from_static("nosniff"));
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    h.insert(header::X_FRAME_OPTIONS, HeaderValue::from_static("DENY"));
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(
            "default-src 'self'; img-src 'self' data: blob:; connect-src 'self'; style-src 'self'; frame-ancestors 'none'",
        ),
    );
    res
}

async fn index() -> Response {
    ([(header::CONTENT_TYPE, "text/html; charset=utf-8")], page::INDEX).into_response()
}

async fn asset(axum::extract::Path(file): axum::extract::Path<String>) -> Response {
    match page::asset(&file) {
        Some((mime, body)) => ([(header::CONTENT_TYPE, mime)], body).into_response(),
        None => refuse(StatusCode::NOT_FOUND, "no such file"),
    }
}

fn json_response(status: StatusCode, v: &Json) -> Response {
    (status, [(header::CONTENT_TYPE, "application/json")], v.to_string()).into_response()
}

async fn state(State(app): State<Arc<App>>) -> Response {
    let s = app.lock().state();
    json_response(StatusCode::OK, &s)
}

async fn schema() -> Response {
    json_response(StatusCode::OK, &hello())
}

fn hello() -> Json {
    json!({ "type": "hello", "schema": reflet::scene::schema::schema(), "max_message": MAX_MESSAGE })
}

/// `POST /api/op`: one operation, its reply as the response.
async fn op(State(app): State<Arc<App>>, body: Bytes) -> Response {
    let reply = handle(&app, &body, None).await;
    let status = if reply["type"] == "error" { StatusCode::BAD_REQUEST } else { StatusCode::OK };
    json_response(status, &reply)
}

/// The query of an image download.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ImageQuery {
    /// `main` or `pinned`.
    #[serde(default)]
    view: Option<String>,
    /// Exposure in stops.
    #[serde(default)]
    exposure: Option<f32>,
    /// `srgb` or `linear` (PNG only).
    #[serde(default)]
    display: Option<String>,
}

fn current_frame(app: &App, q: &ImageQuery) -> Result<(Arc<Frame>, f32), Response> {
    let frames = match q.view.as_deref() {
        None | Some("main") => &app.frames.main,
        Some("pinned") => &app.frames.pinned,
        Some(v) => return Err(refuse(StatusCode::BAD_REQUEST, &format!("view `{v}`: give main or pinned"))),
    };
    let exposure = q.exposure.unwrap_or(0.0);
    if !(exposure.is_finite() && exposure.abs() <= 20.0) {
        return Err(refuse(StatusCode::BAD_REQUEST, "exposure: give stops in [-20, 20]"));
    }
    let frame = frames.borrow().clone().ok_or_else(|| refuse(StatusCode::SERVICE_UNAVAILABLE, "no image yet"))?;
    Ok((frame, exposure.exp2()))
}

fn download(bytes: Result<Vec<u8>, String>, mime: &'static str, name: &str) -> Response {
    match bytes {
        Ok(b) => (
            [
                (header::CONTENT_TYPE, mime.to_owned()),
                (header::CONTENT_DISPOSITION, format!("attachment; filename=\"{name}\"")),
            ],
            Body::from(b),
        )
            .into_response(),
        Err(e) => refuse(StatusCode::INTERNAL_SERVER_ERROR, &e),
    }
}

fn stem(app: &App) -> String {
    let s = app.lock().state();
    let file = s["file"].as_str().unwrap_or("render");
    let stem = file.rsplit_once('.').map_or(file, |(s, _)| s);
    stem.chars().filter(|c| c.is_ascii_alphanumeric() || "-_.".contains(*c)).collect()
}

async fn image_png(State(app): State<Arc<App>>, q: Result<Query<ImageQuery>, QueryRejection>) -> Response {
    let Ok(Query(q)) = q else { return refuse(StatusCode::BAD_REQUEST, "give view, exposure and display") };
    let display = match q.display.as_deref() {
        None | Some("srgb") => Display::Srgb,
        Some("linear") => Display::Linear,
        Some(d) => return refuse(StatusCode::BAD_REQUEST, &format!("display `{d}`: give srgb or linear")),
    };
    match current_frame(&app, &q) {
        Ok((frame, scale)) => {
            let bytes = tokio::task::spawn_blocking(move || frame.png(scale, display))
                .await
                .unwrap_or_else(|e| Err(e.to_string()));
            download(bytes, "image/png", &format!("{}.png", stem(&app)))
        }
        Err(r) => r,
    }
}

async fn image_exr(State(app): State<Arc<App>>, q: Result<Query<ImageQuery>, QueryRejection>) -> Response {
    let Ok(Query(q)) = q else { return refuse(StatusCode::BAD_REQUEST, "give view and exposure") };
    match current_frame(&app, &q) {
        Ok((frame, scale)) => {
            let bytes =
                tokio::task::spawn_blocking(move || frame.exr(scale)).await.unwrap_or_else(|e| Err(e.to_string()));
            download(bytes, "image/x-exr", &format!("{}.exr", stem(&app)))
        }
        Err(r) => r,
    }
}

/// An operation the page sends, as JSON `{"op": "...", "id": N, ...}`.
#[derive(Debug, Deserialize)]
#[serde(tag = "op", rename_all = "snake_case", deny_unknown_fields)]
enum Op {
    /// Sets a value of the scene (`null` removes it).
    Edit {
        key: Json,
        value: Json,
        #[serde(default)]
        gesture: Option<u64>,
    },
    Undo,
    Redo,
    Save,
    SaveAs {
        file: String,
        #[serde(default)]
        overwrite: bool,
    },
    Pin {
        material: String,
    },
    Unpin,
    State,
    /// The BRDF panel's numbers (and over a WebSocket the lit spheres).
    Lab(LabRequest),
    /// The validation battery.
    Check {
        material: String,
        #[serde(default = "default_check_samples")]
        samples: u32,
    },
}

fn default_check_samples() -> u32 {
    20_000
}

fn error(id: &Json, message: impl Into<String>) -> Json {
    json!({ "type": "error", "id": id, "message": message.into() })
}

/// Handles one message: `sphere` receives the lit spheres of a lab request (a WebSocket's connection).
async fn handle(app: &Arc<App>, body: &[u8], sphere: Option<&mpsc::Sender<Message>>) -> Json {
    let mut value: Json = match serde_json::from_slice(body) {
        Ok(v) => v,
        Err(e) => return error(&Json::Null, format!("not a JSON message: {e}")),
    };
    let id = value.as_object_mut().and_then(|m| m.remove("id")).unwrap_or(Json::Null);
    let op: Op = match serde_json::from_value(value) {
        Ok(op) => op,
        Err(e) => return error(&id, format!("not an operation: {e}")),
    };
    let name = format!("{op:?}").split([' ', '(', '{']).next().unwrap_or_default().to_ascii_lowercase();
    let app2 = app.clone();
    let sphere = sphere.cloned();
    let id2 = id.clone();
    let result = tokio::task::spawn_blocking(move || run_op(&app2, op, &id2, sphere.as_ref())).await;
    match result {
        Ok(Ok(mut reply)) => {
            reply["id"] = id;
            reply["op"] = Json::from(name);
            reply
        }
        Ok(Err(message)) => {
            let mut e = error(&id, message);
            e["op"] = Json::from(name);
            e
        }
        Err(e) => error(&id, format!("the operation failed: {e}")),
    }
}

/// Runs an operation on a blocking thread.
fn run_op(app: &App, op: Op, id: &Json, sphere: Option<&mpsc::Sender<Message>>) -> Result<Json, String> {
    match op {
        Op::Lab(r) => return lab(app, &r, id, sphere),
        Op::Check { material, samples } => {
            if !(1000..=1_000_000).contains(&samples) {
                return Err(format!("samples = {samples}: give between 1000 and 1000000"));
            }
            let desc = app.lock().desc().materials.get(&material).map(|m| m.model.clone());
            let desc = desc.ok_or_else(|| format!("no material `{material}`"))?;
            let m = lab_panel::lab_material(&material, &desc)?;
            let mut reply = lab_panel::battery(&m, samples);
            reply["type"] = Json::from("check");
            reply["material"] = Json::from(material);
            return Ok(reply);
        }
        _ => {}
    }
    let mut s = app.lock();
    let before = s.version();
    let mut reply = json!({ "type": "ok" });
    match op {
        Op::Edit { key, value, gesture } => {
            let key = crate::document::Key::from_json(&key)?;
            s.edit(&key, &value, gesture)?;
        }
        Op::Undo => reply["changed"] = Json::from(s.undo()?),
        Op::Redo => reply["changed"] = Json::from(s.redo()?),
        Op::Save => reply["file"] = Json::from(s.save()?.display().to_string()),
        Op::SaveAs { file, overwrite } => {
            reply["file"] = Json::from(s.save_as(&file, overwrite)?.display().to_string())
        }
        Op::Pin { material } => s.pin(&material)?,
        Op::Unpin => s.unpin(),
        Op::State => return Ok(s.state()),
        Op::Lab(_) | Op::Check { .. } => return Err("the laboratory's operations do not change the scene".into()),
    }
    if s.version() != before {
        app.submit(&s);
    }
    // Saving changes what "dirty" says even when the scene stays the same.
    app.publish(&s);
    reply["version"] = Json::from(s.version());
    Ok(reply)
}

/// The BRDF panel's numbers for the material and, in compare mode, the pinned one; the lit spheres go
/// to `sphere` as frames.
fn lab(app: &App, r: &LabRequest, id: &Json, sphere: Option<&mpsc::Sender<Message>>) -> Result<Json, String> {
    r.check()?;
    let (current, pinned) = {
        let s = app.lock();
        let current = s.desc().materials.get(&r.material).map(|m| m.model.clone());
        let pinned = s.pinned().filter(|p| p.material == r.material).map(|p| p.desc.model.clone());
        (current.ok_or_else(|| format!("no material `{}`", r.material))?, pinned)
    };
    let frame_id = id.as_u64().unwrap_or(0);
    let mut reply = json!({ "type": "lab", "material": r.material, "theta_i": r.theta_i });
    let m = lab_panel::lab_material(&r.material, &current)?;
    reply["current"] = lab_panel::numbers(&m, r);
    let mut spheres = vec![(m, View::Sphere)];
    if let Some(p) = pinned {
        let p = lab_panel::lab_material(&r.material, &p)?;
        reply["pinned"] = lab_panel::numbers(&p, r);
        spheres.push((p, View::PinnedSphere));
    }
    if let Some(tx) = sphere {
        for (s, view) in &spheres {
            if let Some(frame) = lab_panel::sphere(s, r, *view, frame_id)? {
                let _ = tx.blocking_send(Message::Binary(frame.message));
            }
        }
    }
    Ok(reply)
}

async fn ws(State(app): State<Arc<App>>, upgrade: WebSocketUpgrade) -> Response {
    if app.connections.load(Ordering::Relaxed) >= MAX_CONNECTIONS {
        return refuse(StatusCode::SERVICE_UNAVAILABLE, "too many connections");
    }
    upgrade.max_message_size(MAX_MESSAGE).max_frame_size(MAX_MESSAGE).on_upgrade(move |socket| connection(app, socket))
}

/// One page's connection: its messages are handled in order (edits never overtake each other; the
/// laboratory's requests run beside them, the latest only), the images and state changes pushed as they
/// come.
async fn connection(app: Arc<App>, mut socket: WebSocket) {
    app.connections.fetch_add(1, Ordering::Relaxed);
    let mut main = app.frames.main.clone();
    let mut pinned = app.frames.pinned.clone();
    main.mark_changed();
    let mut events = app.events.subscribe();
    let (out, mut outgoing) = mpsc::channel::<Message>(32);
    let (ops, mut incoming) = mpsc::channel::<Bytes>(64);
    // The panel asks again on every change: only its latest request is worth computing, one at a time.
    let (lab_requests, mut lab_latest) = tokio::sync::watch::channel::<Option<Bytes>>(None);

    // Operations, one at a time, in order.
    let worker = {
        let (app, out) = (app.clone(), out.clone());
        tokio::spawn(async move {
            while let Some(body) = incoming.recv().await {
                let kind = serde_json::from_slice::<Json>(&body).ok().map(|v| v["op"].clone());
                match kind.as_ref().and_then(Json::as_str) {
                    Some("lab") => {
                        lab_requests.send_replace(Some(body));
                        continue;
                    }
                    Some("check") => {
                        // The battery takes seconds: beside the edits, not in their way.
                        let (app, out) = (app.clone(), out.clone());
                        tokio::spawn(async move {
                            let reply = handle(&app, &body, None).await;
                            let _ = out.send(Message::Text(reply.to_string().into())).await;
                        });
                        continue;
                    }
                    _ => {}
                }
                let reply = handle(&app, &body, None).await;
                if out.send(Message::Text(reply.to_string().into())).await.is_err() {
                    break;
                }
            }
        })
    };
    let lab_worker = {
        let (app, out) = (app.clone(), out.clone());
        tokio::spawn(async move {
            while lab_latest.changed().await.is_ok() {
                let Some(body) = lab_latest.borrow_and_update().clone() else { continue };
                let reply = handle(&app, &body, Some(&out)).await;
                if out.send(Message::Text(reply.to_string().into())).await.is_err() {
                    break;
                }
            }
        })
    };

    let greeting = [hello().to_string(), app.lock().state().to_string()];
    for g in greeting {
        if socket.send(Message::Text(g.into())).await.is_err() {
            app.connections.fetch_sub(1, Ordering::Relaxed);
            worker.abort();
            lab_worker.abort();
            return;
        }
    }
    loop {
        let message = tokio::select! {
            m = socket.recv() => match m {
                Some(Ok(Message::Text(t))) => {
                    if ops.try_send(Bytes::from(t.as_bytes().to_vec())).is_err() {
                        Some(Message::Text(error(&Json::Null, "too many operations waiting; slow down").to_string().into()))
                    } else {
                        None
                    }
                }
                Some(Ok(Message::Binary(_))) => Some(Message::Text(error(&Json::Null, "binary messages are not operations").to_string().into())),
                Some(Ok(Message::Ping(_) | Message::Pong(_))) => None,
                Some(Ok(Message::Close(_))) | Some(Err(_)) | None => break,
            },
            r = main.changed() => match r {
                Ok(()) => main.borrow_and_update().as_ref().map(|f| Message::Binary(f.message.clone())),
                Err(_) => break,
            },
            r = pinned.changed() => match r {
                Ok(()) => pinned.borrow_and_update().as_ref().map(|f| Message::Binary(f.message.clone())),
                Err(_) => break,
            },
            e = events.recv() => match e {
                Ok(state) => Some(Message::Text(state.as_str().into())),
                Err(broadcast::error::RecvError::Lagged(_)) => Some(Message::Text(app.lock().state().to_string().into())),
                Err(broadcast::error::RecvError::Closed) => break,
            },
            o = outgoing.recv() => o,
        };
        if let Some(m) = message
            && socket.send(m).await.is_err()
        {
            break;
        }
    }
    worker.abort();
    lab_worker.abort();
    app.connections.fetch_sub(1, Ordering::Relaxed);
}
