//! The located-TOML layer: every table and value the sections read carries its dotted key path
//! and its byte offset in the file, so that each check can report `FILE:LINE:COL: key `a.b.c``.
//! Also the shared wording of messages: lists of names, truncated strings and "did you mean"
//! suggestions (edit distance at most 2).

use super::{CaseError, R};
use crate::types::Interval;
use toml_edit::{ArrayOfTables, Item, Table, TableLike, Value};

pub(super) struct Src<'a> {
    pub(super) file: &'a str,
    text: &'a str,
    line_starts: Vec<usize>,
    /// Errors recorded so that reading can go on and report the next one too (a bad
    /// expression is replaced by a placeholder and the rest of the file is still checked).
    deferred: std::cell::RefCell<Vec<CaseError>>,
    /// The files the case read so far (name as written, SHA-256 of the bytes).
    files: std::cell::RefCell<Vec<crate::CaseFile>>,
}

impl<'a> Src<'a> {
    pub(super) fn new(file: &'a str, text: &'a str) -> Src<'a> {
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        Src {
            file,
            text,
            line_starts,
            deferred: std::cell::RefCell::new(Vec::new()),
            files: std::cell::RefCell::new(Vec::new()),
        }
    }

    /// Reads the file the case names as `name` (at `path`, resolved against the case file's
    /// folder) as text ([`crate::files::read_text`]) and records its name and SHA-256 for the
    /// case's [`crate::Case::files`] (once per name).
    pub(super) fn read_named(&self, name: &str, path: &std::path::Path) -> std::io::Result<String> {
        let text = crate::files::read_text(path)?;
        let mut files = self.files.borrow_mut();
        if !files.iter().any(|f| f.name == name) {
            files.push(crate::CaseFile {
                name: name.to_string(),
                sha256: crate::sha256_hex(text.as_bytes()),
            });
        }
        Ok(text)
    }

    /// The files read so far ([`Src::read_named`]), taken.
    pub(super) fn take_files(&self) -> Vec<crate::CaseFile> {
        std::mem::take(&mut *self.files.borrow_mut())
    }

    /// Records an error and lets reading go on.
    pub(super) fn defer(&self, e: CaseError) {
        self.deferred.borrow_mut().push(e);
    }

    /// The outcome of reading: `result`, unless errors were deferred, in which case all of
    /// them (in file order) and then `result`'s own error as one [`CaseError`].
    pub(super) fn finish<T>(&self, result: R<T>) -> R<T> {
        let mut errors = std::mem::take(&mut *self.deferred.borrow_mut());
        if errors.is_empty() {
            return result;
        }
        errors.sort_by_key(|e| (e.line(), e.column()));
        if let Err(e) = result {
            errors.push(e);
        }
        let mut it = errors.into_iter();
        let Some(mut first) = it.next() else {
            unreachable!("errors is not empty")
        };
        let rest: Vec<CaseError> = it.collect();
        first.append(rest);
        Err(first)
    }

    /// 1-based line and character column of byte offset `at`.
    pub(super) fn line_col(&self, at: usize) -> (usize, usize) {
        let at = at.min(self.text.len());
        let line = self.line_starts.partition_point(|&s| s <= at).max(1);
        let start = self.line_starts[line - 1];
        let col = self
            .text
            .get(start..at)
            .map_or(at - start, |s| s.chars().count());
        (line, col + 1)
    }

    pub(super) fn err(&self, at: usize, key: &str, message: impl Into<String>) -> CaseError {
        let (line, column) = self.line_col(at);
        CaseError::Invalid {
            file: self.file.to_string(),
            line,
            column,
            key: key.to_string(),
            message: message.into(),
            also: Vec::new(),
        }
    }
}

/// A table (header table or inline table) with its key path and where to report about it.
pub(super) struct Tbl<'a> {
    pub(super) t: &'a dyn TableLike,
    pub(super) key: String,
    pub(super) at: usize,
}

#[derive(Clone, Copy)]
pub(super) enum Node<'a> {
    Value(&'a Value),
    Table(&'a Table),
    Tables(&'a ArrayOfTables),
}

/// A value with its key path, the position of the value and of its key.
#[derive(Clone)]
pub(super) struct Val<'a> {
    pub(super) node: Node<'a>,
    /// The last key segment (for a table entry) or `[i]`.
    pub(super) name: String,
    pub(super) key: String,
    pub(super) at: usize,
    pub(super) key_at: usize,
}

fn is_bare_key(k: &str) -> bool {
    !k.is_empty()
        && k.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
}

pub(super) fn join(parent: &str, k: &str) -> String {
    let k = if is_bare_key(k) {
        k.to_string()
    } else {
        format!("{k:?}")
    };
    if parent.is_empty() {
        k
    } else {
        format!("{parent}.{k}")
    }
}

/// The names, quoted; at most 20 (then how many more), so a message stays short whatever the
/// input's size.
pub(super) fn list(names: &[&str]) -> String {
    const SHOWN: usize = 20;
    let mut s = names
        .iter()
        .take(SHOWN)
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ");
    if names.len() > SHOWN {
        s.push_str(&format!(" and {} more", names.len() - SHOWN));
    }
    s
}

pub(super) fn list_owned(names: &[String]) -> String {
    if names.is_empty() {
        return "none".to_string();
    }
    let v: Vec<&str> = names.iter().map(String::as_str).collect();
    list(&v)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1];
        for (j, &cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != cb);
            cur.push(sub.min(prev[j + 1] + 1).min(cur[j] + 1));
        }
        prev = cur;
    }
    prev[b.len()]
}

/// ` (did you mean `x`?)` for a close candidate.
pub(super) fn suggestion(k: &str, candidates: &[&str]) -> String {
    candidates
        .iter()
        .map(|c| (edit_distance(&k.to_lowercase(), &c.to_lowercase()), c))
        .filter(|(d, c)| *d <= 2 && 3 * *d <= c.len())
        .min_by_key(|(d, _)| *d)
        .map_or(String::new(), |(_, c)| format!(" (did you mean `{c}`?)"))
}

pub(super) fn truncated(s: &str) -> String {
    if s.chars().count() > 40 {
        format!("{:?}…", s.chars().take(40).collect::<String>())
    } else {
        format!("{s:?}")
    }
}

impl<'a> Tbl<'a> {
    pub(super) fn get(&self, k: &str) -> Option<Val<'a>> {
        let (key, item) = self.t.get_key_value(k)?;
        let node = match item {
            Item::None => return None,
            Item::Value(v) => Node::Value(v),
            Item::Table(t) => Node::Table(t),
            Item::ArrayOfTables(a) => Node::Tables(a),
        };
        let key_at = key.span().map_or(self.at, |s| s.start);
        let at = item.span().map_or(key_at, |s| s.start);
        Some(Val {
            node,
            name: k.to_string(),
            key: join(&self.key, k),
            at,
            key_at,
        })
    }

    /// The entries in file order.
    pub(super) fn entries(&self) -> Vec<Val<'a>> {
        self.t.iter().filter_map(|(k, _)| self.get(k)).collect()
    }

    /// Rejects any key not in `allowed`.
    pub(super) fn deny_unknown(&self, src: &Src, allowed: &[&str]) -> R<()> {
        for e in self.entries() {
            if !allowed.contains(&e.name.as_str()) {
                let place = if self.key.is_empty() {
                    "at the top level".to_string()
                } else {
                    format!("in `{}`", self.key)
                };
                return Err(src.err(
                    e.key_at,
                    &e.key,
                    format!(
                        "unknown key {place}{}; expected one of {}",
                        suggestion(&e.name, allowed),
                        list(allowed)
                    ),
                ));
            }
        }
        Ok(())
    }

    pub(super) fn req(&self, src: &Src, k: &str, expected: &str) -> R<Val<'a>> {
        self.get(k).ok_or_else(|| {
            let place = if self.key.is_empty() {
                "at the top level".to_string()
            } else {
                format!("in `{}`", self.key)
            };
            src.err(
                self.at,
                &join(&self.key, k),
                format!("missing required key {place}; expected {expected}"),
            )
        })
    }

    /// The table must have exactly one of `keys`; returns it.
    pub(super) fn one_of(&self, src: &Src, keys: &[&str], what: &str) -> R<Val<'a>> {
        let entries = self.entries();
        for e in &entries {
            if !keys.contains(&e.name.as_str()) {
                return Err(src.err(
                    e.key_at,
                    &e.key,
                    format!(
                        "unknown key in {what}{}; expected exactly one of {}",
                        suggestion(&e.name, keys),
                        list(keys)
                    ),
                ));
            }
        }
        match entries.as_slice() {
            [one] => Ok(one.clone()),
            [] => Err(src.err(
                self.at,
                &self.key,
                format!("empty {what}; expected exactly one of {}", list(keys)),
            )),
            [_, second, ..] => Err(src.err(
                second.key_at,
                &second.key,
                format!(
                    "{what} has more than one key; expected exactly one of {}",
                    list(keys)
                ),
            )),
        }
    }
}

impl<'a> Val<'a> {
    fn found(&self) -> String {
        match self.node {
            Node::Value(v) => match v {
                Value::String(s) => format!("the string {}", truncated(s.value())),
                Value::Integer(i) => format!("the integer {}", i.value()),
                Value::Float(f) => format!("the float {}", f.value()),
                Value::Boolean(b) => format!("the boolean {}", b.value()),
                Value::Datetime(_) => "a date-time".to_string(),
                Value::Array(a) => format!("an array of {} element(s)", a.len()),
                Value::InlineTable(_) => "an inline table".to_string(),
            },
            Node::Table(_) => "a table".to_string(),
            Node::Tables(_) => "an array of tables".to_string(),
        }
    }

    pub(super) fn bad(&self, src: &Src, expected: &str) -> CaseError {
        src.err(
            self.at,
            &self.key,
            format!("expected {expected}, found {}", self.found()),
        )
    }

    pub(super) fn msg(&self, src: &Src, message: impl Into<String>) -> CaseError {
        src.err(self.at, &self.key, message)
    }

    pub(super) fn table(&self, src: &Src, expected: &str) -> R<Tbl<'a>> {
        let t: &'a dyn TableLike = match self.node {
            Node::Value(Value::InlineTable(t)) => t,
            Node::Table(t) => t,
            _ => return Err(self.bad(src, expected)),
        };
        Ok(Tbl {
            t,
            key: self.key.clone(),
            at: self.at,
        })
    }

    /// Whether the value is an array (checked without building an error, which locates
    /// itself by scanning the file).
    pub(super) fn is_array(&self) -> bool {
        matches!(self.node, Node::Value(Value::Array(_)) | Node::Tables(_))
    }

    pub(super) fn is_table(&self) -> bool {
        matches!(
            self.node,
            Node::Value(Value::InlineTable(_)) | Node::Table(_)
        )
    }

    pub(super) fn str(&self, src: &Src, expected: &str) -> R<&'a str> {
        match self.node {
            Node::Value(Value::String(s)) => Ok(s.value()),
            _ => Err(self.bad(src, expected)),
        }
    }

    /// A finite number (integer or float) of magnitude at most
    /// [`crate::limits::MAX_MAGNITUDE`].
    pub(super) fn num(&self, src: &Src) -> R<f64> {
        self.num_within(src, crate::limits::MAX_MAGNITUDE)
    }

    /// A finite number of magnitude at most `max`.
    pub(super) fn num_within(&self, src: &Src, max: f64) -> R<f64> {
        let v = match self.node {
            Node::Value(Value::Integer(i)) => *i.value() as f64,
            Node::Value(Value::Float(f)) if f.value().is_finite() => *f.value(),
            Node::Value(Value::Float(_)) => return Err(self.bad(src, "a finite number")),
            _ => return Err(self.bad(src, "a number")),
        };
        if v.abs() > max {
            return Err(self.bad(
                src,
                &format!(
                    "a number of magnitude at most {max:e} (the range every number of a case \
                     must lie in, see \"Limits\" in docs/case-format.md)"
                ),
            ));
        }
        Ok(v)
    }

    fn int(&self, src: &Src, expected: &str) -> R<i64> {
        match self.node {
            Node::Value(Value::Integer(i)) => Ok(*i.value()),
            _ => Err(self.bad(src, expected)),
        }
    }

    /// An integer in `lo..=hi`.
    pub(super) fn int_in(&self, src: &Src, lo: i64, hi: i64, expected: &str) -> R<i64> {
        let v = self.int(src, expected)?;
        if v < lo || v > hi {
            return Err(self.msg(src, format!("expected {expected}, found {v}")));
        }
        Ok(v)
    }

    pub(super) fn array(&self, src: &Src, expected: &str) -> R<Vec<Val<'a>>> {
        match self.node {
            Node::Value(Value::Array(a)) => Ok(a
                .iter()
                .enumerate()
                .map(|(i, v)| {
                    let at = v.span().map_or(self.at, |s| s.start);
                    Val {
                        node: Node::Value(v),
                        name: format!("[{i}]"),
                        key: format!("{}[{i}]", self.key),
                        at,
                        key_at: at,
                    }
                })
                .collect()),
            Node::Tables(a) => Ok(a
                .iter()
                .enumerate()
                .map(|(i, t)| {
                    let at = t.span().map_or(self.at, |s| s.start);
                    Val {
                        node: Node::Table(t),
                        name: format!("[{i}]"),
                        key: format!("{}[{i}]", self.key),
                        at,
                        key_at: at,
                    }
                })
                .collect()),
            _ => Err(self.bad(src, expected)),
        }
    }

    /// `[lo, hi]`, finite, `lo ≤ hi`.
    pub(super) fn interval(&self, src: &Src) -> R<Interval> {
        let expected = "an interval `[lo, hi]` of two finite numbers with lo <= hi";
        let items = self.array(src, expected)?;
        if items.len() != 2 || !matches!(self.node, Node::Value(_)) {
            return Err(self.bad(src, expected));
        }
        let lo = items[0].num(src)?;
        let hi = items[1].num(src)?;
        if lo > hi {
            return Err(self.msg(
                src,
                format!(
                    "empty interval [{lo}, {hi}]: the lower end exceeds the upper end; \
                     expected `[lo, hi]` with lo <= hi"
                ),
            ));
        }
        Ok(Interval { lo, hi })
    }

    /// `[a, b]` as two finite numbers (no order requirement).
    pub(super) fn pair(&self, src: &Src, expected: &str) -> R<(f64, f64)> {
        let items = self.array(src, expected)?;
        if items.len() != 2 || !matches!(self.node, Node::Value(_)) {
            return Err(self.bad(src, expected));
        }
        Ok((items[0].num(src)?, items[1].num(src)?))
    }

    /// A non-empty list of finite numbers.
    pub(super) fn numbers(&self, src: &Src, expected: &str) -> R<Vec<f64>> {
        let items = self.array(src, expected)?;
        if items.is_empty() || !matches!(self.node, Node::Value(_)) {
            return Err(self.bad(src, expected));
        }
        items.iter().map(|v| v.num(src)).collect()
    }

    /// The byte offset in the file of byte `b` of this string value's contents, when the
    /// contents appear verbatim in the file (no escapes); else `None`.
    fn offset_in_string(&self, src: &Src, contents: &str, b: usize) -> Option<usize> {
        let Node::Value(v) = self.node else {
            return None;
        };
        let span = v.span()?;
        let raw = src.text.get(span.clone())?;
        let (open, close) = if raw.starts_with("\"\"\"") || raw.starts_with("'''") {
            let rest = &raw[3..];
            let nl = if rest.starts_with("\r\n") {
                2
            } else {
                usize::from(rest.starts_with('\n'))
            };
            (3 + nl, &raw[..3])
        } else if raw.starts_with('"') || raw.starts_with('\'') {
            (1, &raw[..1])
        } else {
            return None;
        };
        let inner = raw.get(open..open + contents.len())?;
        let after = raw.get(open + contents.len()..)?;
        (inner == contents && after.starts_with(close)).then_some(span.start + open + b)
    }

    /// An error at byte `b` of this string's contents (or at the string, naming the column).
    pub(super) fn err_in_string(
        &self,
        src: &Src,
        contents: &str,
        b: usize,
        message: &str,
    ) -> CaseError {
        match self.offset_in_string(src, contents, b) {
            Some(at) => src.err(at, &self.key, message),
            None => {
                let col = contents.get(..b).map_or(b, |s| s.chars().count()) + 1;
                src.err(
                    self.at,
                    &self.key,
                    format!("{message} (at column {col} of the expression)"),
                )
            }
        }
    }
}
