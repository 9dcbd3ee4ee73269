//! Resource limits: the memory a render will need, estimated before anything large is allocated, and
//! the memory the machine has available.
//!
//! The estimate is a list of named items, so that a refusal can say where the memory goes. The film and
//! the pass buffer are known from the image size; developing the image, the scene's own arrays, its
//! textures' texels, and (later) meshes and BVHs add their items through [`MemoryEstimate::add`]: a
//! loader should add what it will allocate, from the counts in a file's header or its size, *before*
//! allocating it.

use crate::scene::Scene;
use crate::settings::RenderSettings;
use std::fmt;

/// Bytes per pixel of the film (three `f64` sums).
pub const FILM_BYTES_PER_PIXEL: u64 = 24;
/// Bytes per pixel of the buffer a pass is rendered into before it is added to the film.
pub const PASS_BYTES_PER_PIXEL: u64 = 24;
/// Bytes per pixel, at most, of developing and encoding the image (a linear `f32` copy, the 8-bit or
/// float buffer handed to the encoder, and the encoder's own).
pub const DEVELOP_BYTES_PER_PIXEL: u64 = 48;

/// Memory a render will need, item by item.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct MemoryEstimate {
    /// `(what, bytes)`.
    pub items: Vec<(String, u64)>,
}

impl MemoryEstimate {
    /// The estimate for rendering `scene` with `settings`: its film, pass buffer, image development and
    /// scene data.
    pub fn for_render(scene: &Scene, settings: &RenderSettings) -> Self {
        let pixels = u64::from(settings.width) * u64::from(settings.height);
        let mut e = MemoryEstimate::default();
        e.add("film", pixels * FILM_BYTES_PER_PIXEL);
        e.add("pass buffer", pixels * PASS_BYTES_PER_PIXEL);
        e.add("image development", pixels * DEVELOP_BYTES_PER_PIXEL);
        e.add("scene", scene_bytes(scene));
        e.add("environment maps", environment_bytes(scene));
        e.add("textures", texture_bytes(scene));
        e
    }

    /// Adds an item.
    pub fn add(&mut self, what: impl Into<String>, bytes: u64) {
        self.items.push((what.into(), bytes));
    }

    /// The sum of the items.
    pub fn total(&self) -> u64 {
        self.items.iter().map(|(_, b)| b).sum()
    }

    /// Refuses the render when its total exceeds `available` bytes.
    pub fn check(&self, available: u64, source: &str) -> Result<(), MemoryError> {
        if self.total() > available {
            return Err(MemoryError { estimate: self.clone(), available, limited_by: source.to_owned() });
        }
        Ok(())
    }
}

/// The scene's arrays (objects, materials, lights); meshes, BVHs and textures will add theirs.
fn scene_bytes(scene: &Scene) -> u64 {
    use std::mem::size_of_val;
    (size_of_val(scene.objects.as_slice())
        + size_of_val(scene.materials.as_slice())
        + size_of_val(scene.lights.as_slice())) as u64
}

/// Environment images: their texels (three `f32`) and the sampling distribution built over them (about
/// two `f32` per texel).
fn environment_bytes(scene: &Scene) -> u64 {
    use crate::light::{EnvironmentLight, EnvironmentMap, Light};
    scene
        .lights
        .iter()
        .map(|l| match l {
            Light::Environment(EnvironmentLight { map: EnvironmentMap::Image(image), .. }) => {
                let (w, h) = image.size();
                (w * h) as u64 * (12 + 8)
            }
            _ => 0,
        })
        .sum()
}

/// The texels of every image the materials read, each image once however many textures share it.
fn texture_bytes(scene: &Scene) -> u64 {
    let mut seen = std::collections::HashSet::new();
    scene
        .materials
        .iter()
        .flat_map(|m| m.images())
        .filter(|image| seen.insert(image.address))
        .map(|image| image.bytes as u64)
        .sum()
}

/// A render that would not fit in memory.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub struct MemoryError {
    /// What the render needs.
    pub estimate: MemoryEstimate,
    /// What there is.
    pub available: u64,
    /// Where `available` comes from, e.g. "MemAvailable in /proc/meminfo".
    pub limited_by: String,
}

impl fmt::Display for MemoryError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        let items: Vec<String> = self
            .estimate
            .items
            .iter()
            .filter(|(_, b)| *b > 0)
            .map(|(w, b)| format!("{w} {}", human_bytes(*b)))
            .collect();
        write!(
            f,
            "the render needs about {} ({}), more than the {} available ({})",
            human_bytes(self.estimate.total()),
            items.join(", "),
            human_bytes(self.available),
            self.limited_by
        )
    }
}

/// Bytes in binary units with three significant digits: `1.50 GiB`, `640 KiB`, `12 B`.
pub fn human_bytes(bytes: u64) -> String {
    const UNITS: [&str; 6] = ["B", "KiB", "MiB", "GiB", "TiB", "PiB"];
    let mut v = bytes as f64;
    let mut unit = 0;
    while v >= 1024.0 && unit + 1 < UNITS.len() {
        v /= 1024.0;
        unit += 1;
    }
    match unit {
        0 => format!("{bytes} B"),
        _ if v < 10.0 => format!("{v:.2} {}", UNITS[unit]),
        _ if v < 100.0 => format!("{v:.1} {}", UNITS[unit]),
        _ => format!("{v:.0} {}", UNITS[unit]),
    }
}

/// The memory the machine can give a new allocation without swapping: `MemAvailable` of
/// `/proc/meminfo` on Linux; `None` where it cannot be known (then no limit is applied).
pub fn available_memory() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    parse_meminfo(&text)
}

/// `MemAvailable` in bytes from the text of `/proc/meminfo`.
pub fn parse_meminfo(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let mut words = line.split_whitespace().skip(1);
    let value: u64 = words.next()?.parse().ok()?;
    match words.next() {
        Some("kB") => value.checked_mul(1024),
        None => Some(value),
        Some(_) => None,
    }
}

/// A size such as `512MiB`, `2GiB`, `1.5G`, `800MB` or `1000000` (bytes): binary (KiB, MiB, GiB, TiB,
/// and K, M, G, T) or decimal (kB, MB, GB, TB) units, case-insensitive.
pub fn parse_bytes(text: &str) -> Option<u64> {
    let t = text.trim();
    let split = t.find(|c: char| !(c.is_ascii_digit() || c == '.')).unwrap_or(t.len());
    let (number, unit) = t.split_at(split);
    let number: f64 = number.parse().ok()?;
    let scale: f64 = match unit.trim().to_ascii_lowercase().as_str() {
        "" | "b" => 1.0,
        "k" | "kib" => 1024.0,
        "m" | "mib" => 1024f64.powi(2),
        "g" | "gib" => 1024f64.powi(3),
        "t" | "tib" => 1024f64.powi(4),
        "kb" => 1e3,
        "mb" => 1e6,
        "gb" => 1e9,
        "tb" => 1e12,
        _ => return None,
    };
    let bytes = number * scale;
    (bytes.is_finite() && bytes < u64::MAX as f64).then_some(bytes as u64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Overrides, SceneFormat, load_str};

    #[test]
    fn meminfo_and_sizes_parse() {
        let text = "MemTotal:       24000000 kB\nMemFree:  100 kB\nMemAvailable:   20000000 kB\n";
        assert_eq!(parse_meminfo(text), Some(20_000_000 * 1024));
        assert_eq!(parse_meminfo("MemTotal: 1 kB\n"), None);
        assert_eq!(parse_bytes("512MiB"), Some(512 << 20));
        assert_eq!(parse_bytes("1.5G"), Some(3 << 29));
        assert_eq!(parse_bytes("800 MB"), Some(800_000_000));
        assert_eq!(parse_bytes("1000"), Some(1000));
        for bad in ["", "lots", "-1G", "1 parsec", "1e400"] {
            assert_eq!(parse_bytes(bad), None, "{bad}");
        }
        assert_eq!(human_bytes(12), "12 B");
        assert_eq!(human_bytes(3 << 29), "1.50 GiB");
        assert_eq!(human_bytes(640 << 10), "640 KiB");
    }

    #[test]
    fn the_estimate_counts_the_film_and_refuses_beyond_the_limit() {
        let text = "[render]\nwidth = 1000\nheight = 1000\n[camera]\nposition = [0, 0, 0]\nlook_at = [0, 0, 1]\n";
        let (scene, settings) = load_str("t.toml", text, SceneFormat::Toml, &Overrides::default()).unwrap();
        let e = MemoryEstimate::for_render(&scene, &settings);
        assert_eq!(e.items[0], ("film".to_owned(), 24_000_000));
        assert!(e.total() >= 96_000_000);
        e.check(1 << 30, "test").unwrap();
        let refused = e.check(50 << 20, "--max-memory").unwrap_err().to_string();
        assert!(refused.starts_with("the render needs about 91.6 MiB (film 22.9 MiB"), "{refused}");
        assert!(refused.ends_with("more than the 50.0 MiB available (--max-memory)"), "{refused}");
    }
}
