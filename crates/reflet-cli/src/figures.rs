//! `reflet figures`: the seed report's figures, rendered from the embedded `scenes/seed/*.toml`, with an
//! `index.html` that shows them in the report's order.

use crate::render_cmd::{render_with_progress, set_threads, summary};
use crate::{Failure, seed};
use clap::Args;
use reflet::scene::{Overrides, SceneFormat, load_str};
use std::fmt::Write;
use std::io::IsTerminal;
use std::path::PathBuf;

/// Arguments of `reflet figures`.
#[derive(Args)]
pub struct FiguresArgs {
    /// Folder to write the images and index.html into (created if missing).
    #[arg(long, default_value = "figures")]
    out: PathBuf,
    /// Samples per pixel, 1 … 2²⁰ (overrides the scenes').
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=i64::from(reflet::scene::build::MAX_SPP)))]
    spp: Option<u32>,
    /// Worker threads (default: one per core).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    threads: Option<u32>,
    /// Print nothing but errors.
    #[arg(short, long)]
    quiet: bool,
}

struct Rendered {
    file: String,
    title: String,
    figure: String,
    caption: String,
}

pub fn run(args: FiguresArgs) -> Result<(), Failure> {
    std::fs::create_dir_all(&args.out)
        .map_err(|e| Failure::Input(format!("{}: cannot create the folder: {e}", args.out.display())))?;
    set_threads(args.threads)?;
    let overrides = Overrides { spp: args.spp, ..Default::default() };
    let mut rendered = Vec::new();
    for (name, text) in seed::SEED_SCENES {
        let (scene, settings) = load_str(&format!("scenes/seed/{name}.toml"), text, SceneFormat::Toml, &overrides)?;
        let file = format!("{name}.png");
        let output = args.out.join(&file);
        let show_progress = !args.quiet && std::io::stderr().is_terminal();
        let (film, report, elapsed) = render_with_progress(&scene, &settings, show_progress);
        film.write(&output, settings.display).map_err(|e| Failure::Runtime(e.to_string()))?;
        if !args.quiet {
            crate::say(&summary(&output, &settings, &report, elapsed));
        }
        let info = &scene.info;
        rendered.push(Rendered {
            file,
            title: info.title.clone().unwrap_or_else(|| name.to_string()),
            figure: info.figure.clone().unwrap_or_default(),
            caption: info.caption.clone().unwrap_or_default(),
        });
    }
    let index = args.out.join("index.html");
    reflet::io::write_bytes_atomically(&index, index_html(&rendered).as_bytes())
        .map_err(|e| Failure::Runtime(format!("{}: cannot write: {e}", index.display())))?;
    if !args.quiet {
        crate::say(&format!("{}: open it in a browser to see the figures", index.display()));
    }
    Ok(())
}

/// One section per figure, its variants side by side, in the order of the scene files.
fn index_html(figures: &[Rendered]) -> String {
    let mut html = String::from(concat!(
        "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>reflet — the seed report's figures</title>\n",
        "<style>body{font-family:system-ui,sans-serif;max-width:1300px;margin:2em auto;padding:0 1em;color:#222}",
        "section{margin-bottom:2.5em}.row{display:flex;flex-wrap:wrap;gap:12px}figure{margin:0}",
        "img{width:300px;height:200px;image-rendering:auto;border:1px solid #ccc}figcaption{font-size:.9em}</style>\n",
        "</head>\n<body>\n<h1>The seed report's figures, rendered by reflet</h1>\n",
        "<p>Each image is a scene in <code>scenes/seed/</code>; re-render one with <code>reflet render scenes/seed/NAME.toml</code>. ",
        "600 × 400 pixels, 32 samples per pixel, linear display as in the report.</p>\n"
    ));
    let mut i = 0;
    while i < figures.len() {
        let group = &figures[i].figure;
        let end = figures[i..].iter().position(|f| &f.figure != group).map_or(figures.len(), |n| i + n);
        let _ = writeln!(
            html,
            "<section>\n<h2>Figure {}</h2>\n<p>{}</p>\n<div class=\"row\">",
            escape(group),
            escape(&figures[i].caption)
        );
        for f in &figures[i..end] {
            let _ = writeln!(
                html,
                "<figure><a href=\"{0}\"><img src=\"{0}\" alt=\"{1}\"></a><figcaption>{1}</figcaption></figure>",
                escape(&f.file),
                escape(&f.title)
            );
        }
        html.push_str("</div>\n</section>\n");
        i = end;
    }
    html.push_str("</body>\n</html>\n");
    html
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}
