//! The house rules of the source tree (README, "Standards"), checked on
//! the library's own files: no import circles between its files, and the
//! physics modules do not read the case's input types.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The library's source files by module path (`crack::cohesive`; the
/// crate root is `crate`).
fn modules() -> BTreeMap<String, PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    walk(&src, &mut files);
    files
        .into_iter()
        .map(|p| {
            let rel = p.strip_prefix(&src).unwrap().with_extension("");
            let mut parts: Vec<String> = rel.iter().map(|c| c.to_string_lossy().into_owned()).collect();
            if parts.last().is_some_and(|l| l == "mod" || l == "lib") {
                parts.pop();
            }
            let name = if parts.is_empty() {
                "crate".to_string()
            } else {
                parts.join("::")
            };
            (name, p)
        })
        .collect()
}

/// A file's code without its test module and its comments.
fn code(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The paths a file names: `crate::a::b::c`, and `super::x` resolved
/// against the file's parent module, each as a list of segments.
fn named_paths(module: &str, code: &str) -> Vec<Vec<String>> {
    let segments = |rest: &str| -> Vec<String> {
        let mut out = Vec::new();
        let mut s = rest;
        loop {
            let end = s
                .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
                .unwrap_or(s.len());
            if end == 0 {
                break;
            }
            out.push(s[..end].to_string());
            s = &s[end..];
            match s.strip_prefix("::") {
                Some(r) => s = r,
                None => break,
            }
        }
        out
    };
    let parent: Vec<String> = if module == "crate" {
        Vec::new()
    } else {
        let mut p: Vec<String> = module.split("::").map(String::from).collect();
        p.pop();
        p
    };
    let mut out = Vec::new();
    for (k, _) in code.match_indices("crate::") {
        let before = code[..k].chars().last();
        if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_') {
            continue;
        }
        out.push(segments(&code[k + 7..]));
    }
    for (k, _) in code.match_indices("super::") {
        let before = code[..k].chars().last();
        if before.is_some_and(|c| c.is_ascii_alphanumeric() || c == '_' || c == ':') {
            continue;
        }
        let mut p = parent.clone();
        p.extend(segments(&code[k + 7..]));
        out.push(p);
    }
    out
}

/// The file-level import graph: which files each file names.
fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let mods = modules();
    let resolve = |path: &[String]| -> Option<String> {
        (1..=path.len())
            .rev()
            .map(|k| path[..k].join("::"))
            .find(|c| mods.contains_key(c))
    };
    mods.iter()
        .map(|(m, p)| {
            let targets = named_paths(m, &code(p))
                .iter()
                .filter_map(|path| resolve(path))
                .filter(|t| t != m && t != "crate")
                .collect();
            (m.clone(), targets)
        })
        .collect()
}

/// A cycle of the graph, if it has one (depth-first search).
fn a_cycle(g: &BTreeMap<String, BTreeSet<String>>) -> Option<Vec<String>> {
    fn visit(
        v: &str,
        g: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(v.to_string(), 1);
        stack.push(v.to_string());
        for w in g.get(v).into_iter().flatten() {
            match state.get(w.as_str()).copied().unwrap_or(0) {
                1 => {
                    let at = stack.iter().position(|x| x == w).unwrap();
                    let mut c = stack[at..].to_vec();
                    c.push(w.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(w, g, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(v.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for v in g.keys() {
        if state.get(v.as_str()).copied().unwrap_or(0) == 0 {
            if let Some(c) = visit(v, g, &mut state, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

#[test]
fn no_file_of_the_library_imports_itself_through_others() {
    let g = graph();
    // The graph is read: the step names the state and the solver's parent.
    assert!(g["solver::step"].contains("solver::state") && g["solver::step"].contains("solver"));
    assert!(g["model"].contains("crack::cohesive"), "{:?}", g["model"]);
    if let Some(c) = a_cycle(&g) {
        panic!("an import circle: {}", c.join(" -> "));
    }
    // The search finds a circle where there is one.
    let mut broken = g.clone();
    broken.get_mut("solver::state").unwrap().insert("solver::step".into());
    assert!(a_cycle(&broken).is_some());
}

#[test]
fn physics_modules_do_not_read_the_case() {
    let mods = modules();
    // The case, the run and its outputs read the case; the analytic laws
    // beside a run take it to find the run's problem (laws.rs).
    let readers = ["case", "model", "run", "sweep", "laws", "output"];
    let mut offenders = Vec::new();
    for (m, p) in &mods {
        let top = m.split("::").next().unwrap();
        if readers.contains(&top) || m == "crate" {
            continue;
        }
        if named_paths(m, &code(p))
            .iter()
            .any(|path| path.first().is_some_and(|s| s == "case"))
        {
            offenders.push(m.clone());
        }
    }
    assert!(
        offenders.is_empty(),
        "physics modules that read the case: {offenders:?}"
    );
    // Every physics area is checked (a rename would skip it silently).
    for m in [
        "solver::step",
        "crack::initiation",
        "crack::cohesive",
        "material::elastic",
        "mls",
        "quadrature",
        "chain",
    ] {
        assert!(mods.contains_key(m), "no module {m}");
    }
}

/// No generic code asserts its dimension (issue 19): a 2D-only function
/// takes 2D types and generic code reaches it through `Dimension::two`,
/// so that a 3D run has no path into it.
#[test]
fn no_generic_code_asserts_its_dimension() {
    let mut offenders = Vec::new();
    for (m, p) in &modules() {
        let code: String = code(p).chars().filter(|c| !c.is_whitespace()).collect();
        for pattern in ["assert!(D==", "assert!(D!=", "assert_eq!(D,", "assert_ne!(D,"] {
            if code.contains(pattern) {
                offenders.push(format!("{m}: {pattern}"));
            }
        }
    }
    assert!(
        offenders.is_empty(),
        "dimension asserted in generic code: {offenders:?}"
    );
}
