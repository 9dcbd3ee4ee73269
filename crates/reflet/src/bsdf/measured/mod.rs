//! Measured reflectance: an isotropic BRDF given as a table (a MERL file), evaluated by trilinear
//! interpolation and importance-sampled through tables built once when it is loaded.
//!
//! * [`table`]: the half/difference-angle grid and its interpolation;
//! * [`merl`]: the MERL database's `.binary` files (Matusik et al. 2003);
//! * [`sampling`]: half vectors drawn per outgoing angle, with a cosine-hemisphere defence.
//!
//! ```toml
//! [materials.paint]
//! type = "measured"
//! file = "brdfs/blue-acrylic.binary"
//! ```
//!
//! A [`Measured`] is a handle on shared data (an `Arc`): cloning it, as every hit does, costs a reference
//! count. The data is read-only after loading, so the handle is `Send` and `Sync`.

pub mod merl;
pub mod sampling;
pub mod table;

use super::Lobe;
use crate::color::Rgb;
use glam::{Vec2, Vec3};
use sampling::HalfVectorSampler;
use std::sync::Arc;
use std::time::Instant;
pub use table::{HalfDiff, HalfDiffTable};

/// A measured BRDF: the table, its sampling tables, and where it came from.
#[derive(Clone)]
pub struct Measured {
    data: Arc<MeasuredData>,
}

struct MeasuredData {
    name: String,
    table: HalfDiffTable,
    sampler: HalfVectorSampler,
    /// A hash of the table's values (for the scene's content hash and equality).
    content: u64,
    build_seconds: f64,
    albedo_at_normal: Rgb,
}

/// What a measured material costs: memory and the time its sampling tables took.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeasuredStats {
    /// Bytes of the table and the sampling tables.
    pub bytes: usize,
    /// Seconds spent building the sampling tables.
    pub build_seconds: f64,
    /// Entries of the table that hold data.
    pub entries_with_data: usize,
}

impl Measured {
    /// The measured BRDF of `table`, named `name` (the file it came from, for messages); builds the
    /// sampling tables (tens of milliseconds).
    pub fn new(name: impl Into<String>, table: HalfDiffTable) -> Self {
        let started = Instant::now();
        let sampler = HalfVectorSampler::new(&table);
        let build_seconds = started.elapsed().as_secs_f64();
        let mut hash = crc32fast::Hasher::new();
        for i in 0..table::THETA_H {
            for j in 0..table::THETA_D {
                for k in 0..table::PHI_D {
                    let v = table.entry(i, j, k).map_or([-1.0; 3], |c| c.to_array());
                    hash.update(bytemuck::cast_slice(&v));
                }
            }
        }
        let content = u64::from(hash.finalize()) | ((table.entries_with_data() as u64) << 32);
        let albedo_at_normal = albedo_at_normal(&table);
        Measured {
            data: Arc::new(MeasuredData {
                name: name.into(),
                table,
                sampler,
                content,
                build_seconds,
                albedo_at_normal,
            }),
        }
    }

    /// The measured BRDF of a MERL file's bytes.
    pub fn from_merl(name: impl Into<String>, bytes: &[u8]) -> Result<Self, merl::MerlError> {
        Ok(Measured::new(name, merl::parse(bytes)?))
    }

    /// The name it was given (its file).
    pub fn name(&self) -> &str {
        &self.data.name
    }

    /// Identifies the shared data (its address; never dereferenced): handles on one table share it.
    pub fn id(&self) -> usize {
        Arc::as_ptr(&self.data) as usize
    }

    /// The table.
    pub fn table(&self) -> &HalfDiffTable {
        &self.data.table
    }

    /// Memory and build time.
    pub fn stats(&self) -> MeasuredStats {
        MeasuredStats {
            bytes: self.data.table.bytes() + self.data.sampler.bytes(),
            build_seconds: self.data.build_seconds,
            entries_with_data: self.data.table.entries_with_data(),
        }
    }

    /// f(wo, wi), both above the surface: the table at their half/difference angles.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        HalfDiff::of(wo, wi).map_or(Rgb::ZERO, |a| self.data.table.eval(a))
    }

    /// The density of [`Measured::sample_wi`], both directions above the surface.
    #[inline]
    pub fn pdf(&self, wo: Vec3, wi: Vec3) -> f32 {
        self.data.sampler.pdf(wo, wi)
    }

    /// Draws wi (see [`sampling`]).
    #[inline]
    pub fn sample_wi(&self, wo: Vec3, uc: f32, u: Vec2) -> Option<(Vec3, Lobe)> {
        self.data.sampler.sample(wo, uc, u).map(|wi| (wi, Lobe::GLOSSY_REFLECTION))
    }

    /// The directional albedo at normal incidence, as the base colour (what a denoiser's albedo image
    /// shows), computed once from the table.
    pub fn base_colour(&self) -> Rgb {
        self.data.albedo_at_normal
    }
}

/// ∫ f(z, wi) cos θi dωi by 64 × 64 cosine-distributed midpoints: π × the mean of f.
fn albedo_at_normal(table: &HalfDiffTable) -> Rgb {
    let n = 64;
    let mut sum = Rgb::ZERO;
    for i in 0..n {
        for j in 0..n {
            let u = Vec2::new((i as f32 + 0.5) / n as f32, (j as f32 + 0.5) / n as f32);
            let wi = crate::math::square_to_cosine_hemisphere(u);
            sum += HalfDiff::of(Vec3::Z, wi).map_or(Rgb::ZERO, |a| table.eval(a));
        }
    }
    sum * (std::f32::consts::PI / (n * n) as f32)
}

impl PartialEq for Measured {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.data, &other.data) || self.data.content == other.data.content
    }
}

impl std::fmt::Debug for Measured {
    /// The name and a hash of the values, never the table (the scene's content hash reads this).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Measured({:?}, content {:016x})", self.data.name, self.data.content)
    }
}

#[cfg(test)]
mod tests {
    use super::super::validate::{self, Case, Check, Config, Verdict};
    use super::super::{Bsdf, Conductor, Eon, Fresnel, Lambert, Plastic, RoughPlastic, SpecularForm, microfacet::Ggx};
    use super::*;

    fn measured_of(name: &str, b: &Bsdf) -> Measured {
        Measured::new(name, HalfDiffTable::from_bsdf(b))
    }

    /// Analytic models of different shapes: diffuse, a broad and a narrow GGX lobe, a Phong lobe, a
    /// coated diffuse.
    fn sources() -> Vec<(&'static str, Bsdf)> {
        let colour = Rgb::new(0.9, 0.5, 0.2);
        vec![
            ("lambert", Bsdf::Lambert(Lambert { reflectance: colour })),
            ("eon r=1", Bsdf::Eon(Eon { reflectance: Rgb::ONE, roughness: 1.0 })),
            (
                "conductor r=0.5",
                Bsdf::Conductor(Conductor::new(Ggx::from_roughness(0.5), Fresnel::Schlick(colour), true)),
            ),
            (
                "conductor r=0.15",
                Bsdf::Conductor(Conductor::new(Ggx::from_roughness(0.15), Fresnel::Schlick(Rgb::ONE), false)),
            ),
            (
                "plastic s=64",
                Bsdf::Plastic(Plastic {
                    diffuse: Rgb::splat(0.3),
                    specular: Rgb::splat(0.5),
                    shininess: 64.0,
                    form: SpecularForm::Normalized,
                }),
            ),
            ("rough-plastic r=0.3", Bsdf::RoughPlastic(RoughPlastic::new(colour, 0.3, 1.5))),
        ]
    }

    /// The battery's χ², sampling and finiteness checks on tables made from each source model.
    #[test]
    fn battery_passes_on_tabulated_models() {
        let cases: Vec<Case> = sources()
            .iter()
            .map(|(name, b)| Case::new(format!("measured({name})"), Bsdf::Measured(measured_of(name, b))))
            .collect();
        let report =
            validate::run(&cases, &Config { chi2_samples: 60_000, albedo_samples: 20_000, ..Config::default() });
        let failures: Vec<String> =
            report.failures().map(|r| format!("{} {:?} θo={:?}: {}", r.case, r.check, r.theta_o, r.detail)).collect();
        assert!(failures.is_empty(), "{}", failures.join("\n"));
        let chi2 = report.results.iter().filter(|r| r.check == Check::Chi2 && r.verdict == Verdict::Pass).count();
        assert_eq!(chi2, cases.len() * 5);
    }

    /// The χ² test sees a wrong density: the sampler's draws against its own pdf halved on one side.
    #[test]
    fn chi2_rejects_a_wrong_measured_pdf() {
        let m = measured_of("conductor", &sources()[2].1);
        let wo = validate::directions()[2];
        let t = validate::chi2_tables_of(
            |uc, u| m.sample_wi(wo, uc, u).map(|s| s.0),
            |wi| m.pdf(wo, wi) * if wi.y > 0.0 { 1.05 } else { 0.95 },
            60_000,
            15,
            31,
            5,
        );
        let (_, _, p) = validate::chi2_statistic(&t).unwrap();
        assert!(p < 1e-4, "a 5 % error was accepted: p = {p}");
    }

    #[test]
    fn the_table_reproduces_its_model_within_the_interpolation_error() {
        // Relative error of f cos θi over directions up to 80°, against the scale of the lobe.
        for (name, b, tolerance) in [("conductor r=0.5", &sources()[2].1, 0.02), ("lambert", &sources()[0].1, 1e-5)] {
            let m = measured_of(name, b);
            let mut worst = 0.0f32;
            for i in 0..2000u64 {
                let (_, u) = super::super::random_triple(3, 2 * i);
                let (_, v) = super::super::random_triple(3, 2 * i + 1);
                let (wo, wi) =
                    (crate::math::square_to_cosine_hemisphere(u), crate::math::square_to_cosine_hemisphere(v));
                if wo.z < 0.17 || wi.z < 0.17 {
                    continue;
                }
                let (a, e) = (m.eval(wo, wi), b.eval(wo, wi));
                let peak = b.eval(wo, Vec3::new(-wo.x, -wo.y, wo.z)).max_element().max(e.max_element());
                worst = worst.max((a - e).abs().max_element() / peak);
            }
            assert!(worst < tolerance, "{name}: {worst}");
        }
    }

    #[test]
    fn reciprocity_is_exact_and_stats_are_reported() {
        let m = measured_of("plastic", &sources()[4].1);
        for i in 0..500u64 {
            let (_, u) = super::super::random_triple(9, 2 * i);
            let (_, v) = super::super::random_triple(9, 2 * i + 1);
            let (a, b) = (crate::math::square_to_cosine_hemisphere(u), crate::math::square_to_cosine_hemisphere(v));
            assert_eq!(m.eval(a, b), m.eval(b, a));
        }
        let s = m.stats();
        assert!(s.bytes > 17_000_000 && s.bytes < 20_000_000, "{s:?}");
        assert!(s.entries_with_data > ENTRIES_ABOVE && s.build_seconds > 0.0, "{s:?}");
        // Equality by content; the debug form names the table, never prints it.
        assert_eq!(m, measured_of("again", &sources()[4].1));
        assert!(format!("{m:?}").starts_with("Measured(\"plastic\", content "));
    }

    /// At least half the grid has both directions above the surface.
    const ENTRIES_ABOVE: usize = table::ENTRIES / 2;
}
