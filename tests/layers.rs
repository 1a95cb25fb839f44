//! The source tree's layers, checked on the source itself: each module
//! refers (in code, not in doc links) only to the layers below it, and no
//! two files of one layer refer to each other in a circle.
//!
//! The layers, bottom up: `math`, then `error`; the runtime `control` and the
//! models `model`, beside each other; the certificates `certify`; the
//! design tools `design`; `sim` and `strategies` on top. The runtime must
//! never need the certificate engine: a firmware build links `control`
//! alone.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::Path;

/// The layer of a top-level module; a module may refer to lower layers and
/// to its own.
fn rank(top: &str) -> Option<u32> {
    Some(match top {
        "math" => 0,
        "error" => 1,
        "control" | "model" => 2,
        "certify" => 3,
        "design" => 4,
        "sim" | "strategies" => 5,
        _ => return None,
    })
}

/// Every `.rs` file under `dir`, as its module path (`control::eso`).
fn modules(dir: &Path, prefix: &str, out: &mut BTreeMap<String, String>) {
    for entry in fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_stem().unwrap().to_str().unwrap().to_owned();
        if path.is_dir() {
            let inner = if prefix.is_empty() {
                name.clone()
            } else {
                format!("{prefix}::{name}")
            };
            modules(&path, &inner, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            let module = match (prefix.is_empty(), name.as_str()) {
                (true, "lib") => continue,
                (true, _) => name,
                (false, "mod") => prefix.to_owned(),
                (false, _) => format!("{prefix}::{name}"),
            };
            out.insert(module, fs::read_to_string(&path).unwrap());
        }
    }
}

/// The modules `source` refers to by a `crate::` path outside comments.
fn references(source: &str, known: &BTreeSet<String>) -> BTreeSet<String> {
    let mut found = BTreeSet::new();
    for line in source.lines() {
        let code = line.trim_start();
        if code.starts_with("//") {
            continue;
        }
        let code = code.split("//").next().unwrap();
        let mut rest = code;
        while let Some(at) = rest.find("crate::") {
            rest = &rest[at + "crate::".len()..];
            let path: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                .collect();
            // the longest known module that the path starts with
            let segments: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
            for n in (1..=segments.len()).rev() {
                let candidate = segments[..n].join("::");
                if known.contains(&candidate) {
                    found.insert(candidate);
                    break;
                }
            }
        }
    }
    found
}

fn top(module: &str) -> &str {
    module.split("::").next().unwrap()
}

/// One of the two is the other's ancestor (a module and its submodules are
/// one unit here).
fn nested(a: &str, b: &str) -> bool {
    a.starts_with(&format!("{b}::")) || b.starts_with(&format!("{a}::")) || a == b
}

fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let mut sources = BTreeMap::new();
    modules(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("src"),
        "",
        &mut sources,
    );
    let known: BTreeSet<String> = sources.keys().cloned().collect();
    sources
        .iter()
        .map(|(m, s)| {
            let refs = references(s, &known)
                .into_iter()
                .filter(|r| !nested(m, r))
                .collect();
            (m.clone(), refs)
        })
        .collect()
}

#[test]
fn each_layer_refers_only_to_layers_below_it() {
    let graph = graph();
    assert!(graph.contains_key("control::velocity") && graph.contains_key("certify"));
    let mut wrong = Vec::new();
    for (module, refs) in &graph {
        let own = rank(top(module)).unwrap_or_else(|| panic!("{module}: no layer"));
        for r in refs {
            let other = rank(top(r)).unwrap();
            let same = top(r) == top(module);
            if !same && other >= own {
                wrong.push(format!("{module} -> {r}"));
            }
        }
    }
    assert!(
        wrong.is_empty(),
        "references up or across the layers: {wrong:?}"
    );
}

#[test]
fn no_circle_of_imports() {
    let graph = graph();
    // depth-first search for a back edge, reporting the circle found
    fn visit(
        m: &str,
        graph: &BTreeMap<String, BTreeSet<String>>,
        state: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        state.insert(m.to_owned(), 1);
        stack.push(m.to_owned());
        for r in &graph[m] {
            match state.get(r.as_str()).copied().unwrap_or(0) {
                1 => {
                    let from = stack.iter().position(|s| s == r).unwrap();
                    let mut circle = stack[from..].to_vec();
                    circle.push(r.clone());
                    return Some(circle);
                }
                0 => {
                    if let Some(c) = visit(r, graph, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(m.to_owned(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for m in graph.keys() {
        if state.get(m.as_str()).copied().unwrap_or(0) == 0 {
            let circle = visit(m, &graph, &mut state, &mut Vec::new());
            assert!(circle.is_none(), "import circle: {:?}", circle.unwrap());
        }
    }
}

#[test]
fn the_checker_sees_a_reference_in_code_and_not_in_a_doc_link() {
    let known: BTreeSet<String> = ["certify", "control::eso"].map(String::from).into();
    let refs = references(
        "/// [`X`](crate::certify::X)\nuse crate::control::eso::Eso; // crate::certify\n",
        &known,
    );
    assert_eq!(refs, ["control::eso".to_owned()].into());
}
