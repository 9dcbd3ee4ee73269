//! Mitsuba 3's named conductors (`<string name="material" value="Au"/>`) as the RGB complex indices of
//! refraction its RGB variants use: Mitsuba reduces its bundled spectral data (`data/ior/NAME.eta.spd`,
//! `NAME.k.spd`, mostly from Palik's *Handbook of Optical Constants of Solids*) to linear sRGB with
//! `spectrum_list_to_srgb` (unbounded, without an illuminant). The numbers below are what Mitsuba 3.9.1
//! itself computes (`mi.traverse` of a `conductor` with each material, scalar_rgb variant), written by
//! `bench/peers/mitsuba_conductors.py`, so that a scene naming a material renders with Mitsuba's own
//! Fresnel; `none` is Mitsuba's perfect mirror (η = 0, κ = 1).

/// `(name, η per channel, κ per channel)`.
pub const CONDUCTORS: &[(&str, [f32; 3], [f32; 3])] = &[
    ("Ag", [0.15528, 0.11673, 0.13839], [4.8284, 3.1222, 2.1469]),
    ("Al", [1.6575, 0.8804, 0.52124], [9.2238, 6.2695, 4.837]),
    ("Au", [0.14304, 0.37531, 1.442], [3.983, 2.3856, 1.6034]),
    ("Be", [4.185, 3.185, 2.7841], [3.8355, 3.0101, 2.869]),
    ("Be_palik", [4.185, 3.185, 2.7841], [3.8355, 3.0101, 2.869]),
    ("Cr", [4.3697, 2.9165, 1.6549], [5.2065, 4.2313, 3.7547]),
    ("CsI", [2.1449, 1.7023, 1.6624], [0.0, 0.0, 0.0]),
    ("CsI_palik", [2.1449, 1.7023, 1.6624], [0.0, 0.0, 0.0]),
    ("Cu", [0.20101, 0.92375, 1.1022], [3.9133, 2.453, 2.1421]),
    ("Cu2O", [3.5518, 2.9499, 2.7519], [0.11421, 0.1939, 0.60613]),
    ("Cu2O_palik", [3.5518, 2.9499, 2.7519], [0.11421, 0.1939, 0.60613]),
    ("CuO", [3.2475, 2.4478, 2.2102], [0.52109, 0.57003, 0.72218]),
    ("CuO_palik", [3.2475, 2.4478, 2.2102], [0.52109, 0.57003, 0.72218]),
    ("Cu_palik", [0.21323, 0.91972, 1.1024], [3.9219, 2.4573, 2.1366]),
    ("Hg", [2.3989, 1.44, 0.90957], [6.3276, 4.3719, 3.4218]),
    ("HgTe", [4.779, 3.2312, 2.6599], [1.6316, 1.5808, 1.7293]),
    ("HgTe_palik", [4.779, 3.2312, 2.6599], [1.6316, 1.5808, 1.7293]),
    ("Hg_palik", [2.3989, 1.44, 0.90957], [6.3276, 4.3719, 3.4218]),
    ("Ir", [3.0863, 2.0822, 1.6179], [5.5922, 4.0671, 3.2673]),
    ("Ir_palik", [3.0863, 2.0822, 1.6179], [5.5922, 4.0671, 3.2673]),
    ("K", [0.064043, 0.04641, 0.038185], [2.1042, 1.3489, 0.91313]),
    ("K_palik", [0.064043, 0.04641, 0.038185], [2.1042, 1.3489, 0.91313]),
    ("Li", [0.26579, 0.19562, 0.22095], [3.5402, 2.3111, 1.6686]),
    ("Li_palik", [0.26579, 0.19562, 0.22095], [3.5402, 2.3111, 1.6686]),
    ("Mo", [4.484, 3.5251, 2.7763], [4.1114, 3.4208, 3.1506]),
    ("Mo_palik", [4.484, 3.5251, 2.7763], [4.1114, 3.4208, 3.1506]),
    ("Na_palik", [0.060269, 0.056141, 0.061988], [3.1793, 2.1125, 1.579]),
    ("Nb", [3.4201, 2.7901, 2.3956], [3.4414, 2.7377, 2.5797]),
    ("Nb_palik", [3.4201, 2.7901, 2.3956], [3.4414, 2.7377, 2.5797]),
    ("Ni_palik", [2.3673, 1.6634, 1.4671], [4.4988, 3.0502, 2.3454]),
    ("Rh", [2.5858, 1.8602, 1.5543], [6.7823, 4.703, 3.9761]),
    ("Rh_palik", [2.5858, 1.8602, 1.5543], [6.7823, 4.703, 3.9761]),
    ("Se", [4.0583, 2.8429, 2.8209], [0.75405, 0.63844, 0.52181]),
    ("Se-e", [5.7228, 4.1657, 4.0813], [0.87114, 1.1052, 1.5653]),
    ("Se-e_palik", [5.7228, 4.1657, 4.0813], [0.87114, 1.1052, 1.5653]),
    ("Se_palik", [4.0583, 2.8429, 2.8209], [0.75405, 0.63844, 0.52181]),
    ("SnTe", [4.5242, 1.9816, 1.2816], [0.0, 0.0, 0.0]),
    ("SnTe_palik", [4.5242, 1.9816, 1.2816], [0.0, 0.0, 0.0]),
    ("Ta", [2.0627, 2.3929, 2.6279], [2.4084, 1.7415, 1.947]),
    ("Ta_palik", [2.0627, 2.3929, 2.6279], [2.4084, 1.7415, 1.947]),
    ("Te", [7.3902, 4.4821, 2.6371], [3.256, 3.5271, 3.2921]),
    ("Te-e", [7.5089, 4.2964, 2.37], [5.5839, 4.9472, 3.9976]),
    ("Te-e_palik", [7.5089, 4.2964, 2.37], [5.5839, 4.9472, 3.9976]),
    ("Te_palik", [7.3902, 4.4821, 2.6371], [3.256, 3.5271, 3.2921]),
    ("ThF4", [1.8307, 1.4422, 1.3876], [0.0, 0.0, 0.0]),
    ("ThF4_palik", [1.8307, 1.4422, 1.3876], [0.0, 0.0, 0.0]),
    ("TiC", [3.7005, 2.8374, 2.5823], [3.2656, 2.3516, 2.1728]),
    ("TiC_palik", [3.7005, 2.8374, 2.5823], [3.2656, 2.3516, 2.1728]),
    ("TiN", [1.6484, 1.1505, 1.3798], [3.3683, 1.9435, 1.1021]),
    ("TiN_palik", [1.6484, 1.1505, 1.3798], [3.3683, 1.9435, 1.1021]),
    ("VC", [3.6576, 2.7527, 2.5327], [3.0683, 2.1987, 1.9632]),
    ("VC_palik", [3.6576, 2.7527, 2.5327], [3.0683, 2.1987, 1.9632]),
    ("VN", [2.8656, 2.1192, 1.9401], [3.0322, 2.0561, 1.6163]),
    ("VN_palik", [2.8656, 2.1192, 1.9401], [3.0322, 2.0561, 1.6163]),
    ("V_palik", [4.2776, 3.5129, 2.7611], [3.4913, 2.8895, 3.1115]),
    ("W", [4.3708, 3.3002, 2.9984], [3.5006, 2.6049, 2.2732]),
    ("a-C", [2.944, 2.2271, 1.9682], [0.88746, 0.7993, 0.81529]),
    ("d-C", [2.7087, 2.3188, 2.2289], [0.0, 0.0, 0.0]),
    ("d-C_palik", [2.7087, 2.3188, 2.2289], [0.0, 0.0, 0.0]),
    ("none", [0.0, 0.0, 0.0], [1.0, 1.0, 1.0]),
];

/// The complex index of a named conductor.
pub fn conductor(name: &str) -> Option<([f32; 3], [f32; 3])> {
    CONDUCTORS.iter().find(|c| c.0 == name).map(|c| (c.1, c.2))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bsdf::fresnel::metal;

    fn r0(eta: f32, k: f32) -> f32 {
        ((eta - 1.0).powi(2) + k * k) / ((eta + 1.0).powi(2) + k * k)
    }

    /// Against reflet's own metals (other datasets, sampled at 650/550/450 nm rather than integrated
    /// against the sRGB primaries): the normal-incidence reflectance agrees within what the datasets and
    /// the two reductions disagree by — most in blue, where gold's and silver's reflectance changes fastest
    /// with wavelength (measured: gold −0.070, silver −0.074, copper −0.028, aluminium −0.003) — and the
    /// colours are right.
    #[test]
    fn named_conductors_agree_with_independent_data() {
        for (mitsuba, reflet, tolerance) in
            [("Au", "gold", 0.08), ("Cu", "copper", 0.04), ("Ag", "silver", 0.08), ("Al", "aluminium", 0.03)]
        {
            let (eta, k) = conductor(mitsuba).unwrap();
            let m = metal(reflet).unwrap();
            for c in 0..3 {
                let (a, b) = (r0(eta[c], k[c]), r0(m.eta.to_array()[c], m.k.to_array()[c]));
                assert!((a - b).abs() < tolerance, "{mitsuba} channel {c}: {a} against {reflet}'s {b}");
            }
        }
        let (eta, k) = conductor("Au").unwrap();
        let gold: Vec<f32> = (0..3).map(|c| r0(eta[c], k[c])).collect();
        assert!(gold[0] > gold[1] && gold[1] > gold[2], "{gold:?}");
        assert_eq!(conductor("none"), Some(([0.0; 3], [1.0; 3])));
        assert!(conductor("unobtainium").is_none());
    }
}
