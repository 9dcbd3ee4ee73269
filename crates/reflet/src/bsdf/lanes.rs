//! BSDFs lane by lane, for the path tracer's lane kernels: the single-scattering GGX conductor with the
//! exact Fresnel equations ([`ConductorLanes`]). Each function performs its scalar model's operations in
//! the same order, so each lane gives the scalar value bit for bit (the tests check it).

use super::Bsdf;
use super::fresnel::{self, Fresnel};
use super::microfacet::{self, Ggx};
use crate::color::Rgb;
use crate::real::Vector;
use crate::simd::{F32s, LANES, Vec3s, select};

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
    use glam::{Vec2, Vec3};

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
