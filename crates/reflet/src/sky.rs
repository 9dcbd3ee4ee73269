//! A procedural daylight sky, written as an equirectangular radiance image for an `environment` light.
//!
//! The sky is the analytic model of Preetham, Shirley & Smits 1999 ("A Practical Analytic Model for
//! Daylight", SIGGRAPH '99): for a view direction at angle θ from the zenith and γ from the sun (at θs),
//! each of the luminance Y and the chromaticities x, y is its zenith value times the Perez et al. 1993
//! distribution F(θ, γ) = (1 + A e^(B / cos θ)) (1 + C e^(D γ) + E cos² γ), normalised by F(0, θs). The
//! coefficients A … E are linear in the turbidity T and the zenith values are the paper's fits
//! (its Appendix A.2): Y_z = (4.0453 T − 4.9710) tan χ − 0.2155 T + 2.4192 kcd/m² with
//! χ = (4/9 − T/120)(π − 2θs), and x_z, y_z cubic in θs and quadratic in T. The model holds for the sky
//! above the horizon and turbidities from about 2 (very clear) to 10 (hazy).
//!
//! The sun is a disk of angular radius 0.2666° (Allen 1973). Its luminance outside the atmosphere is the
//! luminous solar constant E0 = 133.8 klx (Darula, Kittler & Gueymard 2005) over the disk's solid angle,
//! taken as white; each channel is then attenuated along the air mass m (Kasten 1966, as Preetham et
//! al. use it) by Rayleigh scattering, optical depth 0.008735 λ^−4.08 (Leckner 1978), and by aerosols,
//! β λ^−1.3 with Ångström's β = 0.04608 T − 0.04586 (Preetham et al., Appendix A.1), at the wavelengths
//! 650, 550 and 450 nm for R, G and B (ozone and water vapour are left out). The disk is rasterised with
//! the exact fraction of each texel it covers (supersampled, then renormalised so that the map holds
//! exactly the sun's power), so it is right at any resolution.
//!
//! Below the horizon is a grey Lambertian ground of albedo ρ lit by this sky and sun:
//! L = ρ E_horizontal / π.
//!
//! Units: each texel's luminance (Rec.709 weights) is the model's luminance in kcd/m² (the sky's zenith
//! is a few, the sun about 10⁶); scale them to the scene with the environment's `scale`. The colours are
//! the model's CIE xyY converted to linear Rec.709 RGB.
//!
//! Mapping, as [`crate::light::EnvironmentLight`] reads it: the top row is the zenith, the centre column
//! the horizon toward −z. The sun's azimuth is measured from −z toward +x, so the sun is at
//! (cos e sin a, sin e, −cos e cos a) for elevation e and azimuth a.

use crate::color::Rgb;
use glam::{DVec3, Vec3};
use std::f64::consts::PI;

/// Angular radius of the sun's disk, radians (0.2666°).
pub const SUN_ANGULAR_RADIUS: f64 = 0.2666 * PI / 180.0;
/// Illuminance of the sun at normal incidence outside the atmosphere, klx.
pub const LUMINOUS_SOLAR_CONSTANT_KLX: f64 = 133.8;

/// The sky to make.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SkyParams {
    /// The sun's height above the horizon, degrees, in [0, 90].
    pub sun_elevation: f64,
    /// The sun's azimuth, degrees, from −z toward +x.
    pub sun_azimuth: f64,
    /// Atmospheric turbidity T, in [2, 10].
    pub turbidity: f64,
    /// Image width in texels (the height is half of it), even, 16 … 16384.
    pub width: u32,
    /// Albedo of the ground below the horizon, in [0, 1].
    pub ground_albedo: f64,
    /// Whether to draw the sun's disk.
    pub sun: bool,
}

impl Default for SkyParams {
    fn default() -> Self {
        SkyParams { sun_elevation: 30.0, sun_azimuth: 30.0, turbidity: 3.0, width: 1024, ground_albedo: 0.2, sun: true }
    }
}

/// An equirectangular sky: `width × height` linear RGB texels, row-major from the zenith down.
#[derive(Clone, Debug, PartialEq)]
pub struct SkyImage {
    /// Width in texels.
    pub width: u32,
    /// Height in texels (`width / 2`).
    pub height: u32,
    /// The texels.
    pub texels: Vec<Rgb>,
}

/// A parameter out of its range: which one, and the range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{name} = {value} is out of range ({range})")]
pub struct SkyError {
    /// The parameter's name.
    pub name: &'static str,
    /// The value given.
    pub value: f64,
    /// What is allowed.
    pub range: &'static str,
}

/// Unit direction of the sun for an elevation and azimuth in degrees (see the module's convention).
pub fn sun_direction(elevation: f64, azimuth: f64) -> DVec3 {
    let (e, a) = (elevation.to_radians(), azimuth.to_radians());
    DVec3::new(e.cos() * a.sin(), e.sin(), -e.cos() * a.cos())
}

/// Preetham et al.'s model for one sun position and turbidity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Preetham {
    /// Zenith angle of the sun, radians.
    pub theta_sun: f64,
    /// Perez coefficients A … E of Y, x and y.
    coefficients: [[f64; 5]; 3],
    /// Zenith values of Y (kcd/m²), x and y.
    zenith: [f64; 3],
}

impl Preetham {
    /// The model for the sun at zenith angle `theta_sun` (radians) and turbidity `t`.
    pub fn new(theta_sun: f64, t: f64) -> Self {
        let coefficients = [
            [
                0.1787 * t - 1.4630,
                -0.3554 * t + 0.4275,
                -0.0227 * t + 5.3251,
                0.1206 * t - 2.5771,
                -0.0670 * t + 0.3703,
            ],
            [
                -0.0193 * t - 0.2592,
                -0.0665 * t + 0.0008,
                -0.0004 * t + 0.2125,
                -0.0641 * t - 0.8989,
                -0.0033 * t + 0.0452,
            ],
            [
                -0.0167 * t - 0.2608,
                -0.0950 * t + 0.0092,
                -0.0079 * t + 0.2102,
                -0.0441 * t - 1.6537,
                -0.0109 * t + 0.0529,
            ],
        ];
        let chi = (4.0 / 9.0 - t / 120.0) * (PI - 2.0 * theta_sun);
        let y_zenith = (4.0453 * t - 4.9710) * chi.tan() - 0.2155 * t + 2.4192;
        let th = [theta_sun.powi(3), theta_sun.powi(2), theta_sun, 1.0];
        let tt = [t * t, t, 1.0];
        let cubic =
            |m: [[f64; 4]; 3]| -> f64 { (0..3).map(|i| tt[i] * (0..4).map(|j| m[i][j] * th[j]).sum::<f64>()).sum() };
        let x_zenith = cubic([
            [0.00166, -0.00375, 0.00209, 0.0],
            [-0.02903, 0.06377, -0.03202, 0.00394],
            [0.11693, -0.21196, 0.06052, 0.25886],
        ]);
        let y_chroma_zenith = cubic([
            [0.00275, -0.00610, 0.00317, 0.0],
            [-0.04214, 0.08970, -0.04153, 0.00516],
            [0.15346, -0.26756, 0.06670, 0.26688],
        ]);
        Preetham { theta_sun, coefficients, zenith: [y_zenith, x_zenith, y_chroma_zenith] }
    }

    /// The zenith luminance Y_z, kcd/m².
    pub fn zenith_luminance(&self) -> f64 {
        self.zenith[0]
    }

    /// (Y in kcd/m², x, y) toward a direction at zenith angle `theta` (≤ π/2) and angle `gamma` from
    /// the sun.
    pub fn luminance_xy(&self, theta: f64, gamma: f64) -> (f64, f64, f64) {
        let perez = |c: &[f64; 5], theta: f64, gamma: f64| {
            let cos_theta = theta.cos().max(0.0);
            // e^(B / cos θ) → 0 at the horizon (B < 0 for every turbidity allowed).
            let a = if cos_theta > 0.0 { 1.0 + c[0] * (c[1] / cos_theta).exp() } else { 1.0 };
            a * (1.0 + c[2] * (c[3] * gamma).exp() + c[4] * gamma.cos().powi(2))
        };
        let value = |k: usize| {
            self.zenith[k] * perez(&self.coefficients[k], theta, gamma)
                / perez(&self.coefficients[k], 0.0, self.theta_sun)
        };
        (value(0), value(1), value(2))
    }

    /// Linear Rec.709 RGB toward a direction above the horizon (luminance in kcd/m²).
    pub fn radiance(&self, theta: f64, gamma: f64) -> DVec3 {
        let (luminance, x, y) = self.luminance_xy(theta, gamma);
        xyy_to_rgb(x, y, luminance)
    }
}

/// CIE xyY to linear Rec.709 RGB (D65 white), negative components clamped to zero.
pub fn xyy_to_rgb(x: f64, y: f64, luminance: f64) -> DVec3 {
    if y <= 0.0 {
        return DVec3::ZERO;
    }
    let (cx, cy, cz) = (x * luminance / y, luminance, (1.0 - x - y) * luminance / y);
    DVec3::new(
        3.240_454_2 * cx - 1.537_138_5 * cy - 0.498_531_4 * cz,
        -0.969_266_0 * cx + 1.876_010_8 * cy + 0.041_556_0 * cz,
        0.055_643_4 * cx - 0.204_025_9 * cy + 1.057_225_2 * cz,
    )
    .max(DVec3::ZERO)
}

/// The relative optical air mass toward zenith angle `theta` (radians): Kasten 1966,
/// m = 1 / (cos θ + 0.15 (93.885° − θ)^−1.253).
pub fn air_mass(theta: f64) -> f64 {
    1.0 / (theta.cos() + 0.15 * (93.885 - theta.to_degrees()).powf(-1.253))
}

/// The sun disk's luminance per channel after the atmosphere (kcd/m², Rec.709), for the sun at zenith
/// angle `theta_sun` and turbidity `t`.
pub fn sun_radiance(theta_sun: f64, t: f64) -> DVec3 {
    let m = air_mass(theta_sun);
    let beta = 0.046_083_658_220_5 * t - 0.045_860_259_285_2;
    let transmittance = |lambda_um: f64| {
        let rayleigh = 0.008735 * lambda_um.powf(-4.08);
        let aerosol = beta * lambda_um.powf(-1.3);
        (-m * (rayleigh + aerosol)).exp()
    };
    let outside = LUMINOUS_SOLAR_CONSTANT_KLX / sun_solid_angle();
    DVec3::new(transmittance(0.65), transmittance(0.55), transmittance(0.45)) * outside
}

/// Solid angle of the sun's disk, sr.
pub fn sun_solid_angle() -> f64 {
    2.0 * PI * (1.0 - SUN_ANGULAR_RADIUS.cos())
}

/// Checks `params` and makes the sky image.
pub fn generate(params: &SkyParams) -> Result<SkyImage, SkyError> {
    let check = |name, value: f64, ok: bool, range| if ok { Ok(()) } else { Err(SkyError { name, value, range }) };
    let p = params;
    check("sun elevation", p.sun_elevation, (0.0..=90.0).contains(&p.sun_elevation), "0 … 90 degrees")?;
    check("sun azimuth", p.sun_azimuth, p.sun_azimuth.is_finite(), "any finite angle in degrees")?;
    check("turbidity", p.turbidity, (2.0..=10.0).contains(&p.turbidity), "2 … 10")?;
    check("ground albedo", p.ground_albedo, (0.0..=1.0).contains(&p.ground_albedo), "0 … 1")?;
    let w = p.width;
    check("width", f64::from(w), (16..=16384).contains(&w) && w % 2 == 0, "an even number of texels, 16 … 16384")?;
    let h = w / 2;

    let theta_sun = (90.0 - p.sun_elevation).to_radians();
    let model = Preetham::new(theta_sun, p.turbidity);
    let sun_dir = sun_direction(p.sun_elevation, p.sun_azimuth);
    // Texel (x, y) spans φ ∈ [2π x/W, 2π (x+1)/W) − π and θ ∈ [π y/H, π (y+1)/H), with φ = atan2(d_x, −d_z).
    let direction = |u: f64, v: f64| {
        let (phi, theta) = ((u - 0.5) * 2.0 * PI, v * PI);
        DVec3::new(theta.sin() * phi.sin(), theta.cos(), -theta.sin() * phi.cos())
    };
    // Solid angle of the texels of row y.
    let row_solid_angle = |y: u32| {
        2.0 * PI / f64::from(w)
            * ((PI * f64::from(y) / f64::from(h)).cos() - (PI * f64::from(y + 1) / f64::from(h)).cos())
    };

    // The sky: each texel the mean of 3 × 3 points spread evenly over its solid angle.
    let sub = 3;
    let mut texels = vec![DVec3::ZERO; (w * h) as usize];
    for y in 0..h / 2 {
        let (c0, c1) = ((PI * f64::from(y) / f64::from(h)).cos(), (PI * f64::from(y + 1) / f64::from(h)).cos());
        for x in 0..w {
            let mut sum = DVec3::ZERO;
            for j in 0..sub {
                let cos_theta = c0 + (c1 - c0) * (f64::from(j) + 0.5) / f64::from(sub);
                let v = cos_theta.clamp(-1.0, 1.0).acos() / PI;
                for i in 0..sub {
                    let u = (f64::from(x) + (f64::from(i) + 0.5) / f64::from(sub)) / f64::from(w);
                    let d = direction(u, v);
                    let gamma = d.dot(sun_dir).clamp(-1.0, 1.0).acos();
                    sum += model.radiance(v * PI, gamma);
                }
            }
            texels[(y * w + x) as usize] = sum / f64::from(sub * sub);
        }
    }

    // The sun: coverage of the texels near it, by 16 × 16 points per texel (equal solid angles), then
    // scaled so that the covered solid angle is exactly the disk's.
    if p.sun {
        let cos_radius = SUN_ANGULAR_RADIUS.cos();
        let texel_span =
            (PI / f64::from(h)).max(2.0 * PI / f64::from(w) * (theta_sun.sin() + SUN_ANGULAR_RADIUS).min(1.0));
        let near = (SUN_ANGULAR_RADIUS + 2.0 * texel_span).cos();
        let n = 16;
        let mut covered = Vec::new();
        for y in 0..h {
            let (c0, c1) = ((PI * f64::from(y) / f64::from(h)).cos(), (PI * f64::from(y + 1) / f64::from(h)).cos());
            for x in 0..w {
                let centre = direction((f64::from(x) + 0.5) / f64::from(w), (f64::from(y) + 0.5) / f64::from(h));
                if centre.dot(sun_dir) < near {
                    continue;
                }
                let mut inside = 0u32;
                for j in 0..n {
                    let cos_theta = c0 + (c1 - c0) * (f64::from(j) + 0.5) / f64::from(n);
                    let v = cos_theta.clamp(-1.0, 1.0).acos() / PI;
                    for i in 0..n {
                        let u = (f64::from(x) + (f64::from(i) + 0.5) / f64::from(n)) / f64::from(w);
                        if direction(u, v).dot(sun_dir) >= cos_radius {
                            inside += 1;
                        }
                    }
                }
                if inside > 0 {
                    covered.push((x, y, f64::from(inside) / f64::from(n * n)));
                }
            }
        }
        let solid: f64 = covered.iter().map(|&(_, y, f)| f * row_solid_angle(y)).sum();
        let radiance = sun_radiance(theta_sun, p.turbidity);
        if solid > 0.0 {
            let renormalise = sun_solid_angle() / solid;
            for (x, y, f) in covered {
                texels[(y * w + x) as usize] += radiance * (f * renormalise);
            }
        }
    }

    // The ground: ρ E / π, E the irradiance of everything above the horizon on a horizontal surface.
    let mut irradiance = DVec3::ZERO;
    for y in 0..h / 2 {
        let v_mid = (f64::from(y) + 0.5) / f64::from(h);
        let weight = row_solid_angle(y) * (v_mid * PI).cos();
        for x in 0..w {
            irradiance += texels[(y * w + x) as usize] * weight;
        }
    }
    let ground = irradiance * (p.ground_albedo / PI);
    for t in &mut texels[(w * h / 2) as usize..] {
        *t = ground;
    }

    Ok(SkyImage { width: w, height: h, texels: texels.into_iter().map(|t| t.as_vec3()).collect::<Vec<Vec3>>() })
}

impl SkyImage {
    /// Writes the image as a linear float OpenEXR file, atomically.
    pub fn write_exr(&self, path: &std::path::Path) -> Result<(), crate::film::WriteError> {
        let data: Vec<f32> = self.texels.iter().flat_map(|t| t.to_array()).collect();
        crate::film::write_exr(path, self.width, self.height, &data)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small(params: SkyParams) -> SkyImage {
        generate(&SkyParams { width: 256, ..params }).unwrap()
    }

    /// Direction of texel (x, y)'s centre, as the environment light reads the map.
    fn texel_direction(img: &SkyImage, x: u32, y: u32) -> DVec3 {
        let (u, v) = ((f64::from(x) + 0.5) / f64::from(img.width), (f64::from(y) + 0.5) / f64::from(img.height));
        let (phi, theta) = ((u - 0.5) * 2.0 * PI, v * PI);
        DVec3::new(theta.sin() * phi.sin(), theta.cos(), -theta.sin() * phi.cos())
    }

    /// Y_z for T = 3 with the sun 30° high, by hand: χ = (4/9 − 3/120)(π − 2π/3) = 0.439241,
    /// tan χ = 0.469854, Y_z = 7.1649 × 0.469854 − 0.6465 + 2.4192 = 5.139156 kcd/m².
    #[test]
    fn zenith_luminance_matches_the_paper_formula_by_hand() {
        let m = Preetham::new(60f64.to_radians(), 3.0);
        assert!((m.zenith_luminance() - 5.139_156).abs() < 1e-5, "{}", m.zenith_luminance());
        // At the zenith the Perez ratio is 1: the model returns its zenith values there.
        let (y, _, _) = m.luminance_xy(0.0, 60f64.to_radians());
        assert!((y - m.zenith_luminance()).abs() < 1e-9);
    }

    /// The top row is the zenith (every texel of it the same, the zenith value, and blue), the lower half
    /// the uniform ground; every value is finite and positive.
    #[test]
    fn the_map_is_oriented_finite_and_positive() {
        let params = SkyParams { sun: false, ..Default::default() };
        let img = small(params);
        assert_eq!((img.width, img.height), (256, 128));
        assert!(img.texels.iter().all(|t| t.is_finite() && t.min_element() > 0.0));
        let top = &img.texels[..256];
        let luminance = |c: Vec3| crate::color::luminance(c);
        let m = Preetham::new(60f64.to_radians(), 3.0);
        // Straight up, the luminance is Y_z (the conversion to RGB keeps luminance).
        let up = m.radiance(0.0, m.theta_sun).as_vec3();
        assert!((f64::from(luminance(up)) / m.zenith_luminance() - 1.0).abs() < 1e-3, "{up}");
        for t in top {
            // The top row's texels reach 1.4° from the zenith.
            assert!((f64::from(luminance(*t)) / m.zenith_luminance() - 1.0).abs() < 0.03, "{t}");
            assert!(t.z > t.x, "the zenith is blue: {t}");
        }
        let ground = img.texels[(256 * 64) as usize];
        assert!(img.texels[(256 * 64) as usize..].iter().all(|&t| t == ground));
        // The horizon is brighter than the zenith for a clear sky.
        assert!(luminance(img.texels[(256 * 63 + 10) as usize]) > luminance(top[10]));
    }

    /// The brightest texel lies in the requested direction of the sun, and the disk holds exactly the
    /// sun's power: the map with the sun minus the map without it integrates to L_sun Ω_sun.
    #[test]
    fn the_sun_is_where_asked_with_its_whole_power() {
        for (elevation, azimuth) in [(30.0, 30.0), (60.0, -120.0), (5.0, 90.0)] {
            let params = SkyParams { sun_elevation: elevation, sun_azimuth: azimuth, ..Default::default() };
            let with = small(params);
            let without = small(SkyParams { sun: false, ..params });
            let brightest =
                (0..with.texels.len()).max_by(|&a, &b| with.texels[a].y.total_cmp(&with.texels[b].y)).unwrap();
            let (x, y) = (brightest as u32 % with.width, brightest as u32 / with.width);
            let angle = texel_direction(&with, x, y).dot(sun_direction(elevation, azimuth)).clamp(-1.0, 1.0).acos();
            // Within one texel (1.4° at this width).
            assert!(angle.to_degrees() < 1.5, "sun at ({elevation}, {azimuth}): brightest texel {angle} rad away");
            let mut power = DVec3::ZERO;
            for yy in 0..with.height / 2 {
                let solid = 2.0 * PI / f64::from(with.width)
                    * ((PI * f64::from(yy) / f64::from(with.height)).cos()
                        - (PI * f64::from(yy + 1) / f64::from(with.height)).cos());
                for xx in 0..with.width {
                    let i = (yy * with.width + xx) as usize;
                    power += (with.texels[i] - without.texels[i]).as_dvec3() * solid;
                }
            }
            let expected = sun_radiance((90.0f64 - elevation).to_radians(), 3.0) * sun_solid_angle();
            assert!(((power - expected).abs() / expected).max_element() < 1e-4, "{power} vs {expected}");
            // Near the horizon the sun is redder.
            if elevation < 10.0 {
                assert!(expected.x > expected.z);
            }
        }
    }

    /// The sun's illuminance at normal incidence through one air mass of a clear sky (T = 2) is near the
    /// 100 klx of a clear noon, and the luminance of the sky's zenith a few kcd/m².
    #[test]
    fn magnitudes_are_those_of_daylight() {
        let e = sun_radiance(0.0, 2.0) * sun_solid_angle();
        let lux = crate::color::luminance(e.as_vec3());
        assert!((90.0..125.0).contains(&lux), "{lux} klx");
        assert!((air_mass(0.0) - 1.0).abs() < 1e-3 && air_mass(85f64.to_radians()) > 10.0);
        let m = Preetham::new(30f64.to_radians(), 2.0);
        assert!((2.0..15.0).contains(&m.zenith_luminance()), "{}", m.zenith_luminance());
    }

    #[test]
    fn out_of_range_parameters_are_refused() {
        for bad in [
            SkyParams { sun_elevation: -1.0, ..Default::default() },
            SkyParams { turbidity: 1.0, ..Default::default() },
            SkyParams { width: 101, ..Default::default() },
            SkyParams { ground_albedo: 2.0, ..Default::default() },
            SkyParams { sun_azimuth: f64::NAN, ..Default::default() },
        ] {
            assert!(generate(&bad).is_err(), "{bad:?}");
        }
    }
}
