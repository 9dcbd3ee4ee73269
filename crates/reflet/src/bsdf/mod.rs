//! Reflectance models.
//!
//! Conventions, the same for every model:
//! * directions are in the local shading frame: `z` is the shading normal, so cos θ = `w.z`;
//! * `wo` points toward the viewer and `wi` toward the light, both unit length, away from the surface;
//! * `eval(wo, wi)` returns the BRDF value f in sr⁻¹, *without* the cosine factor;
//! * these models reflect only: f = 0 when `wo` or `wi` is below the surface.
//!
//! Each model's mathematics lives in its own file as small pure functions; [`Bsdf`] is the closed set
//! that a material hands to the integrator, dispatched with one `match` per method.

pub mod cook_torrance;
pub mod fresnel;
pub mod lambert;
pub mod microfacet;
pub mod oren_nayar;
pub mod phong;

pub use cook_torrance::{CookTorrance, Geometry};
pub use lambert::Lambert;
pub use oren_nayar::OrenNayar;
pub use phong::{Plastic, SpecularForm};

use crate::color::Rgb;
use glam::Vec3;

/// The closed set of reflectance models.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bsdf {
    /// Ideal diffuse reflection.
    Lambert(Lambert),
    /// Rough diffuse reflection, Oren & Nayar's qualitative model.
    OrenNayar(OrenNayar),
    /// Lambert diffuse plus a Phong lobe.
    Plastic(Plastic),
    /// The seed's mix of Oren-Nayar and a GGX microfacet specular lobe.
    CookTorrance(CookTorrance),
}

impl Bsdf {
    /// f(wo, wi) in sr⁻¹, without the cosine; zero unless both directions are above the surface.
    #[inline]
    pub fn eval(&self, wo: Vec3, wi: Vec3) -> Rgb {
        if wo.z <= 0.0 || wi.z <= 0.0 {
            return Rgb::ZERO;
        }
        match self {
            Bsdf::Lambert(b) => b.eval(wo, wi),
            Bsdf::OrenNayar(b) => b.eval(wo, wi),
            Bsdf::Plastic(b) => b.eval(wo, wi),
            Bsdf::CookTorrance(b) => b.eval(wo, wi),
        }
    }
}

#[cfg(test)]
pub(crate) mod test_util {
    use glam::Vec3;

    /// A unit direction from spherical angles in degrees (θ from the normal, φ in the tangent plane).
    pub fn dir(theta_deg: f32, phi_deg: f32) -> Vec3 {
        let (t, p) = (theta_deg.to_radians(), phi_deg.to_radians());
        Vec3::new(t.sin() * p.cos(), t.sin() * p.sin(), t.cos())
    }
}
