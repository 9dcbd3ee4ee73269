//! The GGX (Trowbridge-Reitz) microfacet distribution and its masking-shadowing functions.
//!
//! Walter, Marschner, Li & Torrance 2007, "Microfacet Models for Refraction through Rough Surfaces",
//! EGSR; Heitz 2014, "Understanding the Masking-Shadowing Function in Microfacet-Based BRDFs", JCGT 3(2).
//! Directions are in the local frame (z = normal).

use crate::math::cos_sin_turn;
use crate::real::{Real, Vector};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

/// The smallest α used: below it the lobe is narrower than `f32` can integrate reliably. A roughness of
/// 0 therefore renders as a very sharp, but finite, highlight.
pub const MIN_ALPHA: f32 = 1e-3;

/// GGX α from a perceptual roughness r: α = r², clamped to [`MIN_ALPHA`]. The one place where this
/// mapping is defined.
#[inline]
pub fn alpha_from_roughness(roughness: f32) -> f32 {
    (roughness * roughness).max(MIN_ALPHA)
}

/// The isotropic GGX normal distribution D(m) = α² / (π ((m·n)² (α² − 1) + 1)²), in sr⁻¹.
#[inline]
pub fn ggx_d(alpha: f32, cos_theta_m: f32) -> f32 {
    if cos_theta_m <= 0.0 {
        return 0.0;
    }
    let a2 = alpha * alpha;
    let d = cos_theta_m * cos_theta_m * (a2 - 1.0) + 1.0;
    a2 / (PI * d * d)
}

/// Smith's Λ for GGX: (−1 + √(1 + α² tan²θ)) / 2 (Heitz 2014, eq. 86), 0 at the normal; at either
/// width.
#[inline(always)]
pub fn ggx_lambda<V: Vector>(alpha: V::R, w: V) -> V::R {
    let one = V::R::splat(1.0);
    let cos2 = w.z() * w.z();
    let tan2 = (one - cos2) / cos2;
    let lambda = V::R::splat(0.5) * (V::R::splat(-1.0) + (one + alpha * alpha * tan2).sqrt());
    V::R::select(cos2.ge(one), V::R::splat(0.0), lambda)
}

/// Smith masking G1 = 1 / (1 + Λ).
#[inline]
pub fn smith_g1(alpha: f32, w: Vec3) -> f32 {
    1.0 / (1.0 + ggx_lambda(alpha, w))
}

/// The height-correlated Smith masking-shadowing G2 = 1 / (1 + Λ(wo) + Λ(wi)) (Heitz 2014, eq. 99), at
/// either width.
#[inline(always)]
pub fn smith_g2_height_correlated<V: Vector>(alpha: V::R, wo: V, wi: V) -> V::R {
    let one = V::R::splat(1.0);
    one / (one + ggx_lambda(alpha, wo) + ggx_lambda(alpha, wi))
}

/// The seed report's separable Schlick-GGX G = G1(cos θo) G1(cos θi), G1(x) = x / (x (1 − k) + k), with
/// k = (σ + 1)²/8 from the roughness σ (Karis 2013, "Real Shading in Unreal Engine 4"); at either width.
#[inline(always)]
pub fn schlick_ggx_g2<T: Real>(roughness: T, cos_o: T, cos_i: T) -> T {
    let k = (roughness + 1.0) * (roughness + 1.0) / 8.0;
    let g1 = |x: T| x / (x * (T::splat(1.0) - k) + k);
    g1(cos_o) * g1(cos_i)
}

/// An anisotropic GGX distribution with slopes αx along the first tangent and αy along the second;
/// `Ggx<F32s>` holds a packet's distributions, lane by lane, and each method runs at either width.
///
/// D(m) = 1 / (π αx αy ((mx/αx)² + (my/αy)² + mz²)²) (Heitz 2014, eq. 85);
/// Λ(w) = (−1 + √(1 + (αx² wx² + αy² wy²)/wz²)) / 2 (eq. 86). With αx = αy these are [`ggx_d`] and
/// [`ggx_lambda`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ggx<T = f32> {
    /// α along the first tangent (x).
    pub ax: T,
    /// α along the second tangent (y).
    pub ay: T,
}

impl Ggx {
    /// The isotropic distribution of a perceptual roughness (α = r², [`alpha_from_roughness`]).
    pub fn from_roughness(roughness: f32) -> Self {
        let a = alpha_from_roughness(roughness);
        Ggx { ax: a, ay: a }
    }

    /// The anisotropic distribution of perceptual roughnesses along x and y.
    pub fn from_roughness_xy(rx: f32, ry: f32) -> Self {
        Ggx { ax: alpha_from_roughness(rx), ay: alpha_from_roughness(ry) }
    }

    /// √(αx αy), the α of the isotropic distribution with the same normalisation constant; used where a
    /// table is indexed by one α.
    #[inline]
    pub fn alpha_mean(&self) -> f32 {
        (self.ax * self.ay).sqrt()
    }

    /// [`Ggx::visible_normal`] drawn with `u`.
    #[inline]
    pub fn sample_visible_normal(&self, wo: Vec3, u: Vec2) -> Vec3 {
        self.visible_normal(wo, u.x, u.y)
    }
}

impl<T: Real> Ggx<T> {
    /// D(m) in sr⁻¹ for a unit microfacet normal m (0 below the surface).
    #[inline(always)]
    pub fn d<V: Vector<R = T>>(&self, m: V) -> T {
        let (x, y) = (m.x() / self.ax, m.y() / self.ay);
        let t = x * x + y * y + m.z() * m.z();
        T::select(m.z().le(T::splat(0.0)), T::splat(0.0), T::splat(1.0) / (T::splat(PI) * self.ax * self.ay * t * t))
    }

    /// Smith's Λ(w) (∞ at the horizon).
    #[inline(always)]
    pub fn lambda<V: Vector<R = T>>(&self, w: V) -> T {
        let cos2 = w.z() * w.z();
        let t = (self.ax * self.ax * w.x() * w.x() + self.ay * self.ay * w.y() * w.y()) / cos2;
        let lambda = T::splat(0.5) * (T::splat(-1.0) + (T::splat(1.0) + t).sqrt());
        T::select(cos2.le(T::splat(0.0)), T::splat(f32::INFINITY), lambda)
    }

    /// Masking G1(w) = 1 / (1 + Λ(w)).
    #[inline(always)]
    pub fn g1<V: Vector<R = T>>(&self, w: V) -> T {
        T::splat(1.0) / (T::splat(1.0) + self.lambda(w))
    }

    /// Height-correlated masking-shadowing G2 = 1 / (1 + Λ(wo) + Λ(wi)) (Heitz 2014, eq. 99).
    #[inline(always)]
    pub fn g2<V: Vector<R = T>>(&self, wo: V, wi: V) -> T {
        T::splat(1.0) / (T::splat(1.0) + self.lambda(wo) + self.lambda(wi))
    }

    /// The Torrance-Sparrow reflection term D(h) G2(wo, wi) / (4 cos θo cos θi), without the Fresnel
    /// factor, for the half vector `h` of `wo` and `wi`.
    #[inline(always)]
    pub fn reflection<V: Vector<R = T>>(&self, wo: V, wi: V, h: V) -> T {
        self.d(h) * self.g2(wo, wi) / (T::splat(4.0) * wo.z() * wi.z())
    }

    /// A microfacet normal drawn from the distribution of normals visible from `wo` (wo.z > 0) with
    /// `(ux, uy)`, D_wo(m) = G1(wo) max(0, wo·m) D(m) / wo.z, by the spherical-cap method of Dupuy &
    /// Benyoub 2023, "Sampling Visible GGX Normals with Spherical Caps", HPG: stretch wo to the α = 1
    /// configuration, draw a point on the spherical cap {z ≥ −wo.z} uniformly, add wo, and unstretch.
    #[inline(always)]
    pub fn visible_normal<V: Vector<R = T>>(&self, wo: V, ux: T, uy: T) -> V {
        let one = T::splat(1.0);
        let wo_std = V::new(wo.x() * self.ax, wo.y() * self.ay, wo.z()).normalize();
        let (cos_phi, sin_phi) = cos_sin_turn(ux);
        let z = (one - uy) * (one + wo_std.z()) - wo_std.z();
        let sin_theta = (one - z * z).max(T::splat(0.0)).sqrt();
        let m_std = V::new(sin_theta * cos_phi, sin_theta * sin_phi, z) + wo_std;
        let m = V::new(m_std.x() * self.ax, m_std.y() * self.ay, m_std.z().max(T::splat(0.0)));
        m.normalize_or(V::splat(Vec3::Z))
    }

    /// Solid-angle density of wi = reflect(wo, m) with m from [`Ggx::visible_normal`]:
    /// D_wo(m) / (4 wo·m) = G1(wo) D(m) / (4 wo.z), m = normalize(wo + wi) (Heitz 2018, "Sampling the GGX
    /// Distribution of Visible Normals", JCGT 7(4), eq. 17 with the reflection Jacobian 1/(4 wo·m)); 0
    /// when either direction is below the surface or they have no half vector.
    #[inline(always)]
    pub fn pdf_reflect<V: Vector<R = T>>(&self, wo: V, wi: V) -> T {
        let zero = T::splat(0.0);
        let h = (wo + wi).normalize_or(V::splat(Vec3::ZERO));
        let ok = !(wo.z().le(zero) | wi.z().le(zero)) & h.ne(V::splat(Vec3::ZERO)) & !wo.dot(h).le(zero);
        T::select(ok, self.g1(wo) * self.d(h) / (T::splat(4.0) * wo.z()), zero)
    }
}

/// Reflection of `w` about the microfacet normal `m`: 2 (w·m) m − w, at either width.
#[inline(always)]
pub fn reflect<V: Vector>(w: V, m: V) -> V {
    m * (V::R::splat(2.0) * w.dot(m)) - w
}

/// The density of a mixture of a cosine-weighted diffuse lobe, Kulla-Conty's compensation lobe at
/// `alpha_ms` ([`super::kulla_conty::sample_ms`]) and the GGX reflection lobe of `ggx`, chosen with
/// probabilities proportional to `weights` = [diffuse, compensation, glossy].
#[inline]
pub(crate) fn mixture_pdf(weights: [f32; 3], ggx: &Ggx, alpha_ms: f32, wo: Vec3, wi: Vec3) -> f32 {
    let [pd, pm, pg] = super::lobe_probabilities(weights);
    let mut p = pd * super::lambert::pdf(wi) + pg * ggx.pdf_reflect(wo, wi);
    if pm > 0.0 {
        p += pm * super::kulla_conty::ms_pdf(alpha_ms, wi);
    }
    p
}

/// Draws wi from that mixture: `uc` picks the lobe, `u` the direction (cosine hemisphere, the
/// compensation lobe's sampler, or the mirror of a visible normal).
#[inline]
pub(crate) fn sample_mixture(
    weights: [f32; 3],
    ggx: &Ggx,
    alpha_ms: f32,
    wo: Vec3,
    uc: f32,
    u: glam::Vec2,
) -> Option<(Vec3, super::Lobe)> {
    let (k, _) = super::choose_lobe(uc, weights)?;
    Some(match k {
        0 => (crate::math::square_to_cosine_hemisphere(u), super::Lobe::DIFFUSE_REFLECTION),
        1 => (super::kulla_conty::sample_ms(alpha_ms, u), super::Lobe::GLOSSY_REFLECTION),
        _ => (reflect(wo, ggx.sample_visible_normal(wo, u)), super::Lobe::GLOSSY_REFLECTION),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// D, Λ, G1, G2, the reflection term, the visible-normal sampler, its density and `reflect`: the lane
    /// instantiations equal the scalar ones bit for bit, for random and anisotropic α, directions above
    /// and below the horizon and random numbers.
    #[test]
    fn lanes_equal_the_scalar_kernels_bit_for_bit() {
        use crate::real::test_util::{bits, directions, reals, vec3s};
        use crate::sampling::SampleStream;
        use crate::simd::{F32s, LANES};
        let mut s = SampleStream::new(17, 0, 0);
        for _ in 0..1000 {
            let (ax, ay) = (reals(&mut s, MIN_ALPHA, 1.0), reals(&mut s, MIN_ALPHA, 1.0));
            let (wo, wi, m) = (directions(&mut s), directions(&mut s), directions(&mut s));
            let (ux, uy) = (reals(&mut s, 0.0, 1.0), reals(&mut s, 0.0, 1.0));
            let g = Ggx { ax: F32s::new(ax), ay: F32s::new(ay) };
            let (lo, li, lm) = (vec3s(&wo), vec3s(&wi), vec3s(&m));
            let visible = g.visible_normal(lo, F32s::new(ux), F32s::new(uy));
            let values =
                [g.d(lm), g.lambda(lo), g.g1(li), g.g2(lo, li), g.reflection(lo, li, lm), g.pdf_reflect(lo, li)];
            for i in 0..LANES {
                let g1 = Ggx { ax: ax[i], ay: ay[i] };
                let (o, w, h) = (wo[i], wi[i], m[i]);
                let want = [g1.d(h), g1.lambda(o), g1.g1(w), g1.g2(o, w), g1.reflection(o, w, h), g1.pdf_reflect(o, w)];
                for (k, (got, want)) in values.iter().zip(want).enumerate() {
                    assert_eq!(got.as_array()[i].to_bits(), want.to_bits(), "kernel {k} at {o} {w} {h}");
                }
                let m1 = g1.sample_visible_normal(o, Vec2::new(ux[i], uy[i]));
                assert_eq!(bits(visible.lane(i)), bits(m1), "visible normal from {o}");
                assert_eq!(bits(reflect(lo, visible).lane(i)), bits(reflect(o, m1)));
            }
        }
    }

    fn dir(theta_deg: f32, phi_deg: f32) -> Vec3 {
        let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
        Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
    }

    #[test]
    fn anisotropic_reduces_to_isotropic() {
        let g = Ggx { ax: 0.3, ay: 0.3 };
        for w in [dir(10.0, 20.0), dir(60.0, 100.0), dir(85.0, 250.0)] {
            assert!((g.d(w) - ggx_d(0.3, w.z)).abs() <= 1e-5 * g.d(w));
            assert!((g.lambda(w) - ggx_lambda(0.3, w)).abs() < 1e-5);
        }
    }

    /// ∫ D(m) (m·n) dω = 1 and ∫ D_wo(m) dω = 1 for an anisotropic distribution, by a midpoint rule in
    /// (θ, φ) with the substitution tan θ = α tan(π t / 2) that spreads the peak.
    #[test]
    fn anisotropic_d_and_visible_normals_are_normalised() {
        let g = Ggx { ax: 0.15, ay: 0.6 };
        let wo = dir(50.0, 30.0);
        let (nt, np) = (800, 400);
        let (mut sum_d, mut sum_vis) = (0.0f64, 0.0f64);
        let a = 0.3f64;
        for i in 0..nt {
            let t = (i as f64 + 0.5) / nt as f64;
            let theta = (a * (std::f64::consts::FRAC_PI_2 * t).tan()).atan();
            // dθ/dt
            let s = (std::f64::consts::FRAC_PI_2 * t).tan();
            let dtheta = a * std::f64::consts::FRAC_PI_2 * (1.0 + s * s) / (1.0 + a * a * s * s);
            for j in 0..np {
                let phi = (j as f64 + 0.5) / np as f64 * 2.0 * std::f64::consts::PI;
                let m =
                    Vec3::new((theta.sin() * phi.cos()) as f32, (theta.sin() * phi.sin()) as f32, theta.cos() as f32);
                let w = theta.sin() * dtheta / nt as f64 * 2.0 * std::f64::consts::PI / np as f64;
                let d = g.d(m) as f64;
                sum_d += d * m.z as f64 * w;
                sum_vis += (g.g1(wo) * wo.dot(m).max(0.0) * g.d(m) / wo.z) as f64 * w;
            }
        }
        assert!((sum_d - 1.0).abs() < 2e-3, "∫D cos = {sum_d}");
        assert!((sum_vis - 1.0).abs() < 2e-3, "∫D_wo = {sum_vis}");
    }

    #[test]
    fn visible_normals_face_the_viewer() {
        let g = Ggx { ax: 0.5, ay: 0.1 };
        let wo = dir(80.0, 45.0);
        for i in 0..32 {
            for j in 0..32 {
                let u = Vec2::new((i as f32 + 0.5) / 32.0, (j as f32 + 0.5) / 32.0);
                let m = g.sample_visible_normal(wo, u);
                assert!((m.length() - 1.0).abs() < 1e-5 && m.z >= 0.0);
                assert!(wo.dot(m) >= -1e-5, "{m} is not visible from {wo}");
            }
        }
    }

    /// ∫ D(m) cos θm dω = 1: the projected microfacet area equals the macro-surface area.
    #[test]
    fn ggx_d_is_normalised() {
        for alpha in [0.05f64, 0.2, 0.5, 1.0] {
            // Substituting x = tan²θ / α² gives a smooth integrand; plain midpoint rule in θ is enough
            // for α ≥ 0.05 with many steps.
            let n = 200_000;
            let mut sum = 0.0f64;
            for i in 0..n {
                let theta = (i as f64 + 0.5) / n as f64 * std::f64::consts::FRAC_PI_2;
                let d = ggx_d(alpha as f32, theta.cos() as f32) as f64;
                sum += d * theta.cos() * theta.sin();
            }
            sum *= 2.0 * std::f64::consts::PI * std::f64::consts::FRAC_PI_2 / n as f64;
            assert!((sum - 1.0).abs() < 2e-3, "α={alpha}: {sum}");
        }
    }

    #[test]
    fn hand_values() {
        // At m = n, D = 1/(π α²).
        assert!((ggx_d(0.09, 1.0) - 1.0 / (PI * 0.0081)).abs() < 1e-2);
        // Λ at θ = 60°, α = 0.5: tan² = 3, √(1 + 0.75) = 1.3229, Λ = 0.16144.
        let w = Vec3::new(60f32.to_radians().sin(), 0.0, 0.5);
        assert!((ggx_lambda(0.5, w) - 0.161_438).abs() < 1e-5);
        assert_eq!(ggx_lambda(0.5, Vec3::Z), 0.0);
        // Schlick-GGX with σ = 0.3: k = 1.69/8 = 0.21125; G1(1) = 1, G1(0.5) = 0.5/(0.5·0.78875 + 0.21125).
        let g1 = 0.5 / (0.5 * 0.788_75 + 0.211_25);
        assert!((schlick_ggx_g2(0.3, 1.0, 0.5) - g1).abs() < 1e-6);
    }

    #[test]
    fn g2_bounds() {
        let a = Vec3::new(0.6, 0.0, 0.8);
        let b = Vec3::new(-0.3, 0.4, (1.0f32 - 0.25).sqrt());
        for alpha in [MIN_ALPHA, 0.1, 0.5, 1.0] {
            let g2 = smith_g2_height_correlated(alpha, a, b);
            assert!(g2 > 0.0 && g2 <= 1.0);
            // Height correlation never shadows more than the separable product does.
            assert!(g2 >= smith_g1(alpha, a) * smith_g1(alpha, b) - 1e-6);
        }
    }
}
