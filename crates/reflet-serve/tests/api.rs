//! The HTTP and WebSocket API of `reflet serve`, on an ephemeral port of 127.0.0.1, driven by a plain
//! HTTP client and a WebSocket client: the safety rules, edits, refused edits, cancellation, the save
//! round trip, undo and redo, the laboratory, downloads, compare mode, and oversized and malformed
//! messages.

use reflet::scene::{Overrides, load_file};
use reflet_serve::{Options, Server, Source};
use serde_json::{Value as Json, json};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::time::Duration;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio_tungstenite::tungstenite::{self, Message, client::IntoClientRequest};

const FIG4C: &str = include_str!("../../../scenes/seed/fig4c-cook-torrance-metal1.toml");

/// A small Figure 4 (fast renders), its comments kept, in a folder of its own.
fn scene_folder(test: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("reflet-serve-api-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("fig4.toml"), text).unwrap();
    dir
}

fn small(spp: u32) -> String {
    FIG4C
        .replace("width = 600", "width = 60")
        .replace("height = 400", "height = 40")
        .replace("spp = 32", &format!("spp = {spp}"))
}

struct Running {
    addr: SocketAddr,
    token: String,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    task: tokio::task::JoinHandle<Result<(), String>>,
}

impl Running {
    async fn start(scene: &Path) -> Running {
        let options = Options { port: 0, ..Options::new(Source::File(scene.to_owned())) };
        let server = Server::bind(options).await.expect("the server starts");
        let (addr, token) = (server.addr(), server.token().to_owned());
        assert!(server.url().starts_with(&format!("http://127.0.0.1:{}/", addr.port())));
        assert!(server.url().contains(&token) && token.len() == 32);
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let task = tokio::spawn(server.serve(async {
            let _ = stopped.await;
        }));
        Running { addr, token, stop: Some(stop), task }
    }

    fn host(&self) -> String {
        format!("127.0.0.1:{}", self.addr.port())
    }

    fn origin(&self) -> String {
        format!("http://{}", self.host())
    }

    /// A request with the given extra headers; the status and body.
    async fn request(&self, method: &str, path: &str, headers: &[(&str, String)], body: &[u8]) -> (u16, Vec<u8>) {
        let mut s = tokio::net::TcpStream::connect(self.addr).await.unwrap();
        let mut head = format!("{method} {path} HTTP/1.1\r\nConnection: close\r\nContent-Length: {}\r\n", body.len());
        if !headers.iter().any(|(k, _)| k.eq_ignore_ascii_case("host")) {
            head += &format!("Host: {}\r\n", self.host());
        }
        for (k, v) in headers {
            head += &format!("{k}: {v}\r\n");
        }
        head += "\r\n";
        s.write_all(head.as_bytes()).await.unwrap();
        let _ = s.write_all(body).await;
        let mut out = Vec::new();
        let _ = tokio::time::timeout(Duration::from_secs(30), s.read_to_end(&mut out)).await;
        let split = out.windows(4).position(|w| w == b"\r\n\r\n").expect("a response head");
        let status_line = String::from_utf8_lossy(&out[..split]).lines().next().unwrap_or_default().to_owned();
        let status = status_line.split(' ').nth(1).and_then(|s| s.parse().ok()).unwrap_or(0);
        (status, out[split + 4..].to_vec())
    }

    async fn get(&self, path: &str) -> (u16, Vec<u8>) {
        self.request("GET", path, &[], b"").await
    }

    async fn op(&self, op: &Json) -> (u16, Json) {
        let path = format!("/{}/api/op", self.token);
        let (status, body) = self
            .request("POST", &path, &[("Content-Type", "application/json".into())], op.to_string().as_bytes())
            .await;
        (status, serde_json::from_slice(&body).unwrap_or(Json::Null))
    }

    async fn socket(&self) -> Socket {
        self.socket_with(None).await.expect("the WebSocket opens")
    }

    async fn socket_with(&self, origin: Option<&str>) -> Result<Socket, tungstenite::Error> {
        let mut request = format!("ws://{}/{}/ws", self.host(), self.token).into_client_request().unwrap();
        if let Some(o) = origin {
            request.headers_mut().insert("Origin", o.parse().unwrap());
        }
        let (ws, _) = tokio_tungstenite::connect_async(request).await?;
        Ok(Socket { ws, next_id: 1 })
    }

    async fn stop(mut self) {
        let _ = self.stop.take().map(|s| s.send(()));
        let _ = tokio::time::timeout(Duration::from_secs(10), self.task).await;
    }
}

type Ws = tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

struct Socket {
    ws: Ws,
    next_id: u64,
}

/// A binary frame's header and pixels.
#[derive(Debug)]
struct Frame {
    view: u32,
    version: u32,
    width: u32,
    height: u32,
    spp: u32,
    total: u32,
    pixels: Vec<f32>,
}

fn frame(bytes: &[u8]) -> Frame {
    assert_eq!(&bytes[..4], b"RFL1");
    let w = |i: usize| u32::from_le_bytes(bytes[i..i + 4].try_into().unwrap());
    let pixels = bytes[32..].chunks_exact(4).map(|b| f32::from_le_bytes(b.try_into().unwrap())).collect::<Vec<_>>();
    let f = Frame { view: w(4), version: w(8), width: w(12), height: w(16), spp: w(20), total: w(24), pixels };
    assert_eq!(f.pixels.len(), (f.width * f.height * 3) as usize);
    f
}

enum Received {
    Text(Json),
    Frame(Frame),
}

impl Socket {
    async fn next(&mut self) -> Received {
        use futures_like::next;
        loop {
            match tokio::time::timeout(Duration::from_secs(60), next(&mut self.ws))
                .await
                .expect("a message within a minute")
            {
                Some(Ok(Message::Text(t))) => return Received::Text(serde_json::from_str(&t).unwrap()),
                Some(Ok(Message::Binary(b))) => return Received::Frame(frame(&b)),
                Some(Ok(_)) => continue,
                other => panic!("the connection ended: {other:?}"),
            }
        }
    }

    /// Sends `op` with an id; the reply to it (other messages are passed to `seen`).
    async fn call(&mut self, mut op: Json, seen: &mut Vec<Received>) -> Json {
        let id = self.next_id;
        self.next_id += 1;
        op["id"] = json!(id);
        self.send_text(&op.to_string()).await;
        loop {
            match self.next().await {
                Received::Text(t) if t["id"] == json!(id) => return t,
                other => seen.push(other),
            }
        }
    }

    async fn send_text(&mut self, text: &str) {
        futures_like::send(&mut self.ws, Message::Text(text.into())).await.unwrap();
    }

    /// The first main frame of at least `version` that holds `spp` samples or more.
    async fn main_frame(&mut self, version: u64, spp: u32, seen: Vec<Received>) -> Frame {
        let mut pending = seen.into_iter();
        loop {
            let r = match pending.next() {
                Some(r) => r,
                None => self.next().await,
            };
            if let Received::Frame(f) = r
                && f.view == 0
                && u64::from(f.version) >= version
                && f.spp >= spp
            {
                return f;
            }
        }
    }

    /// The hello and the state, which come first.
    async fn greeting(&mut self) -> (Json, Json) {
        let hello = match self.next().await {
            Received::Text(t) => t,
            Received::Frame(_) => panic!("a frame before the hello"),
        };
        assert_eq!(hello["type"], "hello");
        let state = match self.next().await {
            Received::Text(t) => t,
            Received::Frame(_) => panic!("a frame before the state"),
        };
        assert_eq!(state["type"], "state");
        (hello, state)
    }
}

/// The stream and sink of a WebSocket, by the names the tests use.
mod futures_like {
    use futures_util::{SinkExt, StreamExt};
    use tokio_tungstenite::tungstenite::{Error, Message};

    pub async fn next(ws: &mut super::Ws) -> Option<Result<Message, Error>> {
        ws.next().await
    }

    pub async fn send(ws: &mut super::Ws, m: Message) -> Result<(), Error> {
        ws.send(m).await
    }
}

fn mean(pixels: &[f32]) -> f64 {
    pixels.iter().map(|&v| f64::from(v)).sum::<f64>() / pixels.len() as f64
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn every_request_needs_the_token() {
    let dir = scene_folder("token", &small(4));
    let s = Running::start(&dir.join("fig4.toml")).await;
    assert_eq!(s.get("/").await.0, 403);
    assert_eq!(s.get("/api/state").await.0, 403);
    let wrong: String = s.token.chars().rev().collect();
    assert_eq!(s.get(&format!("/{wrong}/")).await.0, 403);
    assert_eq!(s.get(&format!("/{}x/", s.token)).await.0, 403);
    let (status, body) = s.get(&format!("/{}/", s.token)).await;
    assert_eq!(status, 200);
    assert!(String::from_utf8_lossy(&body).contains("<title>reflet serve</title>"));
    let (status, body) = s.get(&format!("/{}/static/app.js", s.token)).await;
    assert_eq!(status, 200);
    assert!(String::from_utf8_lossy(&body).contains("WebSocket"));
    assert_eq!(s.get(&format!("/{}/static/../Cargo.toml", s.token)).await.0, 404);
    assert_eq!(s.get(&format!("/{}/static/nothing.js", s.token)).await.0, 404);
    let (status, state) = s.get(&format!("/{}/api/state", s.token)).await;
    assert_eq!(status, 200);
    let state: Json = serde_json::from_slice(&state).unwrap();
    assert_eq!(state["file"], "fig4.toml");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn foreign_hosts_and_origins_are_refused() {
    let dir = scene_folder("origin", &small(4));
    let s = Running::start(&dir.join("fig4.toml")).await;
    let page = format!("/{}/", s.token);
    // DNS rebinding: the right address under another name.
    assert_eq!(s.request("GET", &page, &[("Host", format!("evil.example:{}", s.addr.port()))], b"").await.0, 403);
    assert_eq!(s.request("GET", &page, &[("Host", "localhost:1".into())], b"").await.0, 403);
    assert_eq!(s.request("GET", &page, &[("Host", format!("localhost:{}", s.addr.port()))], b"").await.0, 200);
    // Cross-origin and cross-site requests.
    let edit = json!({"op": "edit", "key": "materials.sphere.roughness", "value": 0.5}).to_string();
    let op = format!("/{}/api/op", s.token);
    let evil = [("Origin", "http://evil.example".to_owned())];
    assert_eq!(s.request("POST", &op, &evil, edit.as_bytes()).await.0, 403);
    let cross = [("Sec-Fetch-Site", "cross-site".to_owned())];
    assert_eq!(s.request("POST", &op, &cross, edit.as_bytes()).await.0, 403);
    let own = [("Origin", s.origin())];
    assert_eq!(s.request("POST", &op, &own, edit.as_bytes()).await.0, 200);
    match s.socket_with(Some("http://evil.example")).await {
        Err(tungstenite::Error::Http(r)) => assert_eq!(r.status(), 403),
        other => panic!("a foreign origin's WebSocket opened: {:?}", other.map(|_| ())),
    }
    assert!(s.socket_with(Some(&s.origin())).await.is_ok());
    // Nothing was changed by the refused requests: one edit went through.
    let (_, state) = s.op(&json!({"op": "state"})).await;
    assert_eq!(state["can_undo"], true);
    let (_, undo) = s.op(&json!({"op": "undo"})).await;
    assert_eq!(undo["changed"], true);
    let (_, state) = s.op(&json!({"op": "state"})).await;
    assert_eq!(state["can_undo"], false);
    s.stop().await;
}

/// An edit over the WebSocket restarts the render: the next frames are of the new version, and the
/// image changes the way the edit says (a rougher gold sphere has a dimmer highlight).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn edits_restart_the_render() {
    let dir = scene_folder("edits", &small(8));
    let s = Running::start(&dir.join("fig4.toml")).await;
    let mut ws = s.socket().await;
    let (hello, state) = ws.greeting().await;
    assert!(hello["schema"]["materials"].as_array().unwrap().len() >= 9);
    let v0 = state["version"].as_u64().unwrap();
    let before = ws.main_frame(v0, 8, Vec::new()).await;
    assert_eq!((before.width, before.height, before.total), (60, 40, 8));
    let peak = |f: &Frame| f.pixels.iter().copied().fold(0.0f32, f32::max);
    let mut seen = Vec::new();
    let reply = ws.call(json!({"op": "edit", "key": "materials.sphere.roughness", "value": 0.8}), &mut seen).await;
    assert_eq!(reply["type"], "ok", "{reply}");
    let v1 = reply["version"].as_u64().unwrap();
    assert!(v1 > v0);
    let after = ws.main_frame(v1, 8, seen).await;
    assert!(peak(&after) < 0.8 * peak(&before), "highlight {} → {}", peak(&before), peak(&after));
    // The key may be given as its segments.
    let mut seen = Vec::new();
    let reply =
        ws.call(json!({"op": "edit", "key": ["lights", 0, "intensity"], "value": [30, 30, 30]}), &mut seen).await;
    assert_eq!(reply["type"], "ok", "{reply}");
    let dimmer = ws.main_frame(reply["version"].as_u64().unwrap(), 8, seen).await;
    let ratio = mean(&dimmer.pixels) / mean(&after.pixels);
    // The background (0.5, lit by nothing) stays; the lit part halves.
    assert!(ratio < 0.95 && ratio > 0.5, "{ratio}");
    s.stop().await;
}

/// A new scene's first image is a one-sample preview (its first pass takes 4 samples at 32 spp), then
/// the render's own passes follow, and the finished image is the library's render of the file, bit for
/// bit: the preview is shown, never summed.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_edit_shows_a_one_sample_preview_then_the_render() {
    let dir = scene_folder("preview", &small(32));
    let path = dir.join("fig4.toml");
    let s = Running::start(&path).await;
    let mut ws = s.socket().await;
    let (_, state) = ws.greeting().await;
    ws.main_frame(state["version"].as_u64().unwrap(), 32, Vec::new()).await;
    let mut seen = Vec::new();
    let reply = ws.call(json!({"op": "edit", "key": "materials.sphere.roughness", "value": 0.5}), &mut seen).await;
    assert_eq!(reply["type"], "ok", "{reply}");
    let v1 = reply["version"].as_u64().unwrap();
    let mut pending = seen.into_iter();
    let mut counts = Vec::new();
    let last = loop {
        let r = match pending.next() {
            Some(r) => r,
            None => ws.next().await,
        };
        if let Received::Frame(f) = r
            && f.view == 0
            && u64::from(f.version) == v1
        {
            counts.push(f.spp);
            if f.spp == f.total {
                break f;
            }
        }
    };
    assert_eq!(counts[0], 1, "the preview comes first: {counts:?}");
    assert!(counts[1..].iter().all(|n| n % 4 == 0), "then passes of 4 samples: {counts:?}");
    let r = ws.call(json!({"op": "save"}), &mut Vec::new()).await;
    assert_eq!(r["type"], "ok", "{r}");
    let (scene, settings) = load_file(&path, &Overrides::default()).unwrap();
    let mut film = reflet::Film::new(settings.width, settings.height);
    reflet::render::render(&scene, &settings, &mut film, &|_| {}, &std::sync::atomic::AtomicBool::new(false));
    let rendered: Vec<f32> = film.linear_pixels().iter().flat_map(|p| p.to_array()).collect();
    assert_eq!(last.pixels, rendered, "the finished image is the file's render");
    s.stop().await;
}

/// A value the scene file's builder or parser refuses gets the message the file would get, located in
/// the file as edited, and changes nothing.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn refused_edits_say_what_the_file_parser_says() {
    let dir = scene_folder("refused", &small(4));
    let path = dir.join("fig4.toml");
    let s = Running::start(&path).await;
    let (_, state) = s.op(&json!({"op": "state"})).await;
    let v0 = state["version"].clone();
    let (status, reply) = s.op(&json!({"op": "edit", "key": "materials.sphere.roughness", "value": 1.5})).await;
    assert_eq!((status, reply["type"].as_str()), (400, Some("error")));
    let message = reply["message"].as_str().unwrap();
    // The same file, edited by hand, read by the library.
    let edited = dir.join("edited.toml");
    std::fs::write(&edited, small(4).replace("roughness = 0.3 ", "roughness = 1.5 ")).unwrap();
    let want = load_file(&edited, &Overrides::default()).unwrap_err().to_string();
    let strip = |m: &str| m.split_once(".toml").map(|(_, rest)| rest.to_owned()).unwrap();
    assert_eq!(strip(message), strip(&want));
    assert!(message.contains("materials.sphere.roughness") && message.contains("help:"), "{message}");
    for (key, value, needle) in [
        ("materials.sphere.metalnes", json!(1), "unknown field"),
        ("materials.sphere.geometry", json!("beckmann"), "not one of"),
        ("camera.fov_y", json!(0), "fov_y"),
        ("materials.nothing.roughness", json!(0.5), "no such table"),
        ("lights[5].intensity", json!(1), "no such"),
        ("materials.sphere.diffuse", json!("/etc/passwd"), "numbers, colours and choices"),
        ("materials.sphere.diffuse", json!({"file": "x.png"}), "give a number"),
        ("camera.position", json!([0, 0, "x"]), "give a number"),
    ] {
        let (_, reply) = s.op(&json!({"op": "edit", "key": key, "value": value})).await;
        assert_eq!(reply["type"], "error", "{key}: {reply}");
        assert!(reply["message"].as_str().unwrap().contains(needle), "{key}: {reply}");
    }
    let (_, state) = s.op(&json!({"op": "state"})).await;
    assert_eq!(state["version"], v0, "nothing changed");
    assert_eq!(state["dirty"], false);
    s.stop().await;
}

/// A change while a pass is in flight cancels it: the long render of the first scene stops, and no frame
/// of it comes after the first frame of the new one.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_change_cancels_the_pass_in_flight() {
    // 2²⁰ samples: passes of 16, far more than the test waits for.
    let dir = scene_folder("cancel", &FIG4C.replace("spp = 32", "spp = 1048576"));
    let s = Running::start(&dir.join("fig4.toml")).await;
    let mut ws = s.socket().await;
    let (_, state) = ws.greeting().await;
    let v0 = state["version"].as_u64().unwrap();
    let first = ws.main_frame(v0, 16, Vec::new()).await;
    assert!(first.spp < first.total);
    let mut seen = Vec::new();
    let reply = ws.call(json!({"op": "edit", "key": "render.spp", "value": 16}), &mut seen).await;
    let v1 = reply["version"].as_u64().unwrap();
    let done = ws.main_frame(v1, 16, seen).await;
    assert_eq!((done.spp, done.total), (16, 16), "the new render runs to its end");
    // Nothing more of the old render: the next frames, if any, are the new version's.
    let quiet = tokio::time::timeout(Duration::from_millis(500), ws.next()).await;
    if let Ok(Received::Frame(f)) = quiet {
        assert!(u64::from(f.version) >= v1, "a frame of the cancelled render: {f:?}");
    }
    s.stop().await;
}

/// Save writes the file back atomically with its comments and layout; the saved file renders the image
/// the server shows; Save refuses a file changed on disk; Save as stays in the folder.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn saves_keep_the_file_and_render_the_same() {
    let dir = scene_folder("save", &small(4));
    let path = dir.join("fig4.toml");
    let s = Running::start(&path).await;
    let mut ws = s.socket().await;
    ws.greeting().await;
    let mut seen = Vec::new();
    for (key, value) in [("materials.sphere.roughness", json!(0.55)), ("materials.sphere.metalness", json!(0.7))] {
        let r = ws.call(json!({"op": "edit", "key": key, "value": value}), &mut seen).await;
        assert_eq!(r["type"], "ok", "{r}");
    }
    let r = ws.call(json!({"op": "save"}), &mut seen).await;
    assert_eq!(r["type"], "ok", "{r}");
    let version = r["version"].as_u64().unwrap();
    let saved = std::fs::read_to_string(&path).unwrap();
    let want = small(4)
        .replace("roughness = 0.3               # sigma", "roughness = 0.55               # sigma")
        .replace("metalness = 1\nmultiscatter", "metalness = 0.7\nmultiscatter");
    assert_eq!(saved, want, "only the two values changed");
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1, "no temporary file left");
    let shown = ws.main_frame(version, 4, seen).await;
    let (scene, settings) = load_file(&path, &Overrides::default()).unwrap();
    let mut film = reflet::Film::new(settings.width, settings.height);
    reflet::render::render(&scene, &settings, &mut film, &|_| {}, &std::sync::atomic::AtomicBool::new(false));
    let rendered: Vec<f32> = film.linear_pixels().iter().flat_map(|p| p.to_array()).collect();
    assert_eq!(shown.pixels, rendered, "the saved file renders the image shown");

    // Someone else changes the file: Save refuses to overwrite it.
    std::fs::write(&path, saved.replace("# Figure 4c", "# changed elsewhere")).unwrap();
    let r = ws.call(json!({"op": "edit", "key": "materials.sphere.metalness", "value": 0.2}), &mut Vec::new()).await;
    assert_eq!(r["type"], "ok");
    let r = ws.call(json!({"op": "save"}), &mut Vec::new()).await;
    assert!(r["message"].as_str().unwrap().contains("changed on disk"), "{r}");
    assert!(std::fs::read_to_string(&path).unwrap().contains("# changed elsewhere"));

    // Save as: inside the folder only, never through a symlink, never over a file unasked.
    std::fs::create_dir_all(dir.join("sub")).unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink(std::env::temp_dir(), dir.join("out")).unwrap();
    for bad in ["../escape.toml", "/tmp/escape.toml", "sub/../../escape.toml", "out/escape.toml", "x.png", "fig4.toml"]
    {
        let r = ws.call(json!({"op": "save_as", "file": bad}), &mut Vec::new()).await;
        assert_eq!(r["type"], "error", "{bad}: {r}");
    }
    assert!(!dir.parent().unwrap().join("escape.toml").exists());
    let r = ws.call(json!({"op": "save_as", "file": "sub/copy.toml"}), &mut Vec::new()).await;
    assert_eq!(r["type"], "ok", "{r}");
    let copy = std::fs::read_to_string(dir.join("sub/copy.toml")).unwrap();
    assert!(copy.contains("metalness = 0.2") && copy.contains("# gold"));
    let r = ws.call(json!({"op": "save_as", "file": "fig4.json"}), &mut Vec::new()).await;
    assert_eq!(r["type"], "ok", "{r}");
    let (json_scene, _) = load_file(&dir.join("fig4.json"), &Overrides::default()).unwrap();
    let (toml_scene, _) = load_file(&dir.join("sub/copy.toml"), &Overrides::default()).unwrap();
    assert_eq!(json_scene.materials, toml_scene.materials);
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn undo_and_redo() {
    let dir = scene_folder("undo", &small(4));
    let s = Running::start(&dir.join("fig4.toml")).await;
    let roughness = |state: &Json| state["desc"]["materials"]["sphere"]["roughness"].as_f64().unwrap();
    // A drag is one step.
    for v in [0.4, 0.5, 0.6] {
        s.op(&json!({"op": "edit", "key": "materials.sphere.roughness", "value": v, "gesture": 3})).await;
    }
    s.op(&json!({"op": "edit", "key": "materials.sphere.roughness", "value": 0.9})).await;
    let (_, state) = s.op(&json!({"op": "state"})).await;
    assert!((roughness(&state) - 0.9).abs() < 1e-6);
    s.op(&json!({"op": "undo"})).await;
    let (_, state) = s.op(&json!({"op": "state"})).await;
    assert!((roughness(&state) - 0.6).abs() < 1e-6);
    s.op(&json!({"op": "undo"})).await;
    let (_, state) = s.op(&json!({"op": "state"})).await;
    assert!((roughness(&state) - 0.3).abs() < 1e-6);
    assert_eq!(state["can_undo"], false);
    assert_eq!(state["dirty"], false);
    let (_, r) = s.op(&json!({"op": "undo"})).await;
    assert_eq!(r["changed"], false);
    s.op(&json!({"op": "redo"})).await;
    let (_, state) = s.op(&json!({"op": "state"})).await;
    assert!((roughness(&state) - 0.6).abs() < 1e-6);
    assert_eq!(state["can_redo"], true);
    s.stop().await;
}

/// The BRDF panel's numbers, the lit sphere and the battery's verdicts for a material of the scene.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_laboratory_answers() {
    let dir = scene_folder("lab", &small(4));
    let s = Running::start(&dir.join("fig4.toml")).await;
    let mut ws = s.socket().await;
    ws.greeting().await;
    let mut seen = Vec::new();
    let r = ws
        .call(json!({"op": "lab", "material": "red", "theta_i": 30, "samples": 512, "sphere_size": 32}), &mut seen)
        .await;
    assert_eq!(r["type"], "lab", "{r}");
    let f = &r["current"]["lobe"]["f"];
    // A red Lambert: f = (1, 0, 0)/π at every θo above the horizon.
    let f = f.as_array().unwrap();
    assert!(
        f[1..f.len() - 1]
            .iter()
            .all(|v| (v[0].as_f64().unwrap() - std::f64::consts::FRAC_1_PI).abs() < 1e-6 && v[1] == 0.0)
    );
    assert_eq!(r["current"]["albedo"]["furnace"][0]["mean"][1].as_f64(), Some(1.0));
    let sphere = seen.iter().find_map(|m| match m {
        Received::Frame(f) if f.view == 2 => Some(f),
        _ => None,
    });
    let sphere = match sphere {
        Some(f) => (f.width, f.height),
        None => loop {
            if let Received::Frame(f) = ws.next().await
                && f.view == 2
            {
                break (f.width, f.height);
            }
        },
    };
    assert_eq!(sphere, (32, 32));
    let r = ws.call(json!({"op": "lab", "material": "nothing"}), &mut Vec::new()).await;
    assert!(r["message"].as_str().unwrap().contains("no material"));
    let r = ws.call(json!({"op": "lab", "material": "red", "theta_i": 120}), &mut Vec::new()).await;
    assert!(r["message"].as_str().unwrap().contains("theta_i"));
    let r = ws.call(json!({"op": "check", "material": "sphere", "samples": 4000}), &mut Vec::new()).await;
    assert_eq!(r["type"], "check", "{r}");
    assert_eq!(r["passed"], true, "{r}");
    assert!(r["results"].as_array().unwrap().len() > 10);
    s.stop().await;
}

/// Compare mode renders the pinned material beside the current one; the pinned render goes on when only
/// the pinned material's current version changes.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn compare_mode_renders_both() {
    let dir = scene_folder("compare", &small(4));
    let s = Running::start(&dir.join("fig4.toml")).await;
    let mut ws = s.socket().await;
    ws.greeting().await;
    let mut seen = Vec::new();
    let r = ws.call(json!({"op": "pin", "material": "sphere"}), &mut seen).await;
    assert_eq!(r["type"], "ok", "{r}");
    let r = ws.call(json!({"op": "edit", "key": "materials.sphere.roughness", "value": 0.9}), &mut seen).await;
    let version = r["version"].as_u64().unwrap();
    let mut pending = seen.into_iter();
    let (mut main, mut pinned) = (None, None);
    while main.is_none() || pinned.is_none() {
        let m = match pending.next() {
            Some(m) => m,
            None => ws.next().await,
        };
        if let Received::Frame(f) = m
            && f.spp == f.total
        {
            match f.view {
                0 if u64::from(f.version) >= version => main = Some(f),
                1 => pinned = Some(f),
                _ => {}
            }
        }
    }
    let (main, pinned) = (main.unwrap(), pinned.unwrap());
    assert_ne!(main.pixels, pinned.pixels, "the pinned material differs from the edited one");
    let peak = |f: &Frame| f.pixels.iter().copied().fold(0.0f32, f32::max);
    assert!(peak(&pinned) > peak(&main), "the pinned sphere (roughness 0.3) has the brighter highlight");
    let r =
        ws.call(json!({"op": "lab", "material": "sphere", "samples": 256, "sphere_size": 0}), &mut Vec::new()).await;
    assert!(r["pinned"]["lobe"]["f"].is_array(), "{r}");
    let r = ws.call(json!({"op": "unpin"}), &mut Vec::new()).await;
    assert_eq!(r["type"], "ok");
    s.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn images_download_as_png_and_exr() {
    let dir = scene_folder("download", &small(4));
    let s = Running::start(&dir.join("fig4.toml")).await;
    let mut ws = s.socket().await;
    let (_, state) = ws.greeting().await;
    let shown = ws.main_frame(state["version"].as_u64().unwrap(), 4, Vec::new()).await;
    let (status, png) = s.get(&format!("/{}/api/image.png?display=linear&exposure=0", s.token)).await;
    assert_eq!(status, 200);
    let png = image::load_from_memory(&png).unwrap().to_rgb8();
    assert_eq!(png.dimensions(), (60, 40));
    let (status, exr) = s.get(&format!("/{}/api/image.exr?exposure=1", s.token)).await;
    assert_eq!(status, 200);
    let exr = image::load_from_memory(&exr).unwrap().to_rgb32f();
    let doubled: Vec<f32> = shown.pixels.iter().map(|v| v * 2.0).collect();
    assert_eq!(exr.as_raw(), &doubled, "exposure +1 doubles the linear values");
    assert_eq!(s.get(&format!("/{}/api/image.png?display=gamma", s.token)).await.0, 400);
    assert_eq!(s.get(&format!("/{}/api/image.png?exposure=99", s.token)).await.0, 400);
    assert_eq!(s.get(&format!("/{}/api/image.png?what=1", s.token)).await.0, 400);
    s.stop().await;
}

/// Oversized and malformed messages get an error (or, past the size limit, the connection is closed),
/// and the server goes on serving.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_messages_never_stop_the_server() {
    let dir = scene_folder("bad", &small(4));
    let s = Running::start(&dir.join("fig4.toml")).await;
    let mut ws = s.socket().await;
    ws.greeting().await;
    for bad in [
        "not json",
        "[1, 2]",
        "{\"op\": \"fly\"}",
        "{\"op\": \"edit\"}",
        "{\"op\": \"edit\", \"key\": 5, \"value\": 1}",
        "{\"op\": \"save_as\", \"file\": 3}",
        "null",
        "{\"op\": \"lab\", \"material\": \"sphere\", \"samples\": 1e12}",
    ] {
        ws.send_text(bad).await;
        let reply = loop {
            if let Received::Text(t) = ws.next().await
                && t["type"] == "error"
            {
                break t;
            }
        };
        assert!(!reply["message"].as_str().unwrap().is_empty(), "{bad}");
    }
    futures_like::send(&mut ws.ws, Message::Binary(vec![1, 2, 3].into())).await.unwrap();
    loop {
        if let Received::Text(t) = ws.next().await
            && t["type"] == "error"
        {
            break;
        }
    }
    // Past the limit: the server closes this connection.
    let huge = format!("{{\"op\": \"state\", \"pad\": \"{}\"}}", "x".repeat(100_000));
    let _ = futures_like::send(&mut ws.ws, Message::Text(huge.into())).await;
    let closed = tokio::time::timeout(Duration::from_secs(30), async {
        loop {
            match futures_like::next(&mut ws.ws).await {
                Some(Ok(Message::Close(_))) | None | Some(Err(_)) => break,
                Some(Ok(_)) => continue,
            }
        }
    })
    .await;
    assert!(closed.is_ok(), "the oversized message closed the connection");
    // A body past the limit over HTTP.
    let body = vec![b' '; 200_000];
    let (status, _) = s.request("POST", &format!("/{}/api/op", s.token), &[], &body).await;
    assert_eq!(status, 413);
    let (status, reply) = s.op(&json!({"op": "edit", "key": "materials.sphere.roughness"})).await;
    assert_eq!((status, reply["type"].as_str()), (400, Some("error")));
    // Still serving.
    let mut again = s.socket().await;
    again.greeting().await;
    let (status, _) = s.get(&format!("/{}/api/state", s.token)).await;
    assert_eq!(status, 200);
    s.stop().await;
}
