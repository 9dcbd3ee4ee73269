//! How much the samplers reduce error: the Cornell box (path traced) and the seed's Figure 1 (direct
//! lighting, a point light: only the pixel footprint is random) rendered with `sampler = "sobol"`,
//! `"stratified"` and `"independent"` at several sample counts, against a high-spp reference.
//!
//! ```sh
//! cargo run --release -p reflet --example sampler_variance            # writes docs/benchmarks.md
//! cargo run --release -p reflet --example sampler_variance -- --no-doc
//! ```
//!
//! For each scene, sampler and sample count N it reports the RMSE over all pixels and channels of the
//! linear image against the reference, the mean over several seeds, and the variance ratio
//! MSE(independent) / MSE(sampler) at the same N: independent sampling's error falls as 1/N, so that
//! ratio is how many times more samples the independent sampler needs for the same error (the
//! equal-error spp ratio). The reference is the Sobol sampler at many more samples with a seed of its
//! own (an independent scramble); its own noise, estimated from the Sobol rows, is given and subtracted
//! from every MSE before the ratios are taken.

use reflet::Film;
use reflet::render::render;
use reflet::scene::desc::{SamplerDesc, SceneDesc};
use reflet::scene::{SceneFormat, build, load};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

const BEGIN: &str = "<!-- sampler-variance:begin -->";
const END: &str = "<!-- sampler-variance:end -->";

/// A scene and how it is measured.
struct Case {
    name: &'static str,
    file: &'static str,
    /// Image size (the Cornell box is rendered at half its size to keep the reference affordable).
    size: (u32, u32),
    reference_spp: u32,
    counts: &'static [u32],
}

const CASES: [Case; 2] = [
    Case {
        name: "Cornell box (path tracing, 8 bounces)",
        file: "scenes/cornell.toml",
        size: (200, 200),
        reference_spp: 4096,
        counts: &[4, 16, 64],
    },
    Case {
        name: "Figure 1 (direct lighting, point light)",
        file: "scenes/seed/fig1-lambert.toml",
        size: (600, 400),
        reference_spp: 4096,
        counts: &[4, 16, 64],
    },
];

const SAMPLERS: [(SamplerDesc, &str); 3] =
    [(SamplerDesc::Sobol, "sobol"), (SamplerDesc::Stratified, "stratified"), (SamplerDesc::Independent, "independent")];

/// Seeds averaged per sample count: more where a render is cheap.
fn seeds(spp: u32) -> u64 {
    if spp <= 16 { 4 } else { 2 }
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn render_image(desc: &SceneDesc, base: &Path, sampler: SamplerDesc, spp: u32, seed: u64) -> Vec<[f64; 3]> {
    let mut d = desc.clone();
    d.render.sampler = sampler;
    d.render.spp = spp;
    d.render.seed = seed;
    let (scene, settings) = build::build_in(&d, base).unwrap_or_else(|e| panic!("{}", e.message));
    let mut film = Film::new(settings.width, settings.height);
    render(&scene, &settings, &mut film, &|_| {}, &AtomicBool::new(false));
    film.linear_pixels().iter().map(|p| [f64::from(p.x), f64::from(p.y), f64::from(p.z)]).collect()
}

fn mse(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    let sum: f64 = a.iter().zip(b).map(|(p, q)| (0..3).map(|c| (p[c] - q[c]).powi(2)).sum::<f64>()).sum();
    sum / (3 * a.len()) as f64
}

fn main() {
    let write_doc = !std::env::args().any(|a| a == "--no-doc");
    let started = Instant::now();
    let mut out = vec![
        "## Samplers: Sobol, stratified and independent".to_owned(),
        String::new(),
        "Produced by `cargo run --release -p reflet --example sampler_variance` \
         (`crates/reflet/examples/sampler_variance.rs`). RMSE over all pixels and channels of the linear \
         image against a reference (the Sobol sampler at 4096 spp with another seed, i.e. another \
         scramble), the mean MSE over 4 seeds at 4 and 16 spp and 2 at 64; the ratio is \
         MSE(independent) / MSE(sampler) at the same spp, each MSE first reduced by the reference's own \
         noise (estimated as the Sobol 64-spp MSE × 64 / 4096): the independent sampler's error \
         falls as 1/spp, so the ratio is the factor of samples it needs for the same error."
            .to_owned(),
    ];
    for case in &CASES {
        let path = repo().join(case.file);
        let text = std::fs::read_to_string(&path).unwrap();
        let mut desc = load::parse(case.file, &text, SceneFormat::Toml).unwrap_or_else(|e| panic!("{e}"));
        desc.render.width = case.size.0;
        desc.render.height = case.size.1;
        let base = path.parent().unwrap();
        eprintln!("{}: reference at {} spp", case.name, case.reference_spp);
        let reference = render_image(&desc, base, SamplerDesc::Sobol, case.reference_spp, 99_991);
        // mse[sampler][count]
        let mut table = vec![vec![0.0f64; case.counts.len()]; SAMPLERS.len()];
        for (k, &spp) in case.counts.iter().enumerate() {
            for (j, &(sampler, name)) in SAMPLERS.iter().enumerate() {
                let n = seeds(spp);
                table[j][k] =
                    (0..n).map(|s| mse(&render_image(&desc, base, sampler, spp, 1 + s), &reference)).sum::<f64>()
                        / n as f64;
                eprintln!("  {name} {spp} spp: RMSE {:.5}", table[j][k].sqrt());
            }
        }
        let last = case.counts.len() - 1;
        let reference_noise = table[0][last] * f64::from(case.counts[last]) / f64::from(case.reference_spp);
        out.push(String::new());
        out.push(format!(
            "### {} — {}×{}, reference noise MSE ≈ {:.2e}",
            case.name, case.size.0, case.size.1, reference_noise
        ));
        out.push(String::new());
        let header: Vec<String> = case.counts.iter().map(|n| format!("RMSE {n} spp | ratio {n} spp")).collect();
        out.push(format!("| sampler | {} |", header.join(" | ")));
        out.push(format!("| --- | {} |", case.counts.iter().map(|_| "---: | ---:").collect::<Vec<_>>().join(" | ")));
        for (j, (_, name)) in SAMPLERS.iter().enumerate() {
            let cells: Vec<String> = (0..case.counts.len())
                .map(|k| {
                    let ratio = (table[2][k] - reference_noise).max(0.0) / (table[j][k] - reference_noise).max(1e-300);
                    format!("{:.5} | {:.2}", table[j][k].sqrt(), ratio)
                })
                .collect();
            out.push(format!("| `{name}` | {} |", cells.join(" | ")));
        }
    }
    out.push(String::new());
    out.push(format!(
        "Run time {:.0} s on the project's shared machine (the numbers do not depend on its load).",
        started.elapsed().as_secs_f64()
    ));
    let section = out.join("\n");
    println!("{section}");
    if write_doc {
        let doc_path = repo().join("docs/benchmarks.md");
        let doc = std::fs::read_to_string(&doc_path).unwrap();
        let block = format!("{BEGIN}\n{section}\n{END}");
        let doc = match (doc.find(BEGIN), doc.find(END)) {
            (Some(b), Some(e)) if b < e => format!("{}{block}{}", &doc[..b], &doc[e + END.len()..]),
            _ => format!("{}\n\n{block}\n", doc.trim_end()),
        };
        std::fs::write(&doc_path, doc).unwrap();
    }
}
