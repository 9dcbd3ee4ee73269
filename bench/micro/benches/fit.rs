//! The time of `reflet brdf fit` for a 4-parameter model (a conductor's F82-tint base colour and its
//! roughness, the tint fixed) on a full 90 × 90 × 180 MERL table, written by the tests' independent
//! writer from a glTF metal-rough material (so the model cannot match it exactly, as with real data).
//!
//! `cargo bench -p reflet-microbench --bench fit`; `docs/benchmarks.md` shows the result. The table is read once,
//! outside the measurement; each iteration is one whole fit from the default start.

#[path = "../../../crates/reflet/tests/support/merl.rs"]
mod merl;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::Vec3;
use reflet::bsdf::{Bsdf, Measured};
use reflet::fit::{FitSettings, fit};
use reflet::scene::load::inline_material;
use std::sync::atomic::AtomicBool;

fn target() -> Bsdf {
    let (_, model) = inline_material(
        "m",
        r#"type = "metal-rough", base_color = [0.95, 0.7, 0.35], metallic = 0.9, roughness = 0.45"#,
    )
    .unwrap();
    let bytes = merl::merl_bytes(|wo, wi| {
        let v = |a: [f64; 3]| Vec3::new(a[0] as f32, a[1] as f32, a[2] as f32).normalize();
        let c = model.eval(v(wo), v(wi));
        [c.x as f64, c.y as f64, c.z as f64]
    });
    Bsdf::Measured(Measured::from_merl("metal-rough.binary", &bytes).unwrap())
}

fn bench(c: &mut Criterion) {
    let target = target();
    let (model, _) = inline_material("model", r#"type = "conductor", base_color = 0.5"#).unwrap();
    let fixed = vec!["specular_color".to_owned()];
    let settings = FitSettings::default();
    let once = fit(&target, &model, &fixed, &settings, &|_| {}, &AtomicBool::new(false)).unwrap();
    eprintln!(
        "fit: {} pairs, {} evaluations, {:.2} s, {}; {}",
        once.pairs,
        once.evaluations,
        once.seconds,
        once.stopped,
        reflet::fit::toml_line(&once.desc)
    );
    let mut g = c.benchmark_group("fit");
    g.sample_size(10);
    g.bench_function("conductor base_color+roughness on a full MERL table", |b| {
        b.iter(|| fit(&target, &model, &fixed, &settings, &|_| {}, &AtomicBool::new(false)).unwrap())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
