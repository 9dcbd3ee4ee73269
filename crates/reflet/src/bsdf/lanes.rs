//! BSDFs lane by lane, for the path tracer's lane kernels: the single-scattering GGX conductor with the
//! exact Fresnel equations ([`ConductorLanes`]). Each function performs its scalar model's operations in
//! the same order, so each lane gives the scalar value bit for bit (the tests check it).

use super::Bsdf;
use super::fresnel::Fresnel;
use crate::color::Rgb;
use crate::math::cos_sin_turns;
use crate::simd::LANES;
use crate::simd::{F32s, Mask, Vec3s, select};
use std::f32::consts::PI;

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

/// Conductors lane by lane.
#[derive(Clone, Copy, Debug, Default)]
pub struct ConductorLanes {
    ax: F32s,
    ay: F32s,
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
        ConductorLanes { ax: F32s::new(p.map(|p| p.ax)), ay: F32s::new(p.map(|p| p.ay)), eta, k }
    }

    /// [`Bsdf::eval_pdf`] of the conductors: f and the density of [`ConductorLanes::sample_wi`].
    #[inline(always)]
    pub fn eval_pdf(&self, wo: Vec3s, wi: Vec3s) -> (Vec3s, F32s) {
        let zero = F32s::ZERO;
        // Bsdf::eval's and Bsdf::pdf's test, NaN passing as there.
        let above = !(wo.z.simd_le(zero) | wi.z.simd_le(zero));
        let h = normalize_or(wo + wi, Vec3s::default());
        let h_exists = h.ne(Vec3s::default());
        let d = self.d(h);
        // Conductor::eval.
        let single = d * self.g2(wo, wi) / (F32s::splat(4.0) * wo.z * wi.z);
        let f = self.fresnel(h.dot(wo)) * single;
        let f = Vec3s::select(above & h_exists, f, Vec3s::default());
        // Conductor::pdf: the cosine lobe has probability 0 and the GGX lobe 1 (Ggx::pdf_reflect).
        let facing = !wo.dot(h).simd_le(zero);
        let reflect = select(above & h_exists & facing, self.g1(wo) * d / (F32s::splat(4.0) * wo.z), zero);
        let pdf = zero * (wi.z.max(zero) / PI) + F32s::ONE * reflect;
        (f, select(above, pdf, zero))
    }

    /// The direction [`super::conductor::Conductor::sample_wi`] draws with `(ux, uy)`: wo reflected about
    /// a visible normal ([`super::microfacet::Ggx::sample_visible_normal`]).
    #[inline(always)]
    pub fn sample_wi(&self, wo: Vec3s, ux: F32s, uy: F32s) -> Vec3s {
        let one = F32s::ONE;
        let wo_std = Vec3s { x: wo.x * self.ax, y: wo.y * self.ay, z: wo.z }.normalize();
        let (cos_phi, sin_phi) = cos_sin_turns(ux);
        let z = (one - uy) * (one + wo_std.z) - wo_std.z;
        let sin_theta = (one - z * z).max(F32s::ZERO).sqrt();
        let m_std = Vec3s { x: sin_theta * cos_phi, y: sin_theta * sin_phi, z } + wo_std;
        let m = normalize_or(
            Vec3s { x: m_std.x * self.ax, y: m_std.y * self.ay, z: m_std.z.max(F32s::ZERO) },
            Vec3s { x: F32s::ZERO, y: F32s::ZERO, z: one },
        );
        // microfacet::reflect.
        m * (F32s::splat(2.0) * wo.dot(m)) - wo
    }

    /// [`super::microfacet::Ggx::d`].
    #[inline(always)]
    fn d(&self, m: Vec3s) -> F32s {
        let (x, y) = (m.x / self.ax, m.y / self.ay);
        let t = x * x + y * y + m.z * m.z;
        select(m.z.simd_le(F32s::ZERO), F32s::ZERO, F32s::ONE / (F32s::splat(PI) * self.ax * self.ay * t * t))
    }

    /// [`super::microfacet::Ggx::lambda`].
    #[inline(always)]
    fn lambda(&self, w: Vec3s) -> F32s {
        let cos2 = w.z * w.z;
        let t = (self.ax * self.ax * w.x * w.x + self.ay * self.ay * w.y * w.y) / cos2;
        let lambda = F32s::splat(0.5) * (F32s::splat(-1.0) + (F32s::ONE + t).sqrt());
        select(cos2.simd_le(F32s::ZERO), F32s::splat(f32::INFINITY), lambda)
    }

    /// [`super::microfacet::Ggx::g1`].
    #[inline(always)]
    fn g1(&self, w: Vec3s) -> F32s {
        F32s::ONE / (F32s::ONE + self.lambda(w))
    }

    /// [`super::microfacet::Ggx::g2`].
    #[inline(always)]
    fn g2(&self, wo: Vec3s, wi: Vec3s) -> F32s {
        F32s::ONE / (F32s::ONE + self.lambda(wo) + self.lambda(wi))
    }

    /// [`super::fresnel::conductor`].
    #[inline(always)]
    fn fresnel(&self, cos_theta: F32s) -> Vec3s {
        Vec3s {
            x: conductor_fresnel(cos_theta, self.eta.x, self.k.x),
            y: conductor_fresnel(cos_theta, self.eta.y, self.k.y),
            z: conductor_fresnel(cos_theta, self.eta.z, self.k.z),
        }
    }
}

/// `v` normalised if its length's reciprocal is finite and positive, else `fallback`
/// (`Vec3::normalize_or`).
#[inline(always)]
fn normalize_or(v: Vec3s, fallback: Vec3s) -> Vec3s {
    let rcp = F32s::ONE / v.length();
    let ok: Mask = rcp.is_finite() & rcp.simd_gt(F32s::ZERO);
    Vec3s::select(ok, v * rcp, fallback)
}

/// `x.clamp(lo, hi)` lane by lane (NaN stays NaN, as there).
#[inline(always)]
fn clamp(x: F32s, lo: f32, hi: f32) -> F32s {
    let x = select(x.simd_lt(F32s::splat(lo)), F32s::splat(lo), x);
    select(x.simd_gt(F32s::splat(hi)), F32s::splat(hi), x)
}

/// [`super::fresnel::conductor_scalar`] lane by lane.
#[inline(always)]
fn conductor_fresnel(cos_theta: F32s, eta: F32s, k: F32s) -> F32s {
    let c = clamp(cos_theta, 0.0, 1.0);
    let cos2 = c * c;
    let sin2 = F32s::ONE - cos2;
    let t0 = eta * eta - k * k - sin2;
    let a2b2 = (t0 * t0 + F32s::splat(4.0) * eta * eta * k * k).sqrt();
    let t1 = a2b2 + cos2;
    let a = (F32s::splat(0.5) * (a2b2 + t0)).max(F32s::ZERO).sqrt();
    let t2 = F32s::splat(2.0) * c * a;
    let rs = (t1 - t2) / (t1 + t2);
    let t3 = cos2 * a2b2 + sin2 * sin2;
    let t4 = t2 * sin2;
    let rp = rs * (t3 - t4) / (t3 + t4);
    let f = F32s::splat(0.5) * (rs + rp);
    select(f.is_finite(), clamp(f, 0.0, 1.0), F32s::ONE)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::conductor::Conductor;
    use crate::bsdf::fresnel::metal;
    use crate::bsdf::microfacet::Ggx;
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
