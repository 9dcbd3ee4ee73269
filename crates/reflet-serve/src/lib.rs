//! `reflet serve`: a live material editor and BRDF explorer in the browser, on top of the real renderer.
//!
//! A server (axum on tokio; the library never sees tokio) holds one editing [`session`] of a scene file,
//! renders it on a thread of its own through the library's driver ([`renderer`]), and streams each pass
//! to the page over a WebSocket ([`frame`]); the page ([`page`], embedded) edits the scene through
//! operations that the scene file's own parser and builder check, and shows the selected material's BRDF
//! from [`reflet::lab`] ([`lab_panel`]). [`server`] holds the routes and the safety rules.

#![forbid(unsafe_code)]

pub mod document;
pub mod files;
pub mod frame;
pub mod lab_panel;
pub mod page;
pub mod renderer;
pub mod server;
pub mod session;

use reflet::scene::SceneFormat;
use session::Session;
use std::future::Future;
use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;
use std::sync::Arc;

/// The scene to edit.
#[derive(Clone, Debug)]
pub enum Source {
    /// A scene file; Save writes it back.
    File(PathBuf),
    /// A scene given as text (a built-in one); saved only with Save as, into the current folder.
    Text {
        /// Its name in messages.
        name: String,
        /// Its TOML text.
        text: String,
    },
}

/// How to serve.
#[derive(Clone, Debug)]
pub struct Options {
    /// The scene.
    pub source: Source,
    /// The address to bind: loopback unless told otherwise.
    pub host: IpAddr,
    /// The port; 0 for any free one.
    pub port: u16,
    /// Whether the scene's files may lie outside its folder (`--allow-outside`, as for `reflet render`).
    pub allow_outside: bool,
}

impl Options {
    /// Loopback, port 8000, the scene's files inside its folder.
    pub fn new(source: Source) -> Options {
        Options { source, host: IpAddr::V4(Ipv4Addr::LOCALHOST), port: 8000, allow_outside: false }
    }
}

/// A server bound to its port, not yet serving.
pub struct Server {
    listener: tokio::net::TcpListener,
    app: Arc<server::App>,
    addr: SocketAddr,
}

/// 128 random bits, as hex.
fn new_token() -> Result<String, String> {
    let mut bytes = [0u8; 16];
    getrandom::fill(&mut bytes).map_err(|e| format!("no random numbers for the token: {e}"))?;
    Ok(bytes.iter().map(|b| format!("{b:02x}")).collect())
}

impl Server {
    /// Opens the scene, starts the render thread and binds the port. Errors are one line, for the user.
    pub async fn bind(options: Options) -> Result<Server, String> {
        let session = match &options.source {
            Source::File(path) => Session::open_with(path, options.allow_outside)?,
            Source::Text { name, text } => Session::from_text_with(
                name.clone(),
                text,
                SceneFormat::Toml,
                PathBuf::from("."),
                options.allow_outside,
            )?,
        };
        let listener = tokio::net::TcpListener::bind((options.host, options.port)).await.map_err(|e| {
            let hint = if e.kind() == std::io::ErrorKind::AddrInUse {
                "; give another --port, or --port 0 for any free one"
            } else {
                ""
            };
            format!("cannot listen on {}:{}: {e}{hint}", options.host, options.port)
        })?;
        let addr = listener.local_addr().map_err(|e| e.to_string())?;
        let port = addr.port();
        let mut names = vec![host_name(addr.ip())];
        if addr.ip().is_loopback() {
            names.push("localhost".into());
        }
        let hosts: Vec<String> = names.iter().map(|n| format!("{n}:{port}")).collect();
        let origins = hosts.iter().map(|h| format!("http://{h}")).collect();
        let app = server::App::new(session, new_token()?, hosts, origins)?;
        Ok(Server { listener, app, addr })
    }

    /// The address it listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The token every request must carry.
    pub fn token(&self) -> &str {
        &self.app.token
    }

    /// The page's URL, token included.
    pub fn url(&self) -> String {
        format!("http://{}:{}/{}/", host_name(self.addr.ip()), self.addr.port(), self.app.token)
    }

    /// Serves until `shutdown` completes.
    pub async fn serve(self, shutdown: impl Future<Output = ()> + Send + 'static) -> Result<(), String> {
        axum::serve(self.listener, server::router(self.app))
            .with_graceful_shutdown(shutdown)
            .await
            .map_err(|e| format!("the server stopped: {e}"))
    }
}

/// An address as a URL writes it (IPv6 in brackets).
fn host_name(ip: IpAddr) -> String {
    match ip {
        IpAddr::V4(v4) => v4.to_string(),
        IpAddr::V6(v6) => format!("[{v6}]"),
    }
}

/// Serves `options` until Ctrl-C, calling `ready` with the URL once listening.
pub fn run(options: Options, ready: impl FnOnce(&str)) -> Result<(), String> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .worker_threads(2)
        .thread_name("reflet-serve")
        .build()
        .map_err(|e| format!("cannot start the server's runtime: {e}"))?;
    runtime.block_on(async move {
        let server = Server::bind(options).await?;
        ready(&server.url());
        server
            .serve(async {
                let _ = tokio::signal::ctrl_c().await;
            })
            .await
    })
}
