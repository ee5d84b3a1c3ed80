//! The case as a tree of spanned values, parsed from TOML and amended by
//! `--set key.path=value` overrides, before it is read into typed structs.

use super::diagnostic::{CaseErrors, Diagnostic, Source, Span};
use toml_span::value::ValueInner;

/// A value with the span it came from.
#[derive(Debug, Clone)]
pub struct Node {
    /// The value.
    pub kind: Kind,
    /// Where it is written.
    pub span: Span,
}

/// The TOML value kinds the case format uses.
#[derive(Debug, Clone)]
pub enum Kind {
    /// A string.
    Str(String),
    /// An integer.
    Int(i64),
    /// A float.
    Float(f64),
    /// A boolean.
    Bool(bool),
    /// An array.
    Array(Vec<Node>),
    /// A table, entries in the order written.
    Table(Vec<Entry>),
}

/// A table entry: key (with its span) and value.
#[derive(Debug, Clone)]
pub struct Entry {
    /// The key.
    pub key: String,
    /// Where the key is written.
    pub key_span: Span,
    /// The value.
    pub value: Node,
}

impl Kind {
    /// The TOML name of the kind, for messages.
    pub fn type_name(&self) -> &'static str {
        match self {
            Kind::Str(_) => "a string",
            Kind::Int(_) => "an integer",
            Kind::Float(_) => "a float",
            Kind::Bool(_) => "a boolean",
            Kind::Array(_) => "an array",
            Kind::Table(_) => "a table",
        }
    }
}

fn convert(v: &toml_span::Value<'_>, source: usize) -> Node {
    let span = Span {
        source,
        start: v.span.start,
        end: v.span.end,
    };
    let kind = match v.as_ref() {
        ValueInner::String(s) => Kind::Str(s.to_string()),
        ValueInner::Integer(i) => Kind::Int(*i),
        ValueInner::Float(x) => Kind::Float(*x),
        ValueInner::Boolean(b) => Kind::Bool(*b),
        ValueInner::Array(a) => Kind::Array(a.iter().map(|x| convert(x, source)).collect()),
        ValueInner::Table(t) => {
            let mut entries: Vec<Entry> = t
                .iter()
                .map(|(k, x)| Entry {
                    key: k.name.to_string(),
                    key_span: Span {
                        source,
                        start: k.span.start,
                        end: k.span.end,
                    },
                    value: convert(x, source),
                })
                .collect();
            entries.sort_by_key(|e| e.key_span.start);
            Kind::Table(entries)
        }
    };
    Node { kind, span }
}

fn parse_error(e: toml_span::Error, source: usize) -> Diagnostic {
    let mut message = e.to_string();
    if let Some(stripped) = message.split(" at line").next() {
        message = stripped.to_string();
    }
    Diagnostic {
        key: String::new(),
        message: format!("invalid TOML: {message}"),
        span: Span {
            source,
            start: e.span.start,
            end: e.span.end,
        },
        help: None,
    }
}

/// Parses TOML text (source index `source`) into a tree.
pub fn parse(text: &str, source: usize) -> Result<Node, Diagnostic> {
    let v = toml_span::parse(text).map_err(|e| parse_error(e, source))?;
    Ok(convert(&v, source))
}

/// The case text and overrides, with their sources, ready to be read.
pub struct Input {
    /// The root table.
    pub root: Node,
    /// Sources referenced by spans (index 0: the case file).
    pub sources: Vec<Source>,
}

impl Input {
    /// Parses the case text `text` named `name` (a file path, or `<built-in>`).
    pub fn parse(name: &str, text: &str) -> Result<Self, CaseErrors> {
        let sources = vec![Source {
            name: name.to_string(),
            text: text.to_string(),
        }];
        match parse(text, 0) {
            Ok(root) => Ok(Input { root, sources }),
            Err(d) => Err(CaseErrors {
                sources,
                diagnostics: vec![d],
            }),
        }
    }

    /// Applies `--set key.path=value` overrides; the value is TOML (a bare
    /// word is taken as a string). Array elements are addressed by index:
    /// `boundary.0.velocity.x=1`.
    pub fn apply_overrides(&mut self, sets: &[String]) -> Result<(), CaseErrors> {
        let mut diags = Vec::new();
        for arg in sets {
            let source = self.sources.len();
            self.sources.push(Source {
                name: "--set".to_string(),
                text: arg.clone(),
            });
            if let Err(d) = self.apply_one(arg, source) {
                diags.push(d);
            }
        }
        if diags.is_empty() {
            Ok(())
        } else {
            Err(CaseErrors {
                sources: self.sources.clone(),
                diagnostics: diags,
            })
        }
    }

    fn apply_one(&mut self, arg: &str, source: usize) -> Result<(), Diagnostic> {
        let whole = Span {
            source,
            start: 0,
            end: arg.len(),
        };
        let Some((path, value)) = arg.split_once('=') else {
            return Err(Diagnostic {
                key: String::new(),
                message: "expected `key.path=value`".into(),
                span: whole,
                help: Some("for example --set material.density=2450".into()),
            });
        };
        let path = path.trim();
        let value_start = path.len() + 1 + (value.len() - value.trim_start().len());
        let value = value.trim();
        let value_span = Span {
            source,
            start: value_start,
            end: value_start + value.len(),
        };
        if path.is_empty() || path.split('.').any(|p| p.trim().is_empty()) {
            return Err(Diagnostic {
                key: path.to_string(),
                message: "the key path is empty or has an empty part".into(),
                span: Span {
                    source,
                    start: 0,
                    end: path.len(),
                },
                help: None,
            });
        }
        let node = parse_override_value(value, value_span)?;
        let parts: Vec<&str> = path.split('.').map(str::trim).collect();
        insert(&mut self.root, &parts, node, whole, path)
    }
}

fn parse_override_value(value: &str, span: Span) -> Result<Node, Diagnostic> {
    let doc = format!("v = {value}");
    if let Ok(Node {
        kind: Kind::Table(mut entries),
        ..
    }) = parse(&doc, span.source)
    {
        if entries.len() == 1 {
            let mut n = entries.remove(0).value;
            reanchor(&mut n, span);
            return Ok(n);
        }
    }
    let bare = !value.is_empty() && value.chars().all(|c| c.is_ascii_alphanumeric() || "_-+./".contains(c));
    if bare {
        return Ok(Node {
            kind: Kind::Str(value.to_string()),
            span,
        });
    }
    Err(Diagnostic {
        key: String::new(),
        message: format!("`{value}` is not a TOML value"),
        span,
        help: Some("quote strings that contain spaces or symbols: --set name='\"my case\"'".into()),
    })
}

/// Moves all spans of an override value onto the value's place in the argument.
fn reanchor(n: &mut Node, span: Span) {
    n.span = span;
    match &mut n.kind {
        Kind::Array(items) => items.iter_mut().for_each(|x| reanchor(x, span)),
        Kind::Table(entries) => entries.iter_mut().for_each(|e| {
            e.key_span = span;
            reanchor(&mut e.value, span)
        }),
        _ => {}
    }
}

fn insert(node: &mut Node, parts: &[&str], value: Node, span: Span, path: &str) -> Result<(), Diagnostic> {
    let (head, rest) = (parts[0], &parts[1..]);
    match &mut node.kind {
        Kind::Table(entries) => {
            let pos = entries.iter().position(|e| e.key == head);
            if rest.is_empty() {
                match pos {
                    Some(i) => entries[i].value = value,
                    None => entries.push(Entry {
                        key: head.to_string(),
                        key_span: span,
                        value,
                    }),
                }
                return Ok(());
            }
            let i = match pos {
                Some(i) => i,
                None => {
                    entries.push(Entry {
                        key: head.to_string(),
                        key_span: span,
                        value: Node {
                            kind: Kind::Table(Vec::new()),
                            span,
                        },
                    });
                    entries.len() - 1
                }
            };
            insert(&mut entries[i].value, rest, value, span, path)
        }
        Kind::Array(items) => {
            let len = items.len();
            let idx = head.parse::<usize>().ok().filter(|&i| i < len);
            let Some(i) = idx else {
                return Err(Diagnostic {
                    key: path.to_string(),
                    message: format!("`{head}` is not an index of this array (it has {len} element(s))"),
                    span,
                    help: None,
                });
            };
            if rest.is_empty() {
                items[i] = value;
                Ok(())
            } else {
                insert(&mut items[i], rest, value, span, path)
            }
        }
        other => Err(Diagnostic {
            key: path.to_string(),
            message: format!("cannot set `{head}` inside {}", other.type_name()),
            span,
            help: None,
        }),
    }
}
