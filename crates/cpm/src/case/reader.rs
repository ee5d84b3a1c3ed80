//! Typed reading of the spanned tree with error collection: every problem
//! is recorded and reading goes on, so one pass reports them all.

use super::diagnostic::{Diagnostic, Span};
use super::tree::{Entry, Kind, Node};

/// Collects diagnostics while a case is read.
#[derive(Debug, Default)]
pub struct Reader {
    /// Problems found so far.
    pub diagnostics: Vec<Diagnostic>,
    /// Things the user should know that are not errors (keys read but not
    /// used because their model is switched off).
    pub notes: Vec<String>,
}

impl Reader {
    /// Records a problem.
    pub fn error(&mut self, key: &str, span: Span, message: impl Into<String>, help: Option<String>) {
        self.diagnostics.push(Diagnostic {
            key: key.to_string(),
            message: message.into(),
            span,
            help,
        });
    }
}

/// A value check: `Ok` or what was expected.
pub type Check = fn(f64) -> Result<(), &'static str>;

/// Accepts any finite number.
pub fn finite(_: f64) -> Result<(), &'static str> {
    Ok(())
}
/// Requires `x > 0`.
pub fn positive(x: f64) -> Result<(), &'static str> {
    if x > 0.0 {
        Ok(())
    } else {
        Err("a number > 0")
    }
}
/// Requires `x >= 0`.
pub fn non_negative(x: f64) -> Result<(), &'static str> {
    if x >= 0.0 {
        Ok(())
    } else {
        Err("a number >= 0")
    }
}

/// A table being read; remembers which keys were asked for so that the
/// rest can be reported as unknown, with a suggestion.
pub struct Table<'a> {
    path: String,
    entries: &'a [Entry],
    /// Span of the table itself (for "missing key" errors).
    pub span: Span,
    asked: Vec<String>,
    used: Vec<bool>,
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

fn number(n: &Node) -> Option<f64> {
    match n.kind {
        Kind::Float(x) => Some(x),
        Kind::Int(i) => Some(i as f64),
        _ => None,
    }
}

impl<'a> Table<'a> {
    /// Opens `node` as the table at dotted `path`; records an error if it is
    /// not a table.
    pub fn open(r: &mut Reader, path: &str, node: &'a Node) -> Option<Self> {
        match &node.kind {
            Kind::Table(entries) => Some(Table {
                path: path.to_string(),
                entries,
                span: node.span,
                asked: Vec::new(),
                used: vec![false; entries.len()],
            }),
            other => {
                r.error(
                    path,
                    node.span,
                    format!("expected a table, found {}", other.type_name()),
                    None,
                );
                None
            }
        }
    }

    /// Dotted path of `key` in this table.
    pub fn key_path(&self, key: &str) -> String {
        join(&self.path, key)
    }

    /// Whether the table has `key` (does not mark it used).
    pub fn has(&self, key: &str) -> bool {
        self.entries.iter().any(|e| e.key == key)
    }

    /// Reports an error at the value of `key` (at the table when the key is
    /// absent), marking it used.
    pub fn key_error(&mut self, r: &mut Reader, key: &str, message: impl Into<String>, help: Option<String>) {
        let span = self.get(key).map_or(self.span, |n| n.span);
        r.error(&self.key_path(key), span, message, help);
    }

    /// The one of `keys` that the table has. With none or several, every
    /// key is marked used and `None` returned, with an error at `span` under
    /// `path` saying what was found (unless `quiet`: another error says it).
    pub fn exactly_one(
        &mut self,
        r: &mut Reader,
        path: &str,
        span: Span,
        keys: &[&'static str],
        quiet: bool,
    ) -> Option<&'static str> {
        let present: Vec<&'static str> = keys.iter().copied().filter(|k| self.has(k)).collect();
        if present.len() == 1 {
            return Some(present[0]);
        }
        if !quiet {
            let names: Vec<String> = keys.iter().map(|k| format!("`{k}`")).collect();
            let (last, first) = names.split_last().expect("keys");
            r.error(
                path,
                span,
                format!(
                    "expected exactly one of {}, {last}, found {}",
                    first.join(", "),
                    if present.is_empty() {
                        "none".to_string()
                    } else {
                        present.join(" and ")
                    }
                ),
                None,
            );
        }
        for k in keys {
            self.get(k);
        }
        None
    }

    /// The raw node of `key`, marking it used.
    pub fn get(&mut self, key: &str) -> Option<&'a Node> {
        self.asked.push(key.to_string());
        let i = self.entries.iter().position(|e| e.key == key)?;
        self.used[i] = true;
        Some(&self.entries[i].value)
    }

    fn missing(&self, r: &mut Reader, key: &str, what: &str) {
        let where_ = if self.path.is_empty() {
            "the case".to_string()
        } else {
            format!("[{}]", self.path)
        };
        r.error(
            &self.key_path(key),
            self.span,
            format!("missing key `{key}` in {where_}: expected {what}"),
            None,
        );
    }

    fn type_error(&self, r: &mut Reader, key: &str, n: &Node, what: &str) {
        r.error(
            &self.key_path(key),
            n.span,
            format!("expected {what}, found {}", n.kind.type_name()),
            None,
        );
    }

    /// A number (integer or float) checked by `check`; `default` when absent.
    /// Returns `None` (with an error recorded) when required and absent, or invalid.
    pub fn number(&mut self, r: &mut Reader, key: &str, default: Option<f64>, what: &str, check: Check) -> Option<f64> {
        let Some(n) = self.get(key) else {
            if default.is_none() {
                self.missing(r, key, what);
            }
            return default;
        };
        self.number_node(r, key, n, what, check)
    }

    /// An optional number: `None` when absent or invalid (error recorded).
    pub fn opt_number(&mut self, r: &mut Reader, key: &str, what: &str, check: Check) -> Option<f64> {
        let n = self.get(key)?;
        self.number_node(r, key, n, what, check)
    }

    fn number_node(&self, r: &mut Reader, key: &str, n: &Node, what: &str, check: Check) -> Option<f64> {
        let Some(x) = number(n) else {
            self.type_error(r, key, n, &format!("a number ({what})"));
            return None;
        };
        if !x.is_finite() {
            r.error(
                &self.key_path(key),
                n.span,
                format!("expected a finite number ({what}), found {x}"),
                None,
            );
            return None;
        }
        match check(x) {
            Ok(()) => Some(x),
            Err(expected) => {
                r.error(
                    &self.key_path(key),
                    n.span,
                    format!("expected {expected} ({what}), found {x}"),
                    None,
                );
                None
            }
        }
    }

    /// A non-negative integer.
    pub fn unsigned(&mut self, r: &mut Reader, key: &str, default: Option<u64>, what: &str) -> Option<u64> {
        let Some(n) = self.get(key) else {
            if default.is_none() {
                self.missing(r, key, what);
            }
            return default;
        };
        match n.kind {
            Kind::Int(i) if i >= 0 => Some(i as u64),
            Kind::Int(i) => {
                r.error(
                    &self.key_path(key),
                    n.span,
                    format!("expected an integer >= 0 ({what}), found {i}"),
                    None,
                );
                None
            }
            _ => {
                self.type_error(r, key, n, &format!("an integer ({what})"));
                None
            }
        }
    }

    /// A boolean.
    pub fn boolean(&mut self, r: &mut Reader, key: &str, default: bool) -> bool {
        match self.get(key) {
            None => default,
            Some(Node {
                kind: Kind::Bool(b), ..
            }) => *b,
            Some(n) => {
                self.type_error(r, key, n, "true or false");
                default
            }
        }
    }

    /// A string.
    pub fn string(&mut self, r: &mut Reader, key: &str, default: Option<&str>, what: &str) -> Option<String> {
        match self.get(key) {
            None => {
                if default.is_none() {
                    self.missing(r, key, what);
                }
                default.map(str::to_string)
            }
            Some(Node { kind: Kind::Str(s), .. }) => Some(s.clone()),
            Some(n) => {
                self.type_error(r, key, n, &format!("a string ({what})"));
                None
            }
        }
    }

    /// One of `choices` (strings); returns its index.
    pub fn choice(&mut self, r: &mut Reader, key: &str, choices: &[&str], default: Option<usize>) -> Option<usize> {
        let expected = choices
            .iter()
            .map(|c| format!("\"{c}\""))
            .collect::<Vec<_>>()
            .join(" | ");
        let n = match self.get(key) {
            None => {
                if default.is_none() {
                    self.missing(r, key, &expected);
                }
                return default;
            }
            Some(n) => n,
        };
        let Kind::Str(s) = &n.kind else {
            self.type_error(r, key, n, &expected);
            return None;
        };
        if let Some(i) = choices.iter().position(|c| c == s) {
            return Some(i);
        }
        r.error(
            &self.key_path(key),
            n.span,
            format!("expected {expected}, found \"{s}\""),
            suggest(s, choices.iter().copied()).map(|c| format!("did you mean \"{c}\"?")),
        );
        None
    }

    /// A point: an array of `D` numbers.
    pub fn point<const D: usize>(
        &mut self,
        r: &mut Reader,
        key: &str,
        default: Option<[f64; D]>,
        what: &str,
    ) -> Option<[f64; D]> {
        let Some(n) = self.get(key) else {
            if default.is_none() {
                self.missing(r, key, &format!("[x, y] ({what})"));
            }
            return default;
        };
        point_node(r, &self.key_path(key), n, what)
    }

    /// A sub-table; `None` if absent (no error) or not a table (error).
    pub fn table(&mut self, r: &mut Reader, key: &str) -> Option<Table<'a>> {
        let path = self.key_path(key);
        let n = self.get(key)?;
        Table::open(r, &path, n)
    }

    /// A required sub-table.
    pub fn required_table(&mut self, r: &mut Reader, key: &str, what: &str) -> Option<Table<'a>> {
        if !self.has(key) {
            self.asked.push(key.to_string());
            let where_ = if self.path.is_empty() {
                String::new()
            } else {
                format!(" in [{}]", self.path)
            };
            r.error(
                &self.key_path(key),
                self.span,
                format!("missing table [{}]{where_}: {what}", self.key_path(key)),
                None,
            );
            return None;
        }
        self.table(r, key)
    }

    /// An array of tables (`[[key]]` or an array of inline tables); empty if absent.
    pub fn tables(&mut self, r: &mut Reader, key: &str) -> Vec<Table<'a>> {
        let path = self.key_path(key);
        let Some(n) = self.get(key) else {
            return Vec::new();
        };
        match &n.kind {
            Kind::Array(items) => items
                .iter()
                .enumerate()
                .filter_map(|(i, x)| Table::open(r, &format!("{path}.{i}"), x))
                .collect(),
            _ => {
                self.type_error(r, key, n, "an array of tables");
                Vec::new()
            }
        }
    }

    /// An array of strings.
    pub fn strings(&mut self, r: &mut Reader, key: &str) -> Option<Vec<(String, Span)>> {
        let n = self.get(key)?;
        let Kind::Array(items) = &n.kind else {
            self.type_error(r, key, n, "an array of strings");
            return None;
        };
        let mut out = Vec::new();
        for x in items {
            match &x.kind {
                Kind::Str(s) => out.push((s.clone(), x.span)),
                _ => self.type_error(r, key, x, "a string"),
            }
        }
        Some(out)
    }

    /// Accepts every key not asked for so far without using it, and notes
    /// that they are unused `because` (a model switched off): switching a
    /// model off, in the file or with `--set`, must not make its other keys
    /// errors.
    pub fn unused_because(&mut self, r: &mut Reader, because: &str) {
        let unused: Vec<String> = self
            .entries
            .iter()
            .zip(&self.used)
            .filter(|(_, used)| !**used)
            .map(|(e, _)| format!("`{}`", join(&self.path, &e.key)))
            .collect();
        self.used.iter_mut().for_each(|u| *u = true);
        if !unused.is_empty() {
            r.notes.push(format!("{} not used: {because}", unused.join(", ")));
        }
    }

    /// Reports every key that was present but never asked for.
    pub fn finish(self, r: &mut Reader) {
        for (e, used) in self.entries.iter().zip(&self.used) {
            if *used {
                continue;
            }
            let where_ = if self.path.is_empty() {
                "at the top level".to_string()
            } else {
                format!("in [{}]", self.path)
            };
            let mut known: Vec<&str> = self.asked.iter().map(String::as_str).collect();
            known.sort_unstable();
            known.dedup();
            let help = match suggest(&e.key, known.iter().copied()) {
                Some(k) => Some(format!("did you mean `{k}`?")),
                None if !known.is_empty() => Some(format!("expected one of: {}", known.join(", "))),
                None => None,
            };
            r.error(
                &join(&self.path, &e.key),
                e.key_span,
                format!("unknown key `{}` {where_}", e.key),
                help,
            );
        }
    }
}

/// A point `[x, y, ...]` from a node.
pub fn point_node<const D: usize>(r: &mut Reader, path: &str, n: &Node, what: &str) -> Option<[f64; D]> {
    let bad = |r: &mut Reader| {
        r.error(
            path,
            n.span,
            format!("expected an array of {D} numbers ({what}), found {}", describe(n)),
            None,
        );
        None
    };
    let Kind::Array(items) = &n.kind else {
        return bad(r);
    };
    if items.len() != D {
        return bad(r);
    }
    let mut p = [0.0; D];
    for (k, x) in items.iter().enumerate() {
        match number(x) {
            Some(v) if v.is_finite() => p[k] = v,
            _ => return bad(r),
        }
    }
    Some(p)
}

fn describe(n: &Node) -> String {
    match &n.kind {
        Kind::Array(items) => format!("an array of {} element(s)", items.len()),
        k => k.type_name().to_string(),
    }
}

/// The closest of `known` to `word`, if it is close enough to be a likely typo.
pub fn suggest<'k>(word: &str, known: impl Iterator<Item = &'k str>) -> Option<&'k str> {
    known
        .map(|k| (k, strsim::damerau_levenshtein(&word.to_lowercase(), &k.to_lowercase())))
        .filter(|(k, d)| *d <= 2.max(k.len() / 3))
        .min_by_key(|(_, d)| *d)
        .map(|(k, _)| k)
}
