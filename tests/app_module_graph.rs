//! The app's module graph, read from the sources (`use super::…` and `super::…::` paths,
//! `mod.rs` and its re-exports left out): the modules the viewport draws with share their
//! vocabulary through `view` and their thread through `worker`, so none of them uses
//! another that uses it back. A compiler would not object to a cycle; this test does.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Each app module (one file each, `mod.rs` aside) and the app modules it names.
type Graph = BTreeMap<String, BTreeSet<String>>;

fn graph() -> Graph {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/app");
    let mut sources = BTreeMap::new();
    for entry in std::fs::read_dir(&dir)
        .expect("the app's source folder")
        .flatten()
    {
        let path = entry.path();
        let name = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or_default();
        if path.extension().is_some_and(|e| e == "rs") && name != "mod" {
            let text = std::fs::read_to_string(&path).expect("a readable source");
            sources.insert(name.to_string(), without_comments(&text));
        }
    }
    let modules: BTreeSet<String> = sources.keys().cloned().collect();
    sources
        .iter()
        .map(|(name, code)| {
            let uses = named_after_super(code)
                .into_iter()
                .filter(|m| modules.contains(m) && m != name)
                .collect();
            (name.clone(), uses)
        })
        .collect()
}

/// `text` with its line comments (doc comments too) dropped.
fn without_comments(text: &str) -> String {
    text.lines()
        .map(|l| l.split("//").next().unwrap_or_default())
        .collect::<Vec<_>>()
        .join("\n")
}

/// The name after every `super::`, and each item's first name in a `use super::{…}`.
fn named_after_super(code: &str) -> Vec<String> {
    let mut names = Vec::new();
    let mut rest = code;
    while let Some(at) = rest.find("super::") {
        // A path segment, not the end of a longer name.
        let whole = rest[..at]
            .chars()
            .last()
            .is_none_or(|c| !(c.is_alphanumeric() || c == '_'));
        rest = &rest[at + "super::".len()..];
        if !whole {
            continue;
        }
        match rest.strip_prefix('{') {
            Some(group) => names.extend(group_items(group).map(leading_name)),
            None => names.push(leading_name(rest)),
        }
    }
    names
}

/// The items of a `{…}` group that `group` starts inside of, split at its own commas.
fn group_items(group: &str) -> impl Iterator<Item = &str> {
    let (mut depth, mut start, mut items) = (0, 0, Vec::new());
    for (at, c) in group.char_indices() {
        match c {
            '{' => depth += 1,
            '}' if depth == 0 => {
                items.push(&group[start..at]);
                break;
            }
            '}' => depth -= 1,
            ',' if depth == 0 => {
                items.push(&group[start..at]);
                start = at + 1;
            }
            _ => {}
        }
    }
    items.into_iter()
}

/// The name `path` starts with.
fn leading_name(path: &str) -> String {
    path.trim_start()
        .chars()
        .take_while(|c| c.is_alphanumeric() || *c == '_')
        .collect()
}

/// A way from `from` back to itself, if the graph has one.
fn cycle_through(graph: &Graph, from: &str) -> Option<Vec<String>> {
    // Depth first, keeping the path that led to each module.
    let mut stack = vec![vec![from.to_string()]];
    let mut seen = BTreeSet::new();
    while let Some(path) = stack.pop() {
        let last = path.last().map(String::as_str).unwrap_or(from);
        for next in graph.get(last).into_iter().flatten() {
            let mut longer = path.clone();
            longer.push(next.clone());
            if next == from {
                return Some(longer);
            }
            if seen.insert(next.clone()) {
                stack.push(longer);
            }
        }
    }
    None
}

/// The graph, one module a line, for a failure's message.
fn listed(graph: &Graph) -> String {
    graph
        .iter()
        .map(|(m, uses)| format!("{m} → {}", Vec::from_iter(uses.iter().cloned()).join(", ")))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn the_viewport_and_what_it_draws_with_use_each_other_in_one_direction() {
    let graph = graph();
    for module in [
        "viewport",
        "gpu_view",
        "render_worker",
        "scan_worker",
        "tools",
        "view",
        "worker",
    ] {
        assert!(graph.contains_key(module), "{module} is an app module");
    }
    for module in graph.keys() {
        if let Some(cycle) = cycle_through(&graph, module) {
            panic!("a cycle: {}\n\n{}", cycle.join(" → "), listed(&graph));
        }
    }
}

#[test]
fn the_check_sees_the_uses() {
    let graph = graph();
    let uses = |a: &str, b: &str| graph.get(a).is_some_and(|u| u.contains(b));
    // A plain path, a path in an expression and a group.
    assert!(uses("viewport", "render_worker"), "{}", listed(&graph));
    assert!(uses("viewport", "tools"), "{}", listed(&graph));
    assert!(uses("menu", "file_prompt"), "{}", listed(&graph));
    let mut looped = Graph::new();
    looped.insert("a".into(), BTreeSet::from(["b".to_string()]));
    looped.insert("b".into(), BTreeSet::from(["a".to_string()]));
    assert_eq!(
        cycle_through(&looped, "a"),
        Some(vec!["a".into(), "b".into(), "a".into()])
    );
    let groups = named_after_super("use super::{Document, file_prompt::{self, X}};");
    assert_eq!(groups, ["Document", "file_prompt"]);
}
