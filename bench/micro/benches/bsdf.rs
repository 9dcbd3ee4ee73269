//! eval and sample per reflectance model, in ns per call.
//!
//! `cargo bench -p reflet-microbench --bench bsdf`; each iteration makes 256 calls over fixed, varied direction
//! pairs, so the time per call is the iteration's time / 256 (`docs/benchmarks.md` shows it).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::{Vec2, Vec3};
use reflet::bsdf::microfacet::Ggx;
use reflet::bsdf::*;
use std::hint::black_box;

const CALLS: usize = 256;

fn models() -> Vec<(&'static str, Bsdf)> {
    let gold = Vec3::new(1.0, 0.85, 0.57);
    let colour = Vec3::new(0.9, 0.5, 0.2);
    let au = fresnel::metal("gold").unwrap();
    let au = Fresnel::Conductor { eta: au.eta, k: au.k };
    vec![
        ("lambert", Bsdf::Lambert(Lambert { reflectance: colour })),
        ("oren-nayar qualitative", Bsdf::OrenNayar(OrenNayar::new(colour, 0.4))),
        ("oren-nayar fujii", Bsdf::Fujii(Fujii { reflectance: colour, roughness: 0.5 })),
        ("oren-nayar eon", Bsdf::Eon(Eon { reflectance: colour, roughness: 0.5 })),
        (
            "plastic normalized",
            Bsdf::Plastic(Plastic {
                diffuse: Vec3::splat(0.35),
                specular: Vec3::splat(0.15),
                shininess: 32.0,
                form: SpecularForm::Normalized,
            }),
        ),
        (
            "plastic classic",
            Bsdf::Plastic(Plastic {
                diffuse: Vec3::splat(0.35),
                specular: Vec3::splat(0.15),
                shininess: 32.0,
                form: SpecularForm::Classic,
            }),
        ),
        ("cook-torrance seed", Bsdf::CookTorrance(CookTorrance::new(gold, 0.3, gold, 0.3, 0.5, Geometry::Smith))),
        (
            "cook-torrance multiscatter",
            Bsdf::CookTorrance(CookTorrance::new(gold, 0.3, gold, 0.3, 0.5, Geometry::Smith).with_multiscatter(true)),
        ),
        ("conductor gold", Bsdf::Conductor(Conductor::new(Ggx::from_roughness(0.3), au, true))),
        ("conductor gold anisotropic", Bsdf::Conductor(Conductor::new(Ggx::from_roughness_xy(0.2, 0.6), au, true))),
        (
            "conductor f82-tint",
            Bsdf::Conductor(Conductor::new(Ggx::from_roughness(0.3), Fresnel::f82_tint(gold, Vec3::ONE), true)),
        ),
        ("metal-rough", Bsdf::MetalRough(MetalRough::new(colour, 0.5, 0.4, true))),
        ("rough-plastic", Bsdf::RoughPlastic(RoughPlastic::new(colour, 0.3, 1.5))),
        // Tables of analytic models, as a MERL file would give them: the cost of the lookup and of the
        // tabulated sampling, beside the models they came from.
        (
            "measured (table of conductor gold)",
            measured(&Bsdf::Conductor(Conductor::new(Ggx::from_roughness(0.3), au, true))),
        ),
        ("measured (table of rough-plastic)", measured(&Bsdf::RoughPlastic(RoughPlastic::new(colour, 0.3, 1.5)))),
    ]
}

fn measured(b: &Bsdf) -> Bsdf {
    Bsdf::Measured(Measured::new("table", measured::HalfDiffTable::from_bsdf(b)))
}

fn inputs() -> Vec<(Vec3, Vec3, f32, Vec2)> {
    (0..CALLS as u64)
        .map(|i| {
            let (uc, u) = random_triple(1, i);
            let (_, v) = random_triple(2, i);
            let wo = reflet::math::square_to_cosine_hemisphere(v);
            let wi = reflet::math::square_to_cosine_hemisphere(u);
            (wo, wi, uc, u)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let inputs = inputs();
    for (name, b) in models() {
        let mut g = c.benchmark_group(name);
        g.throughput(Throughput::Elements(CALLS as u64));
        g.bench_function("eval", |bench| {
            bench.iter(|| {
                let mut acc = Vec3::ZERO;
                for &(wo, wi, _, _) in &inputs {
                    acc += black_box(&b).eval(black_box(wo), black_box(wi));
                }
                acc
            })
        });
        g.bench_function("sample", |bench| {
            bench.iter(|| {
                let mut acc = Vec3::ZERO;
                for &(wo, _, uc, u) in &inputs {
                    if let Some(s) = black_box(&b).sample(black_box(wo), black_box(uc), black_box(u)) {
                        acc += s.weight;
                    }
                }
                acc
            })
        });
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).warm_up_time(std::time::Duration::from_millis(300)).measurement_time(std::time::Duration::from_secs(1));
    targets = bench
}
criterion_main!(benches);
