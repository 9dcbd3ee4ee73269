//! An independent MERL `.binary` writer for the tests and benchmarks: its own half/difference geometry
//! (rotations by Rodrigues' formula in f64, as the MERL database's reference reader describes the
//! parameterisation), its own layout code. It shares nothing with the library's reader.

/// θh of entry `i` of MERL's non-linear axis: (i/90)² · 90°, radians.
pub fn theta_h(i: usize) -> f64 {
    let t = i as f64 / 90.0;
    t * t * std::f64::consts::FRAC_PI_2
}

/// v turned by `angle` about the unit `axis` (Rodrigues).
fn rotate(v: [f64; 3], axis: [f64; 3], angle: f64) -> [f64; 3] {
    let (s, c) = angle.sin_cos();
    let dot = v[0] * axis[0] + v[1] * axis[1] + v[2] * axis[2];
    let cross = [axis[1] * v[2] - axis[2] * v[1], axis[2] * v[0] - axis[0] * v[2], axis[0] * v[1] - axis[1] * v[0]];
    [0, 1, 2].map(|k| v[k] * c + axis[k] * dot * (1.0 - c) + cross[k] * s)
}

/// (wo, wi) of the half/difference angles, the half vector at azimuth 0: wi is the difference vector
/// turned by θh about the binormal y; wo is its mirror image about the half vector.
pub fn directions(theta_h: f64, theta_d: f64, phi_d: f64) -> ([f64; 3], [f64; 3]) {
    let d = [theta_d.sin() * phi_d.cos(), theta_d.sin() * phi_d.sin(), theta_d.cos()];
    let wi = rotate(d, [0.0, 1.0, 0.0], theta_h);
    let h = [theta_h.sin(), 0.0, theta_h.cos()];
    let k = 2.0 * (wi[0] * h[0] + wi[1] * h[1] + wi[2] * h[2]);
    let wo = [0, 1, 2].map(|n| k * h[n] - wi[n]);
    (wo, wi)
}

/// The bytes of a MERL file of `f(wo, wi)` (sr⁻¹, RGB); configurations with a direction below the
/// surface are stored as −1, as in the database.
pub fn merl_bytes(f: impl Fn([f64; 3], [f64; 3]) -> [f64; 3]) -> Vec<u8> {
    const SCALE: [f64; 3] = [1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0];
    let n = 90 * 90 * 180;
    let mut channels = vec![vec![0.0f64; n]; 3];
    for i in 0..90 {
        for j in 0..90 {
            for k in 0..180 {
                let (wo, wi) = directions(theta_h(i), (j as f64).to_radians(), (k as f64).to_radians());
                let v = if wo[2] <= 0.0 || wi[2] <= 0.0 { [-1.0; 3] } else { f(wo, wi) };
                for c in 0..3 {
                    channels[c][(i * 90 + j) * 180 + k] = if v[c] < 0.0 { -1.0 } else { v[c] / SCALE[c] };
                }
            }
        }
    }
    let mut bytes = Vec::with_capacity(12 + 3 * n * 8);
    for d in [90i32, 90, 180] {
        bytes.extend_from_slice(&d.to_le_bytes());
    }
    for c in &channels {
        for v in c {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    bytes
}
