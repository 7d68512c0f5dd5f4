//! The library's top-level modules form a layered graph: no module imports (directly or through
//! others) a module that imports it back.
//!
//! The graph is read from the source text: an edge `a → b` for every `crate::b` path in code (not in
//! comments or doc text) under `src/a.rs` or `src/a/`. `cargo test --test module_graph -- --nocapture`
//! prints it layer by layer (the lowest layer first), which is how docs/architecture.md's module
//! graph is kept honest.

mod support;

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use support::{code_of, rust_files};

type Graph = BTreeMap<String, BTreeSet<String>>;

/// The modules named by `crate::name` paths in `text`, including those inside a `use crate::{…}`
/// group (every identifier directly after `{` or `,` at the group's top level).
fn crate_refs(text: &str) -> BTreeSet<String> {
    let code: String = text.lines().map(code_of).collect::<Vec<_>>().join("\n");
    let mut out = BTreeSet::new();
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
            .collect()
    };
    let mut rest = code.as_str();
    while let Some(i) = rest.find("crate::") {
        rest = &rest[i + "crate::".len()..];
        if let Some(group) = rest.strip_prefix('{') {
            // `crate::{a::X, b, c::{…}}`: the first identifier of each top-level item.
            let mut depth = 0usize;
            let mut item_start = true;
            for (k, ch) in group.char_indices() {
                match ch {
                    '{' => depth += 1,
                    '}' if depth == 0 => break,
                    '}' => depth -= 1,
                    ',' if depth == 0 => item_start = true,
                    c if item_start && (c.is_ascii_alphabetic() || c == '_') => {
                        out.insert(ident(&group[k..]));
                        item_start = false;
                    }
                    _ => {}
                }
            }
        } else {
            let name = ident(rest);
            if !name.is_empty() {
                out.insert(name);
            }
        }
    }
    out
}

/// The graph of `src/`: one node per top-level module (`src/x.rs` or `src/x/`).
fn module_graph(src: &Path) -> Graph {
    let mut modules = BTreeSet::new();
    for e in std::fs::read_dir(src).expect("src/") {
        let p = e.expect("entry").path();
        let stem = p
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("")
            .to_string();
        if stem == "lib" || stem == "main" {
            continue;
        }
        if p.is_dir() || p.extension().is_some_and(|x| x == "rs") {
            modules.insert(stem);
        }
    }
    let mut graph = Graph::new();
    for m in &modules {
        let mut files = Vec::new();
        let file = src.join(format!("{m}.rs"));
        if file.is_file() {
            files.push(file);
        }
        let dir = src.join(m);
        if dir.is_dir() {
            rust_files(&dir, &mut files);
        }
        let mut deps = BTreeSet::new();
        for f in files {
            let text =
                std::fs::read_to_string(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            deps.extend(
                crate_refs(&text)
                    .into_iter()
                    .filter(|d| d != m && modules.contains(d)),
            );
        }
        graph.insert(m.clone(), deps);
    }
    graph
}

/// A cycle of `graph` (its modules in order, the first repeated at the end), if there is one.
fn find_cycle(graph: &Graph) -> Option<Vec<String>> {
    // Depth-first search with the three colours: 0 unvisited, 1 on the stack, 2 done.
    fn visit(
        n: &str,
        g: &Graph,
        colour: &mut BTreeMap<String, u8>,
        stack: &mut Vec<String>,
    ) -> Option<Vec<String>> {
        colour.insert(n.to_string(), 1);
        stack.push(n.to_string());
        for d in g.get(n).into_iter().flatten() {
            match colour.get(d.as_str()).copied().unwrap_or(0) {
                1 => {
                    let start = stack.iter().position(|s| s == d).expect("on the stack");
                    let mut cycle = stack[start..].to_vec();
                    cycle.push(d.clone());
                    return Some(cycle);
                }
                0 => {
                    if let Some(c) = visit(d, g, colour, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        colour.insert(n.to_string(), 2);
        None
    }
    let mut colour = BTreeMap::new();
    for n in graph.keys() {
        if colour.get(n.as_str()).copied().unwrap_or(0) == 0 {
            if let Some(c) = visit(n, graph, &mut colour, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

/// The layers of an acyclic graph: layer 0 imports nothing, layer k only lower layers.
fn layers(graph: &Graph) -> Vec<Vec<String>> {
    let mut level: BTreeMap<&str, usize> = BTreeMap::new();
    let mut changed = true;
    while changed {
        changed = false;
        for (n, deps) in graph {
            let l = deps
                .iter()
                .map(|d| level.get(d.as_str()).map_or(0, |l| l + 1))
                .max()
                .unwrap_or(0);
            if level.get(n.as_str()) != Some(&l) {
                level.insert(n, l);
                changed = true;
            }
        }
    }
    let top = level.values().copied().max().unwrap_or(0);
    (0..=top)
        .map(|k| {
            level
                .iter()
                .filter(|(_, l)| **l == k)
                .map(|(n, _)| n.to_string())
                .collect()
        })
        .collect()
}

#[test]
fn top_level_modules_have_no_import_cycle() {
    let graph = module_graph(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"));
    assert!(
        graph.len() >= 10,
        "the graph read too few modules: {graph:?}"
    );
    if let Some(c) = find_cycle(&graph) {
        panic!("import cycle among src/'s modules: {}", c.join(" → "));
    }
    for (k, layer) in layers(&graph).iter().enumerate() {
        let rows: Vec<String> = layer
            .iter()
            .map(|n| {
                let deps: Vec<&str> = graph[n].iter().map(String::as_str).collect();
                format!("{n} → {{{}}}", deps.join(", "))
            })
            .collect();
        println!("layer {k}: {}", rows.join("; "));
    }
}

/// The reader and the cycle finder catch a cycle, including one spelled through a `use` group and
/// one two steps long, and do not see edges in comments.
#[test]
fn a_cycle_is_caught() {
    let refs = crate_refs(
        "use crate::{geometry::Ray, real::{Real, Mp}, shapes};\n// crate::render is only named here\nlet x = crate::oracle::exact_hit(s);\n",
    );
    let want: BTreeSet<String> = ["geometry", "real", "shapes", "oracle"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    assert_eq!(refs, want);

    let mut g = Graph::new();
    let set = |xs: &[&str]| xs.iter().map(|s| s.to_string()).collect::<BTreeSet<_>>();
    g.insert("real".into(), set(&[]));
    g.insert("shapes".into(), set(&["real", "oracle"]));
    g.insert("oracle".into(), set(&["real", "scene"]));
    g.insert("scene".into(), set(&["shapes"]));
    let c = find_cycle(&g).expect("a three-module cycle");
    assert_eq!(c.first(), c.last());
    assert_eq!(c.len(), 4, "{c:?}");
    g.insert("scene".into(), set(&["real"]));
    assert_eq!(find_cycle(&g), None);
    assert_eq!(layers(&g)[0], vec!["real".to_string()]);
}
