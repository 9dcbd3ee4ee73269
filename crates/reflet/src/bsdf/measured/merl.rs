//! The MERL BRDF database's `.binary` format.
//!
//! Matusik, Pfister, Brand & McMillan 2003, "A Data-Driven Reflectance Model" (ACM TOG 22(3)), measured
//! 100 isotropic materials; the database's reference reader (`BRDFRead.cpp`, MERL 2005) defines the
//! file, which this reader follows (no code of it is used):
//!
//! * three little-endian `int32`: the dimensions 90 (θh), 90 (θd), 180 (φd);
//! * then 3 × 90 × 90 × 180 little-endian `f64`: the red block, the green block, the blue block, each
//!   in the order (θh index, θd index, φd index), φd fastest — the grid of [`super::table`];
//! * values are scaled per channel: red × 1/1500, green × 1.15/1500, blue × 1.66/1500 give sr⁻¹;
//! * a negative value marks a configuration that was not measured ("below the horizon").
//!
//! A file is therefore exactly [`FILE_BYTES`] = 12 + 3 · 1 458 000 · 8 = 34 992 012 bytes; anything
//! else is refused with the reason, as are NaN and infinite values (with the entry they are in).

use super::table::{ENTRIES, HalfDiffTable, PHI_D, THETA_D, THETA_H, theta_h_of};
use std::fmt;

/// The dimensions a MERL file declares.
pub const DIMENSIONS: [i32; 3] = [THETA_H as i32, THETA_D as i32, PHI_D as i32];
/// The size of the header: three `int32`.
pub const HEADER_BYTES: usize = 12;
/// The size of a MERL file, exactly.
pub const FILE_BYTES: usize = HEADER_BYTES + 3 * ENTRIES * 8;
/// The factors that turn each channel's stored values into sr⁻¹ (red, green, blue).
pub const SCALE: [f64; 3] = [1.0 / 1500.0, 1.15 / 1500.0, 1.66 / 1500.0];

/// Why a file is not a MERL BRDF, and where.
#[derive(Clone, Debug, PartialEq)]
pub struct MerlError {
    /// The byte offset of the problem in the file, if it is at one place.
    pub offset: Option<usize>,
    /// What is wrong.
    pub message: String,
    /// What to do.
    pub help: String,
}

impl MerlError {
    /// The place and the message, without the help.
    pub fn to_string_without_help(&self) -> String {
        match self.offset {
            Some(o) => format!("byte {o}: {}", self.message),
            None => self.message.clone(),
        }
    }
}

impl fmt::Display for MerlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.offset {
            Some(o) => write!(f, "byte {o}: {} (help: {})", self.message, self.help),
            None => write!(f, "{} (help: {})", self.message, self.help),
        }
    }
}

fn error(offset: Option<usize>, message: String, help: &str) -> MerlError {
    MerlError { offset, message, help: help.to_owned() }
}

const NOT_MERL: &str = "give a file of the MERL BRDF database (.binary), or one written in its layout";

/// Reads a MERL `.binary` file's bytes into a table.
pub fn parse(bytes: &[u8]) -> Result<HalfDiffTable, MerlError> {
    if bytes.len() < HEADER_BYTES {
        return Err(error(
            None,
            format!("{} bytes: too short for the 12-byte header of a MERL file", bytes.len()),
            NOT_MERL,
        ));
    }
    let dims: Vec<i32> =
        bytes[..HEADER_BYTES].chunks_exact(4).map(|c| i32::from_le_bytes(c.try_into().unwrap())).collect();
    if dims != DIMENSIONS {
        return Err(error(
            Some(0),
            format!("the header declares dimensions {dims:?}; a MERL file declares {DIMENSIONS:?} (θh, θd, φd)"),
            NOT_MERL,
        ));
    }
    if bytes.len() != FILE_BYTES {
        let what = if bytes.len() < FILE_BYTES { "truncated" } else { "too long" };
        return Err(error(
            None,
            format!("{what}: {} bytes, where a MERL file of {DIMENSIONS:?} has exactly {FILE_BYTES}", bytes.len()),
            if bytes.len() < FILE_BYTES {
                "the file was cut short (an interrupted download or copy?): fetch it again"
            } else {
                "the file has bytes after the three channels: it is not a MERL .binary file, or it is damaged"
            },
        ));
    }
    let mut values = vec![[0.0f32; 3]; ENTRIES];
    for (c, scale) in SCALE.iter().enumerate() {
        let start = HEADER_BYTES + c * ENTRIES * 8;
        for (n, chunk) in bytes[start..start + ENTRIES * 8].chunks_exact(8).enumerate() {
            let v = f64::from_le_bytes(chunk.try_into().unwrap());
            if !v.is_finite() {
                let (i, j, k) = (n / (THETA_D * PHI_D), (n / PHI_D) % THETA_D, n % PHI_D);
                return Err(error(
                    Some(start + n * 8),
                    format!(
                        "the {} value of entry (θh {i}, θd {j}, φd {k}) — θh = {:.3}°, θd = {j}°, φd = {k}° — is {v}",
                        ["red", "green", "blue"][c],
                        theta_h_of(i as f32).to_degrees(),
                    ),
                    "a MERL file holds finite numbers, negative where there is no data: the file is damaged",
                ));
            }
            // Negative: no data (kept negative, whatever the scale).
            values[n][c] = if v < 0.0 { -1.0 } else { (v * scale) as f32 };
        }
    }
    let table = HalfDiffTable::new(values);
    if table.entries_with_data() == 0 {
        return Err(error(None, "every entry is negative: the file holds no data".into(), NOT_MERL));
    }
    Ok(table)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A file whose red channel holds `value` everywhere (green and blue 0), with `patch` applied.
    fn file(value: f64, patch: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
        let mut b = Vec::with_capacity(FILE_BYTES);
        for d in [90i32, 90, 180] {
            b.extend_from_slice(&d.to_le_bytes());
        }
        for c in 0..3 {
            let v = if c == 0 { value } else { 0.0 };
            for _ in 0..ENTRIES {
                b.extend_from_slice(&v.to_le_bytes());
            }
        }
        patch(&mut b);
        b
    }

    #[test]
    fn the_size_is_exact() {
        assert_eq!(FILE_BYTES, 34_992_012);
        let t = parse(&file(1500.0, |_| {})).unwrap();
        assert_eq!(t.entry(3, 4, 5), Some(glam::Vec3::new(1.0, 0.0, 0.0)));
    }

    #[test]
    fn bad_files_are_refused_with_the_reason() {
        let e = parse(&file(1.0, |b| b.truncate(FILE_BYTES - 8))).unwrap_err();
        assert!(e.message.starts_with("truncated: 34992004 bytes"), "{e}");
        let e = parse(&file(1.0, |b| b.push(0))).unwrap_err();
        assert!(e.message.starts_with("too long"), "{e}");
        let e = parse(&file(1.0, |b| b[8..12].copy_from_slice(&360i32.to_le_bytes()))).unwrap_err();
        assert!(e.message.contains("[90, 90, 360]") && e.offset == Some(0), "{e}");
        let e = parse(&[0u8; 5]).unwrap_err();
        assert!(e.message.contains("too short"), "{e}");
        // A NaN in the green block, entry (θh 1, θd 2, φd 3).
        let n = (THETA_D + 2) * PHI_D + 3;
        let at = HEADER_BYTES + (ENTRIES + n) * 8;
        let e = parse(&file(1.0, |b| b[at..at + 8].copy_from_slice(&f64::NAN.to_le_bytes()))).unwrap_err();
        assert_eq!(e.offset, Some(at));
        assert!(e.message.contains("green value of entry (θh 1, θd 2, φd 3)"), "{e}");
        let e = parse(&file(-1.0, |_| {})).unwrap_err();
        assert!(e.message.contains("no data"), "{e}");
    }
}
