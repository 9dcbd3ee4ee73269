//! Materials: what a scene names, turned into a [`Bsdf`] at a hit.
//!
//! A material is, for now, one BSDF with constant parameters; textures (a later addition) make
//! `bsdf_at` depend on the hit.

use crate::bsdf::Bsdf;

/// A named material of the scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// The name given in the scene file.
    pub name: String,
    /// The reflectance model.
    pub bsdf: Bsdf,
}

impl Material {
    /// The BSDF at a surface point.
    #[inline]
    pub fn bsdf_at(&self) -> Bsdf {
        self.bsdf
    }
}
