//! `reflet serve`: the live material editor and BRDF explorer in the browser ([`reflet_serve`]).

use crate::{Failure, say};
use clap::Args;
use std::net::{IpAddr, Ipv4Addr};
use std::path::PathBuf;

/// The scene served without one: the seed's Figure 4 at metalness 1 (gold).
const DEFAULT_SCENE: &str = "fig4c-cook-torrance-metal1";

/// Arguments of `reflet serve`.
#[derive(Args)]
pub struct ServeArgs {
    /// The scene file to edit (.toml or .json); without one, the seed's Figure 4 (gold, metalness 1),
    /// which Save as writes into the current folder.
    scene: Option<PathBuf>,
    /// The port to listen on (0: any free port).
    #[arg(long, default_value_t = 8000)]
    port: u16,
    /// The address to listen on. The default, 127.0.0.1, lets only this machine in; any other address
    /// lets other machines reach the editor (and its files) with the URL's token: a warning is printed.
    #[arg(long, value_name = "ADDRESS")]
    host: Option<IpAddr>,
    /// Open the page in the default browser.
    #[arg(long)]
    open: bool,
    /// Let the scene read files outside its folder (absolute paths, `..` beyond it, links leading out),
    /// in every rebuild too. By default every file a scene names must lie inside the scene file's folder.
    #[arg(long)]
    allow_outside: bool,
}

pub fn run(args: ServeArgs) -> Result<(), Failure> {
    let source = match args.scene {
        Some(path) => reflet_serve::Source::File(path),
        None => {
            let (_, text) = crate::seed::SEED_SCENES
                .iter()
                .find(|(name, _)| *name == DEFAULT_SCENE)
                .ok_or_else(|| Failure::Runtime(format!("the built-in scene {DEFAULT_SCENE} is missing")))?;
            reflet_serve::Source::Text { name: format!("{DEFAULT_SCENE}.toml"), text: (*text).to_owned() }
        }
    };
    let host = args.host.unwrap_or(IpAddr::V4(Ipv4Addr::LOCALHOST));
    if !host.is_loopback() {
        eprintln!(
            "warning: listening on {host}, not only on this machine: anyone who can reach it and has the URL can edit the scene and write files in its folder"
        );
    }
    let options = reflet_serve::Options { source, host, port: args.port, allow_outside: args.allow_outside };
    let open = args.open;
    reflet_serve::run(options, |url| {
        say(&format!("reflet serve: open {url}"));
        say("(the token in the URL is required; Ctrl-C stops the server)");
        if open {
            open_browser(url);
        }
    })
    .map_err(Failure::Input)
}

/// Asks the desktop to open `url` (best effort: a message says so if it cannot).
fn open_browser(url: &str) {
    let opener = if cfg!(target_os = "macos") {
        "open"
    } else if cfg!(windows) {
        "explorer"
    } else {
        "xdg-open"
    };
    if std::process::Command::new(opener)
        .arg(url)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .is_err()
    {
        eprintln!("warning: could not run {opener}; open the URL by hand");
    }
}
