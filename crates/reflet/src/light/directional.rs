//! Directional light: parallel light of irradiance E (W/m², on a surface facing it) travelling along
//! `direction`, as from a very distant source.

use super::{DeltaSample, LightSample};
use crate::color::Rgb;
use glam::Vec3;

/// A directional light.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DirectionalLight {
    /// Unit direction in which the light travels.
    pub direction: Vec3,
    /// Irradiance on a surface perpendicular to the light, W/m².
    pub irradiance: Rgb,
}

impl DirectionalLight {
    /// The single exact sample, from infinitely far away.
    #[inline]
    pub fn sample_li(&self) -> LightSample {
        // It always exists.
        self.delta_sample().sample()
    }

    /// [`DirectionalLight::sample_li`] in the form of the other delta lights' lane samples.
    #[inline(always)]
    pub fn delta_sample(&self) -> DeltaSample {
        DeltaSample { wi: -self.direction, distance: f32::INFINITY, radiance: self.irradiance, exists: true }
    }
}
