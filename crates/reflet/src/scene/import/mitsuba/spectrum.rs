//! Spectra written as wavelength:value pairs, reduced to linear sRGB (Rec. 709 primaries) as Mitsuba 3's
//! RGB variants do (`spectrum_list_to_srgb` in its `src/core/spectrum.cpp`): the piecewise-linear
//! spectrum is integrated against the CIE 1931 2° colour-matching functions by the midpoint-free sum of
//! 1000 equally spaced wavelengths over 360–830 nm (zero outside the given range), times the CIE D65
//! illuminant for reflectances (so that a flat reflectance of 1 is white) and without it for emitters,
//! normalised so that a unit spectrum has luminance 1, and converted from XYZ to linear sRGB.
//! Reflectances are then clamped to [0, 1], emitted radiance to ≥ 0.
//!
//! Data: the CIE 1931 standard colorimetric observer at 5 nm (CIE 018:2019, ISO/CIE 11664-1) and the
//! CIE standard illuminant D65 at 5 nm (ISO/CIE 11664-2), 360–830 nm.

/// Samples of the tables: 360, 365, …, 830 nm.
const SAMPLES: usize = 95;
const MIN: f64 = 360.0;
const MAX: f64 = 830.0;
/// 1/∫ȳ as Mitsuba's sum evaluates it: a unit spectrum integrates to luminance 1.
const Y_NORMALIZATION: f64 = 1.0 / 106.750_259_399_414_06;
/// 1/∫ȳ·D65/100 over the same sum, so that D65 itself has luminance 1.
const D65_NORMALIZATION: f64 = 1.0 / 98.99741751876255;

/// x̄(λ).
const CIE_X: [f64; SAMPLES] = [
    0.0001299,
    0.0002321,
    0.0004149,
    0.0007416,
    0.001368,
    0.002236,
    0.004243,
    0.00765,
    0.01431,
    0.02319,
    0.04351,
    0.07763,
    0.13438,
    0.21477,
    0.2839,
    0.3285,
    0.34828,
    0.34806,
    0.3362,
    0.3187,
    0.2908,
    0.2511,
    0.19536,
    0.1421,
    0.09564,
    0.05795,
    0.03201,
    0.0147,
    0.0049,
    0.0024,
    0.0093,
    0.0291,
    0.06327,
    0.1096,
    0.1655,
    0.22575,
    0.2904,
    0.3597,
    0.43345,
    0.51205,
    0.5945,
    0.6784,
    0.7621,
    0.8425,
    0.9163,
    0.9786,
    1.0263,
    1.0567,
    1.0622,
    1.0456,
    1.0026,
    0.9384,
    0.85445,
    0.7514,
    0.6424,
    0.5419,
    0.4479,
    0.3608,
    0.2835,
    0.2187,
    0.1649,
    0.1212,
    0.0874,
    0.0636,
    0.04677,
    0.0329,
    0.0227,
    0.01584,
    0.0113592,
    0.00811092,
    0.00579035,
    0.00410946,
    0.00289933,
    0.00204919,
    0.00143997,
    0.000999949,
    0.000690079,
    0.000476021,
    0.000332301,
    0.000234826,
    0.00016615,
    0.000117413,
    8.30753e-5,
    5.87065e-5,
    4.15099e-5,
    2.93533e-5,
    2.06738e-5,
    1.45598e-5,
    1.0254e-5,
    7.22146e-6,
    5.08587e-6,
    3.58165e-6,
    2.52252e-6,
    1.77651e-6,
    1.25114e-6,
];
/// ȳ(λ).
const CIE_Y: [f64; SAMPLES] = [
    3.917e-6, 6.965e-6, 1.239e-5, 2.202e-5, 3.9e-5, 6.4e-5, 0.00012, 0.000217, 0.000396, 0.00064, 0.00121, 0.00218,
    0.004, 0.0073, 0.0116, 0.01684, 0.023, 0.0298, 0.038, 0.048, 0.06, 0.0739, 0.09098, 0.1126, 0.13902, 0.1693,
    0.20802, 0.2586, 0.323, 0.4073, 0.503, 0.6082, 0.71, 0.7932, 0.862, 0.91485, 0.954, 0.9803, 0.99495, 1.0, 0.995,
    0.9786, 0.952, 0.9154, 0.87, 0.8163, 0.757, 0.6949, 0.631, 0.5668, 0.503, 0.4412, 0.381, 0.321, 0.265, 0.217,
    0.175, 0.1382, 0.107, 0.0816, 0.061, 0.04458, 0.032, 0.0232, 0.017, 0.01192, 0.00821, 0.005723, 0.004102, 0.002929,
    0.002091, 0.001484, 0.001047, 0.00074, 0.00052, 0.0003611, 0.0002492, 0.0001719, 0.00012, 8.48e-5, 6e-5, 4.24e-5,
    3e-5, 2.12e-5, 1.499e-5, 1.06e-5, 7.4657e-6, 5.2578e-6, 3.7029e-6, 2.6078e-6, 1.8366e-6, 1.2934e-6, 9.1093e-7,
    6.4153e-7, 4.5181e-7,
];
/// z̄(λ).
const CIE_Z: [f64; SAMPLES] = [
    0.0006061, 0.001086, 0.001946, 0.003486, 0.00645, 0.01055, 0.02005, 0.03621, 0.06785, 0.1102, 0.2074, 0.3713,
    0.6456, 1.03905, 1.3856, 1.62296, 1.74706, 1.7826, 1.77211, 1.7441, 1.6692, 1.5281, 1.28764, 1.0419, 0.81295,
    0.6162, 0.46518, 0.3533, 0.272, 0.2123, 0.1582, 0.1117, 0.07825, 0.05725, 0.04216, 0.02984, 0.0203, 0.0134,
    0.00875, 0.00575, 0.0039, 0.00275, 0.0021, 0.0018, 0.00165, 0.0014, 0.0011, 0.001, 0.0008, 0.0006, 0.00034,
    0.00024, 0.00019, 0.0001, 5e-5, 3e-5, 2e-5, 1e-5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    0.0,
];
/// D65, relative to its power at 560 nm.
const D65: [f64; SAMPLES] = [
    46.6383, 49.3637, 52.0891, 51.0323, 49.9755, 52.3118, 54.6482, 68.7015, 82.7549, 87.1204, 91.486, 92.4589, 93.4318,
    90.057, 86.6823, 95.7736, 104.865, 110.936, 117.008, 117.41, 117.812, 116.336, 114.861, 115.392, 115.923, 112.367,
    108.811, 109.082, 109.354, 108.578, 107.802, 106.296, 104.79, 106.239, 107.689, 106.047, 104.405, 104.225, 104.046,
    102.023, 100.0, 98.1671, 96.3342, 96.0611, 95.788, 92.2368, 88.6856, 89.3459, 90.0062, 89.8026, 89.5991, 88.6489,
    87.6987, 85.4936, 83.2886, 83.4939, 83.6992, 81.863, 80.0268, 80.1207, 80.2146, 81.2462, 82.2778, 80.281, 78.2842,
    74.0027, 69.7213, 70.6652, 71.6091, 72.979, 74.349, 67.9765, 61.604, 65.7448, 69.8856, 72.4863, 75.087, 69.3398,
    63.5927, 55.0054, 46.4182, 56.6118, 66.8054, 65.0941, 63.3828, 63.8434, 64.304, 61.8779, 59.4519, 55.7054, 51.959,
    54.6998, 57.4406, 58.8765, 60.3125,
];

/// Linear interpolation of a table at `w` nm (zero outside 360–830).
fn lookup(table: &[f64; SAMPLES], w: f64) -> f64 {
    if !(MIN..=MAX).contains(&w) {
        return 0.0;
    }
    let t = (w - MIN) * (SAMPLES - 1) as f64 / (MAX - MIN);
    let i = (t as usize).min(SAMPLES - 2);
    let f = t - i as f64;
    table[i] * (1.0 - f) + table[i + 1] * f
}

/// CIE XYZ to linear sRGB (IEC 61966-2-1's matrix, as Mitsuba has it).
pub fn xyz_to_srgb([x, y, z]: [f64; 3]) -> [f64; 3] {
    [
        3.240479 * x - 1.537150 * y - 0.498535 * z,
        -0.969256 * x + 1.875991 * y + 0.041556 * z,
        0.055648 * x - 0.204043 * y + 1.057311 * z,
    ]
}

/// The linear sRGB of a spectrum given as increasing `(wavelength nm, value)` pairs: a reflectance
/// (`emitted == false`: under D65, clamped to [0, 1]) or an emitted radiance (clamped to ≥ 0).
pub fn pairs_to_srgb(pairs: &[(f64, f64)], emitted: bool) -> [f64; 3] {
    const STEPS: usize = 1000;
    let mut xyz = [0.0f64; 3];
    let (first, last) = (pairs[0].0, pairs[pairs.len() - 1].0);
    for i in 0..STEPS {
        let w = MIN + (i as f64 / (STEPS - 1) as f64) * (MAX - MIN);
        if w < first || w > last {
            continue;
        }
        let k = pairs.partition_point(|p| p.0 <= w).clamp(1, pairs.len().max(2) - 1);
        let v = if pairs.len() == 1 {
            pairs[0].1
        } else {
            let ((w0, v0), (w1, v1)) = (pairs[k - 1], pairs[k]);
            ((w - w1) * v0 + (w0 - w) * v1) / (w0 - w1)
        };
        let weight = v * if emitted { 1.0 } else { lookup(&D65, w) * D65_NORMALIZATION };
        xyz[0] += lookup(&CIE_X, w) * weight;
        xyz[1] += lookup(&CIE_Y, w) * weight;
        xyz[2] += lookup(&CIE_Z, w) * weight;
    }
    let scale = (MAX - MIN) * Y_NORMALIZATION / STEPS as f64;
    let rgb = xyz_to_srgb(xyz.map(|c| c * scale));
    rgb.map(|c| if emitted { c.max(0.0) } else { c.clamp(0.0, 1.0) })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The tables hold the CIE's published values (spot checks against CIE 018:2019 and D65's
    /// definition: ȳ peaks at 1 at 555 nm, D65 is 100 at 560 nm).
    #[test]
    fn tables_are_the_cie_data() {
        let at = |w: usize| (w - 360) / 5;
        assert_eq!(CIE_Y[at(555)], 1.0);
        assert_eq!((CIE_X[at(450)], CIE_Y[at(450)], CIE_Z[at(450)]), (0.3362, 0.038, 1.77211));
        assert_eq!((CIE_X[at(600)], CIE_Y[at(600)]), (1.0622, 0.631));
        assert_eq!(D65[at(560)], 100.0);
        // The equal-energy spectrum is white: x̄, ȳ and z̄ have (almost) equal integrals.
        let (sx, sy, sz): (f64, f64, f64) = (CIE_X.iter().sum(), CIE_Y.iter().sum(), CIE_Z.iter().sum());
        assert!((sx / sy - 1.0).abs() < 2e-3 && (sz / sy - 1.0).abs() < 2e-3, "{sx} {sy} {sz}");
    }

    /// A flat reflectance of 1 under D65 is sRGB white (D65 is sRGB's white point), to the tables'
    /// precision; a flat emitter is the XYZ white (1, 1, 1) in sRGB, Mitsuba's "purple-ish" grey.
    #[test]
    fn flat_spectra_are_white() {
        let rgb = pairs_to_srgb(&[(360.0, 1.0), (830.0, 1.0)], false);
        assert!(rgb.iter().all(|&c| (c - 1.0).abs() < 5e-3), "{rgb:?}");
        let e = pairs_to_srgb(&[(360.0, 1.0), (830.0, 1.0)], true);
        let expected = xyz_to_srgb([1.0; 3]);
        assert!(e.iter().zip(expected).all(|(a, b)| (a - b).abs() < 5e-3), "{e:?} against {expected:?}");
    }

    /// Against Mitsuba 3.9.1's own `mi.spectrum_list_to_srgb` (scalar_rgb variant) on two spectra of
    /// its Cornell box scene.
    #[test]
    fn agrees_with_mitsuba() {
        let flat = pairs_to_srgb(&[(400.0, 0.78), (500.0, 0.78), (600.0, 0.78), (700.0, 0.78)], false);
        for (a, b) in flat.iter().zip([0.776368, 0.779809, 0.776029]) {
            assert!((a - b).abs() < 2e-5, "{flat:?}");
        }
        let light = pairs_to_srgb(&[(400.0, 0.0), (500.0, 8.0), (600.0, 15.6), (700.0, 18.4)], true);
        for (a, b) in light.iter().zip([20.7108, 10.8546, 2.77115]) {
            assert!((a - b).abs() < 2e-4 * b, "{light:?}");
        }
    }
}
