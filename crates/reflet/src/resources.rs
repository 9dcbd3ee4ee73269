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
        e.add("meshes and BVHs", scene.geometry_stats.bytes as u64);
        e.add("measured materials", measured_bytes(scene));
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

/// The tables of the measured materials (already allocated when the scene was built), each once.
fn measured_bytes(scene: &Scene) -> u64 {
    let mut seen = std::collections::HashSet::new();
    scene
        .materials
        .iter()
        .filter_map(|m| match &m.bsdf {
            crate::bsdf::Bsdf::Measured(b) if seen.insert(b.id()) => Some(b.stats().bytes as u64),
            _ => None,
        })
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

/// The memory this process can still allocate, and what limits it: the least of the machine's
/// available memory ([`available_memory`]), the address-space and data limits of the process
/// (`ulimit -v`, `ulimit -d`, less what it already maps) and its control group's `memory.max` (less
/// `memory.current`), on Linux. `None` where none of them can be known.
pub fn process_memory_limit() -> Option<(u64, &'static str)> {
    let mut limits: Vec<(u64, &'static str)> = Vec::new();
    if let Some(m) = available_memory() {
        limits.push((m, "MemAvailable in /proc/meminfo"));
    }
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let kib = |key: &str| -> Option<u64> {
        let line = status.lines().find(|l| l.starts_with(key))?;
        line.split_whitespace().nth(1)?.parse::<u64>().ok()?.checked_mul(1024)
    };
    if let Ok(text) = std::fs::read_to_string("/proc/self/limits") {
        let soft = |name: &str| -> Option<u64> {
            let line = text.lines().find(|l| l.starts_with(name))?;
            line[name.len()..].split_whitespace().next()?.parse().ok()
        };
        if let (Some(limit), Some(used)) = (soft("Max address space"), kib("VmSize:")) {
            limits.push((limit.saturating_sub(used), "the address-space limit (ulimit -v)"));
        }
        if let (Some(limit), Some(used)) = (soft("Max data size"), kib("VmData:")) {
            limits.push((limit.saturating_sub(used), "the data-size limit (ulimit -d)"));
        }
    }
    if let Some(left) = cgroup_memory_left() {
        limits.push((left, "the control group's memory.max"));
    }
    limits.into_iter().min_by_key(|&(m, _)| m)
}

/// `memory.max − memory.current` of this process's cgroup (v2), where it has a limit.
fn cgroup_memory_left() -> Option<u64> {
    let cgroup = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let path = cgroup.lines().find_map(|l| l.strip_prefix("0::"))?.trim();
    let dir = std::path::Path::new("/sys/fs/cgroup").join(path.trim_start_matches('/'));
    let read = |name: &str| std::fs::read_to_string(dir.join(name)).ok();
    let max: u64 = read("memory.max")?.trim().parse().ok()?;
    let current: u64 = read("memory.current")?.trim().parse().ok()?;
    Some(max.saturating_sub(current))
}

/// Memory that loading may still take: reads of files and decoded images reserve their bytes here
/// *before* allocating them, so that a file too large, or an image whose header announces more
/// texels than fit (a decompression bomb), is refused with the figure rather than aborting the
/// process. Shared between threads.
#[derive(Debug, Default)]
pub struct MemoryBudget {
    /// The limit in bytes and where it comes from ("--max-memory"); `None`: unlimited.
    limit: Option<(u64, String)>,
    used: std::sync::atomic::AtomicU64,
}

impl MemoryBudget {
    /// No limit (every reservation succeeds; the amounts are still counted).
    pub fn unlimited() -> Self {
        MemoryBudget::default()
    }

    /// At most `limit` bytes, `source` saying where the limit comes from.
    pub fn new(limit: u64, source: impl Into<String>) -> Self {
        MemoryBudget { limit: Some((limit, source.into())), used: Default::default() }
    }

    /// The budget of this process: the least of `max` (`--max-memory`, if given) and
    /// [`process_memory_limit`].
    pub fn for_process(max: Option<u64>) -> Self {
        let flag = max.map(|m| (m, "--max-memory"));
        match (process_memory_limit(), flag) {
            (Some(a), Some(b)) => {
                let (m, s) = if b.0 <= a.0 { b } else { a };
                MemoryBudget::new(m, s)
            }
            (a, b) => a.or(b).map_or_else(MemoryBudget::unlimited, |(m, s)| MemoryBudget::new(m, s)),
        }
    }

    /// Takes `bytes` for `what` ("texture a.png: 4096 × 4096 texels"), or refuses if they do not fit.
    pub fn reserve(&self, what: &str, bytes: u64) -> Result<(), BudgetError> {
        use std::sync::atomic::Ordering;
        let Some((limit, source)) = &self.limit else {
            self.used.fetch_add(bytes, Ordering::Relaxed);
            return Ok(());
        };
        let mut used = self.used.load(Ordering::Relaxed);
        loop {
            let total = used.saturating_add(bytes);
            if total > *limit {
                return Err(BudgetError {
                    what: what.to_owned(),
                    bytes,
                    used,
                    limit: *limit,
                    limited_by: source.clone(),
                });
            }
            match self.used.compare_exchange_weak(used, total, Ordering::Relaxed, Ordering::Relaxed) {
                Ok(_) => return Ok(()),
                Err(now) => used = now,
            }
        }
    }

    /// Bytes reserved so far.
    pub fn used(&self) -> u64 {
        self.used.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// The limit and its source, if any.
    pub fn limit(&self) -> Option<(u64, &str)> {
        self.limit.as_ref().map(|(m, s)| (*m, s.as_str()))
    }
}

/// A reservation that does not fit in a [`MemoryBudget`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "{what} needs about {}, but only {} of the {} allowed ({limited_by}) are left",
    human_bytes(*bytes),
    human_bytes(limit.saturating_sub(*used)),
    human_bytes(*limit)
)]
pub struct BudgetError {
    /// What asked.
    pub what: String,
    /// How much it asked for.
    pub bytes: u64,
    /// How much was taken before.
    pub used: u64,
    /// The limit.
    pub limit: u64,
    /// Where the limit comes from.
    pub limited_by: String,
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
