//! The content hash of a scene: a checkpoint stores it, and resuming a render against a scene whose hash
//! differs is refused, so a film is never continued with samples of another scene.
//!
//! The hash is 64-bit FNV-1a over an explicit encoding, version [`VERSION`]: a sequence of records, each
//! its tag, the length of its bytes (`u64`, little-endian) and the bytes, so that no two sequences of
//! records encode alike. The records, in this order:
//!
//! | tag | bytes |
//! | --- | --- |
//! | `reflet content hash` | [`VERSION`], `u32` |
//! | `description` | the canonical JSON of the scene's description, with the fields that do not change any sample cleared: `[info]`, `render.display`, `render.denoise` (how the film is developed, not what it holds), and `render.spp` and `render.seed` (a checkpoint stores those apart, so a mismatch gets its own message) |
//! | `files` | the hash (`u64`) of the mesh files' records, per file in the order first read: `file` (its name as the scene gives it, then its bytes), a `mesh` per mesh (its triangles' vertices and indices, normals and texture coordinates, [`Mesh::write_content`](crate::geometry::Mesh::write_content), which covers the buffers a glTF file names), an `embedded image` per image inside it, a `material` per material it brought (an MTL file's, a glTF file's: the name and the canonical JSON of its description) |
//! | `images` | the hash (`u64`) of the texture images' records, an `image` per image read: its name, then the file's bytes |
//! | `environment` | per environment image: its size and texels, `f32`s |
//!
//! A name in a record is preceded by its length (`u64`). //! Being a hash of parsed values and file bytes, it does not change when a scene file is reformatted,
//! commented, reordered, converted between TOML and JSON, or when a default is written out; any value
//! that changes the samples changes it (the tests change each in turn). A change to the encoding bumps
//! [`VERSION`].

use super::desc::{DisplayDesc, SceneDesc};

/// The version of the encoding; part of every hash.
pub const VERSION: u32 = 2;

/// The hash of a scene described by `desc` that reads no other file (see the module's documentation).
pub fn content_hash(desc: &SceneDesc) -> u64 {
    content_hasher(desc).finish()
}

/// The hasher of a scene described by `desc`, with its first two records written; the builder adds the
/// records of the files it reads.
pub fn content_hasher(desc: &SceneDesc) -> ContentHasher {
    let mut canonical = desc.clone();
    canonical.info = Default::default();
    canonical.render.display = DisplayDesc::Srgb;
    canonical.render.denoise = false;
    canonical.render.spp = 0;
    canonical.render.seed = 0;
    let mut hasher = ContentHasher::default();
    hasher.record("reflet content hash", &[&VERSION.to_le_bytes()]);
    hasher.record("description", &[&serde_json::to_vec(&canonical).expect("a description always serialises")]);
    hasher
}

/// 64-bit FNV-1a (Fowler, Noll & Vo): not cryptographic, but every input byte changes the result, which
/// is all a check against an accidentally changed scene needs.
#[derive(Clone, Copy, Debug)]
pub struct ContentHasher(u64);

impl Default for ContentHasher {
    fn default() -> Self {
        ContentHasher(0xcbf2_9ce4_8422_2325)
    }
}

impl ContentHasher {
    /// Folds in one record: `tag`, the total length of `parts` and their bytes.
    pub fn record(&mut self, tag: &str, parts: &[&[u8]]) {
        self.write(tag.as_bytes());
        let len: usize = parts.iter().map(|p| p.len()).sum();
        self.write(&(len as u64).to_le_bytes());
        for p in parts {
            self.write(p);
        }
    }

    /// Folds `bytes` in, as they are.
    pub fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// The hash so far.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use crate::scene::desc::SceneDesc;
    use crate::scene::load::parse;
    use crate::scene::{SceneFormat, build};
    use serde_json::Value;

    fn scene_file(name: &str) -> String {
        std::fs::read_to_string(format!("{}/../../scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"))).unwrap()
    }

    fn hash_of(json: &Value) -> Option<u64> {
        let desc: SceneDesc = serde_json::from_value(json.clone()).ok()?;
        build::build(&desc).ok().map(|(scene, _)| scene.content_hash)
    }

    /// Every leaf of `v` (numbers, booleans, strings), with its path.
    fn leaves(v: &Value, path: String, out: &mut Vec<String>) {
        match v {
            Value::Object(m) => m.iter().for_each(|(k, v)| leaves(v, format!("{path}/{k}"), out)),
            Value::Array(a) => a.iter().enumerate().for_each(|(i, v)| leaves(v, format!("{path}/{i}"), out)),
            _ => out.push(path),
        }
    }

    /// Other values a leaf may take, to be tried in turn until the scene builds with one.
    fn others(v: &Value) -> Vec<Value> {
        match v {
            Value::Bool(b) => vec![Value::Bool(!b)],
            Value::Number(n) if n.is_u64() => {
                let n = n.as_u64().unwrap();
                vec![(n + 1).into(), n.saturating_sub(1).into()]
            }
            Value::Number(n) => {
                let x = n.as_f64().unwrap();
                [x * 0.5 + 0.125, x * 0.9, x + 0.01, x - 0.01].into_iter().map(Value::from).collect()
            }
            Value::String(s) => vec![Value::from(format!("{s}x"))],
            _ => vec![],
        }
    }

    /// Changing any value of a scene's description that changes a sample changes its hash: every leaf
    /// of the seed's Figure 4c, the Cornell box, the furnace and the checkerboards, each changed in turn
    /// to a value the scene still builds with. The fields the hash leaves out by design (`[info]`,
    /// `render.spp`, `render.seed`, `render.display`, `render.denoise`) change nothing.
    #[test]
    fn every_value_changes_the_hash_but_the_ones_left_out() {
        let ignored = ["/info/", "/render/spp", "/render/seed", "/render/display", "/render/denoise"];
        for name in ["seed/fig4c-cook-torrance-metal1", "cornell", "furnace", "checker"] {
            let desc = parse(name, &scene_file(name), SceneFormat::Toml).unwrap();
            let mut json = serde_json::to_value(&desc).unwrap();
            // Every optional field written out, so that it is a leaf too.
            json["info"]["title"] = Value::from("a title");
            json["render"]["display"] = Value::from("linear");
            let base = hash_of(&json).unwrap();
            let mut paths = Vec::new();
            leaves(&json, String::new(), &mut paths);
            let (mut changed, mut untested) = (0, Vec::new());
            for path in &paths {
                let original = json.pointer(path).unwrap().clone();
                let hashes: Vec<u64> = others(&original)
                    .into_iter()
                    .filter(|other| *other != original)
                    .filter_map(|other| {
                        let mut edited = json.clone();
                        *edited.pointer_mut(path).unwrap() = other;
                        hash_of(&edited)
                    })
                    .collect();
                let Some(&hash) = hashes.first() else {
                    untested.push(path.clone());
                    continue;
                };
                if ignored.iter().any(|i| path.starts_with(i)) {
                    assert_eq!(hash, base, "{name}: {path} changed the hash");
                } else {
                    assert_ne!(hash, base, "{name}: {path} left the hash unchanged");
                    changed += 1;
                }
            }
            // What no other value builds with: a type tag, a material's name, a file name, a one-sided count.
            assert!(changed >= 3 * untested.len(), "{name}: {changed} values tested, not {untested:?}");
        }
    }

    /// Neither the format nor the layout of a scene file changes the hash: TOML and JSON, comments,
    /// reordered tables and keys, defaults written out.
    #[test]
    fn the_spelling_of_a_scene_does_not_change_the_hash() {
        let text = scene_file("cornell");
        let desc = parse("cornell", &text, SceneFormat::Toml).unwrap();
        let hash = |text: &str, format| {
            build::build(&parse("c", text, format).unwrap()).map(|(scene, _)| scene.content_hash).unwrap()
        };
        let base = hash(&text, SceneFormat::Toml);
        assert_eq!(hash(&serde_json::to_string_pretty(&desc).unwrap(), SceneFormat::Json), base);
        assert_eq!(hash(&toml::to_string(&desc).unwrap(), SceneFormat::Toml), base);
        let commented: String = text.lines().map(|l| format!("{l}\n# a comment\n")).collect();
        assert_eq!(hash(&commented, SceneFormat::Toml), base);
        // The tables in reverse order, the array tables (objects, lights) after them in theirs.
        let tables: Vec<&str> = text.split("\n[").collect();
        let (arrays, plain): (Vec<&&str>, Vec<&&str>) = tables[1..].iter().partition(|t| t.starts_with('['));
        let reordered = plain.iter().rev().chain(&arrays).map(|t| format!("\n[{t}")).collect::<String>();
        assert_eq!(hash(&format!("{}{reordered}", tables[0]), SceneFormat::Toml), base);
        let defaults = text.replacen("[render]\n", "[render]\nsampler = \"sobol\"\nbackground = [0, 0, 0]\n", 1);
        assert_eq!(hash(&defaults, SceneFormat::Toml), base);
        assert_eq!(super::VERSION, 2, "a changed encoding changes VERSION (and the checkpoint format)");
    }

    /// The files a scene reads are part of it: an OBJ file's MTL file, which the scene does not name.
    #[test]
    fn a_mesh_files_materials_change_the_hash() {
        let dir = std::env::temp_dir().join(format!("reflet-hash-mtl-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("tri.obj"), "mtllib tri.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl red\nf 1 2 3\n")
            .unwrap();
        let text = "[camera]\nposition = [0, 0, -3]\nlook_at = [0, 0, 0]\n\
                    [[objects]]\nshape = { type = \"mesh\", file = \"tri.obj\" }\n";
        let desc = parse("s.toml", text, SceneFormat::Toml).unwrap();
        let hash_with = |mtl: &str| {
            std::fs::write(dir.join("tri.mtl"), mtl).unwrap();
            build::build_in(&desc, &dir).unwrap().0.content_hash
        };
        let a = hash_with("newmtl red\nKd 0.8 0.1 0.1\n");
        assert_eq!(a, hash_with("newmtl red\nKd 0.8 0.1 0.1\n"));
        assert_ne!(a, hash_with("newmtl red\nKd 0.8 0.2 0.1\n"), "an edited MTL file left the hash unchanged");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
