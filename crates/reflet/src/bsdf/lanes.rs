//! BSDFs lane by lane, for the integrators' lane kernels: the single-scattering GGX conductor with the
//! exact Fresnel equations ([`ConductorLanes`]), and the diffuse and glossy models of the seed
//! ([`BsdfLanes`]: Oren-Nayar qualitative and Fujii, both Phong plastics, Cook-Torrance without
//! compensation), a packet's lanes holding any mix of them. Each calls its scalar model's kernels (written
//! once over [`crate::real`]) at the packet's width, so each lane gives the scalar value bit for bit
//! (the tests check it).

use super::fresnel::{self, Fresnel};
use super::microfacet::{self, Ggx};
use super::{Bsdf, SpecularForm, cook_torrance, lambert, oren_nayar, phong};
use crate::color::Rgb;
use crate::real::Vector;
use crate::simd::{F32s, LANES, Mask, Vec3s, from_bools, select, splat_mask, to_bools};
use glam::{Vec2, Vec3};

/// The models of [`BsdfLanes`], one mask each.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum Model {
    /// No model: the lane is not shaded by [`BsdfLanes`].
    #[default]
    None,
    OrenNayar,
    Fujii,
    PhongClassic,
    PhongNormalized,
    CookTorrance,
}

/// The models with a mask, in [`BsdfLanes::models`]' order.
const MODELS: [Model; 5] =
    [Model::OrenNayar, Model::Fujii, Model::PhongClassic, Model::PhongNormalized, Model::CookTorrance];

/// What [`BsdfLanes`] needs of a BSDF: its model and its parameters in slots, two colours and five
/// numbers ([`BsdfLanes`]' accessors say which is which).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BsdfParams {
    model: Model,
    c0: Rgb,
    c1: Rgb,
    s: [f32; 5],
    smith: bool,
}

impl BsdfParams {
    /// The parameters of `bsdf` if [`BsdfLanes`] evaluates it: the Oren-Nayar models but EON, the Phong
    /// plastics, Cook-Torrance without Kulla-Conty's lobe.
    pub fn of(bsdf: &Bsdf) -> Option<Self> {
        let p = BsdfParams::default();
        Some(match bsdf {
            Bsdf::OrenNayar(b) => {
                let (a, bb) = b.coefficients();
                BsdfParams { model: Model::OrenNayar, c0: b.reflectance, s: [a, bb, 0.0, 0.0, 0.0], ..p }
            }
            Bsdf::Fujii(b) => {
                BsdfParams { model: Model::Fujii, c0: b.reflectance, s: [b.roughness, 0.0, 0.0, 0.0, 0.0], ..p }
            }
            Bsdf::Plastic(b) => {
                let [pd, ps] = b.probabilities();
                BsdfParams {
                    model: match b.form {
                        SpecularForm::Classic => Model::PhongClassic,
                        SpecularForm::Normalized => Model::PhongNormalized,
                    },
                    c0: b.diffuse,
                    c1: b.specular,
                    s: [b.shininess, pd, ps, 0.0, 0.0],
                    ..p
                }
            }
            Bsdf::CookTorrance(b) if !b.multiscatter() => {
                let t = b.terms();
                BsdfParams {
                    model: Model::CookTorrance,
                    c0: t.rho,
                    c1: t.f0,
                    s: [t.a, t.b, t.roughness, t.alpha, t.metalness],
                    smith: t.smith,
                }
            }
            _ => return None,
        })
    }

    /// Whether [`BsdfLanes::eval_pdf`] and [`BsdfLanes::sample_wi`] serve it too (the Oren-Nayar
    /// models and the plastics), not only [`BsdfLanes::eval`].
    pub fn samples_lane_wise(&self) -> bool {
        matches!(self.model, Model::OrenNayar | Model::Fujii | Model::PhongClassic | Model::PhongNormalized)
    }
}

/// [`BsdfParams`] lane by lane: the lanes of each model, and the slots.
#[derive(Clone, Copy, Debug, Default)]
pub struct BsdfLanes {
    models: [Mask; MODELS.len()],
    c0: Vec3s,
    c1: Vec3s,
    s: [F32s; 5],
    smith: Mask,
}

impl BsdfLanes {
    /// Every lane `p`.
    #[inline(always)]
    pub fn splat(p: &BsdfParams) -> Self {
        BsdfLanes {
            models: MODELS.map(|m| splat_mask(p.model == m)),
            c0: Vec3s::splat(p.c0),
            c1: Vec3s::splat(p.c1),
            s: p.s.map(F32s::splat),
            smith: splat_mask(p.smith),
        }
    }

    /// Lane `i` is `p(i)`.
    #[inline(always)]
    pub fn from_lanes<'a>(p: impl Fn(usize) -> &'a BsdfParams) -> Self {
        let p: [&BsdfParams; LANES] = std::array::from_fn(p);
        let (mut c0, mut c1) = (Vec3s::default(), Vec3s::default());
        for (i, p) in p.iter().enumerate() {
            c0.set_lane(i, p.c0);
            c1.set_lane(i, p.c1);
        }
        BsdfLanes {
            models: MODELS.map(|m| from_bools(&p.map(|p| p.model == m))),
            c0,
            c1,
            s: std::array::from_fn(|k| F32s::new(p.map(|p| p.s[k]))),
            smith: from_bools(&p.map(|p| p.smith)),
        }
    }

    /// `a` in the lanes of `mask`, else `b`.
    #[inline(always)]
    pub fn select(mask: Mask, a: &Self, b: &Self) -> Self {
        BsdfLanes {
            models: std::array::from_fn(|k| select(mask, a.models[k], b.models[k])),
            c0: Vec3s::select(mask, a.c0, b.c0),
            c1: Vec3s::select(mask, a.c1, b.c1),
            s: std::array::from_fn(|k| select(mask, a.s[k], b.s[k])),
            smith: select(mask, a.smith, b.smith),
        }
    }

    /// The lanes of `model`.
    #[inline(always)]
    fn lanes(&self, model: Model) -> Mask {
        self.models[MODELS.iter().position(|&m| m == model).unwrap_or(0)]
    }

    /// [`Bsdf::eval`] of each lane's model: the lanes of no model get zeros.
    #[inline(always)]
    pub fn eval(&self, wo: Vec3s, wi: Vec3s) -> Vec3s {
        let zero = F32s::ZERO;
        let (c0, c1, [s0, s1, ..]) = (self.c0, self.c1, self.s);
        // Each model present is evaluated in every lane, its lanes kept.
        let f = Vec3s::default();
        let f = self.keep(Model::OrenNayar, f, || oren_nayar::qualitative_eval(c0, s0, s1, wo, wi));
        let f = self.keep(Model::Fujii, f, || oren_nayar::fujii_eval(c0, s0, wo, wi));
        let f = self.keep(Model::PhongClassic, f, || phong::eval(c0, c1, phong::classic_factor(s0, wo, wi)));
        let f = self.keep(Model::PhongNormalized, f, || phong::eval(c0, c1, phong::normalized_factor(s0, wo, wi)));
        let f = self.keep(Model::CookTorrance, f, || {
            let t = self.cook_torrance();
            t.mix(t.diffuse(wo, wi), t.specular_lobe(wo, wi))
        });
        // Bsdf::eval's test, NaN passing as there.
        let above = !(wo.z.simd_le(zero) | wi.z.simd_le(zero));
        Vec3s::select(above, f, Vec3s::default())
    }

    /// `eval()` in the lanes of `model`, if any, else `f`.
    #[inline(always)]
    fn keep(&self, model: Model, f: Vec3s, eval: impl FnOnce() -> Vec3s) -> Vec3s {
        let lanes = self.lanes(model);
        if lanes.any() { Vec3s::select(lanes, eval(), f) } else { f }
    }

    /// Cook-Torrance's terms from the slots.
    #[inline(always)]
    fn cook_torrance(&self) -> cook_torrance::Terms<Vec3s> {
        let [a, b, roughness, alpha, metalness] = self.s;
        cook_torrance::Terms { rho: self.c0, a, b, f0: self.c1, roughness, alpha, metalness, smith: self.smith }
    }

    /// [`Bsdf::eval_pdf`] of the lanes whose model [`BsdfParams::samples_lane_wise`].
    #[inline(always)]
    pub fn eval_pdf(&self, wo: Vec3s, wi: Vec3s) -> (Vec3s, F32s) {
        let zero = F32s::ZERO;
        let above = !(wo.z.simd_le(zero) | wi.z.simd_le(zero));
        // The Oren-Nayar models' density is Lambert's.
        let pdf = lambert::pdf(wi);
        let phong = self.lanes(Model::PhongClassic) | self.lanes(Model::PhongNormalized);
        let [s, pd, ps, ..] = self.s;
        let pdf = if phong.any() { select(phong, phong::pdf([pd, ps], s, wo, wi), pdf) } else { pdf };
        (self.eval(wo, wi), select(above, pdf, zero))
    }

    /// The direction [`Bsdf::sample`] draws with `uc` (the lobe) and `(ux, uy)` for the lanes whose model
    /// [`BsdfParams::samples_lane_wise`]: the cosine hemisphere or a plastic's Phong lobe; NaN where
    /// nothing is drawn (a black plastic), as `Bsdf::sample` returns `None`.
    #[inline(always)]
    pub fn sample_wi(&self, wo: Vec3s, uc: F32s, ux: F32s, uy: F32s) -> Vec3s {
        let cosine = lambert::sample_wi(ux, uy);
        let phong = self.lanes(Model::PhongClassic) | self.lanes(Model::PhongNormalized);
        if !phong.any() {
            return cosine;
        }
        let [s, pd, ps, ..] = self.s;
        let (drawn, diffuse) = super::two_lobes(uc, [pd, ps]);
        // The Phong lobe's sampler (trigonometry and powers of the C library) one lane at a time.
        let mut wi = cosine;
        let lobe = to_bools(phong & drawn & !diffuse);
        for i in (0..LANES).filter(|&i| lobe[i]) {
            let u = Vec2::new(ux.as_array()[i], uy.as_array()[i]);
            wi.set_lane(i, phong::sample_phong_lobe(s.as_array()[i], wo.lane(i), u));
        }
        Vec3s::select(phong & !drawn, Vec3s::splat(Vec3::NAN), wi)
    }
}

/// What [`ConductorLanes`] needs of a conductor: GGX's α and the complex index.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ConductorParams {
    ax: f32,
    ay: f32,
    eta: Rgb,
    k: Rgb,
}

impl ConductorParams {
    /// The parameters of `bsdf` if it is a conductor [`ConductorLanes`] evaluates: single scattering
    /// (no Kulla-Conty lobe to choose) with the exact Fresnel equations.
    pub fn of(bsdf: &Bsdf) -> Option<Self> {
        match bsdf {
            Bsdf::Conductor(c) if !c.multiscatter() => match c.fresnel {
                Fresnel::Conductor { eta, k } => Some(ConductorParams { ax: c.ggx.ax, ay: c.ggx.ay, eta, k }),
                _ => None,
            },
            _ => None,
        }
    }
}

/// Conductors lane by lane: the scalar conductor's kernels ([`Ggx`]'s, [`fresnel::conductor`]) at the
/// packet's width.
#[derive(Clone, Copy, Debug, Default)]
pub struct ConductorLanes {
    ggx: Ggx<F32s>,
    eta: Vec3s,
    k: Vec3s,
}

impl ConductorLanes {
    /// Lane `i` is `params(i)`.
    pub fn from_lanes(params: impl Fn(usize) -> ConductorParams) -> Self {
        let p: [ConductorParams; LANES] = std::array::from_fn(params);
        let (mut eta, mut k) = (Vec3s::default(), Vec3s::default());
        for (i, p) in p.iter().enumerate() {
            eta.set_lane(i, p.eta);
            k.set_lane(i, p.k);
        }
        let ggx = Ggx { ax: F32s::new(p.map(|p| p.ax)), ay: F32s::new(p.map(|p| p.ay)) };
        ConductorLanes { ggx, eta, k }
    }

    /// [`Bsdf::eval_pdf`] of the conductors: f and the density of [`ConductorLanes::sample_wi`].
    #[inline(always)]
    pub fn eval_pdf(&self, wo: Vec3s, wi: Vec3s) -> (Vec3s, F32s) {
        let zero = F32s::ZERO;
        // Bsdf::eval's and Bsdf::pdf's test, NaN passing as there.
        let above = !(wo.z.simd_le(zero) | wi.z.simd_le(zero));
        let h = Vector::normalize_or(wo + wi, Vec3s::default());
        // Conductor::eval.
        let f = fresnel::conductor(h.dot(wo), self.eta, self.k) * self.ggx.reflection(wo, wi, h);
        let f = Vec3s::select(above & h.ne(Vec3s::default()), f, Vec3s::default());
        // Conductor::pdf: the cosine lobe has probability 0 and the GGX lobe 1 (microfacet::mixture_pdf).
        let pdf = zero * super::lambert::pdf(wi) + F32s::ONE * self.ggx.pdf_reflect(wo, wi);
        (f, select(above, pdf, zero))
    }

    /// The direction [`super::conductor::Conductor::sample_wi`] draws with `(ux, uy)`: wo reflected about
    /// a visible normal.
    #[inline(always)]
    pub fn sample_wi(&self, wo: Vec3s, ux: F32s, uy: F32s) -> Vec3s {
        microfacet::reflect(wo, self.ggx.visible_normal(wo, ux, uy))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::conductor::Conductor;
    use crate::bsdf::fresnel::metal;
    use crate::sampling::SampleStream;

    fn random_dirs(s: &mut SampleStream, below: bool) -> [Vec3; LANES] {
        std::array::from_fn(|i| {
            let v = Vec3::new(s.next_1d() - 0.5, s.next_1d() - 0.5, s.next_1d());
            // Some lanes below the surface, some grazing, one at the normal.
            match i {
                0 => Vec3::Z,
                1 => Vec3::new(1.0, 0.0, 0.0),
                2 if below => Vec3::new(0.3, 0.2, -0.5).normalize(),
                _ => v.normalize(),
            }
        })
    }

    fn lanes(v: &[Vec3; LANES]) -> Vec3s {
        let mut out = Vec3s::default();
        for (i, v) in v.iter().enumerate() {
            out.set_lane(i, *v);
        }
        out
    }

    fn bits(v: Vec3) -> [u32; 3] {
        v.to_array().map(f32::to_bits)
    }

    /// Gold, rough and smooth, isotropic and not: eval, pdf and sampled directions equal the scalar
    /// model's bit for bit.
    #[test]
    fn conductor_lanes_equal_the_scalar_conductor_bit_for_bit() {
        let gold = metal("gold").unwrap();
        let fresnel = Fresnel::Conductor { eta: gold.eta, k: gold.k };
        let mut s = SampleStream::new(21, 0, 0);
        for ggx in [Ggx { ax: 0.16, ay: 0.16 }, Ggx { ax: 0.02, ay: 0.02 }, Ggx { ax: 0.5, ay: 0.1 }] {
            let bsdf = Bsdf::Conductor(Conductor::new(ggx, fresnel, false));
            let params = ConductorParams::of(&bsdf).unwrap();
            let c = ConductorLanes::from_lanes(|_| params);
            for round in 0..500 {
                let (wo, wi) = (random_dirs(&mut s, round % 2 == 0), random_dirs(&mut s, true));
                let (f, pdf) = c.eval_pdf(lanes(&wo), lanes(&wi));
                let u: [Vec2; LANES] = std::array::from_fn(|_| s.next_2d());
                let sampled = c.sample_wi(lanes(&wo), F32s::new(u.map(|u| u.x)), F32s::new(u.map(|u| u.y)));
                for i in 0..LANES {
                    let (want_f, want_pdf) = bsdf.eval_pdf(wo[i], wi[i]);
                    assert_eq!(bits(f.lane(i)), bits(want_f), "f({}, {})", wo[i], wi[i]);
                    assert_eq!(pdf.as_array()[i].to_bits(), want_pdf.to_bits(), "pdf({}, {})", wo[i], wi[i]);
                    if wo[i].z > 0.0 {
                        let Bsdf::Conductor(cond) = &bsdf else { unreachable!() };
                        let (want, _) = cond.sample_wi(wo[i], 0.5, u[i]).unwrap();
                        assert_eq!(bits(sampled.lane(i)), bits(want), "sample from {} with {}", wo[i], u[i]);
                    }
                }
            }
        }
    }

    /// Every model of [`BsdfLanes`], several in one packet: eval (and, for the models it samples, pdf and
    /// sampled directions) equal the scalar models' bit for bit.
    #[test]
    fn bsdf_lanes_equal_the_scalar_models_bit_for_bit() {
        use crate::bsdf::{CookTorrance, Fujii, Geometry, OrenNayar, Plastic};
        let gold = Rgb::new(1.0, 0.85, 0.57);
        let plastic = |form, shininess| {
            Bsdf::Plastic(Plastic { diffuse: Rgb::splat(0.35), specular: Rgb::new(0.15, 0.2, 0.1), shininess, form })
        };
        let ct =
            |roughness, metalness, g| Bsdf::CookTorrance(CookTorrance::new(gold, 0.3, gold, roughness, metalness, g));
        let models = [
            Bsdf::OrenNayar(OrenNayar::new(Rgb::new(0.5, 0.4, 0.3), 0.0)),
            Bsdf::OrenNayar(OrenNayar::new(Rgb::new(0.5, 0.4, 0.3), 0.4)),
            Bsdf::Fujii(Fujii { reflectance: Rgb::new(0.8, 0.5, 0.2), roughness: 0.7 }),
            plastic(SpecularForm::Classic, 8.0),
            plastic(SpecularForm::Classic, 64.0),
            plastic(SpecularForm::Normalized, 32.0),
            plastic(SpecularForm::Normalized, 0.0),
            Bsdf::Plastic(Plastic {
                diffuse: Rgb::ZERO,
                specular: Rgb::ZERO,
                shininess: 4.0,
                form: SpecularForm::Classic,
            }),
            ct(0.3, 0.0, Geometry::SchlickGgx),
            ct(0.3, 0.5, Geometry::SchlickGgx),
            ct(0.3, 1.0, Geometry::SchlickGgx),
            ct(0.05, 1.0, Geometry::Smith),
            ct(0.6, 0.3, Geometry::Smith),
        ];
        let params: Vec<BsdfParams> = models.iter().map(|m| BsdfParams::of(m).unwrap()).collect();
        let mut s = SampleStream::new(23, 0, 0);
        for round in 0..2000 {
            // Lane i holds model (i + round) mod n: each packet mixes models.
            let model = |i: usize| (i + round) % models.len();
            let b = BsdfLanes::from_lanes(|i| &params[model(i)]);
            let (wo, wi) = (random_dirs(&mut s, round % 2 == 0), random_dirs(&mut s, true));
            let f = b.eval(lanes(&wo), lanes(&wi));
            let (f2, pdf) = b.eval_pdf(lanes(&wo), lanes(&wi));
            let u: [Vec2; LANES] = std::array::from_fn(|_| s.next_2d());
            let uc: [f32; LANES] = std::array::from_fn(|_| s.next_1d());
            let (ux, uy) = (F32s::new(u.map(|u| u.x)), F32s::new(u.map(|u| u.y)));
            let sampled = b.sample_wi(lanes(&wo), F32s::new(uc), ux, uy);
            for i in 0..LANES {
                let (bsdf, p) = (&models[model(i)], &params[model(i)]);
                let at = format!("{} ({}, {})", bsdf.name(), wo[i], wi[i]);
                assert_eq!(bits(f.lane(i)), bits(bsdf.eval(wo[i], wi[i])), "f of {at}");
                if p.samples_lane_wise() {
                    assert_eq!(bits(f2.lane(i)), bits(bsdf.eval(wo[i], wi[i])), "f of {at}");
                    assert_eq!(pdf.as_array()[i].to_bits(), bsdf.pdf(wo[i], wi[i]).to_bits(), "pdf of {at}");
                    if let Some(want) = bsdf.sample(wo[i], uc[i], u[i]) {
                        assert_eq!(bits(sampled.lane(i)), bits(want.wi), "sample of {at} with {}", u[i]);
                    }
                }
            }
        }
    }

    #[test]
    fn compensated_cook_torrance_has_no_lane_parameters() {
        use crate::bsdf::{CookTorrance, Geometry};
        let ct = CookTorrance::new(Rgb::ONE, 0.3, Rgb::ONE, 0.3, 1.0, Geometry::Smith);
        assert!(BsdfParams::of(&Bsdf::CookTorrance(ct)).is_some());
        assert!(BsdfParams::of(&Bsdf::CookTorrance(ct.with_multiscatter(true))).is_none());
    }

    #[test]
    fn only_single_scattering_exact_conductors_have_lane_parameters() {
        let gold = metal("gold").unwrap();
        let ggx = Ggx { ax: 0.16, ay: 0.16 };
        let exact = Fresnel::Conductor { eta: gold.eta, k: gold.k };
        assert!(ConductorParams::of(&Bsdf::Conductor(Conductor::new(ggx, exact, false))).is_some());
        assert!(ConductorParams::of(&Bsdf::Conductor(Conductor::new(ggx, exact, true))).is_none());
        let schlick = Fresnel::Schlick(Rgb::splat(0.9));
        assert!(ConductorParams::of(&Bsdf::Conductor(Conductor::new(ggx, schlick, false))).is_none());
    }
}
