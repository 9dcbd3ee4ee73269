//! Errors in scene files, located to the file, line and column where the input allows.

use std::fmt;

/// One step of a path into the scene description: a table key or an array index.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PathSegment {
    /// A key of a table.
    Key(String),
    /// An element of an array.
    Index(usize),
}

/// Where in the description a value sits, e.g. `objects[1].shape.radius`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FieldPath(pub Vec<PathSegment>);

impl FieldPath {
    /// The path of a top-level key.
    pub fn key(key: &str) -> Self {
        FieldPath(vec![PathSegment::Key(key.to_owned())])
    }

    /// This path extended by a key.
    pub fn at(&self, key: &str) -> Self {
        let mut p = self.0.clone();
        p.push(PathSegment::Key(key.to_owned()));
        FieldPath(p)
    }

    /// This path extended by an index.
    pub fn index(&self, i: usize) -> Self {
        let mut p = self.0.clone();
        p.push(PathSegment::Index(i));
        FieldPath(p)
    }
}

impl fmt::Display for FieldPath {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        for (i, seg) in self.0.iter().enumerate() {
            match seg {
                PathSegment::Key(k) if i == 0 => write!(f, "{k}")?,
                PathSegment::Key(k) => write!(f, ".{k}")?,
                PathSegment::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

/// A value the builder refused, with the path to it and what to do.
#[derive(Clone, Debug, PartialEq)]
pub struct BuildError {
    /// Which value.
    pub path: FieldPath,
    /// What is wrong with it.
    pub message: String,
    /// How to fix it.
    pub help: String,
}

impl BuildError {
    /// An error at `path`.
    pub fn new(path: FieldPath, message: impl Into<String>, help: impl Into<String>) -> Self {
        BuildError { path, message: message.into(), help: help.into() }
    }
}

/// A scene that could not be read or built, ready to print on one line.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub struct SceneError {
    /// The file (or `<built-in>`, `<stdin>`).
    pub file: String,
    /// 1-based line and column, where known.
    pub location: Option<(usize, usize)>,
    /// What is wrong.
    pub message: String,
    /// How to fix it.
    pub help: Option<String>,
}

/// One line, always: names and values quoted from the file (a material called "a\nb") may hold control
/// characters, which are written escaped.
impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{}", one_line(&self.file))?;
        if let Some((line, column)) = self.location {
            write!(f, ":{line}:{column}")?;
        }
        write!(f, ": {}", one_line(&self.message))?;
        if let Some(help) = &self.help {
            write!(f, " (help: {})", one_line(help))?;
        }
        Ok(())
    }
}

/// `text` with its control characters (newlines, tabs, escapes…) and its invisible formatting ones
/// (the bidirectional overrides and isolates such as U+202E, which would show the rest of a message
/// reversed, and zero-width ones) written as Rust escapes (`\n`, `\u{1b}`, `\u{202e}`), so that it
/// prints on one line, as it is, and cannot drive the terminal.
pub fn one_line(text: &str) -> std::borrow::Cow<'_, str> {
    let hidden = |c: char| {
        c.is_control()
            || matches!(c, '\u{61c}' | '\u{200b}'..='\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2060}'..='\u{2069}' | '\u{feff}')
    };
    if !text.chars().any(hidden) {
        return text.into();
    }
    text.chars()
        .map(|c| if hidden(c) { c.escape_unicode().to_string() } else { c.to_string() })
        .map(|e| match e.as_str() {
            // The usual short escapes for the usual characters.
            "\\u{a}" => "\\n".to_owned(),
            "\\u{9}" => "\\t".to_owned(),
            "\\u{d}" => "\\r".to_owned(),
            _ => e,
        })
        .collect::<String>()
        .into()
}

/// 1-based (line, column) of byte offset `offset` in `text`, the column counted in characters.
pub fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

/// For serde's "unknown field `x`, expected one of `a`, `b`" and "unknown variant" messages, the
/// closest expected name when it is close enough to be a likely typo.
pub fn did_you_mean(message: &str) -> Option<String> {
    if !(message.starts_with("unknown field") || message.starts_with("unknown variant")) {
        return None;
    }
    let quoted: Vec<&str> = message.split('`').skip(1).step_by(2).collect();
    let (given, expected) = quoted.split_first()?;
    closest(given, expected.iter().copied())
}

/// The candidate nearest to `given` by edit distance, if within about a third of its length.
pub fn closest<'a>(given: &str, candidates: impl Iterator<Item = &'a str>) -> Option<String> {
    let (best, distance) = candidates.map(|c| (c, edit_distance(given, c))).min_by_key(|&(_, d)| d)?;
    (distance <= (given.chars().count() / 3).max(2)).then(|| best.to_owned())
}

/// Levenshtein distance in characters.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let next = (row[j + 1] + 1).min(row[j] + 1).min(diagonal + usize::from(ca != cb));
            diagonal = row[j + 1];
            row[j + 1] = next;
        }
    }
    row[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_and_column_count_characters() {
        let text = "a = 1\nbé = 2\n  c = x";
        assert_eq!(line_column(text, 0), (1, 1));
        assert_eq!(line_column(text, 6), (2, 1));
        let c = text.find('c').unwrap();
        assert_eq!(line_column(text, c), (3, 3));
        let x = text.find('x').unwrap();
        assert_eq!(line_column(text, x), (3, 7));
    }

    #[test]
    fn suggestions_for_typos_only() {
        assert_eq!(
            did_you_mean("unknown field `rougness`, expected one of `roughness`, `metalness`").as_deref(),
            Some("roughness")
        );
        assert_eq!(
            did_you_mean("unknown variant `lamber`, expected one of `lambert`, `plastic`").as_deref(),
            Some("lambert")
        );
        assert_eq!(did_you_mean("unknown field `zzzzzzzz`, expected `radius`"), None);
        assert_eq!(did_you_mean("missing field `radius`"), None);
    }

    #[test]
    fn messages_stay_on_one_line() {
        let e = SceneError {
            file: "a\nb.toml".into(),
            location: Some((1, 2)),
            message: "material `x\ny` \u{1b}[31m".into(),
            help: Some("tab\there".into()),
        };
        assert_eq!(e.to_string(), "a\\nb.toml:1:2: material `x\\ny` \\u{1b}[31m (help: tab\\there)");
        // A right-to-left override would print the rest of the line reversed.
        assert_eq!(one_line("evil\u{202e}gnp.toml"), "evil\\u{202e}gnp.toml");
        assert_eq!(one_line("zero\u{200b}width\u{2066}"), "zero\\u{200b}width\\u{2066}");
        assert_eq!(one_line("café ü"), "café ü");
    }

    #[test]
    fn paths_print_like_toml_keys() {
        let p = FieldPath::key("objects").index(1).at("shape").at("radius");
        assert_eq!(p.to_string(), "objects[1].shape.radius");
    }
}
