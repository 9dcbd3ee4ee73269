//! The page, embedded in the binary: plain ES modules and a style sheet from `crates/reflet-serve/page/`,
//! so that `reflet serve` needs no Node and no network.

/// `index.html`.
pub const INDEX: &str = include_str!("../page/index.html");

/// The page's other files, by name: (name, MIME type, content).
const ASSETS: &[(&str, &str, &str)] = &[
    ("app.js", "text/javascript; charset=utf-8", include_str!("../page/app.js")),
    ("view.js", "text/javascript; charset=utf-8", include_str!("../page/view.js")),
    ("editor.js", "text/javascript; charset=utf-8", include_str!("../page/editor.js")),
    ("lab.js", "text/javascript; charset=utf-8", include_str!("../page/lab.js")),
    ("plots.js", "text/javascript; charset=utf-8", include_str!("../page/plots.js")),
    ("style.css", "text/css; charset=utf-8", include_str!("../page/style.css")),
];

/// The MIME type and content of the file `name`.
pub fn asset(name: &str) -> Option<(&'static str, &'static str)> {
    ASSETS.iter().find(|(n, _, _)| *n == name).map(|(_, mime, body)| (*mime, *body))
}
