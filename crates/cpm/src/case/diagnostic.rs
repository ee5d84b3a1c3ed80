//! Error reports for case input: every problem names the file, the line,
//! the key, underlines the value and says what was expected.

use std::fmt;

/// Where a piece of input came from: the case file or a `--set` argument.
#[derive(Debug, Clone)]
pub struct Source {
    /// Display name: a file path, or `--set <arg>`.
    pub name: String,
    /// Full text.
    pub text: String,
}

/// A byte range in one of the sources.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Span {
    /// Index into the source list.
    pub source: usize,
    /// Byte offset of the first character.
    pub start: usize,
    /// Byte offset one past the last character.
    pub end: usize,
}

/// One problem in the input.
#[derive(Debug, Clone)]
pub struct Diagnostic {
    /// Dotted key path, e.g. `material.density` (empty when not about a key).
    pub key: String,
    /// What is wrong and what was expected.
    pub message: String,
    /// Where.
    pub span: Span,
    /// An optional hint (e.g. "did you mean `density`?").
    pub help: Option<String>,
}

/// All problems found in a case, with the sources needed to show them.
#[derive(Debug, Clone)]
pub struct CaseErrors {
    /// The sources the spans refer to.
    pub sources: Vec<Source>,
    /// The problems, in the order of their position in the input.
    pub diagnostics: Vec<Diagnostic>,
}

impl std::error::Error for CaseErrors {}

/// 1-based line and column of a byte offset.
pub fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = &text[..floor_char_boundary(text, offset)];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

fn floor_char_boundary(text: &str, mut i: usize) -> usize {
    while i > 0 && !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

impl fmt::Display for CaseErrors {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.diagnostics.len();
        for d in &self.diagnostics {
            let src = self.sources.get(d.span.source);
            let (name, text) = src.map_or(("<input>", ""), |s| (s.name.as_str(), s.text.as_str()));
            let (line, col) = line_col(text, d.span.start);
            let key = if d.key.is_empty() {
                String::new()
            } else {
                format!("`{}`: ", d.key)
            };
            writeln!(f, "error: {name}:{line}:{col}: {key}{}", d.message)?;
            if let Some(src_line) = text.lines().nth(line - 1) {
                let gutter = line.to_string().len();
                writeln!(f, "{:gutter$} |", "")?;
                writeln!(f, "{line} | {src_line}")?;
                let start_col = col - 1;
                let line_len = src_line.chars().count();
                let span_chars = text
                    .get(d.span.start..d.span.end.max(d.span.start))
                    .map_or(1, |s| s.lines().next().map_or(1, |l| l.chars().count()))
                    .max(1)
                    .min(line_len.saturating_sub(start_col).max(1));
                writeln!(
                    f,
                    "{:gutter$} | {}{}",
                    "",
                    " ".repeat(start_col),
                    "^".repeat(span_chars)
                )?;
            }
            if let Some(help) = &d.help {
                writeln!(f, "  = help: {help}")?;
            }
        }
        write!(f, "{n} error{} in the case", if n == 1 { "" } else { "s" })
    }
}
