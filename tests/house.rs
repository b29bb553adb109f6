//! The house's shape, checked: the top-level modules of `src/` import each other without cycles
//! (LAYOUT: each arrow points down), so a stage never reaches back up to what builds on it.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Every `crate::<module>` a file names outside comments and its unit tests.
fn imports(text: &str) -> BTreeSet<String> {
    let code = text.split("#[cfg(test)]").next().unwrap_or("");
    let mut out = BTreeSet::new();
    for line in code.lines().map(str::trim).filter(|l| !l.starts_with("//")) {
        let mut rest = line;
        while let Some(at) = rest.find("crate::") {
            rest = &rest[at + "crate::".len()..];
            let name: String = rest.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
            out.insert(name);
        }
    }
    out
}

fn walk(dir: &Path, files: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            walk(&path, files);
        } else if path.extension().is_some_and(|e| e == "rs") {
            files.push(path);
        }
    }
}

#[test]
fn top_level_modules_import_each_other_without_cycles() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    walk(&src, &mut files);
    let mut graph: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for f in &files {
        let rel = f.strip_prefix(&src).unwrap();
        let top = rel.components().next().unwrap().as_os_str().to_string_lossy().trim_end_matches(".rs").to_owned();
        if top == "main" || top == "lib" {
            continue;
        }
        let names = imports(&std::fs::read_to_string(f).unwrap());
        let entry = graph.entry(top.clone()).or_default();
        entry.extend(
            names.into_iter().filter(|n| *n != top && n != "Error" && n != "Result" && n != "glam" && n != "error"),
        );
    }
    assert!(graph.len() >= 15, "modules found: {:?}", graph.keys().collect::<Vec<_>>());
    // Depth-first search for a path that comes back to its start.
    fn cycle(
        graph: &BTreeMap<String, BTreeSet<String>>,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) -> Option<Vec<String>> {
        let here = path.last().unwrap().clone();
        for next in graph.get(&here).into_iter().flatten() {
            if let Some(at) = path.iter().position(|p| p == next) {
                let mut c = path[at..].to_vec();
                c.push(next.clone());
                return Some(c);
            }
            if done.contains(next) {
                continue;
            }
            path.push(next.clone());
            if let Some(c) = cycle(graph, path, done) {
                return Some(c);
            }
            path.pop();
        }
        done.insert(here);
        None
    }
    let mut done = BTreeSet::new();
    for start in graph.keys() {
        if let Some(c) = cycle(&graph, &mut vec![start.clone()], &mut done) {
            panic!("modules import each other in a cycle: {}", c.join(" → "));
        }
    }
}
