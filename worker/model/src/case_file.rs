//! Case-file parsing (TOML), as documented in `docs/case-format.md`.
//!
//! [`parse`] walks the TOML document by hand (through `toml_edit`, which keeps every key's
//! and value's position and the file order of tables) and validates everything it reads, so
//! that each mistake is reported as `FILE:LINE:COL: key `a.b.c`: message` at the offending
//! key or value — inside an expression string when the error is in the expression. It never
//! panics and never substitutes a default for something that is wrong.

use super::monolithic::{self, Coupling};
use super::types::{
    BoxSet, Case, ControllerMethod, Draw, Heterogeneity, Interval, Network, Quantifier, Region,
    Safety, SetSpec, SpecTask, SubsystemTemplate, SynthesisOptions, Topology, Unconnected,
};
use smallgain_poly::{parse_expr, Distribution, Expr, MulOp, MAX_DEGREE};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use toml_edit::{ArrayOfTables, Document, Item, Table, TableLike, Value};

/// Why a case file could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum CaseError {
    /// The file is not a valid case: where, at which key, and what is wrong (and expected).
    #[error("{file}:{line}:{column}: {}{message}", key_prefix(.key))]
    Invalid {
        /// File name as given to [`parse`] (the path for [`load`]).
        file: String,
        /// 1-based line.
        line: usize,
        /// 1-based column, in characters.
        column: usize,
        /// Dotted key path (`subsystem.sets.state.T`, array elements as `unsafe[1]`); empty
        /// only for TOML syntax errors and invalid UTF-8, which belong to no key.
        key: String,
        /// What is wrong, and what was expected.
        message: String,
    },
    /// The file could not be read.
    #[error("{}: cannot read the case file: {source}", .path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
}

fn key_prefix(key: &str) -> String {
    if key.is_empty() {
        String::new()
    } else {
        format!("key `{key}`: ")
    }
}

impl CaseError {
    /// The file name (the path for an I/O error).
    pub fn file(&self) -> String {
        match self {
            CaseError::Invalid { file, .. } => file.clone(),
            CaseError::Io { path, .. } => path.display().to_string(),
        }
    }

    /// The 1-based line (`None` for an I/O error).
    pub fn line(&self) -> Option<usize> {
        match self {
            CaseError::Invalid { line, .. } => Some(*line),
            CaseError::Io { .. } => None,
        }
    }

    /// The 1-based column (`None` for an I/O error).
    pub fn column(&self) -> Option<usize> {
        match self {
            CaseError::Invalid { column, .. } => Some(*column),
            CaseError::Io { .. } => None,
        }
    }

    /// The dotted key path (`None` for an I/O error; empty for a TOML syntax error).
    pub fn key(&self) -> Option<&str> {
        match self {
            CaseError::Invalid { key, .. } => Some(key),
            CaseError::Io { .. } => None,
        }
    }

    /// What is wrong.
    pub fn message(&self) -> String {
        match self {
            CaseError::Invalid { message, .. } => message.clone(),
            CaseError::Io { source, .. } => source.to_string(),
        }
    }
}

/// Reads and validates the case file at `path` (errors name the path as given).
pub fn load(path: &Path) -> Result<Case, CaseError> {
    let bytes = std::fs::read(path).map_err(|source| CaseError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let file = path.display().to_string();
    match String::from_utf8(bytes) {
        Ok(text) => parse(&text, &file),
        Err(e) => {
            let good = e.utf8_error().valid_up_to();
            let text = String::from_utf8_lossy(&e.as_bytes()[..good]).into_owned();
            Err(Src::new(&file, &text).err(
                good,
                "",
                "the file is not valid UTF-8 (a TOML file must be UTF-8 text)",
            ))
        }
    }
}

/// Parses and validates case-file `text`; `file_name` is used in error messages only.
pub fn parse(text: &str, file_name: &str) -> Result<Case, CaseError> {
    let src = Src::new(file_name, text);
    let doc = Document::parse(text).map_err(|e| {
        let at = e.span().map_or(0, |s| s.start);
        src.err(at, "", format!("TOML syntax error: {}", e.message()))
    })?;
    let root = Tbl {
        t: doc.as_table(),
        key: String::new(),
        at: 0,
    };
    build_case(&src, &root)
}

impl Case {
    /// The parameters of subsystem `i`: the nominal values with [`Heterogeneity`] applied.
    ///
    /// Deterministic in `(seed, i, parameter name)`: each draw uses its own SplitMix64 stream
    /// seeded from those three, so the result does not depend on the order in which
    /// subsystems are evaluated, nor on which other parameters vary.
    pub fn parameters_for(&self, i: usize) -> BTreeMap<String, f64> {
        let mut params = self.subsystem.parameters.clone();
        let seed = self.heterogeneity.seed;
        for (name, draw) in &self.heterogeneity.draws {
            let Some(value) = params.get_mut(name) else {
                continue;
            };
            let u = || unit_draw(seed, i, name);
            *value = match draw {
                Draw::ScaleUniform(a, b) => *value * lerp(*a, *b, u()),
                Draw::Uniform(a, b) => lerp(*a, *b, u()),
                Draw::List(list) if !list.is_empty() => list[i % list.len()],
                Draw::List(_) => *value,
            };
        }
        params
    }
}

/// `a + (b − a)·t`, kept inside `[a, b]` despite rounding.
fn lerp(a: f64, b: f64, t: f64) -> f64 {
    (a + (b - a) * t).clamp(a.min(b), a.max(b))
}

fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A uniform number in `[0, 1)` determined by `(seed, i, name)`.
fn unit_draw(seed: u64, i: usize, name: &str) -> f64 {
    // FNV-1a of the name.
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in name.bytes() {
        h = (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3);
    }
    let s = splitmix64(splitmix64(splitmix64(seed) ^ i as u64) ^ h);
    (s >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

// ---------------------------------------------------------------------------------------------
// Source positions and the document walker.

struct Src<'a> {
    file: &'a str,
    text: &'a str,
    line_starts: Vec<usize>,
}

impl<'a> Src<'a> {
    fn new(file: &'a str, text: &'a str) -> Src<'a> {
        let mut line_starts = vec![0];
        line_starts.extend(text.match_indices('\n').map(|(i, _)| i + 1));
        Src {
            file,
            text,
            line_starts,
        }
    }

    /// 1-based line and character column of byte offset `at`.
    fn line_col(&self, at: usize) -> (usize, usize) {
        let at = at.min(self.text.len());
        let line = self.line_starts.partition_point(|&s| s <= at).max(1);
        let start = self.line_starts[line - 1];
        let col = self
            .text
            .get(start..at)
            .map_or(at - start, |s| s.chars().count());
        (line, col + 1)
    }

    fn err(&self, at: usize, key: &str, message: impl Into<String>) -> CaseError {
        let (line, column) = self.line_col(at);
        CaseError::Invalid {
            file: self.file.to_string(),
            line,
            column,
            key: key.to_string(),
            message: message.into(),
        }
    }
}

type R<T> = Result<T, CaseError>;

/// A table (header table or inline table) with its key path and where to report about it.
struct Tbl<'a> {
    t: &'a dyn TableLike,
    key: String,
    at: usize,
}

#[derive(Clone, Copy)]
enum Node<'a> {
    Value(&'a Value),
    Table(&'a Table),
    Tables(&'a ArrayOfTables),
}

/// A value with its key path, the position of the value and of its key.
#[derive(Clone)]
struct Val<'a> {
    node: Node<'a>,
    /// The last key segment (for a table entry) or `[i]`.
    name: String,
    key: String,
    at: usize,
    key_at: usize,
}

fn is_bare_key(k: &str) -> bool {
    !k.is_empty()
        && k.bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'_' || b == b'-')
}

fn join(parent: &str, k: &str) -> String {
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

fn list(names: &[&str]) -> String {
    names
        .iter()
        .map(|n| format!("`{n}`"))
        .collect::<Vec<_>>()
        .join(", ")
}

fn list_owned(names: &[String]) -> String {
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
fn suggestion(k: &str, candidates: &[&str]) -> String {
    candidates
        .iter()
        .map(|c| (edit_distance(&k.to_lowercase(), &c.to_lowercase()), c))
        .filter(|(d, c)| *d <= 2 && 3 * *d <= c.len())
        .min_by_key(|(d, _)| *d)
        .map_or(String::new(), |(_, c)| format!(" (did you mean `{c}`?)"))
}

fn truncated(s: &str) -> String {
    if s.chars().count() > 40 {
        format!("{:?}…", s.chars().take(40).collect::<String>())
    } else {
        format!("{s:?}")
    }
}

impl<'a> Tbl<'a> {
    fn get(&self, k: &str) -> Option<Val<'a>> {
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
    fn entries(&self) -> Vec<Val<'a>> {
        self.t.iter().filter_map(|(k, _)| self.get(k)).collect()
    }

    /// Rejects any key not in `allowed`.
    fn deny_unknown(&self, src: &Src, allowed: &[&str]) -> R<()> {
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

    fn req(&self, src: &Src, k: &str, expected: &str) -> R<Val<'a>> {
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
    fn one_of(&self, src: &Src, keys: &[&str], what: &str) -> R<Val<'a>> {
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

    fn bad(&self, src: &Src, expected: &str) -> CaseError {
        src.err(
            self.at,
            &self.key,
            format!("expected {expected}, found {}", self.found()),
        )
    }

    fn msg(&self, src: &Src, message: impl Into<String>) -> CaseError {
        src.err(self.at, &self.key, message)
    }

    fn table(&self, src: &Src, expected: &str) -> R<Tbl<'a>> {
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

    fn is_table(&self) -> bool {
        matches!(
            self.node,
            Node::Value(Value::InlineTable(_)) | Node::Table(_)
        )
    }

    fn str(&self, src: &Src, expected: &str) -> R<&'a str> {
        match self.node {
            Node::Value(Value::String(s)) => Ok(s.value()),
            _ => Err(self.bad(src, expected)),
        }
    }

    /// A finite number (integer or float).
    fn num(&self, src: &Src) -> R<f64> {
        match self.node {
            Node::Value(Value::Integer(i)) => Ok(*i.value() as f64),
            Node::Value(Value::Float(f)) if f.value().is_finite() => Ok(*f.value()),
            Node::Value(Value::Float(_)) => Err(self.bad(src, "a finite number")),
            _ => Err(self.bad(src, "a number")),
        }
    }

    fn int(&self, src: &Src, expected: &str) -> R<i64> {
        match self.node {
            Node::Value(Value::Integer(i)) => Ok(*i.value()),
            _ => Err(self.bad(src, expected)),
        }
    }

    /// An integer in `lo..=hi`.
    fn int_in(&self, src: &Src, lo: i64, hi: i64, expected: &str) -> R<i64> {
        let v = self.int(src, expected)?;
        if v < lo || v > hi {
            return Err(self.msg(src, format!("expected {expected}, found {v}")));
        }
        Ok(v)
    }

    fn array(&self, src: &Src, expected: &str) -> R<Vec<Val<'a>>> {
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
    fn interval(&self, src: &Src) -> R<Interval> {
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
    fn pair(&self, src: &Src, expected: &str) -> R<(f64, f64)> {
        let items = self.array(src, expected)?;
        if items.len() != 2 || !matches!(self.node, Node::Value(_)) {
            return Err(self.bad(src, expected));
        }
        Ok((items[0].num(src)?, items[1].num(src)?))
    }

    /// A non-empty list of finite numbers.
    fn numbers(&self, src: &Src, expected: &str) -> R<Vec<f64>> {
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
    fn err_in_string(&self, src: &Src, contents: &str, b: usize, message: &str) -> CaseError {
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

// ---------------------------------------------------------------------------------------------
// Symbols.

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    State,
    Input,
    InternalInput,
    Parameter,
    Uncertain,
    Noise,
}

impl Role {
    fn name(self) -> &'static str {
        match self {
            Role::State => "a state",
            Role::Input => "an external input",
            Role::InternalInput => "an internal input",
            Role::Parameter => "a parameter",
            Role::Uncertain => "an uncertain parameter",
            Role::Noise => "a noise variable",
        }
    }

    fn plural(self) -> &'static str {
        match self {
            Role::State => "states",
            Role::Input => "inputs",
            Role::InternalInput => "internal inputs",
            Role::Parameter => "parameters",
            Role::Uncertain => "uncertain parameters",
            Role::Noise => "noise variables",
        }
    }
}

#[derive(Default)]
struct Symbols {
    roles: BTreeMap<String, (Role, usize)>,
    order: Vec<(Role, String)>,
}

impl Symbols {
    fn role(&self, name: &str) -> Option<Role> {
        self.roles.get(name).map(|r| r.0)
    }

    /// Declares `name` (given at `v`) in `role`.
    fn declare(&mut self, src: &Src, v: &Val, at: usize, name: &str, role: Role) -> R<()> {
        if !is_identifier(name) {
            return Err(src.err(
                at,
                &v.key,
                format!(
                    "invalid name {}: expected a name of letters, digits and `_` that does not \
                     start with a digit",
                    truncated(name)
                ),
            ));
        }
        if smallgain_poly::Func::from_name(name).is_some() {
            return Err(src.err(
                at,
                &v.key,
                format!(
                    "`{name}` is a reserved function name (`sin`, `cos`, `exp`); pick another name"
                ),
            ));
        }
        if let Some(&(old, old_at)) = self.roles.get(name) {
            let (line, _) = src.line_col(old_at);
            let what = if old == role {
                format!(
                    "`{name}` is declared twice as {} (first on line {line})",
                    role.name()
                )
            } else {
                format!(
                    "`{name}` is already declared as {} (line {line}); a symbol has exactly one \
                     role",
                    old.name()
                )
            };
            return Err(src.err(at, &v.key, what));
        }
        self.roles.insert(name.to_string(), (role, at));
        self.order.push((role, name.to_string()));
        Ok(())
    }

    fn names(&self, role: Role) -> Vec<String> {
        self.order
            .iter()
            .filter(|(r, _)| *r == role)
            .map(|(_, n)| n.clone())
            .collect()
    }

    /// "states `T`; inputs `u`; …" over `roles`.
    fn describe(&self, roles: &[Role]) -> String {
        let mut parts = Vec::new();
        for &r in roles {
            let names = self.names(r);
            if !names.is_empty() {
                parts.push(format!("{} {}", r.plural(), list_owned(&names)));
            }
        }
        if parts.is_empty() {
            "none".to_string()
        } else {
            parts.join("; ")
        }
    }
}

fn is_identifier(s: &str) -> bool {
    let mut b = s.bytes();
    matches!(b.next(), Some(c) if c.is_ascii_alphabetic() || c == b'_')
        && b.all(|c| c.is_ascii_alphanumeric() || c == b'_')
}

const ALL_ROLES: [Role; 6] = [
    Role::State,
    Role::Input,
    Role::InternalInput,
    Role::Parameter,
    Role::Uncertain,
    Role::Noise,
];
const STATE_ROLES: [Role; 2] = [Role::State, Role::Parameter];

/// Every symbol occurrence with its byte offset, left to right.
fn symbols_with_spans(e: &Expr, out: &mut Vec<(String, usize)>) {
    match e {
        Expr::Num(_) => {}
        Expr::Sym { name, span } => out.push((name.clone(), span.start)),
        Expr::Neg(e) => symbols_with_spans(e, out),
        Expr::Sum { first, rest } => {
            symbols_with_spans(first, out);
            rest.iter().for_each(|(_, t)| symbols_with_spans(t, out));
        }
        Expr::Product { first, rest } => {
            symbols_with_spans(first, out);
            rest.iter().for_each(|(_, f, _)| symbols_with_spans(f, out));
        }
        Expr::Pow { base, .. } => symbols_with_spans(base, out),
        Expr::Call { arg, .. } => symbols_with_spans(arg, out),
    }
}

/// An upper bound on the polynomial degree of `e` in the symbols `is_var` accepts, or why `e`
/// is not a polynomial: `(byte offset, reason)`.
fn poly_degree(
    e: &Expr,
    is_var: &dyn Fn(&str) -> bool,
    params: &BTreeMap<String, f64>,
) -> Result<u64, (usize, String)> {
    Ok(match e {
        Expr::Num(_) => 0,
        Expr::Sym { name, .. } => u64::from(is_var(name)),
        Expr::Neg(e) => poly_degree(e, is_var, params)?,
        Expr::Sum { first, rest } => {
            let mut d = poly_degree(first, is_var, params)?;
            for (_, t) in rest {
                d = d.max(poly_degree(t, is_var, params)?);
            }
            d
        }
        Expr::Product { first, rest } => {
            let mut d = poly_degree(first, is_var, params)?;
            for (op, f, span) in rest {
                let df = poly_degree(f, is_var, params)?;
                match op {
                    MulOp::Mul => d = d.saturating_add(df),
                    MulOp::Div if df > 0 => {
                        return Err((
                            span.start,
                            "division by an expression that depends on a variable".to_string(),
                        ))
                    }
                    MulOp::Div => {
                        let value = f.eval(&|n| params.get(n).copied());
                        if value == Ok(0.0) {
                            return Err((span.start, "division by zero".to_string()));
                        }
                    }
                }
            }
            d
        }
        Expr::Pow { base, exp, .. } => {
            poly_degree(base, is_var, params)?.saturating_mul(u64::from(*exp))
        }
        Expr::Call { func, span, .. } => {
            return Err((span.start, format!("`{func}` is not a polynomial")));
        }
    })
}

/// What an expression is, and which symbols it may use.
struct ExprRules<'s> {
    what: &'s str,
    allowed: &'s [Role],
    /// `Some(variables)`: the expression must be a polynomial in these.
    polynomial_in: Option<&'s [Role]>,
}

struct Checked {
    expr: Expr,
    text: String,
    degree: Option<u64>,
}

fn expression(
    src: &Src,
    v: &Val,
    syms: &Symbols,
    params: &BTreeMap<String, f64>,
    rules: &ExprRules,
) -> R<Checked> {
    let text = v.str(
        src,
        &format!("{} as a string such as \"2*x + 1\"", rules.what),
    )?;
    let expr = parse_expr(text).map_err(|e| {
        let b = text
            .char_indices()
            .nth(e.column.saturating_sub(1))
            .map_or(text.len(), |(b, _)| b);
        v.err_in_string(
            src,
            text,
            b,
            &format!(
                "cannot parse {}: expected {}, found {}",
                rules.what, e.expected, e.found
            ),
        )
    })?;
    let mut occurrences = Vec::new();
    symbols_with_spans(&expr, &mut occurrences);
    for (name, at) in &occurrences {
        match syms.role(name) {
            None => {
                return Err(v.err_in_string(
                    src,
                    text,
                    *at,
                    &format!(
                        "undeclared symbol `{name}` in {}; it may use {}",
                        rules.what,
                        syms.describe(rules.allowed)
                    ),
                ))
            }
            Some(role) if !rules.allowed.contains(&role) => {
                let roles: Vec<&str> = rules.allowed.iter().map(|r| r.plural()).collect();
                return Err(v.err_in_string(
                    src,
                    text,
                    *at,
                    &format!(
                        "`{name}` is {}, but {} may use only {}",
                        role.name(),
                        rules.what,
                        roles.join(" and ")
                    ),
                ));
            }
            Some(_) => {}
        }
    }
    let degree = match rules.polynomial_in {
        None => None,
        Some(vars) => {
            let is_var = |n: &str| syms.role(n).is_some_and(|r| vars.contains(&r));
            let d = poly_degree(&expr, &is_var, params).map_err(|(at, why)| {
                v.err_in_string(
                    src,
                    text,
                    at,
                    &format!("{why}; {} must be a polynomial", rules.what),
                )
            })?;
            if d > u64::from(MAX_DEGREE) {
                return Err(v.msg(
                    src,
                    format!(
                        "{} has degree {d}, above the maximum {MAX_DEGREE}",
                        rules.what
                    ),
                ));
            }
            Some(d)
        }
    };
    Ok(Checked {
        expr,
        text: text.to_string(),
        degree,
    })
}

// ---------------------------------------------------------------------------------------------
// The case.

fn build_case(src: &Src, root: &Tbl) -> R<Case> {
    root.deny_unknown(
        src,
        &[
            "name",
            "network",
            "subsystem",
            "heterogeneity",
            "regions",
            "safety",
            "spec",
            "synthesis",
        ],
    )?;
    let name_v = root.req(src, "name", "the case name as a string")?;
    let name = name_v.str(src, "the case name as a string")?.to_string();
    if name.trim().is_empty() {
        return Err(name_v.msg(src, "empty case name; expected a non-empty string"));
    }

    let (network, coupling) = match root.get("network") {
        None => (
            Network {
                count: 1,
                topology: Topology::Ring,
            },
            None,
        ),
        Some(v) => network(src, &v.table(src, "the `[network]` table")?)?,
    };

    let sub_v = root.req(src, "subsystem", "the `[subsystem]` table")?;
    let sub_t = sub_v.table(src, "the `[subsystem]` table")?;
    let (subsystem, syms) = subsystem(src, &sub_t, &network)?;

    let heterogeneity = match root.get("heterogeneity") {
        None => Heterogeneity::default(),
        Some(v) => heterogeneity(
            src,
            &v.table(src, "the `[heterogeneity]` table")?,
            &subsystem,
            &syms,
        )?,
    };

    let regions_v = root.req(src, "regions", "the `[regions]` table")?;
    let regions = regions(
        src,
        &regions_v.table(src, "the `[regions]` table")?,
        &subsystem,
        &syms,
    )?;

    let spec = match root.get("spec") {
        None => None,
        Some(v) => Some(spec_section(
            src,
            &v.table(src, "the `[spec]` table")?,
            &regions,
        )?),
    };
    let safety = match (root.get("safety"), &spec) {
        (Some(v), _) => safety(src, &v.table(src, "the `[safety]` table")?, &regions)?,
        (None, Some(sp)) => safety_of_spec(sp),
        (None, None) => {
            return Err(src.err(
                root.at,
                "safety",
                "missing required key at the top level; expected the `[safety]` table (or a \
                 `[spec]` table)",
            ))
        }
    };

    let synthesis = match root.get("synthesis") {
        None => SynthesisOptions::default(),
        Some(v) => synthesis(
            src,
            &v.table(src, "the `[synthesis]` table")?,
            &subsystem,
            &syms,
        )?,
    };
    let mut case = Case {
        name,
        subsystem,
        network,
        heterogeneity,
        regions,
        safety,
        spec,
        synthesis,
    };
    if let Some(c) = coupling {
        let at = |k: &str| sub_t.get(k).map_or(sub_t.at, |v| v.at);
        for k in ["internal_inputs", "outputs"] {
            if sub_t.get(k).is_some() {
                return Err(src.err(
                    at(k),
                    &join(&sub_t.key, k),
                    format!(
                        "a monolithic network (`network.coupling`) generates the {k}; remove `{k}`"
                    ),
                ));
            }
        }
        monolithic::partition(&mut case, &c)
            .map_err(|m| src.err(root.at, "network.coupling.state", m))?;
    }
    Ok(case)
}

/// The `[spec]` section: one of `ltlf`, `hoa`, `mona`, `dfa`; `horizon`; `initial`.
fn spec_section(src: &Src, t: &Tbl, regions: &[Region]) -> R<SpecTask> {
    use smallgain_spec::{ltlf, Dfa, ELSE};
    t.deny_unknown(src, &["ltlf", "hoa", "mona", "dfa", "horizon", "initial"])?;
    if regions.iter().any(|r| r.name == ELSE) {
        return Err(src.err(
            t.at,
            &t.key,
            "a region is named `else`, which is the implicit label of states in no region; \
             rename the region to use a `[spec]`",
        ));
    }
    let mut alphabet: Vec<String> = regions.iter().map(|r| r.name.clone()).collect();
    alphabet.push(ELSE.to_string());
    let names: Vec<&str> = regions.iter().map(|r| r.name.as_str()).collect();
    let sources: Vec<Val> = ["ltlf", "hoa", "mona", "dfa"]
        .iter()
        .filter_map(|k| t.get(k))
        .collect();
    let sv = match sources.as_slice() {
        [one] => one.clone(),
        [] => {
            return Err(src.err(
                t.at,
                &t.key,
                "missing the specification; expected exactly one of `ltlf = \"formula\"`, \
                 `hoa = \"file\"`, `mona = \"file\"` or `dfa = { ... }`",
            ))
        }
        [_, second, ..] => {
            return Err(src.err(
                second.key_at,
                &second.key,
                "a `[spec]` has exactly one of `ltlf`, `hoa`, `mona`, `dfa`",
            ))
        }
    };
    let base_dir = Path::new(src.file)
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let external = |sv: &Val, what: &str| -> R<(String, String)> {
        let rel = sv.str(src, &format!("the path of a {what} file as a string"))?;
        let path = base_dir.join(rel);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            sv.msg(
                src,
                format!("cannot read the {what} file `{}`: {e}", path.display()),
            )
        })?;
        Ok((path.display().to_string(), text))
    };
    let located = |file: &str, key: &str, e: &smallgain_spec::ParseError| CaseError::Invalid {
        file: file.to_string(),
        line: e.line,
        column: e.column,
        key: key.to_string(),
        message: e.message.clone(),
    };
    let (source, dfa) = match sv.name.as_str() {
        "ltlf" => {
            let text = sv.str(src, "an LTLf formula as a string")?;
            let f = ltlf::parse(text).map_err(|e| {
                sv.err_in_string(src, text, e.offset, &format!("LTLf: {}", e.message))
            })?;
            let d = ltlf::to_dfa(&f, &alphabet).map_err(|e| match &e {
                ltlf::TranslateError::UnknownLabel { offset, .. } => {
                    sv.err_in_string(src, text, *offset, &format!("LTLf: {e}"))
                }
                other => sv.msg(src, format!("LTLf: {other}")),
            })?;
            d.check_nonempty()
                .map_err(|e| sv.msg(src, format!("LTLf: {e}")))?;
            (format!("ltlf: {text}"), d)
        }
        "hoa" => {
            let (file, text) = external(&sv, "HOA")?;
            let d = smallgain_spec::hoa::parse(&text, &alphabet).map_err(|e| match e {
                smallgain_spec::hoa::HoaError::Parse(p) => located(&file, &sv.key, &p),
                smallgain_spec::hoa::HoaError::Dfa(d) => sv.msg(src, format!("{file}: {d}")),
            })?;
            (format!("hoa: {file}"), d)
        }
        "mona" => {
            let (file, text) = external(&sv, "MONA")?;
            let d = smallgain_spec::mona::parse(&text, &alphabet).map_err(|e| match e {
                smallgain_spec::mona::MonaError::Parse(p) => located(&file, &sv.key, &p),
                smallgain_spec::mona::MonaError::Dfa(d) => sv.msg(src, format!("{file}: {d}")),
            })?;
            (format!("mona: {file}"), d)
        }
        _ => {
            let dt = sv.table(
                src,
                "an inline DFA { states, initial, accepting, transitions }",
            )?;
            dt.deny_unknown(src, &["states", "initial", "accepting", "transitions"])?;
            let sv_states = dt.req(src, "states", "an array of state names")?;
            let mut states: Vec<String> = Vec::new();
            for e in sv_states.array(src, "an array of state names such as [\"q0\", \"q1\"]")? {
                let n = e.str(src, "a state name as a string")?;
                if states.iter().any(|s| s == n) {
                    return Err(e.msg(src, format!("state `{n}` is listed twice")));
                }
                states.push(n.to_string());
            }
            if states.is_empty() {
                return Err(sv_states.msg(src, "no states; expected at least one"));
            }
            let state_of = |v: &Val| -> R<usize> {
                let n = v.str(src, "a state name as a string")?;
                let refs: Vec<&str> = states.iter().map(String::as_str).collect();
                states.iter().position(|s| s == n).ok_or_else(|| {
                    v.msg(
                        src,
                        format!(
                            "no state named {}{}; the states are {}",
                            truncated(n),
                            suggestion(n, &refs),
                            list(&refs)
                        ),
                    )
                })
            };
            let initial = state_of(&dt.req(src, "initial", "the initial state's name")?)?;
            let mut accepting = vec![false; states.len()];
            let acc_v = dt.req(src, "accepting", "an array of accepting state names")?;
            for e in acc_v.array(src, "an array of accepting state names")? {
                accepting[state_of(&e)?] = true;
            }
            let label_of = |v: &Val| -> R<usize> {
                let n = v.str(src, "a region name or `else`")?;
                alphabet.iter().position(|a| a == n).ok_or_else(|| {
                    v.msg(
                        src,
                        format!(
                            "label {} is no region{}; the labels are {} and `else`",
                            truncated(n),
                            suggestion(n, &names),
                            list(&names)
                        ),
                    )
                })
            };
            let tv = dt.req(src, "transitions", "an array of [from, label, to] triples")?;
            let mut transitions = Vec::new();
            for e in tv.array(src, "an array of [from, label, to] triples")? {
                let parts = e.array(
                    src,
                    "a transition [\"from\", \"label\", \"to\"] (label: a region, `else`, or an array of them)",
                )?;
                let [from, label, to] = parts.as_slice() else {
                    return Err(e.msg(
                        src,
                        format!(
                            "a transition has 3 entries [from, label, to], found {}",
                            parts.len()
                        ),
                    ));
                };
                let (q, r) = (state_of(from)?, state_of(to)?);
                let letters: Vec<usize> = match label.array(src, "") {
                    Ok(ls) => ls.iter().map(label_of).collect::<R<Vec<_>>>()?,
                    Err(_) => vec![label_of(label)?],
                };
                for a in letters {
                    if let Some(&(_, _, old)) = transitions
                        .iter()
                        .find(|&&(f, l, _): &&(usize, usize, usize)| f == q && l == a)
                    {
                        if old != r {
                            return Err(e.msg(
                                src,
                                format!(
                                    "non-deterministic transition: state `{}` on `{}` goes to both `{}` and `{}`",
                                    states[q], alphabet[a], states[old], states[r]
                                ),
                            ));
                        }
                    }
                    transitions.push((q, a, r));
                }
            }
            let d =
                Dfa::from_transitions(states, alphabet.clone(), initial, accepting, &transitions)
                    .map_err(|e| sv.msg(src, e.to_string()))?;
            d.check_nonempty().map_err(|e| sv.msg(src, e.to_string()))?;
            ("inline".to_string(), d)
        }
    };
    let horizon = t
        .req(
            src,
            "horizon",
            "the horizon M in steps (a positive integer)",
        )?
        .int_in(
            src,
            1,
            100_000,
            "a positive integer horizon M (steps, at most 100000)",
        )? as u32;
    let iv = t.req(
        src,
        "initial",
        "an array of initial region names whose bounds are reported, such as [\"p1\"]",
    )?;
    let mut initial = Vec::new();
    for e in iv.array(src, "an array of initial region names such as [\"p1\"]")? {
        let n = e.str(src, "a region name as a string")?;
        if !names.contains(&n) {
            return Err(e.msg(
                src,
                format!(
                    "no region named {}{}; the regions are {}",
                    truncated(n),
                    suggestion(n, &names),
                    list(&names)
                ),
            ));
        }
        if initial.iter().any(|s: &String| s == n) {
            return Err(e.msg(src, format!("`{n}` is listed twice")));
        }
        initial.push(n.to_string());
    }
    if initial.is_empty() {
        return Err(iv.msg(src, "no initial regions; expected at least one region name"));
    }
    Ok(SpecTask {
        source,
        dfa,
        horizon,
        initial,
    })
}

/// The task `smallgain csbc` certifies for a case with a `[spec]` and no `[safety]`: the first
/// partition set's (initial region, target regions, largest horizon); without one, the first
/// initial region with no target.
fn safety_of_spec(sp: &SpecTask) -> Safety {
    use smallgain_spec::{complement, partition_sets, reachable_elements};
    let c = complement(&sp.dfa);
    let labels: Vec<usize> = sp.initial.iter().filter_map(|p| c.letter(p)).collect();
    let els = reachable_elements(&c, sp.horizon as usize, &labels);
    let parts = partition_sets(&c, &els);
    let regions_of = |ls: &[usize]| -> Vec<String> {
        ls.iter()
            .map(|&l| c.alphabet[l].clone())
            .filter(|a| a != smallgain_spec::ELSE)
            .collect()
    };
    match parts.first() {
        Some(g) => Safety {
            initial: regions_of(&g.initial_letters)
                .into_iter()
                .next()
                .unwrap_or_else(|| sp.initial[0].clone()),
            unsafe_regions: regions_of(&g.target_letters),
            horizon: g.max_horizon.max(1),
        },
        None => Safety {
            initial: sp.initial[0].clone(),
            unsafe_regions: Vec::new(),
            horizon: sp.horizon,
        },
    }
}

fn network(src: &Src, t: &Tbl) -> R<(Network, Option<Coupling>)> {
    t.deny_unknown(src, &["count", "topology", "coupling"])?;
    let count = match t.get("count") {
        None => 1,
        Some(v) => v.int_in(src, 1, i64::MAX, "a positive integer number of subsystems")? as usize,
    };
    if let Some(cv) = t.get("coupling") {
        if let Some(tv) = t.get("topology") {
            return Err(tv.msg(
                src,
                "a monolithic network (`coupling`) derives its topology from the matrix; remove `topology`",
            ));
        }
        let c = coupling(src, &cv, count)?;
        let network = Network {
            count,
            topology: Topology::Edges(c.edges.iter().map(|e| (e.0, e.1)).collect()),
        };
        return Ok((network, Some(c)));
    }
    let topology = match t.get("topology") {
        None => Topology::Ring,
        Some(v) => topology(src, &v, count)?,
    };
    Ok((Network { count, topology }, None))
}

/// `coupling = { matrix = "A.txt" | entries = "A.txt" | entries = [[i, j, a], ...], state = "x" }`.
fn coupling(src: &Src, v: &Val, count: usize) -> R<Coupling> {
    let t = v.table(
        src,
        "a coupling table such as { matrix = \"A.txt\", state = \"T\" }",
    )?;
    t.deny_unknown(src, &["matrix", "entries", "state"])?;
    let state_v = t.req(src, "state", "the coupled state, e.g. state = \"T\"")?;
    let state = state_v
        .str(src, "the name of the coupled state")?
        .to_string();
    let (m, e) = (t.get("matrix"), t.get("entries"));
    let (diagonal, edges) = match (m, e) {
        (Some(m), None) => read_coupling_file(src, &m, count, monolithic::parse_matrix)?,
        (None, Some(e)) if matches!(e.node, Node::Value(Value::String(_))) => {
            read_coupling_file(src, &e, count, monolithic::parse_entries)?
        }
        (None, Some(e)) => {
            let mut text = String::new();
            for item in e.array(src, "an array of `[row, column, value]` entries or a file name")? {
                let triple = item.array(src, "an entry `[row, column, value]`")?;
                if triple.len() != 3 {
                    return Err(item.bad(src, "an entry `[row, column, value]`"));
                }
                let max = i64::try_from(count).unwrap_or(i64::MAX) - 1;
                let idx = format!("a node index from 0 to {max} (`network.count` is {count})");
                let i = triple[0].int_in(src, 0, max, &idx)?;
                let j = triple[1].int_in(src, 0, max, &idx)?;
                let a = triple[2].num(src)?;
                text.push_str(&format!("{i} {j} {a:e}\n"));
            }
            monolithic::parse_entries(&text, count).map_err(|err| e.msg(src, err.message))?
        }
        (Some(_), Some(second)) => {
            return Err(second.msg(src, "give either `matrix` or `entries`, not both"))
        }
        (None, None) => {
            return Err(v.msg(
                src,
                "expected `matrix = \"file\"` (dense) or `entries = \"file\"` / `entries = [[row, column, value], ...]`",
            ))
        }
    };
    Ok(Coupling {
        n: count,
        diagonal,
        edges,
        state,
    })
}

type CouplingParser = fn(&str, usize) -> Result<monolithic::Entries, monolithic::CouplingFileError>;

/// Reads a coupling file named at `v` (relative to the case file's folder).
fn read_coupling_file(
    src: &Src,
    v: &Val,
    count: usize,
    parse: CouplingParser,
) -> R<monolithic::Entries> {
    let name = v.str(src, "a file name")?;
    let path = Path::new(src.file)
        .parent()
        .unwrap_or(Path::new(""))
        .join(name);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| v.msg(src, format!("cannot read {}: {e}", path.display())))?;
    parse(&text, count).map_err(|e| CaseError::Invalid {
        file: path.display().to_string(),
        line: e.line,
        column: e.column,
        key: String::new(),
        message: e.message,
    })
}

fn topology(src: &Src, v: &Val, count: usize) -> R<Topology> {
    let expected = "`ring`, `complete`, `star`, `{ grid2d = [rows, cols] }` or \
                    `{ edges = [[from, to], ...] }`";
    if let Node::Value(Value::String(s)) = v.node {
        return match s.value().as_str() {
            "ring" => Ok(Topology::Ring),
            "complete" => Ok(Topology::Complete),
            "star" => Ok(Topology::Star),
            other => Err(v.msg(
                src,
                format!("unknown topology {}; expected {expected}", truncated(other)),
            )),
        };
    }
    let t = v.table(src, &format!("a topology: {expected}"))?;
    let inner = t.one_of(src, &["grid2d", "edges"], "a topology table")?;
    if inner.name == "grid2d" {
        let items = inner.array(src, "`[rows, cols]`")?;
        if items.len() != 2 {
            return Err(inner.bad(src, "`[rows, cols]` (two positive integers)"));
        }
        let rows = items[0].int_in(src, 1, i64::MAX, "a positive number of rows")? as usize;
        let cols = items[1].int_in(src, 1, i64::MAX, "a positive number of columns")? as usize;
        if rows.checked_mul(cols) != Some(count) {
            return Err(inner.msg(
                src,
                format!(
                    "a {rows} x {cols} grid has {} nodes but `network.count` is {count}; \
                     expected rows * cols = count",
                    rows as u128 * cols as u128
                ),
            ));
        }
        return Ok(Topology::Grid2d { rows, cols });
    }
    let edges_v = inner.array(src, "an array of `[from, to]` pairs")?;
    let mut edges = Vec::with_capacity(edges_v.len());
    for e in &edges_v {
        let pair = e.array(src, "an edge `[from, to]` of two subsystem indices")?;
        if pair.len() != 2 {
            return Err(e.bad(src, "an edge `[from, to]` of two subsystem indices"));
        }
        let max = i64::try_from(count).unwrap_or(i64::MAX) - 1;
        let idx = format!("a subsystem index from 0 to {max} (`network.count` is {count})");
        let from = pair[0].int_in(src, 0, max, &idx)? as usize;
        let to = pair[1].int_in(src, 0, max, &idx)? as usize;
        if from == to {
            return Err(e.msg(
                src,
                format!("edge [{from}, {to}] connects a subsystem to itself"),
            ));
        }
        if edges.contains(&(from, to)) {
            return Err(e.msg(src, format!("duplicate edge [{from}, {to}]")));
        }
        edges.push((from, to));
    }
    Ok(Topology::Edges(edges))
}

/// The names in an optional string array `key`, declared in `role`.
fn declare_names(src: &Src, t: &Tbl, key: &str, role: Role, syms: &mut Symbols) -> R<Vec<String>> {
    let mut names = Vec::new();
    let Some(v) = t.get(key) else {
        return Ok(names);
    };
    let expected = format!("an array of {} names such as [\"x\"]", role.plural());
    for e in v.array(src, &expected)? {
        let name = e.str(src, &format!("the name of {} as a string", role.name()))?;
        syms.declare(src, &e, e.at, name, role)?;
        names.push(name.to_string());
    }
    Ok(names)
}

fn subsystem(src: &Src, t: &Tbl, network: &Network) -> R<(SubsystemTemplate, Symbols)> {
    t.deny_unknown(
        src,
        &[
            "states",
            "inputs",
            "internal_inputs",
            "parameters",
            "uncertain",
            "outputs",
            "noise",
            "dynamics",
            "sets",
            "unconnected",
        ],
    )?;
    let mut syms = Symbols::default();
    let states_v = t.req(src, "states", "an array of state names such as [\"x\"]")?;
    let states = declare_names(src, t, "states", Role::State, &mut syms)?;
    if states.is_empty() {
        return Err(states_v.msg(src, "no states; expected at least one state name"));
    }
    let inputs = declare_names(src, t, "inputs", Role::Input, &mut syms)?;
    let internal_inputs = declare_names(src, t, "internal_inputs", Role::InternalInput, &mut syms)?;
    let unconnected = match t.get("unconnected") {
        None => None,
        Some(v) => Some(unconnected_value(src, &v)?),
    };

    let mut parameters = BTreeMap::new();
    if let Some(v) = t.get("parameters") {
        let pt = v.table(src, "a table of parameter values such as { a = 0.5 }")?;
        for e in pt.entries() {
            syms.declare(src, &e, e.key_at, &e.name, Role::Parameter)?;
            parameters.insert(e.name.clone(), e.num(src)?);
        }
    }
    let mut uncertain = Vec::new();
    if let Some(v) = t.get("uncertain") {
        let ut = v.table(
            src,
            "a table of uncertain parameters such as { d = [-1, 1] }",
        )?;
        for e in ut.entries() {
            syms.declare(src, &e, e.key_at, &e.name, Role::Uncertain)?;
            uncertain.push((e.name.clone(), e.interval(src)?));
        }
    }
    let mut noise = Vec::new();
    if let Some(v) = t.get("noise") {
        let nt = v.table(src, "a table of noise variables such as { s = \"normal\" }")?;
        for e in nt.entries() {
            syms.declare(src, &e, e.key_at, &e.name, Role::Noise)?;
            noise.push((e.name.clone(), distribution(src, &e)?));
        }
    }

    // Outputs h(x).
    let mut outputs = Vec::new();
    let mut outputs_text = Vec::new();
    let outputs_v = t.get("outputs");
    if let Some(v) = &outputs_v {
        let rules = ExprRules {
            what: "an output",
            allowed: &STATE_ROLES,
            polynomial_in: None,
        };
        for e in v.array(src, "an array of output expressions such as [\"x\"]")? {
            let c = expression(src, &e, &syms, &parameters, &rules)?;
            outputs.push(c.expr);
            outputs_text.push(c.text);
        }
    }
    if !internal_inputs.is_empty() {
        let iv = t.get("internal_inputs");
        let at = iv.as_ref().map_or(t.at, |v| v.at);
        let key = join(&t.key, "internal_inputs");
        let n_in = internal_inputs.len();
        let n_out = outputs.len();
        if n_out == 0 {
            return Err(src.err(
                at,
                &key,
                "internal inputs are bound to the neighbours' outputs, but `outputs` is empty; \
                 expected `outputs = [...]` (what each subsystem sends its neighbours)",
            ));
        }
        let neighbours = match network.topology {
            Topology::Ring => Some(2),
            Topology::Complete => Some(network.count - 1),
            _ => None,
        };
        if let Some(k) = neighbours {
            if Some(n_in) != k.checked_mul(n_out) {
                return Err(src.err(
                    at,
                    &key,
                    format!(
                        "{n_in} internal input(s), but in a `{}` network each subsystem receives \
                         {k} neighbour(s) x {n_out} output(s); expected {} internal inputs",
                        if network.topology == Topology::Ring {
                            "ring"
                        } else {
                            "complete"
                        },
                        k as u128 * n_out as u128
                    ),
                ));
            }
        } else if n_in % n_out != 0 {
            return Err(src.err(
                at,
                &key,
                format!(
                    "{n_in} internal input(s) is not a multiple of the {n_out} output(s); each \
                     neighbour contributes all its outputs"
                ),
            ));
        } else {
            in_degrees_fit(
                src,
                t,
                &key,
                at,
                network,
                n_in / n_out,
                unconnected.is_some(),
            )?;
        }
    }

    // Dynamics.
    let dyn_v = t.req(
        src,
        "dynamics",
        "the `[subsystem.dynamics]` table, one entry per state",
    )?;
    let dt = dyn_v.table(src, "a table with one update expression per state")?;
    let rules = ExprRules {
        what: "the dynamics",
        allowed: &ALL_ROLES,
        polynomial_in: None,
    };
    let mut by_state = BTreeMap::new();
    for e in dt.entries() {
        if syms.role(&e.name) != Some(Role::State) {
            let what = match syms.role(&e.name) {
                Some(r) => format!("`{}` is {}, not a state", e.name, r.name()),
                None => format!("`{}` is not a state", e.name),
            };
            return Err(src.err(
                e.key_at,
                &e.key,
                format!(
                    "{what}; dynamics are given per state (states: {})",
                    list_owned(&states)
                ),
            ));
        }
        by_state.insert(
            e.name.clone(),
            expression(src, &e, &syms, &parameters, &rules)?,
        );
    }
    let mut dynamics = Vec::new();
    let mut dynamics_text = Vec::new();
    for s in &states {
        let Some(c) = by_state.remove(s) else {
            return Err(src.err(
                dt.at,
                &join(&dt.key, s),
                format!(
                    "missing the dynamics of state `{s}`; every state needs an update expression"
                ),
            ));
        };
        dynamics.push(c.expr);
        dynamics_text.push(c.text);
    }

    // Sets.
    let sets_v = t.req(src, "sets", "the `[subsystem.sets]` table")?;
    let st = sets_v.table(src, "the `[subsystem.sets]` table")?;
    st.deny_unknown(
        src,
        &["state", "state_inequalities", "input", "internal_input"],
    )?;
    let state_v = st.req(
        src,
        "state",
        "the state set: a box such as { x = [0, 1] } or an array of boxes",
    )?;
    let mut state_set = SetSpec {
        boxes: boxes(src, &state_v, &states, Role::State)?,
        ..SetSpec::default()
    };
    if let Some(v) = st.get("state_inequalities") {
        inequalities(src, &v, &syms, &parameters, &mut state_set)?;
    }
    let input_set = match st.get("input") {
        Some(v) => boxset(src, &v, &inputs, Role::Input)?,
        None if inputs.is_empty() => BoxSet::default(),
        None => {
            return Err(src.err(
                st.at,
                &join(&st.key, "input"),
                format!(
                    "missing the input set; expected a box over the inputs {} such as \
                     {{ {} = [0, 1] }}",
                    list_owned(&inputs),
                    inputs[0]
                ),
            ))
        }
    };
    let internal_input_set = match st.get("internal_input") {
        Some(v) => Some(boxset(src, &v, &internal_inputs, Role::InternalInput)?),
        None => None,
    };

    Ok((
        SubsystemTemplate {
            states,
            inputs,
            internal_inputs,
            noise,
            parameters,
            uncertain,
            dynamics,
            dynamics_text,
            outputs,
            outputs_text,
            state_set,
            input_set,
            internal_input_set,
            unconnected,
        },
        syms,
    ))
}

/// `unconnected = <number>` or `unconnected = "free"`.
fn unconnected_value(src: &Src, v: &Val) -> R<Unconnected> {
    if let Node::Value(Value::String(s)) = v.node {
        return match s.value().as_str() {
            "free" => Ok(Unconnected::Free),
            _ => Err(v.bad(
                src,
                "a number (the value of an internal input no neighbour feeds) or \"free\" (any value in W)",
            )),
        };
    }
    v.num(src).map(Unconnected::Value)
}

/// For topologies whose in-degree varies (grid, star, edges): every subsystem has at most
/// `groups` in-neighbours, and fewer only if the template says what unfed inputs take.
fn in_degrees_fit(
    src: &Src,
    t: &Tbl,
    key: &str,
    at: usize,
    network: &Network,
    groups: usize,
    has_unconnected: bool,
) -> R<()> {
    let degree = |i| crate::topology::in_degree(network, i);
    if let Some(i) = (0..network.count).find(|&i| degree(i) > groups) {
        return Err(src.err(
            at,
            key,
            format!(
                "subsystem {i} has {} in-neighbours but the template has internal inputs for \
                 {groups}; expected one group of internal inputs (one per output) per \
                 in-neighbour",
                degree(i)
            ),
        ));
    }
    if !has_unconnected {
        if let Some(i) = (0..network.count).find(|&i| degree(i) < groups) {
            return Err(src.err(
                t.at,
                &join(&t.key, "unconnected"),
                format!(
                    "subsystem {i} has {} in-neighbour(s) but the template has internal inputs \
                     for {groups}; say what the unfed internal inputs are: `unconnected = <number>` \
                     (a fixed value, e.g. the temperature beyond a boundary wall) or \
                     `unconnected = \"free\"` (any value in W)",
                    degree(i)
                ),
            ));
        }
    }
    Ok(())
}

fn distribution(src: &Src, v: &Val) -> R<Distribution> {
    let expected = "a distribution: \"normal\" (standard), { normal = [mean, std] }, \
                    { uniform = [a, b] } or { moments = [m1, m2, ...] }";
    if let Node::Value(Value::String(s)) = v.node {
        return match s.value().as_str() {
            "normal" => Ok(Distribution::StandardNormal),
            other => Err(v.msg(
                src,
                format!(
                    "unknown distribution {}; expected {expected}",
                    truncated(other)
                ),
            )),
        };
    }
    if !v.is_table() {
        return Err(v.bad(src, expected));
    }
    let t = v.table(src, expected)?;
    let inner = t.one_of(
        src,
        &["normal", "uniform", "moments"],
        "a distribution table",
    )?;
    match inner.name.as_str() {
        "normal" => {
            let (mean, std) = inner.pair(src, "`[mean, std]` (two finite numbers)")?;
            if std < 0.0 {
                return Err(inner.msg(
                    src,
                    format!(
                        "negative standard deviation {std}; expected `[mean, std]` with std >= 0"
                    ),
                ));
            }
            Ok(Distribution::Normal { mean, std })
        }
        "uniform" => {
            let (a, b) = inner.pair(src, "`[a, b]` (two finite numbers)")?;
            if a >= b {
                return Err(inner.msg(
                    src,
                    format!(
                        "uniform on [{a}, {b}] is empty or a point; expected `[a, b]` with a < b"
                    ),
                ));
            }
            Ok(Distribution::Uniform { a, b })
        }
        _ => Ok(Distribution::RawMoments(inner.numbers(
            src,
            "a non-empty array of raw moments `[E s, E s^2, ...]`",
        )?)),
    }
}

/// A box over `vars` (every one bounded, nothing else).
fn boxset(src: &Src, v: &Val, vars: &[String], role: Role) -> R<BoxSet> {
    let example = vars.first().map_or("x", String::as_str);
    let t = v.table(
        src,
        &format!("a box: a table of intervals such as {{ {example} = [0, 1] }}"),
    )?;
    let mut found = BTreeMap::new();
    for e in t.entries() {
        if !vars.contains(&e.name) {
            return Err(src.err(
                e.key_at,
                &e.key,
                format!(
                    "`{}` is not {}{}; this box may bound only the {} {}",
                    e.name,
                    role.name(),
                    suggestion(
                        &e.name,
                        &vars.iter().map(String::as_str).collect::<Vec<_>>()
                    ),
                    role.plural(),
                    list_owned(vars)
                ),
            ));
        }
        found.insert(e.name.clone(), e.interval(src)?);
    }
    let mut bounds = Vec::new();
    for var in vars {
        match found.get(var) {
            Some(&i) => bounds.push((var.clone(), i)),
            None => {
                return Err(src.err(
                    t.at,
                    &t.key,
                    format!(
                        "the box does not bound {} `{var}`; expected an interval for each of the \
                         {} {}",
                        role.name(),
                        role.plural(),
                        list_owned(vars)
                    ),
                ))
            }
        }
    }
    Ok(BoxSet { bounds })
}

/// One box (a table) or a union (a non-empty array of tables).
fn boxes(src: &Src, v: &Val, vars: &[String], role: Role) -> R<Vec<BoxSet>> {
    if v.is_table() {
        return Ok(vec![boxset(src, v, vars, role)?]);
    }
    let items = v.array(src, "a box such as { x = [0, 1] } or an array of boxes")?;
    if items.is_empty() {
        return Err(v.msg(src, "empty union of boxes; expected at least one box"));
    }
    items.iter().map(|b| boxset(src, b, vars, role)).collect()
}

fn inequalities(
    src: &Src,
    v: &Val,
    syms: &Symbols,
    params: &BTreeMap<String, f64>,
    set: &mut SetSpec,
) -> R<()> {
    let rules = ExprRules {
        what: "an inequality g(x) >= 0",
        allowed: &STATE_ROLES,
        polynomial_in: Some(&[Role::State]),
    };
    for e in v.array(
        src,
        "an array of polynomial strings g(x), each meaning g(x) >= 0",
    )? {
        let c = expression(src, &e, syms, params, &rules)?;
        set.ineqs.push(c.expr);
        set.ineq_text.push(c.text);
    }
    Ok(())
}

fn heterogeneity(src: &Src, t: &Tbl, sub: &SubsystemTemplate, syms: &Symbols) -> R<Heterogeneity> {
    let mut h = Heterogeneity::default();
    let mut seed = None;
    let mut random = None;
    let names: Vec<&str> = sub.parameters.keys().map(String::as_str).collect();
    for e in t.entries() {
        if e.name == "seed" {
            seed = Some(e.int_in(src, 0, i64::MAX, "a non-negative integer seed")? as u64);
            continue;
        }
        if !sub.parameters.contains_key(&e.name) {
            let what = match syms.role(&e.name) {
                Some(r) => format!("`{}` is {}, not a parameter", e.name, r.name()),
                None => format!("there is no parameter `{}`", e.name),
            };
            return Err(src.err(
                e.key_at,
                &e.key,
                format!(
                    "{what}{}; heterogeneity varies the entries of `subsystem.parameters` ({})",
                    suggestion(&e.name, &names),
                    list(&names)
                ),
            ));
        }
        let dt = e.table(
            src,
            "a draw: { scale_uniform = [a, b] }, { uniform = [a, b] } or { list = [...] }",
        )?;
        let inner = dt.one_of(src, &["scale_uniform", "uniform", "list"], "a draw")?;
        let draw = match inner.name.as_str() {
            "list" => Draw::List(inner.numbers(src, "a non-empty array of values")?),
            kind => {
                let iv = inner.interval(src)?;
                random.get_or_insert(e.key_at);
                if kind == "scale_uniform" {
                    Draw::ScaleUniform(iv.lo, iv.hi)
                } else {
                    Draw::Uniform(iv.lo, iv.hi)
                }
            }
        };
        h.draws.insert(e.name.clone(), draw);
    }
    match (seed, random) {
        (Some(s), _) => h.seed = s,
        (None, Some(_)) => {
            return Err(src.err(
                t.at,
                &join(&t.key, "seed"),
                "missing `seed`: random draws need an explicit integer seed (results are \
                 reproducible from it)",
            ))
        }
        (None, None) => {}
    }
    Ok(h)
}

fn regions(src: &Src, t: &Tbl, sub: &SubsystemTemplate, syms: &Symbols) -> R<Vec<Region>> {
    let mut out = Vec::new();
    for e in t.entries() {
        let rt = e.table(
            src,
            "a region: a table such as { box = { x = [0, 1] }, quantifier = \"all\" }",
        )?;
        rt.deny_unknown(src, &["box", "boxes", "inequalities", "quantifier"])?;
        let boxes_list = match (rt.get("box"), rt.get("boxes")) {
            (Some(b), None) => vec![boxset(src, &b, &sub.states, Role::State)?],
            (None, Some(bs)) => {
                let items = bs.array(src, "an array of boxes such as [{ x = [0, 1] }]")?;
                if items.is_empty() {
                    return Err(bs.msg(src, "empty union of boxes; expected at least one box"));
                }
                items
                    .iter()
                    .map(|b| boxset(src, b, &sub.states, Role::State))
                    .collect::<R<Vec<_>>>()?
            }
            (Some(_), Some(bs)) => {
                return Err(src.err(
                    bs.key_at,
                    &bs.key,
                    "a region has either `box` or `boxes`, not both",
                ))
            }
            (None, None) => return Err(src.err(
                rt.at,
                &join(&rt.key, "box"),
                "missing the region's set; expected `box = { ... }` or `boxes = [{ ... }, ...]`",
            )),
        };
        let mut set = SetSpec {
            boxes: boxes_list,
            ..SetSpec::default()
        };
        if let Some(v) = rt.get("inequalities") {
            inequalities(src, &v, syms, &sub.parameters, &mut set)?;
        }
        let quantifier = match rt.get("quantifier") {
            None => Quantifier::All,
            Some(q) => match q.str(src, "`all` or `any`")? {
                "all" => Quantifier::All,
                "any" => Quantifier::Any,
                other => {
                    return Err(q.msg(
                        src,
                        format!(
                            "unknown quantifier {}; expected `all` (every subsystem in the set) \
                             or `any` (some subsystem in the set)",
                            truncated(other)
                        ),
                    ))
                }
            },
        };
        out.push(Region {
            name: e.name.clone(),
            quantifier,
            set,
        });
    }
    if out.is_empty() {
        return Err(src.err(
            t.at,
            &t.key,
            "no regions; expected at least the initial and an unsafe region",
        ));
    }
    Ok(out)
}

fn safety(src: &Src, t: &Tbl, regions: &[Region]) -> R<Safety> {
    t.deny_unknown(src, &["initial", "unsafe", "horizon"])?;
    let names: Vec<&str> = regions.iter().map(|r| r.name.as_str()).collect();
    let region = |v: &Val| -> R<String> {
        let name = v.str(src, "a region name as a string")?;
        if !names.contains(&name) {
            return Err(v.msg(
                src,
                format!(
                    "no region named {}{}; the regions are {}",
                    truncated(name),
                    suggestion(name, &names),
                    list(&names)
                ),
            ));
        }
        Ok(name.to_string())
    };
    let initial_v = t.req(src, "initial", "the name of the initial region")?;
    let initial = region(&initial_v)?;
    let unsafe_v = t.req(src, "unsafe", "an array of unsafe region names")?;
    let mut unsafe_regions = Vec::new();
    for e in unsafe_v.array(src, "an array of unsafe region names such as [\"p1\"]")? {
        let name = region(&e)?;
        if name == initial {
            return Err(e.msg(
                src,
                format!("`{name}` is the initial region; it cannot also be unsafe"),
            ));
        }
        if unsafe_regions.contains(&name) {
            return Err(e.msg(src, format!("`{name}` is listed twice")));
        }
        unsafe_regions.push(name);
    }
    if unsafe_regions.is_empty() {
        return Err(unsafe_v.msg(src, "no unsafe regions; expected at least one region name"));
    }
    let horizon = t
        .req(src, "horizon", "the horizon in steps (a positive integer)")?
        .int_in(
            src,
            1,
            i64::from(u32::MAX),
            "a positive integer horizon (steps)",
        )? as u32;
    Ok(Safety {
        initial,
        unsafe_regions,
        horizon,
    })
}

fn synthesis(src: &Src, t: &Tbl, sub: &SubsystemTemplate, syms: &Symbols) -> R<SynthesisOptions> {
    t.deny_unknown(
        src,
        &[
            "barrier_degree",
            "controller_degree",
            "method",
            "controller",
            "gain_budget",
            "margin",
            "multiplier_degree",
        ],
    )?;
    let mut o = SynthesisOptions::default();
    let max = i64::from(MAX_DEGREE);
    if let Some(v) = t.get("barrier_degree") {
        let d = v.int_in(
            src,
            2,
            max,
            &format!("an even barrier degree from 2 to {max}"),
        )?;
        if d % 2 != 0 {
            return Err(v.msg(
                src,
                format!("odd barrier degree {d}; expected an even degree (a barrier must be bounded below)"),
            ));
        }
        o.barrier_degree = d as u32;
    }
    if let Some(v) = t.get("controller_degree") {
        o.controller_degree =
            v.int_in(src, 0, max, &format!("a controller degree from 0 to {max}"))? as u32;
    }
    if let Some(v) = t.get("method") {
        // `sos` names the default SOS method (`search`); `cegis` is issue 8's method.
        o.method = match v.str(src, "`search`, `sos`, `fixed`, `relaxation` or `cegis`")? {
            "search" | "sos" => ControllerMethod::Search,
            "fixed" => ControllerMethod::Fixed,
            "relaxation" => ControllerMethod::Relaxation,
            "cegis" => ControllerMethod::Cegis,
            other => {
                return Err(v.msg(
                    src,
                    format!(
                        "unknown method {}{}; expected `search` (alias `sos`), `fixed`, `relaxation` or `cegis`",
                        truncated(other),
                        suggestion(other, &["search", "sos", "fixed", "relaxation", "cegis"])
                    ),
                ))
            }
        };
    }
    if let Some(v) = t.get("gain_budget") {
        let g = v.num(src)?;
        if !(g > 0.0 && g < 1.0) {
            return Err(v.msg(
                src,
                format!("gain budget {g} is outside (0, 1); expected 0 < gain_budget < 1"),
            ));
        }
        o.gain_budget = g;
    }
    if let Some(v) = t.get("margin") {
        let m = v.num(src)?;
        if m < 0.0 {
            return Err(v.msg(src, format!("negative margin {m}; expected margin >= 0")));
        }
        o.margin = m;
    }
    if let Some(v) = t.get("multiplier_degree") {
        let d = v.int_in(
            src,
            0,
            max,
            &format!("an even multiplier degree from 0 to {max}"),
        )?;
        if d % 2 != 0 {
            return Err(v.msg(
                src,
                format!("odd multiplier degree {d}; SOS multipliers have even degree"),
            ));
        }
        o.multiplier_degree = Some(d as u32);
    }
    match t.get("controller") {
        Some(v) => {
            if o.method == ControllerMethod::Relaxation {
                return Err(src.err(
                    v.key_at,
                    &v.key,
                    "method `relaxation` does not use a controller; remove `controller` or use \
                     method `search` (which starts from it) or `fixed`",
                ));
            }
            let ct = v.table(
                src,
                "a table with one expression per input such as { u = \"-x\" }",
            )?;
            let rules = ExprRules {
                what: "a controller",
                allowed: &STATE_ROLES,
                polynomial_in: Some(&[Role::State]),
            };
            let mut by_input = BTreeMap::new();
            for e in ct.entries() {
                if !sub.inputs.contains(&e.name) {
                    let what = match syms.role(&e.name) {
                        Some(r) => format!("`{}` is {}, not an external input", e.name, r.name()),
                        None => format!("`{}` is not an external input", e.name),
                    };
                    return Err(src.err(
                        e.key_at,
                        &e.key,
                        format!(
                            "{what}; a controller gives one expression per input (inputs: {})",
                            list_owned(&sub.inputs)
                        ),
                    ));
                }
                let c = expression(src, &e, syms, &sub.parameters, &rules)?;
                if o.method == ControllerMethod::Search {
                    if let Some(d) = c.degree.filter(|&d| d > u64::from(o.controller_degree)) {
                        return Err(e.msg(
                            src,
                            format!(
                                "the starting controller has degree {d} but `controller_degree` \
                                 is {}; the search cannot start outside its controller space",
                                o.controller_degree
                            ),
                        ));
                    }
                }
                by_input.insert(e.name.clone(), c);
            }
            let mut exprs = Vec::new();
            let mut texts = Vec::new();
            for u in &sub.inputs {
                let Some(c) = by_input.remove(u) else {
                    return Err(src.err(
                        ct.at,
                        &join(&ct.key, u),
                        format!("missing the controller of input `{u}`; every input needs one"),
                    ));
                };
                exprs.push(c.expr);
                texts.push(c.text);
            }
            o.controller = Some(exprs);
            o.controller_text = Some(texts);
        }
        None if matches!(o.method, ControllerMethod::Fixed | ControllerMethod::Cegis)
            && sub.inputs.is_empty() =>
        {
            o.controller = Some(Vec::new());
            o.controller_text = Some(Vec::new());
        }
        None if matches!(o.method, ControllerMethod::Fixed | ControllerMethod::Cegis) => {
            return Err(src.err(
                t.at,
                &join(&t.key, "controller"),
                format!(
                    "method `{}` needs a controller; expected `controller = {{ {} = \"...\" }}` \
                     with one expression per input",
                    if o.method == ControllerMethod::Cegis {
                        "cegis"
                    } else {
                        "fixed"
                    },
                    sub.inputs[0]
                ),
            ))
        }
        None => {}
    }
    Ok(o)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::fmt::Write as _;

    const ROOM: &str = include_str!("../../../examples/room.toml");
    const ROOM_HET: &str = include_str!("../../../examples/room-heterogeneous.toml");
    const KURAMOTO: &str = include_str!("../../../examples/kuramoto.toml");
    const INFEASIBLE: &str = include_str!("../../../examples/infeasible.toml");
    const KURAMOTO_SPEC: &str = include_str!("../../../examples/kuramoto-spec.toml");
    const ROOM_SPEC: &str = include_str!("../../../examples/room-spec.toml");

    /// A small valid case; tests splice mistakes into it.
    const BASE: &str = r#"name = "base"

[network]
count = 3
topology = "ring"

[subsystem]
states = ["x"]
inputs = ["u"]
internal_inputs = ["w1", "w2"]
parameters = { a = 0.5, b = 2.0 }
outputs = ["x"]
noise = { s = "normal" }

[subsystem.dynamics]
x = "a*x + u + 0.1*(w1 + w2) + s"

[subsystem.sets]
state = { x = [0, 10] }
input = { u = [-1, 1] }

[regions]
p0 = { box = { x = [4, 5] } }
p1 = { box = { x = [0, 1] }, quantifier = "any" }

[safety]
initial = "p0"
unsafe = ["p1"]
horizon = 5

[synthesis]
barrier_degree = 2
"#;

    fn ok(text: &str) -> Case {
        match parse(text, "t.toml") {
            Ok(c) => c,
            Err(e) => panic!("unexpected error: {e}"),
        }
    }

    fn err(text: &str) -> CaseError {
        match parse(text, "t.toml") {
            Ok(_) => panic!("expected an error for:\n{text}"),
            Err(e) => e,
        }
    }

    /// `BASE` with the first occurrence of `from` replaced by `to`.
    fn edit(from: &str, to: &str) -> String {
        assert!(BASE.contains(from), "BASE lacks {from:?}");
        BASE.replacen(from, to, 1)
    }

    /// The error of `text` is at `line` and `key`, and its message contains every needle.
    fn check(text: &str, line: usize, key: &str, needles: &[&str]) -> CaseError {
        let e = err(text);
        let shown = e.to_string();
        assert_eq!(e.line(), Some(line), "{shown}");
        assert_eq!(e.key(), Some(key), "{shown}");
        for n in needles {
            assert!(shown.contains(n), "{shown:?} lacks {n:?}");
        }
        assert!(shown.starts_with(&format!("t.toml:{line}:")), "{shown}");
        if !key.is_empty() {
            assert!(shown.contains(&format!("key `{key}`: ")), "{shown}");
        }
        e
    }

    fn line_of(text: &str, needle: &str) -> usize {
        let at = text.find(needle).expect("needle");
        text[..at].matches('\n').count() + 1
    }

    #[test]
    fn base_parses() {
        let c = ok(BASE);
        assert_eq!(c.network.count, 3);
        assert_eq!(c.subsystem.states, vec!["x"]);
        assert_eq!(c.regions[0].quantifier, Quantifier::All);
        assert_eq!(c.synthesis, SynthesisOptions::default());
        assert!(c.subsystem.internal_input_set.is_none());
    }

    #[test]
    fn room_example_is_the_paper_case() {
        let c = ok(ROOM);
        assert_eq!(c.network.count, 1000);
        assert_eq!(c.network.topology, Topology::Ring);
        let s = &c.subsystem;
        assert_eq!(s.states, vec!["T"]);
        assert_eq!(s.inputs, vec!["u"]);
        assert_eq!(s.internal_inputs, vec!["w1", "w2"]);
        assert_eq!(s.parameters["eps"], 0.005);
        assert_eq!(s.parameters["TE"], -15.0);
        assert_eq!(
            s.noise,
            vec![("s".to_string(), Distribution::StandardNormal)]
        );
        assert_eq!(
            s.state_set.boxes[0].get("T"),
            Some(Interval { lo: 1.0, hi: 50.0 })
        );
        assert_eq!(s.input_set.get("u"), Some(Interval { lo: 0.0, hi: 1.0 }));
        let names: Vec<_> = c.regions.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(names, ["p0", "p1", "p2"]);
        let q: Vec<_> = c.regions.iter().map(|r| r.quantifier).collect();
        assert_eq!(q, [Quantifier::All, Quantifier::Any, Quantifier::Any]);
        assert_eq!(
            c.regions[0].set.boxes[0].get("T"),
            Some(Interval { lo: 19.5, hi: 20.0 })
        );
        assert_eq!(c.safety.initial, "p0");
        assert_eq!(c.safety.unsafe_regions, ["p1", "p2"]);
        assert_eq!(c.safety.horizon, 10);
        assert_eq!(c.synthesis.method, ControllerMethod::Search);
        assert_eq!(
            c.synthesis.controller_text.as_deref(),
            Some(&["-0.012*T + 0.8".to_string()][..])
        );
        // The dynamics at T = 20, u = 0.5, w = 20, s = 0.
        let v = c.subsystem.dynamics[0]
            .eval(&|n| match n {
                "T" | "w1" | "w2" => Some(20.0),
                "u" => Some(0.5),
                "s" => Some(0.0),
                p => c.subsystem.parameters.get(p).copied(),
            })
            .unwrap();
        let want = (1.0 - 0.01 - 0.06) * 20.0 + 0.145 * 0.5 * 25.0 + 0.005 * 40.0 - 0.9;
        assert!((v - want).abs() < 1e-12);
        // No heterogeneity: every room has the nominal parameters.
        assert_eq!(c.parameters_for(999), c.subsystem.parameters);
    }

    #[test]
    fn spec_examples_parse_and_derive_a_safety_task() {
        let k = ok(KURAMOTO_SPEC);
        let sp = k.spec.as_ref().expect("spec");
        assert_eq!(sp.horizon, 7);
        assert_eq!(sp.initial, ["p1", "p4"]);
        assert_eq!(sp.dfa.alphabet.last().map(String::as_str), Some("else"));
        // No [safety]: csbc certifies the first partition set, γ(q0, ·) from p1.
        assert_eq!(k.safety.initial, "p1");
        assert_eq!(k.safety.unsafe_regions, ["p0", "p2"]);
        assert_eq!(k.safety.horizon, 6);
        let r = ok(ROOM_SPEC);
        let sp = r.spec.as_ref().expect("spec");
        assert_eq!(sp.source, "inline");
        assert!(sp.dfa.accepts(&[0, 3, 0]));
        assert!(!sp.dfa.accepts(&[0, 1]));
        assert_eq!(r.safety.horizon, 9);
        // [safety] without [spec] is still required.
        let e = err(&ROOM.replace("[safety]", "[safetx]"));
        assert!(e.to_string().contains("safety"), "{e}");
        // An LTLf error points into the formula.
        let bad = KURAMOTO_SPEC.replace("G !(p3 | p5)", "G !(p3 | p5");
        let e = err(&bad);
        let line = line_of(&bad, "ltlf =");
        assert_eq!(e.line(), Some(line), "{e}");
        assert_eq!(e.key(), Some("spec.ltlf"), "{e}");
    }

    #[test]
    fn other_examples_parse() {
        let h = ok(ROOM_HET);
        assert_eq!(h.network.count, 100);
        assert_eq!(h.heterogeneity.draws.len(), 3);
        assert_eq!(h.heterogeneity.draws["mu"], Draw::ScaleUniform(0.9, 1.1));
        let k = ok(KURAMOTO);
        assert_eq!(k.network.topology, Topology::Complete);
        assert_eq!(
            k.subsystem.uncertain,
            vec![(
                "d".to_string(),
                Interval {
                    lo: -99.0,
                    hi: 99.0
                }
            )]
        );
        assert!(k.subsystem.internal_inputs.is_empty() && k.subsystem.outputs.is_empty());
        assert_eq!(k.regions.len(), 6);
        assert_eq!(k.safety.initial, "p1");
        assert_eq!(k.safety.unsafe_regions, ["p0", "p2"]);
        assert_eq!(k.safety.horizon, 7);
        assert_eq!(k.synthesis.barrier_degree, 4);
        let top = k.regions[5].set.boxes[0].get("theta").unwrap().hi;
        assert_eq!(top, 2.0 * std::f64::consts::PI);
        let inf = ok(INFEASIBLE);
        assert_eq!(inf.regions[1].set.boxes[0].get("T").unwrap().hi, 19.7);
    }

    #[test]
    fn load_reads_files_and_reports_io_errors() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
        for f in [
            "room.toml",
            "room-heterogeneous.toml",
            "kuramoto.toml",
            "infeasible.toml",
        ] {
            load(&dir.join(f)).unwrap_or_else(|e| panic!("{e}"));
        }
        let missing = dir.join("no-such-case.toml");
        let e = load(&missing).unwrap_err();
        assert!(matches!(e, CaseError::Io { .. }));
        assert!(e.to_string().contains("no-such-case.toml"), "{e}");
        assert_eq!(e.line(), None);
    }

    #[test]
    fn display_format() {
        let text = edit("count = 3", "count = 0");
        let e = err(&text);
        assert_eq!(
            e.to_string(),
            "t.toml:4:9: key `network.count`: expected a positive integer number of \
             subsystems, found 0"
        );
        assert_eq!(e.column(), Some(9));
        assert_eq!(e.file(), "t.toml");
        assert!(e.message().starts_with("expected a positive integer"));
    }

    #[test]
    fn toml_syntax_error() {
        let text = edit("horizon = 5", "horizon = = 5");
        let e = check(&text, line_of(BASE, "horizon"), "", &["TOML syntax error"]);
        assert_eq!(e.column(), Some(11), "{e}");
        // A duplicate key is a TOML error too, at the second occurrence.
        let text = edit("horizon = 5", "horizon = 5\nhorizon = 6");
        check(&text, line_of(BASE, "horizon") + 1, "", &["duplicate key"]);
    }

    #[test]
    fn unknown_keys_everywhere() {
        check(
            &edit("name = \"base\"", "name = \"base\"\ncolour = 1"),
            2,
            "colour",
            &["unknown key at the top level", "`subsystem`"],
        );
        check(
            &edit("count = 3", "count = 3\nsize = 3"),
            5,
            "network.size",
            &["unknown key in `network`"],
        );
        check(
            &edit("states = [\"x\"]", "states = [\"x\"]\nstate = [\"y\"]"),
            9,
            "subsystem.state",
            &["did you mean `states`?"],
        );
        check(
            &edit(
                "p0 = { box = { x = [4, 5] } }",
                "p0 = { box = { x = [4, 5] }, quantifer = \"all\" }",
            ),
            line_of(BASE, "p0 ="),
            "regions.p0.quantifer",
            &["did you mean `quantifier`?"],
        );
        check(
            &edit("barrier_degree = 2", "barrier_degree = 2\nbarier = 3"),
            line_of(BASE, "barrier_degree") + 1,
            "synthesis.barier",
            &["unknown key"],
        );
        check(
            &edit("input = { u", "inputs = { u"),
            line_of(BASE, "input = {"),
            "subsystem.sets.inputs",
            &["did you mean `input`?"],
        );
        check(
            &edit("initial = \"p0\"", "initial = \"p0\"\nstart = \"p0\""),
            line_of(BASE, "initial") + 1,
            "safety.start",
            &["unknown key"],
        );
    }

    #[test]
    fn wrong_types_and_missing_keys() {
        check(
            &edit("count = 3", "count = \"3\""),
            4,
            "network.count",
            &["found the string \"3\""],
        );
        check(
            &edit("count = 3", "count = 3.0"),
            4,
            "network.count",
            &["found the float 3"],
        );
        check(
            &edit("states = [\"x\"]", "states = \"x\""),
            8,
            "subsystem.states",
            &["expected an array of states names"],
        );
        check(
            &edit(
                "parameters = { a = 0.5, b = 2.0 }",
                "parameters = { a = \"0.5\", b = 2.0 }",
            ),
            11,
            "subsystem.parameters.a",
            &["expected a number"],
        );
        check(
            &edit("name = \"base\"\n", ""),
            1,
            "name",
            &["missing required key"],
        );
        check(
            &edit("horizon = 5\n", ""),
            line_of(BASE, "[safety]"),
            "safety.horizon",
            &["missing required key in `safety`"],
        );
        check(
            &edit(
                "[subsystem.dynamics]\nx = \"a*x + u + 0.1*(w1 + w2) + s\"\n",
                "",
            ),
            line_of(BASE, "[subsystem]"),
            "subsystem.dynamics",
            &["missing required key"],
        );
        check(
            &edit("horizon = 5", "horizon = true"),
            line_of(BASE, "horizon"),
            "safety.horizon",
            &["found the boolean true"],
        );
    }

    #[test]
    fn intervals() {
        let line = line_of(BASE, "state = {");
        let e = check(
            &edit("x = [0, 10]", "x = [5, 1]"),
            line,
            "subsystem.sets.state.x",
            &["empty interval [5, 1]", "lo <= hi"],
        );
        assert_eq!(e.column(), Some(15));
        check(
            &edit("x = [0, 10]", "x = [0, 1, 2]"),
            line,
            "subsystem.sets.state.x",
            &["an array of 3 element(s)"],
        );
        check(
            &edit("x = [0, 10]", "x = []"),
            line,
            "subsystem.sets.state.x",
            &["interval"],
        );
        check(
            &edit("x = [0, 10]", "x = 3"),
            line,
            "subsystem.sets.state.x",
            &["found the integer 3"],
        );
        check(
            &edit("x = [0, 10]", "x = [0, nan]"),
            line,
            "subsystem.sets.state.x[1]",
            &["a finite number", "NaN"],
        );
        check(
            &edit("x = [0, 10]", "x = [-inf, 1]"),
            line,
            "subsystem.sets.state.x[0]",
            &["a finite number"],
        );
        check(
            &edit("x = [0, 10]", "x = [0, \"1\"]"),
            line,
            "subsystem.sets.state.x[1]",
            &["a number"],
        );
        check(
            &edit(
                "p0 = { box = { x = [4, 5] } }",
                "p0 = { box = { x = [5, 4] } }",
            ),
            line_of(BASE, "p0 ="),
            "regions.p0.box.x",
            &["empty interval"],
        );
        // A point is a valid (degenerate) interval.
        ok(&edit("x = [4, 5] }", "x = [4, 4] }"));
    }

    #[test]
    fn undeclared_symbol_in_dynamics_is_named_and_located() {
        let text = edit("a*x + u", "a*x + u + zeta");
        let line = line_of(BASE, "x = \"a*x");
        let e = check(
            &text,
            line,
            "subsystem.dynamics.x",
            &["undeclared symbol `zeta`", "states `x`"],
        );
        // Column of `zeta` inside the string on that line: `x = "` is 5 characters.
        let in_expr = "a*x + u + ".len();
        assert_eq!(e.column(), Some(5 + in_expr + 1));
        // A syntax error inside the expression points at the offending character.
        let e = check(
            &edit("a*x + u", "a*x + * u"),
            line,
            "subsystem.dynamics.x",
            &["cannot parse"],
        );
        assert_eq!(e.column(), Some(5 + "a*x + ".len() + 1));
        // With an escape in the string the position inside cannot be mapped: the column
        // within the expression is named instead.
        let e = check(
            &edit("a*x + u", "a\\u002Ax + zeta"),
            line,
            "subsystem.dynamics.x",
            &["`zeta`", "column 7 of the expression"],
        );
        assert_eq!(e.column(), Some(5));
    }

    #[test]
    fn symbol_roles() {
        check(
            &edit("inputs = [\"u\"]", "inputs = [\"u\", \"a\"]"),
            line_of(BASE, "parameters"),
            "subsystem.parameters.a",
            &["`a` is already declared as an external input (line 9)"],
        );
        check(
            &edit("inputs = [\"u\"]", "inputs = [\"u\", \"x\"]"),
            line_of(BASE, "inputs"),
            "subsystem.inputs[1]",
            &["`x` is already declared as a state (line 8)"],
        );
        check(
            &edit("states = [\"x\"]", "states = [\"x\", \"x\"]"),
            8,
            "subsystem.states[1]",
            &["declared twice"],
        );
        check(
            &edit("states = [\"x\"]", "states = [\"2x\"]"),
            8,
            "subsystem.states[0]",
            &["invalid name"],
        );
        check(
            &edit("states = [\"x\"]", "states = [\"sin\"]"),
            8,
            "subsystem.states[0]",
            &["reserved function name"],
        );
        // Outputs may use only states and parameters.
        check(
            &edit("outputs = [\"x\"]", "outputs = [\"x + u\"]"),
            line_of(BASE, "outputs"),
            "subsystem.outputs[0]",
            &["`u` is an external input", "only states and parameters"],
        );
    }

    #[test]
    fn dynamics_entries() {
        let line = line_of(BASE, "x = \"a*x");
        check(
            &edit(
                "x = \"a*x + u + 0.1*(w1 + w2) + s\"",
                "x = \"a*x\"\nu = \"x\"",
            ),
            line + 1,
            "subsystem.dynamics.u",
            &["`u` is an external input, not a state"],
        );
        check(
            &edit("x = \"a*x + u + 0.1*(w1 + w2) + s\"", "y = \"x\""),
            line,
            "subsystem.dynamics.y",
            &["`y` is not a state"],
        );
        let two = edit("states = [\"x\"]", "states = [\"x\", \"y\"]")
            .replace(
                "state = { x = [0, 10] }",
                "state = { x = [0, 10], y = [0, 1] }",
            )
            .replace("[4, 5] }", "[4, 5], y = [0, 1] }")
            .replace("[0, 1] }, quantifier", "[0, 1], y = [0, 1] }, quantifier");
        check(
            &two,
            line_of(&two, "[subsystem.dynamics]"),
            "subsystem.dynamics.y",
            &["missing the dynamics of state `y`"],
        );
        check(
            &edit("a*x + u", "a*x + (u"),
            line,
            "subsystem.dynamics.x",
            &["`)`"],
        );
        check(
            &edit("\"a*x + u + 0.1*(w1 + w2) + s\"", "3"),
            line,
            "subsystem.dynamics.x",
            &["expected the dynamics as a string"],
        );
    }

    #[test]
    fn sets() {
        let line = line_of(BASE, "state = {");
        check(
            &edit("x = [0, 10]", "x = [0, 10], u = [0, 1]"),
            line,
            "subsystem.sets.state.u",
            &["`u` is not a state"],
        );
        let two = edit("states = [\"x\"]", "states = [\"x\", \"y\"]")
            .replace("x = \"a*x", "y = \"y\"\nx = \"a*x");
        check(
            &two,
            line_of(&two, "state = {"),
            "subsystem.sets.state",
            &["does not bound a state `y`"],
        );
        check(
            &edit("input = { u = [-1, 1] }", "input = { x = [-1, 1] }"),
            line_of(BASE, "input = {"),
            "subsystem.sets.input.x",
            &["`x` is not an external input"],
        );
        check(
            &edit("input = { u = [-1, 1] }\n", ""),
            line_of(BASE, "[subsystem.sets]"),
            "subsystem.sets.input",
            &["missing the input set"],
        );
        check(
            &edit(
                "input = { u = [-1, 1] }",
                "input = { u = [-1, 1] }\ninternal_input = { w1 = [0, 1] }",
            ),
            line_of(BASE, "input = {") + 1,
            "subsystem.sets.internal_input",
            &["does not bound an internal input `w2`"],
        );
        let union = ok(&edit(
            "state = { x = [0, 10] }",
            "state = [{ x = [0, 1] }, { x = [2, 3] }]",
        ));
        assert_eq!(union.subsystem.state_set.boxes.len(), 2);
        check(
            &edit("state = { x = [0, 10] }", "state = []"),
            line,
            "subsystem.sets.state",
            &["empty union"],
        );
        let ineq = ok(&edit(
            "state = { x = [0, 10] }",
            "state = { x = [0, 10] }\nstate_inequalities = [\"25 - x^2\"]",
        ));
        assert_eq!(ineq.subsystem.state_set.ineq_text, ["25 - x^2"]);
        check(
            &edit(
                "state = { x = [0, 10] }",
                "state = { x = [0, 10] }\nstate_inequalities = [\"1 - sin(x)\"]",
            ),
            line + 1,
            "subsystem.sets.state_inequalities[0]",
            &["`sin` is not a polynomial"],
        );
        check(
            &edit(
                "state = { x = [0, 10] }",
                "state = { x = [0, 10] }\nstate_inequalities = [\"1 - u\"]",
            ),
            line + 1,
            "subsystem.sets.state_inequalities[0]",
            &["`u` is an external input"],
        );
    }

    #[test]
    fn regions_and_safety() {
        check(
            &edit("unsafe = [\"p1\"]", "unsafe = [\"p1\", \"p7\"]"),
            line_of(BASE, "unsafe"),
            "safety.unsafe[1]",
            &["no region named \"p7\"", "`p0`, `p1`"],
        );
        check(
            &edit("initial = \"p0\"", "initial = \"p9\""),
            line_of(BASE, "initial"),
            "safety.initial",
            &["no region named"],
        );
        check(
            &edit("unsafe = [\"p1\"]", "unsafe = [\"p0\"]"),
            line_of(BASE, "unsafe"),
            "safety.unsafe[0]",
            &["initial region"],
        );
        check(
            &edit("unsafe = [\"p1\"]", "unsafe = []"),
            line_of(BASE, "unsafe"),
            "safety.unsafe",
            &["no unsafe regions"],
        );
        check(
            &edit("horizon = 5", "horizon = 0"),
            line_of(BASE, "horizon"),
            "safety.horizon",
            &["positive integer horizon", "found 0"],
        );
        check(
            &edit(
                "p0 = { box = { x = [4, 5] } }",
                "p0 = { box = { y = [4, 5] } }",
            ),
            line_of(BASE, "p0 ="),
            "regions.p0.box.y",
            &["`y` is not a state"],
        );
        check(
            &edit("quantifier = \"any\"", "quantifier = \"some\""),
            line_of(BASE, "p1 ="),
            "regions.p1.quantifier",
            &["unknown quantifier", "`any`"],
        );
        check(
            &edit(
                "p0 = { box = { x = [4, 5] } }",
                "p0 = { quantifier = \"all\" }",
            ),
            line_of(BASE, "p0 ="),
            "regions.p0.box",
            &["missing the region's set"],
        );
        let u = ok(&edit(
            "p0 = { box = { x = [4, 5] } }",
            "p0 = { boxes = [{ x = [4, 5] }, { x = [6, 7] }], inequalities = [\"x - 4\"] }",
        ));
        assert_eq!(u.regions[0].set.boxes.len(), 2);
        assert_eq!(u.regions[0].set.ineqs.len(), 1);
    }

    #[test]
    fn region_file_order_is_kept() {
        let names = ["zeta", "alpha", "mid", "b", "a"];
        let mut regions = String::new();
        for (k, n) in names.iter().enumerate() {
            let _ = writeln!(regions, "{n} = {{ box = {{ x = [{k}, {}] }} }}", k + 1);
        }
        let text = BASE
            .replace(
                "p0 = { box = { x = [4, 5] } }\np1 = { box = { x = [0, 1] }, quantifier = \"any\" }\n",
                &regions,
            )
            .replace("\"p0\"", "\"mid\"")
            .replace("\"p1\"", "\"a\"");
        let c = ok(&text);
        let got: Vec<_> = c.regions.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(got, names);
        // Sub-table form too.
        let text = BASE.replace(
            "[regions]\np0 = { box = { x = [4, 5] } }\np1 = { box = { x = [0, 1] }, quantifier = \"any\" }\n",
            "[regions.p1]\nbox = { x = [0, 1] }\nquantifier = \"any\"\n\n[regions.p0]\nbox = { x = [4, 5] }\n",
        );
        let c = ok(&text);
        let got: Vec<_> = c.regions.iter().map(|r| r.name.as_str()).collect();
        assert_eq!(got, ["p1", "p0"]);
    }

    #[test]
    fn synthesis_options() {
        let line = line_of(BASE, "barrier_degree");
        check(
            &edit("barrier_degree = 2", "barrier_degree = 3"),
            line,
            "synthesis.barrier_degree",
            &["odd barrier degree 3"],
        );
        check(
            &edit("barrier_degree = 2", "barrier_degree = 0"),
            line,
            "synthesis.barrier_degree",
            &["from 2"],
        );
        check(
            &edit("barrier_degree = 2", "gain_budget = 1.0"),
            line,
            "synthesis.gain_budget",
            &["outside (0, 1)"],
        );
        check(
            &edit("barrier_degree = 2", "gain_budget = 0"),
            line,
            "synthesis.gain_budget",
            &["outside (0, 1)"],
        );
        check(
            &edit("barrier_degree = 2", "margin = -1e-3"),
            line,
            "synthesis.margin",
            &["negative margin"],
        );
        check(
            &edit("barrier_degree = 2", "multiplier_degree = 3"),
            line,
            "synthesis.multiplier_degree",
            &["odd multiplier degree"],
        );
        check(
            &edit("barrier_degree = 2", "method = \"fixd\""),
            line,
            "synthesis.method",
            &["unknown method", "did you mean `fixed`?"],
        );
        check(
            &edit("barrier_degree = 2", "method = \"fixed\""),
            line_of(BASE, "[synthesis]"),
            "synthesis.controller",
            &["method `fixed` needs a controller"],
        );
        check(
            &edit("barrier_degree = 2", "controller = { x = \"1\" }"),
            line,
            "synthesis.controller.x",
            &["`x` is a state, not an external input", "inputs: `u`"],
        );
        check(
            &edit("barrier_degree = 2", "controller = { }"),
            line,
            "synthesis.controller.u",
            &["missing the controller of input `u`"],
        );
        check(
            &edit("barrier_degree = 2", "controller = { u = \"-x + w1\" }"),
            line,
            "synthesis.controller.u",
            &["`w1` is an internal input"],
        );
        check(
            &edit("barrier_degree = 2", "controller = { u = \"-x^2\" }"),
            line,
            "synthesis.controller.u",
            &["degree 2", "`controller_degree` is 1"],
        );
        check(
            &edit("barrier_degree = 2", "controller = { u = \"1/x\" }"),
            line,
            "synthesis.controller.u",
            &["division by an expression that depends on a variable"],
        );
        check(
            &edit(
                "barrier_degree = 2",
                "method = \"relaxation\"\ncontroller = { u = \"-x\" }",
            ),
            line + 1,
            "synthesis.controller",
            &["does not use a controller"],
        );
        let c = ok(&edit(
            "barrier_degree = 2",
            "barrier_degree = 4\ncontroller_degree = 2\nmethod = \"fixed\"\ncontroller = { u = \"-a*x^2 + b\" }\ngain_budget = 0.5\nmargin = 0\nmultiplier_degree = 2",
        ));
        let s = &c.synthesis;
        assert_eq!(
            (s.barrier_degree, s.controller_degree, s.method),
            (4, 2, ControllerMethod::Fixed)
        );
        assert_eq!(
            (s.gain_budget, s.margin, s.multiplier_degree),
            (0.5, 0.0, Some(2))
        );
        assert_eq!(s.controller.as_ref().map(Vec::len), Some(1));
    }

    #[test]
    fn network_and_topology() {
        check(
            &edit("topology = \"ring\"", "topology = \"torus\""),
            5,
            "network.topology",
            &["unknown topology", "grid2d"],
        );
        check(
            &edit("count = 3", "count = 0"),
            4,
            "network.count",
            &["positive integer"],
        );
        check(
            &edit(
                "count = 3\ntopology = \"ring\"",
                "count = 6\ntopology = { grid2d = [2, 2] }",
            ),
            5,
            "network.topology.grid2d",
            &["2 x 2 grid has 4 nodes", "`network.count` is 6"],
        );
        check(
            &edit(
                "topology = \"ring\"",
                "topology = { edges = [[0, 1], [1, 3]] }",
            ),
            5,
            "network.topology.edges[1][1]",
            &["from 0 to 2"],
        );
        check(
            &edit(
                "topology = \"ring\"",
                "topology = { edges = [[0, 1], [0, 1]] }",
            ),
            5,
            "network.topology.edges[1]",
            &["duplicate edge"],
        );
        check(
            &edit("topology = \"ring\"", "topology = { hypercube = 3 }"),
            5,
            "network.topology.hypercube",
            &["exactly one of `grid2d`, `edges`"],
        );
        // A star's leaves have one in-neighbour, the hub two: unfed inputs need `unconnected`.
        check(
            &edit("topology = \"ring\"", "topology = \"star\""),
            line_of(BASE, "[subsystem]"),
            "subsystem.unconnected",
            &[
                "subsystem 1 has 1 in-neighbour(s)",
                "`unconnected = <number>`",
            ],
        );
        let star = ok(
            &edit("topology = \"ring\"", "topology = \"star\"").replacen(
                "internal_inputs = [\"w1\", \"w2\"]",
                "internal_inputs = [\"w1\", \"w2\"]\nunconnected = 4.5",
                1,
            ),
        );
        assert_eq!(star.subsystem.unconnected, Some(Unconnected::Value(4.5)));
        let free = ok(&edit(
            "internal_inputs = [\"w1\", \"w2\"]",
            "internal_inputs = [\"w1\", \"w2\"]\nunconnected = \"free\"",
        ));
        assert_eq!(free.subsystem.unconnected, Some(Unconnected::Free));
        check(
            &edit(
                "internal_inputs = [\"w1\", \"w2\"]",
                "internal_inputs = [\"w1\", \"w2\"]\nunconnected = \"zero\"",
            ),
            line_of(BASE, "internal_inputs") + 1,
            "subsystem.unconnected",
            &["\"free\""],
        );
        // A star of 4: the hub has 3 in-neighbours, more than 2 groups.
        check(
            &edit(
                "count = 3\ntopology = \"ring\"",
                "count = 4\ntopology = \"star\"",
            ),
            line_of(BASE, "internal_inputs"),
            "subsystem.internal_inputs",
            &["subsystem 0 has 3 in-neighbours"],
        );
        // A complete network of 3 gives each subsystem 2 neighbours: 2 internal inputs fit.
        let c = ok(&edit("topology = \"ring\"", "topology = \"complete\""));
        assert_eq!(c.network.topology, Topology::Complete);
        check(
            &edit(
                "count = 3\ntopology = \"ring\"",
                "count = 4\ntopology = \"complete\"",
            ),
            line_of(BASE, "internal_inputs"),
            "subsystem.internal_inputs",
            &["3 neighbour(s)", "expected 3 internal inputs"],
        );
        check(
            &edit("outputs = [\"x\"]", "outputs = []"),
            line_of(BASE, "internal_inputs"),
            "subsystem.internal_inputs",
            &["`outputs` is empty"],
        );
        let e = ok(&edit(
            "topology = \"ring\"",
            "topology = { edges = [[0, 1], [2, 1], [1, 0], [2, 0], [0, 2], [1, 2]] }",
        ));
        assert_eq!(
            e.network.topology,
            Topology::Edges(vec![(0, 1), (2, 1), (1, 0), (2, 0), (0, 2), (1, 2)])
        );
        // Defaults.
        let d = ok(&edit("[network]\ncount = 3\ntopology = \"ring\"\n", ""));
        assert_eq!(
            d.network,
            Network {
                count: 1,
                topology: Topology::Ring
            }
        );
    }

    #[test]
    fn noise_specs() {
        let line = line_of(BASE, "noise");
        let key = "subsystem.noise.s";
        for (spec, want) in [
            (
                "{ normal = [1, 0.5] }",
                Distribution::Normal {
                    mean: 1.0,
                    std: 0.5,
                },
            ),
            (
                "{ uniform = [-1, 1] }",
                Distribution::Uniform { a: -1.0, b: 1.0 },
            ),
            (
                "{ moments = [0, 1, 0, 3] }",
                Distribution::RawMoments(vec![0.0, 1.0, 0.0, 3.0]),
            ),
        ] {
            let c = ok(&edit("{ s = \"normal\" }", &format!("{{ s = {spec} }}")));
            assert_eq!(c.subsystem.noise[0].1, want);
        }
        check(
            &edit("\"normal\" }", "\"gaussian\" }"),
            line,
            key,
            &["unknown distribution"],
        );
        check(
            &edit("\"normal\" }", "{ normal = [0, -1] } }"),
            line,
            "subsystem.noise.s.normal",
            &["negative standard deviation"],
        );
        check(
            &edit("\"normal\" }", "{ uniform = [1, 1] } }"),
            line,
            "subsystem.noise.s.uniform",
            &["a < b"],
        );
        check(
            &edit("\"normal\" }", "{ moments = [] } }"),
            line,
            "subsystem.noise.s.moments",
            &["non-empty"],
        );
        check(
            &edit("\"normal\" }", "{ normal = [0] } }"),
            line,
            "subsystem.noise.s.normal",
            &["[mean, std]"],
        );
        check(
            &edit("\"normal\" }", "{ normal = [0, 1], uniform = [0, 1] } }"),
            line,
            "subsystem.noise.s.uniform",
            &["more than one key"],
        );
        check(
            &edit("\"normal\" }", "3 }"),
            line,
            key,
            &["expected a distribution"],
        );
    }

    #[test]
    fn heterogeneity_validation() {
        let add = |h: &str| edit("[regions]", &format!("[heterogeneity]\n{h}\n\n[regions]"));
        let line = line_of(BASE, "[regions]") + 1;
        check(
            &add("seed = 1\nc = { uniform = [0, 1] }"),
            line + 1,
            "heterogeneity.c",
            &["there is no parameter `c`", "`a`, `b`"],
        );
        check(
            &add("seed = 1\nx = { uniform = [0, 1] }"),
            line + 1,
            "heterogeneity.x",
            &["`x` is a state, not a parameter"],
        );
        check(
            &add("a = { uniform = [0, 1] }"),
            line - 1,
            "heterogeneity.seed",
            &["missing `seed`"],
        );
        check(
            &add("seed = 1\na = { scale_uniform = [1.1, 0.9] }"),
            line + 1,
            "heterogeneity.a.scale_uniform",
            &["empty interval"],
        );
        check(
            &add("seed = 1\na = { gaussian = [0, 1] }"),
            line + 1,
            "heterogeneity.a.gaussian",
            &["exactly one of `scale_uniform`, `uniform`, `list`"],
        );
        check(
            &add("seed = -1"),
            line,
            "heterogeneity.seed",
            &["non-negative integer seed"],
        );
        let c = ok(&add("a = { list = [1, 2, 3] }"));
        assert_eq!(c.parameters_for(4)["a"], 2.0);
        assert_eq!(c.parameters_for(4)["b"], 2.0);
    }

    #[test]
    fn parameters_for_is_deterministic_and_in_range() {
        let c = ok(ROOM_HET);
        let nominal = c.subsystem.parameters.clone();
        let forward: Vec<_> = (0..100).map(|i| c.parameters_for(i)).collect();
        let backward: Vec<_> = (0..100).rev().map(|i| c.parameters_for(i)).collect();
        for (i, p) in forward.iter().enumerate() {
            assert_eq!(p, &backward[99 - i]);
            assert_eq!(p, &c.clone().parameters_for(i));
            for name in ["eps", "iota", "mu"] {
                let f = p[name] / nominal[name];
                assert!(
                    (0.9 - 1e-12..=1.1 + 1e-12).contains(&f),
                    "{name} factor {f}"
                );
            }
            assert_eq!(p["TH"], 45.0);
            assert_eq!(p["TE"], -15.0);
        }
        // The draws really vary, per room and per parameter.
        let eps: Vec<f64> = forward.iter().map(|p| p["eps"]).collect();
        assert!(eps.windows(2).any(|w| w[0] != w[1]));
        assert!(forward
            .iter()
            .any(|p| p["eps"] / nominal["eps"] != p["mu"] / nominal["mu"]));
        let spread = eps.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - eps.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(
            spread > 0.005 * 0.1,
            "draws cover the range: spread {spread}"
        );
        // Another seed gives other values.
        let mut other = c.clone();
        other.heterogeneity.seed += 1;
        assert_ne!(other.parameters_for(0), forward[0]);
    }

    /// Every line of `text` mutated in a few ways: each must parse or fail cleanly.
    fn mutations(text: &str) -> Vec<String> {
        let lines: Vec<&str> = text.lines().collect();
        let mut out = Vec::new();
        for k in 0..lines.len() {
            let mut drop = lines.clone();
            drop.remove(k);
            out.push(drop.join("\n"));
            let mut dup = lines.clone();
            dup.insert(k, lines[k]);
            out.push(dup.join("\n"));
        }
        out
    }

    #[test]
    fn line_mutations_of_examples_never_panic() {
        for text in [
            ROOM,
            ROOM_HET,
            KURAMOTO,
            INFEASIBLE,
            BASE,
            KURAMOTO_SPEC,
            ROOM_SPEC,
        ] {
            for m in mutations(text) {
                if let Err(CaseError::Invalid { line, column, .. }) = parse(&m, "m.toml") {
                    assert!(line >= 1 && column >= 1);
                }
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
            let text = String::from_utf8_lossy(&bytes);
            let _ = parse(&text, "fuzz.toml");
        }

        #[test]
        fn mutated_examples_never_panic(
            which in 0usize..5,
            edits in proptest::collection::vec((any::<prop::sample::Index>(), 0u8..4, any::<char>()), 1..6),
        ) {
            let mut text = [ROOM, ROOM_HET, KURAMOTO, INFEASIBLE, BASE][which].to_string();
            for (at, op, ch) in edits {
                let chars: Vec<char> = text.chars().collect();
                let i = at.index(chars.len() + 1);
                let mut chars = chars;
                match op {
                    0 => chars.insert(i, ch),
                    1 if i < chars.len() => { chars.remove(i); }
                    2 if i < chars.len() => chars[i] = ch,
                    _ => {
                        // Insert a TOML-significant character.
                        let pool = ['[', ']', '{', '}', '"', '=', ',', '\n', '.', '-', '5', '#'];
                        chars.insert(i, pool[(ch as usize) % pool.len()]);
                    }
                }
                text = chars.into_iter().collect();
            }
            match parse(&text, "m.toml") {
                Ok(case) => {
                    // A valid mutant is fully usable.
                    let _ = case.parameters_for(3);
                }
                Err(e) => {
                    let shown = e.to_string();
                    prop_assert!(shown.starts_with("m.toml:"), "{}", shown);
                    prop_assert!(e.line().unwrap_or(0) >= 1);
                }
            }
        }
    }

    #[test]
    fn doc_examples_parse() {
        let doc = include_str!("../../../docs/case-format.md");
        let blocks: Vec<&str> = doc
            .split("```toml\n")
            .skip(1)
            .filter_map(|b| b.split("```").next())
            .collect();
        assert_eq!(blocks.len(), 2);
        for b in &blocks {
            ok(b);
        }
        let two = ok(blocks[1]);
        assert_eq!(two.network.topology, Topology::Grid2d { rows: 4, cols: 4 });
        assert_eq!(two.subsystem.state_set.boxes.len(), 2);
        assert_eq!(two.subsystem.noise.len(), 2);
        assert_eq!(two.regions[1].quantifier, Quantifier::Any);
        assert_eq!(two.parameters_for(1)["dt"], 0.04);
    }
}
