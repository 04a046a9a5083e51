//! Where things are in a TOML file: byte spans to lines and columns, dotted field paths to spans.

use std::ops::Range;

use toml::Spanned;
use toml::de::{DeTable, DeValue};

use crate::error::InputError;

/// A parsed TOML document that remembers where every key and value stands.
pub struct SourceMap<'a> {
    file: String,
    text: &'a str,
    root: Spanned<DeTable<'a>>,
    /// The byte offset of every line's start, so that locating an error costs
    /// O(log lines), not a scan of the text: a file of many errors stays linear.
    line_starts: Vec<usize>,
}

/// One step of a dotted field path.
enum Seg<'p> {
    Key(&'p str),
    Index(usize),
}

fn parse_path(path: &str) -> Vec<Seg<'_>> {
    let mut segs = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        if !key.is_empty() {
            segs.push(Seg::Key(key));
        }
        while let Some(close) = rest.find(']') {
            if let Ok(i) = rest[1..close].parse() {
                segs.push(Seg::Index(i));
            }
            rest = &rest[close + 1..];
        }
    }
    segs
}

impl<'a> SourceMap<'a> {
    /// Parses `text`; a syntax error comes back located.
    pub fn parse(file: &str, text: &'a str) -> Result<Self, InputError> {
        match DeTable::parse(text) {
            Ok(root) => Ok(SourceMap {
                file: file.to_string(),
                text,
                root,
                line_starts: std::iter::once(0)
                    .chain(text.match_indices('\n').map(|(i, _)| i + 1))
                    .collect(),
            }),
            Err(e) => {
                let offset = e.span().map(|s| s.start).unwrap_or(0);
                let (line, column) = line_col(text, offset);
                Err(InputError {
                    file: file.to_string(),
                    line,
                    column,
                    field: "(syntax)".to_string(),
                    message: format!("TOML syntax error: {}", e.message().trim()),
                })
            }
        }
    }

    /// The document, for serde.
    pub fn document(&self) -> Spanned<DeTable<'a>> {
        self.root.clone()
    }

    /// The file name used in messages.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// 1-based line and column (in characters) of a byte offset, as [`line_col`].
    fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = floor_char_boundary(self.text, offset.min(self.text.len()));
        let line = self.line_starts.partition_point(|&start| start <= offset);
        let start = self.line_starts[line - 1];
        (line, self.text[start..offset].chars().count() + 1)
    }

    /// The span of the value at `path`, or of its closest existing ancestor.
    pub fn span_of(&self, path: &str) -> Range<usize> {
        let mut span = 0..0;
        let mut table: Option<&DeTable<'a>> = Some(self.root.get_ref());
        let mut array: Option<&[Spanned<DeValue<'a>>]> = None;
        for seg in parse_path(path) {
            let next = match (seg, table, array) {
                (Seg::Key(k), Some(t), _) => t.iter().find(|(key, _)| key.get_ref() == k).map(|(_, v)| v),
                (Seg::Index(i), _, Some(a)) => a.get(i),
                _ => None,
            };
            let Some(v) = next else { break };
            span = v.span();
            table = None;
            array = None;
            match v.get_ref() {
                DeValue::Table(t) => table = Some(t),
                DeValue::Array(a) => array = Some(&a[..]),
                _ => {}
            }
        }
        span
    }

    /// The span of the key `name` directly inside the table at `table_path`, if it is there.
    pub fn key_span(&self, table_path: &str, name: &str) -> Option<Range<usize>> {
        let table = if table_path.is_empty() {
            Some(self.root.get_ref())
        } else {
            self.value_at(table_path).and_then(|v| match v {
                DeValue::Table(t) => Some(t),
                _ => None,
            })
        };
        table?.iter().find(|(k, _)| k.get_ref() == name).map(|(k, _)| k.span())
    }

    fn value_at(&self, path: &str) -> Option<&DeValue<'a>> {
        self.spanned_at(path).map(|v| v.get_ref())
    }

    /// The value at `path` with its span (and the spans of everything in it), if it is there.
    pub fn spanned_at(&self, path: &str) -> Option<&Spanned<DeValue<'a>>> {
        let mut table: &DeTable<'a> = self.root.get_ref();
        let mut cur: Option<&Spanned<DeValue<'a>>> = None;
        for seg in parse_path(path) {
            let next = match (seg, cur.map(|v| v.get_ref())) {
                (Seg::Key(k), None) => table.iter().find(|(key, _)| key.get_ref() == k)?.1,
                (Seg::Key(k), Some(DeValue::Table(t))) => t.iter().find(|(key, _)| key.get_ref() == k)?.1,
                (Seg::Index(i), Some(DeValue::Array(a))) => a.get(i)?,
                _ => return None,
            };
            if let DeValue::Table(t) = next.get_ref() {
                table = t;
            }
            cur = Some(next);
        }
        cur
    }

    /// The dotted path of the deepest key or value whose span holds `offset`.
    ///
    /// Table spans cover only their headers, so the whole tree is searched.
    pub fn path_at(&self, offset: usize) -> String {
        fn walk(v: &DeValue<'_>, offset: usize, path: &mut String, best: &mut Option<String>) {
            let keep = path.len();
            match v {
                DeValue::Table(t) => {
                    for (k, child) in t.iter() {
                        push_key(path, k.get_ref());
                        if (k.span().contains(&offset) || child.span().contains(&offset))
                            && best.as_ref().is_none_or(|b| b.len() < path.len())
                        {
                            *best = Some(path.clone());
                        }
                        walk(child.get_ref(), offset, path, best);
                        path.truncate(keep);
                    }
                }
                DeValue::Array(a) => {
                    for (i, child) in a.iter().enumerate() {
                        path.push_str(&format!("[{i}]"));
                        if child.span().contains(&offset) && best.as_ref().is_none_or(|b| b.len() < path.len()) {
                            *best = Some(path.clone());
                        }
                        walk(child.get_ref(), offset, path, best);
                        path.truncate(keep);
                    }
                }
                _ => {}
            }
        }
        let mut best = None;
        let root = DeValue::Table(self.root.get_ref().clone());
        walk(&root, offset, &mut String::new(), &mut best);
        best.unwrap_or_default()
    }

    /// The path of the first entry (depth first) for which `hit(key span, value span)`
    /// holds; array elements have no key span.
    fn find_path(&self, hit: &dyn Fn(Option<Range<usize>>, Range<usize>) -> bool) -> Option<String> {
        fn walk_table(
            t: &DeTable<'_>,
            hit: &dyn Fn(Option<Range<usize>>, Range<usize>) -> bool,
            path: &mut String,
        ) -> bool {
            let keep = path.len();
            for (k, child) in t.iter() {
                push_key(path, k.get_ref());
                if hit(Some(k.span()), child.span()) || walk(child.get_ref(), hit, path) {
                    return true;
                }
                path.truncate(keep);
            }
            false
        }
        fn walk(v: &DeValue<'_>, hit: &dyn Fn(Option<Range<usize>>, Range<usize>) -> bool, path: &mut String) -> bool {
            match v {
                DeValue::Table(t) => walk_table(t, hit, path),
                DeValue::Array(a) => {
                    let keep = path.len();
                    for (i, child) in a.iter().enumerate() {
                        path.push_str(&format!("[{i}]"));
                        if hit(None, child.span()) || walk(child.get_ref(), hit, path) {
                            return true;
                        }
                        path.truncate(keep);
                    }
                    false
                }
                _ => false,
            }
        }
        let mut path = String::new();
        walk_table(self.root.get_ref(), hit, &mut path).then_some(path)
    }

    /// The path of the table or array element whose span is exactly `span`.
    fn table_at(&self, span: &Range<usize>) -> Option<String> {
        self.find_path(&|_, value| value == *span)
    }

    /// The dotted path of the key whose own span is `span`, if there is one.
    fn key_path_with_span(&self, span: &Range<usize>) -> Option<String> {
        if span.is_empty() {
            return None;
        }
        self.find_path(&|key, _| key.as_ref() == Some(span))
    }

    /// An error at the value of `path` (or its closest existing ancestor).
    pub fn error_at(&self, path: &str, message: impl Into<String>) -> InputError {
        let span = self.span_of(path);
        self.error_span(span, path, message)
    }

    /// An error at an explicit span.
    pub fn error_span(&self, span: Range<usize>, path: &str, message: impl Into<String>) -> InputError {
        let (line, column) = self.line_col(span.start);
        InputError {
            file: self.file.clone(),
            line,
            column,
            field: if path.is_empty() {
                "(top level)".into()
            } else {
                path.to_string()
            },
            message: message.into(),
        }
    }

    /// Locates a serde error raised while deserializing this document.
    pub fn serde_error(&self, e: &toml::de::Error) -> InputError {
        let message = e.message().trim().to_string();
        let span = e.span().unwrap_or(0..0);
        // An empty span (a field missing from the top level) is the document itself.
        let mut path = if span.is_empty() {
            String::new()
        } else {
            self.path_at(span.start)
        };
        let mut at = span.clone();
        // "unknown field `x`": the span is the key itself; name it by its own path.
        if let Some(name) = backticked(&message, "unknown field `") {
            match self.key_path_with_span(&span) {
                Some(p) => path = p,
                None => {
                    if let Some(ks) = self.key_span(&path, name) {
                        at = ks;
                    }
                    push_key(&mut path, name);
                }
            }
        } else if let Some(name) = backticked(&message, "missing field `") {
            // The span is the table that lacks the key (the whole file, or nothing, for the top level).
            path = if span.is_empty() || span == self.root.span() {
                String::new()
            } else {
                self.table_at(&span).unwrap_or(path)
            };
            push_key(&mut path, name);
        }
        self.error_span(at, &path, message)
    }
}

fn backticked<'m>(message: &'m str, prefix: &str) -> Option<&'m str> {
    let rest = message.strip_prefix(prefix)?;
    rest.find('`').map(|end| &rest[..end])
}

fn push_key(path: &mut String, key: &str) {
    if !path.is_empty() {
        path.push('.');
    }
    path.push_str(key);
}

/// 1-based line and column (in characters) of a byte offset.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..floor_char_boundary(text, offset)];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
    let column = before[line_start..].chars().count() + 1;
    (line, column)
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spans_and_paths() {
        let text =
            "dt = 0.01\n[params.link]\nk1 = 5\n[[robots]]\nposition = [1.0, 2.0]\n[[robots]]\nposition = [3.0, 4.0]\n";
        let m = SourceMap::parse("s.toml", text).unwrap();
        let e = m.error_at("params.link.k1", "bad");
        assert_eq!((e.line, e.column), (3, 6));
        let e = m.error_at("robots[1].position", "bad");
        assert_eq!((e.line, e.column), (7, 12));
        let off = text.find("[3.0").unwrap() + 1;
        assert_eq!(m.path_at(off), "robots[1].position[0]");
        assert_eq!(line_col(text, 0), (1, 1));
    }

    #[test]
    fn indexed_lines_locate_as_the_scan_does() {
        let text = "a = 1\n\nname = \"r\u{e9}seau \u{3b1}\"\n# \u{e9}\u{e9}\nb = 2";
        let m = SourceMap::parse("s.toml", text).unwrap();
        for offset in 0..=text.len() + 3 {
            assert_eq!(m.line_col(offset), line_col(text, offset), "offset {offset}");
        }
        assert_eq!(m.line_col(text.len()), (5, 6));
    }

    #[test]
    fn syntax_error_is_located() {
        let e = SourceMap::parse("s.toml", "dt = 0.01\nduration = = 3\n").err().unwrap();
        assert_eq!(e.line, 2);
        assert!(e.message.contains("syntax"));
    }

    #[test]
    fn serde_errors_name_the_field_once() {
        use serde::Deserialize;
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct Inner {
            kind: String,
        }
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        #[allow(dead_code)]
        struct Top {
            a: i64,
            inner: Option<Inner>,
            list: Option<Vec<Inner>>,
        }
        let cases = [
            ("a = 1\nb = 2\n", (2, 1), "b"),
            ("a = 1\n[inner]\nkind = \"x\"\nzz = 3\n", (4, 1), "inner.zz"),
            (
                "a = 1\n[[list]]\nkind = \"x\"\n[[list]]\nkind = \"y\"\nqq = 1\n",
                (6, 1),
                "list[1].qq",
            ),
            ("inner = { kind = \"x\" }\n", (1, 1), "a"),
            ("a = 1\n[inner.deep]\nkind = \"x\"\n", (2, 8), "inner.deep"),
            ("a = 1\n[zz.deep]\nkind = \"x\"\n", (2, 2), "zz"),
            ("a = 1\n[inner]\n", (2, 1), "inner.kind"),
        ];
        for (text, at, field) in cases {
            let m = SourceMap::parse("s.toml", text).unwrap();
            let e = match Top::deserialize(toml::de::Deserializer::from(m.document())) {
                Err(e) => m.serde_error(&e),
                Ok(_) => panic!("{text:?} must not deserialize"),
            };
            assert_eq!(((e.line, e.column), e.field.as_str()), (at, field), "{text:?}");
        }
    }
}
