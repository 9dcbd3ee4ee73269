//! The scene file being edited, as a document that keeps its text: TOML through `toml_edit` (comments,
//! order and layout survive every edit, and an edited value keeps the comment beside it), or JSON
//! (written back pretty-printed, keys in alphabetical order: a JSON file has no comments to keep).
//!
//! Values are addressed by keys that name the file's own fields, as the Python API's parameters do:
//! `materials.gold.roughness`, `lights[0].intensity`, `camera.position`, `objects[1].shape.radius`.

use serde_json::Value as Json;
use std::fmt;
use toml_edit::{Array, ArrayOfTables, DocumentMut, InlineTable, Item, TableLike, Value};

/// One step of a key: a table's key or an array's index.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Segment {
    /// A key of a table.
    Key(String),
    /// An element of an array.
    Index(usize),
}

/// A path to a value in the document.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Key(pub Vec<Segment>);

impl Key {
    /// Parses `materials.gold.roughness` or `lights[0].intensity`. Table keys holding dots or brackets
    /// cannot be written this way: give the segments as a JSON array instead ([`Key::from_json`]).
    pub fn parse(text: &str) -> Result<Key, String> {
        let mut segments = Vec::new();
        for part in text.split('.') {
            let (name, mut rest) = match part.find('[') {
                Some(i) => (&part[..i], &part[i..]),
                None => (part, ""),
            };
            if name.is_empty() && (segments.is_empty() || rest.is_empty()) {
                return Err(format!("`{text}`: an empty key segment"));
            }
            if !name.is_empty() {
                segments.push(Segment::Key(name.to_owned()));
            }
            while !rest.is_empty() {
                let close = rest.find(']').ok_or_else(|| format!("`{text}`: a `[` without its `]`"))?;
                let index =
                    rest[1..close].parse().map_err(|_| format!("`{text}`: `{}` is not an index", &rest[1..close]))?;
                segments.push(Segment::Index(index));
                rest = &rest[close + 1..];
                if !rest.is_empty() && !rest.starts_with('[') {
                    return Err(format!("`{text}`: expected `.` or `[` after `]`"));
                }
            }
        }
        if segments.len() > 16 {
            return Err(format!("`{text}`: too deep"));
        }
        Ok(Key(segments))
    }

    /// A key given as a string, or as an array of strings (table keys) and numbers (indices).
    pub fn from_json(v: &Json) -> Result<Key, String> {
        match v {
            Json::String(s) => Key::parse(s),
            Json::Array(parts) if !parts.is_empty() && parts.len() <= 16 => parts
                .iter()
                .map(|p| match p {
                    Json::String(s) => Ok(Segment::Key(s.clone())),
                    Json::Number(n) => {
                        n.as_u64().map(|i| Segment::Index(i as usize)).ok_or_else(|| format!("{n} is not an index"))
                    }
                    other => Err(format!("{other} is not a key segment")),
                })
                .collect::<Result<_, _>>()
                .map(Key),
            _ => Err("a key is a string such as \"materials.gold.roughness\" or an array of its segments".into()),
        }
    }

    /// The last segment's name, if it is a table key.
    pub fn last_name(&self) -> Option<&str> {
        match self.0.last() {
            Some(Segment::Key(k)) => Some(k),
            _ => None,
        }
    }

    /// The key of the table holding this value.
    pub fn parent(&self) -> Key {
        Key(self.0[..self.0.len().saturating_sub(1)].to_vec())
    }
}

impl fmt::Display for Key {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        for (i, s) in self.0.iter().enumerate() {
            match s {
                Segment::Key(k) if i == 0 => write!(f, "{k}")?,
                Segment::Key(k) => write!(f, ".{k}")?,
                Segment::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

/// The text of a scene file, editable value by value.
#[derive(Clone, Debug)]
pub enum Document {
    /// A TOML file, its formatting kept.
    Toml(DocumentMut),
    /// A JSON file.
    Json(Json),
}

impl Document {
    /// Parses `text`; the error is only the syntax's (the scene loader gives the located message).
    pub fn parse(text: &str, json: bool) -> Result<Document, String> {
        if json {
            serde_json::from_str(text).map(Document::Json).map_err(|e| e.to_string())
        } else {
            text.parse::<DocumentMut>().map(Document::Toml).map_err(|e| e.to_string())
        }
    }

    /// The file's text.
    pub fn text(&self) -> String {
        match self {
            Document::Toml(d) => d.to_string(),
            Document::Json(v) => serde_json::to_string_pretty(v).unwrap_or_default() + "\n",
        }
    }

    /// Whether the document is JSON.
    pub fn is_json(&self) -> bool {
        matches!(self, Document::Json(_))
    }

    /// Sets the value at `key` to `value` (`null` removes it), creating the last table key if absent;
    /// the tables and arrays on the way must exist.
    pub fn set(&mut self, key: &Key, value: &Json) -> Result<(), String> {
        let (last, parents) = key.0.split_last().ok_or("an empty key")?;
        let missing = |depth: usize| format!("{}: no such table or array", Key(key.0[..=depth].to_vec()));
        match self {
            Document::Toml(doc) => {
                let mut at = Cursor::Table(doc.as_table_mut());
                for (depth, s) in parents.iter().enumerate() {
                    at = at.step(s).ok_or_else(|| missing(depth))?;
                }
                at.set(last, value).map_err(|e| format!("{key}: {e}"))
            }
            Document::Json(root) => {
                let mut v = root;
                for (depth, s) in parents.iter().enumerate() {
                    let next = match s {
                        Segment::Key(k) => v.get_mut(k.as_str()),
                        Segment::Index(i) => v.get_mut(*i),
                    };
                    v = next.ok_or_else(|| missing(depth))?;
                }
                match (last, v) {
                    (Segment::Key(k), Json::Object(map)) if value.is_null() => {
                        map.remove(k);
                        Ok(())
                    }
                    (Segment::Key(k), Json::Object(map)) => {
                        map.insert(k.clone(), value.clone());
                        Ok(())
                    }
                    (Segment::Index(i), Json::Array(a)) if *i < a.len() && !value.is_null() => {
                        a[*i] = value.clone();
                        Ok(())
                    }
                    _ => Err(format!("{key}: no such value")),
                }
            }
        }
    }

    /// The number, string or boolean at `key`, if there is one.
    pub fn get_scalar(&mut self, key: &Key) -> Option<Json> {
        let (last, parents) = key.0.split_last()?;
        match self {
            Document::Toml(doc) => {
                let mut at = Cursor::Table(doc.as_table_mut());
                for s in parents {
                    at = at.step(s)?;
                }
                let value = match (at, last) {
                    (Cursor::Table(t), Segment::Key(k)) => t.get(k)?.as_value()?.clone(),
                    (Cursor::Array(a), Segment::Index(i)) => a.get(*i)?.clone(),
                    _ => return None,
                };
                match value {
                    Value::String(s) => Some(Json::from(s.value().as_str())),
                    Value::Integer(i) => Some(Json::from(*i.value())),
                    Value::Float(f) => serde_json::Number::from_f64(*f.value()).map(Json::Number),
                    Value::Boolean(b) => Some(Json::from(*b.value())),
                    _ => None,
                }
            }
            Document::Json(root) => {
                let mut v: &Json = root;
                for s in &key.0 {
                    v = match s {
                        Segment::Key(k) => v.get(k.as_str())?,
                        Segment::Index(i) => v.get(*i)?,
                    };
                }
                (v.is_string() || v.is_number() || v.is_boolean()).then(|| v.clone())
            }
        }
    }

    /// The keys of the table at `key` (none if there is no table there).
    pub fn keys(&mut self, key: &Key) -> Vec<String> {
        match self {
            Document::Toml(doc) => {
                let mut at = Cursor::Table(doc.as_table_mut());
                for s in &key.0 {
                    match at.step(s) {
                        Some(next) => at = next,
                        None => return Vec::new(),
                    }
                }
                match at {
                    Cursor::Table(t) => t.iter().map(|(k, _)| k.to_owned()).collect(),
                    _ => Vec::new(),
                }
            }
            Document::Json(root) => {
                let mut v: &Json = root;
                for s in &key.0 {
                    let next = match s {
                        Segment::Key(k) => v.get(k.as_str()),
                        Segment::Index(i) => v.get(*i),
                    };
                    match next {
                        Some(n) => v = n,
                        None => return Vec::new(),
                    }
                }
                v.as_object().map(|m| m.keys().cloned().collect()).unwrap_or_default()
            }
        }
    }
}

/// A place in a TOML document that holds values: a table (standard or inline), an array, or an array
/// of tables.
enum Cursor<'a> {
    Table(&'a mut dyn TableLike),
    Array(&'a mut Array),
    Tables(&'a mut ArrayOfTables),
}

impl<'a> Cursor<'a> {
    fn of_item(item: &'a mut Item) -> Option<Cursor<'a>> {
        match item {
            Item::ArrayOfTables(a) => Some(Cursor::Tables(a)),
            Item::Value(Value::Array(a)) => Some(Cursor::Array(a)),
            other => other.as_table_like_mut().map(Cursor::Table),
        }
    }

    fn of_value(value: &'a mut Value) -> Option<Cursor<'a>> {
        match value {
            Value::Array(a) => Some(Cursor::Array(a)),
            Value::InlineTable(t) => Some(Cursor::Table(t)),
            _ => None,
        }
    }

    /// One step down.
    fn step(self, s: &Segment) -> Option<Cursor<'a>> {
        match (self, s) {
            (Cursor::Table(t), Segment::Key(k)) => t.get_mut(k).and_then(Cursor::of_item),
            (Cursor::Tables(a), Segment::Index(i)) => a.get_mut(*i).map(|t| Cursor::Table(t as &mut dyn TableLike)),
            (Cursor::Array(a), Segment::Index(i)) => a.get_mut(*i).and_then(Cursor::of_value),
            _ => None,
        }
    }

    /// Sets (or with `null` removes) the value at `s` here, keeping the decoration (spacing, the comment
    /// after it) of the value it replaces.
    fn set(self, s: &Segment, value: &Json) -> Result<(), String> {
        match (self, s) {
            (Cursor::Table(t), Segment::Key(k)) => {
                if value.is_null() {
                    t.remove(k);
                    return Ok(());
                }
                let new = toml_value(value, 0)?;
                match t.get_mut(k) {
                    Some(Item::Value(old)) => replace_keeping_decor(old, new),
                    Some(other) => *other = Item::Value(new),
                    None => {
                        t.insert(k, Item::Value(new));
                    }
                }
                Ok(())
            }
            (Cursor::Array(a), Segment::Index(i)) if !value.is_null() => {
                let new = toml_value(value, 0)?;
                let old = a.get_mut(*i).ok_or("no such element")?;
                replace_keeping_decor(old, new);
                Ok(())
            }
            _ => Err("no such value".into()),
        }
    }
}

fn replace_keeping_decor(old: &mut Value, mut new: Value) {
    *new.decor_mut() = old.decor().clone();
    *old = new;
}

/// The TOML form of a JSON value (objects as inline tables); `null` has none.
fn toml_value(v: &Json, depth: usize) -> Result<Value, String> {
    if depth > 8 {
        return Err("the value is nested too deeply".into());
    }
    Ok(match v {
        Json::Null => return Err("null is not a value (it removes a key, and only there)".into()),
        Json::Bool(b) => Value::from(*b),
        Json::Number(n) => match (n.as_i64(), n.as_f64()) {
            (Some(i), _) => Value::from(i),
            (None, Some(f)) if f.is_finite() => Value::from(f),
            _ => return Err(format!("{n} is not a number TOML can hold")),
        },
        Json::String(s) => Value::from(s.as_str()),
        Json::Array(items) => {
            let mut a = Array::new();
            for x in items {
                a.push(toml_value(x, depth + 1)?);
            }
            a.fmt();
            Value::Array(a)
        }
        Json::Object(map) => {
            let mut t = InlineTable::new();
            for (k, x) in map {
                t.insert(k, toml_value(x, depth + 1)?);
            }
            t.fmt();
            Value::InlineTable(t)
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    const TEXT: &str = "# a scene\n[materials.gold]\ntype = \"cook-torrance\"\nroughness = 0.3   # sigma\n\n[[lights]]\ntype = \"point\"\nintensity = [60, 60, 60]  # W/sr\n\n[[objects]]\nshape = { type = \"sphere\", radius = 1 }\n";

    #[test]
    fn keys_parse() {
        let k = Key::parse("lights[0].intensity").unwrap();
        assert_eq!(k.0, vec![Segment::Key("lights".into()), Segment::Index(0), Segment::Key("intensity".into())]);
        assert_eq!(k.to_string(), "lights[0].intensity");
        assert_eq!(Key::parse("a[1][2]").unwrap().0.len(), 3);
        for bad in ["", "a..b", "a[x]", "a[1", "a[1]b", ".a"] {
            assert!(Key::parse(bad).is_err(), "{bad}");
        }
        let k = Key::from_json(&json!(["materials", "a.b", "roughness"])).unwrap();
        assert_eq!(k.0[1], Segment::Key("a.b".into()));
    }

    /// An edit changes the value and nothing else: comments, spacing and order stay.
    #[test]
    fn toml_edits_keep_the_layout() {
        let mut d = Document::parse(TEXT, false).unwrap();
        d.set(&Key::parse("materials.gold.roughness").unwrap(), &json!(0.5)).unwrap();
        d.set(&Key::parse("lights[0].intensity").unwrap(), &json!([10, 20, 30.5])).unwrap();
        d.set(&Key::parse("objects[0].shape.radius").unwrap(), &json!(2)).unwrap();
        d.set(&Key::parse("materials.gold.metalness").unwrap(), &json!(1)).unwrap();
        let want = TEXT
            .replace("roughness = 0.3   # sigma", "roughness = 0.5   # sigma\nmetalness = 1")
            .replace("[60, 60, 60]  # W/sr", "[10, 20, 30.5]  # W/sr")
            .replace("radius = 1 }", "radius = 2 }");
        assert_eq!(d.text(), want);
        d.set(&Key::parse("materials.gold.metalness").unwrap(), &Json::Null).unwrap();
        assert!(!d.text().contains("metalness"));
        assert_eq!(d.keys(&Key::parse("materials.gold").unwrap()), ["type", "roughness"]);
        assert!(d.set(&Key::parse("materials.silver.roughness").unwrap(), &json!(1)).is_err());
        assert!(d.set(&Key::parse("lights[3].intensity").unwrap(), &json!(1)).is_err());
    }

    #[test]
    fn json_edits() {
        let mut d =
            Document::parse(r#"{"materials": {"m": {"type": "lambert"}}, "lights": [{"type": "point"}]}"#, true)
                .unwrap();
        d.set(&Key::parse("materials.m.reflectance").unwrap(), &json!(0.2)).unwrap();
        d.set(&Key::parse("lights[0].intensity").unwrap(), &json!(5)).unwrap();
        let v: Json = serde_json::from_str(&d.text()).unwrap();
        assert_eq!(v["materials"]["m"]["reflectance"], json!(0.2));
        assert_eq!(v["lights"][0]["intensity"], json!(5));
        assert_eq!(d.keys(&Key::parse("materials.m").unwrap()), ["reflectance", "type"]);
    }
}
