//! World-file errors that point at the file, line, column and key.

use std::fmt;
use std::ops::Range;

use toml::de::{DeTable, DeValue};
use toml::Spanned;

/// One problem in a world file.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldError {
    /// The file as named when it was loaded.
    pub file: String,
    /// 1-based; 0 when the problem has no place in the text.
    pub line: usize,
    /// 1-based, in characters; 0 when the problem has no place in the text.
    pub column: usize,
    /// The dotted key, e.g. `controller.eps` or `agents[2].radius`, when known.
    pub key: Option<String>,
    /// What is wrong and what was expected.
    pub message: String,
}

impl fmt::Display for WorldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}: ", self.file, self.line, self.column)?;
        match &self.key {
            Some(key) => write!(f, "`{key}`: {}", self.message),
            None => f.write_str(&self.message),
        }
    }
}

/// Every independent problem found in one world file, in file order.
#[derive(Debug, Clone, PartialEq)]
pub struct WorldErrors(pub Vec<WorldError>);

impl fmt::Display for WorldErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, e) in self.0.iter().enumerate() {
            if i > 0 {
                writeln!(f)?;
            }
            write!(f, "{e}")?;
        }
        Ok(())
    }
}

impl std::error::Error for WorldErrors {}

/// Maps byte spans and key paths of one source text to lines, columns and keys.
pub(crate) struct SourceMap<'a> {
    pub file: &'a str,
    pub text: &'a str,
    pub doc: Option<Spanned<DeTable<'a>>>,
    /// Byte offset of each line's start, built on the first lookup, so
    /// locating n errors costs O(n log lines), not O(n · file size).
    line_starts: std::cell::OnceCell<Vec<usize>>,
}

/// One step of a key path.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Seg {
    Key(String),
    Index(usize),
}

/// Splits `agents[2].radius` into `[Key(agents), Index(2), Key(radius)]`.
pub(crate) fn parse_path(path: &str) -> Vec<Seg> {
    let mut segs = Vec::new();
    for part in path.split('.') {
        let mut rest = part;
        if let Some(open) = rest.find('[') {
            segs.push(Seg::Key(rest[..open].to_string()));
            rest = &rest[open..];
            while let Some(stripped) = rest.strip_prefix('[') {
                let close = stripped.find(']').unwrap_or(stripped.len());
                if let Ok(i) = stripped[..close].parse() {
                    segs.push(Seg::Index(i));
                }
                rest = stripped.get(close + 1..).unwrap_or("");
            }
        } else if !rest.is_empty() {
            segs.push(Seg::Key(rest.to_string()));
        }
    }
    segs
}

pub(crate) fn join_path(segs: &[Seg]) -> String {
    let mut out = String::new();
    for s in segs {
        match s {
            Seg::Key(k) => {
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(k);
            }
            Seg::Index(i) => out.push_str(&format!("[{i}]")),
        }
    }
    out
}

fn table_get<'t, 'i>(
    t: &'t DeTable<'i>,
    key: &str,
) -> Option<(Range<usize>, &'t Spanned<DeValue<'i>>)> {
    t.iter()
        .find(|(k, _)| k.get_ref().as_ref() == key)
        .map(|(k, v)| (k.span(), v))
}

impl<'a> SourceMap<'a> {
    pub(crate) fn new(file: &'a str, text: &'a str) -> Self {
        Self {
            file,
            text,
            // A document with syntax errors still maps the keys before and around them.
            doc: Some(DeTable::parse_recoverable(text).0),
            line_starts: std::cell::OnceCell::new(),
        }
    }

    /// 1-based line and column (in characters) of a byte offset.
    pub(crate) fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = floor_char_boundary(self.text, offset.min(self.text.len()));
        let starts = self.line_starts.get_or_init(|| {
            std::iter::once(0)
                .chain(self.text.match_indices('\n').map(|(i, _)| i + 1))
                .collect()
        });
        // The last line start at or before the offset.
        let line = starts.partition_point(|&s| s <= offset);
        let col = self.text[starts[line - 1]..offset].chars().count() + 1;
        (line, col)
    }

    /// The span of the value at `path`, or of the nearest ancestor that exists.
    pub(crate) fn span_of(&self, path: &str) -> Range<usize> {
        let Some(doc) = &self.doc else { return 0..0 };
        let mut span = 0..0;
        let mut current: Option<&DeValue> = None;
        let mut table: Option<&DeTable> = Some(doc.get_ref());
        for seg in parse_path(path) {
            let next = match (&seg, table, current) {
                (Seg::Key(k), Some(t), _) => table_get(t, k).map(|(_, v)| v),
                (Seg::Index(i), _, Some(DeValue::Array(a))) => a.get(*i),
                _ => None,
            };
            let Some(v) = next else { break };
            span = v.span();
            current = Some(v.get_ref());
            table = v.get_ref().as_table();
        }
        span
    }

    /// The dotted key whose key or value span holds `offset`, deepest first.
    pub(crate) fn key_at(&self, offset: usize) -> Option<String> {
        let doc = self.doc.as_ref()?;
        let mut path = Vec::new();
        find_key(doc.get_ref(), offset, &mut path);
        (!path.is_empty()).then(|| join_path(&path))
    }

    pub(crate) fn error_at(
        &self,
        span: Range<usize>,
        key: Option<String>,
        message: String,
    ) -> WorldError {
        let (line, column) = self.line_col(span.start);
        WorldError {
            file: self.file.to_string(),
            line,
            column,
            key,
            message,
        }
    }

    /// An error about the value at `path` (a defaulted value points at its table).
    pub(crate) fn error(&self, path: &str, message: String) -> WorldError {
        self.error_at(self.span_of(path), Some(path.to_string()), message)
    }
}

fn find_key(t: &DeTable, offset: usize, path: &mut Vec<Seg>) -> bool {
    for (k, v) in t.iter() {
        path.push(Seg::Key(k.get_ref().to_string()));
        let here = k.span().contains(&offset) || v.span().contains(&offset);
        // Arrays of tables do not always span their tables, so look inside regardless.
        if descend(v.get_ref(), offset, path) || here {
            return true;
        }
        path.pop();
    }
    false
}

fn descend(v: &DeValue, offset: usize, path: &mut Vec<Seg>) -> bool {
    match v {
        DeValue::Table(t) => find_key(t, offset, path),
        DeValue::Array(a) => {
            for (i, item) in a.iter().enumerate() {
                path.push(Seg::Index(i));
                if descend(item.get_ref(), offset, path) || item.span().contains(&offset) {
                    return true;
                }
                path.pop();
            }
            false
        }
        _ => false,
    }
}

fn floor_char_boundary(s: &str, mut i: usize) -> usize {
    while i > 0 && !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// The candidate nearest to `unknown` by Jaro-Winkler similarity, if any is close.
pub(crate) fn suggest<'c>(unknown: &str, candidates: &[&'c str]) -> Option<&'c str> {
    candidates
        .iter()
        .map(|c| (strsim::jaro_winkler(unknown, c), *c))
        .filter(|(score, _)| *score > 0.7)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, c)| c)
}

/// Adds "did you mean `x`?" to serde's "unknown field `y`, expected one of …"
/// (and "unknown variant …").
pub(crate) fn suggest_unknown_field(message: &str) -> String {
    let rest = ["unknown field `", "unknown variant `"]
        .iter()
        .find_map(|p| message.strip_prefix(p));
    let Some(rest) = rest else {
        return message.to_string();
    };
    let Some(end) = rest.find('`') else {
        return message.to_string();
    };
    let unknown = &rest[..end];
    let candidates: Vec<&str> = rest[end..].split('`').skip(2).step_by(2).collect();
    match suggest(unknown, &candidates) {
        Some(c) => format!("{message}; did you mean `{c}`?"),
        None => message.to_string(),
    }
}

/// serde's words for what was expected, in a world-file author's words, plus a suggestion.
pub(crate) fn polish_serde_message(message: &str) -> String {
    let m = suggest_unknown_field(message.trim())
        .replacen("unknown field `", "unknown key `", 1)
        .replacen("unknown variant `", "unknown value `", 1);
    let m = match m.strip_prefix("missing field `") {
        Some(rest) => format!("is missing the required key `{rest}"),
        None => m,
    };
    m.replace("expected f64", "expected a number")
        .replace("expected u64", "expected a whole number ≥ 0")
        .replace("expected i64", "expected a whole number")
        .replace("expected a sequence", "expected an array")
        .replace("invalid type: sequence", "invalid type: array")
        .replace("invalid type: map", "invalid type: table")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_split_into_keys_and_indices() {
        assert_eq!(
            parse_path("agents[2].radius"),
            vec![
                Seg::Key("agents".into()),
                Seg::Index(2),
                Seg::Key("radius".into())
            ]
        );
        assert_eq!(
            join_path(&parse_path("missions.avoidance.safe_distance")),
            "missions.avoidance.safe_distance"
        );
    }

    #[test]
    fn spans_resolve_to_lines_and_columns() {
        let text = "name = \"x\"\n[controller]\neps = -1.0\n[[agents]]\nstart = [0, 0]\n[[agents]]\nradius = 2\n";
        let map = SourceMap::new("w.toml", text);
        assert_eq!(map.line_col(map.span_of("controller.eps").start), (3, 7));
        assert_eq!(map.line_col(map.span_of("agents[1].radius").start), (7, 10));
        // A key that is absent points at its nearest ancestor.
        assert_eq!(map.line_col(map.span_of("controller.c1").start).0, 2);
        assert_eq!(
            map.key_at(map.span_of("agents[1].radius").start).as_deref(),
            Some("agents[1].radius")
        );
    }

    #[test]
    fn unknown_fields_get_a_suggestion() {
        let m = suggest_unknown_field("unknown field `gian`, expected `gain`");
        assert!(m.ends_with("did you mean `gain`?"), "{m}");
        let m = suggest_unknown_field("unknown field `zzz`, expected `gain`");
        assert!(!m.contains("did you mean"));
    }
}
