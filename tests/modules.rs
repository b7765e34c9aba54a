//! No import circles: among the crate's top-level modules (the math core below the simulation,
//! the simulation below the server), and within `src/server`, where with `mod.rs` (the server
//! itself, which wires everything) on top, no module reaches itself through the modules it names
//! (`super::x`, `crate::server::x`). Lower layers (error, types, command, events, replay, store,
//! sessions) therefore never depend on upper ones (routes, ws, the bridges).

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// The top-level server modules each file of `src/server` names, by the module it is part of.
fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/server");
    let mut out: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    let mut files = vec![root.clone()];
    while let Some(path) = files.pop() {
        if path.is_dir() {
            for e in std::fs::read_dir(&path).unwrap() {
                files.push(e.unwrap().path());
            }
            continue;
        }
        if path.extension().is_none_or(|e| e != "rs") {
            continue;
        }
        let rel = path.strip_prefix(&root).unwrap();
        let parts: Vec<_> = rel.iter().map(|p| p.to_str().unwrap()).collect();
        if parts == ["mod.rs"] {
            continue; // the server itself, on top of everything
        }
        let module = parts[0].trim_end_matches(".rs").to_string();
        // `super::` names a server module only from a top-level file or a folder's mod.rs.
        let super_is_server = parts.len() == 1 || parts[1] == "mod.rs";
        let text = std::fs::read_to_string(&path).unwrap();
        // Unit tests may use anything.
        let text = text.split("#[cfg(test)]\nmod tests").next().unwrap();
        // Comments (doc links among them) are not imports.
        let text: String = text
            .lines()
            .filter(|l| !l.trim_start().starts_with("//"))
            .map(|l| format!("{l}\n"))
            .collect();
        let deps = out.entry(module.clone()).or_default();
        let mut prefixes = vec!["crate::server::"];
        if super_is_server {
            prefixes.push("super::");
        }
        for prefix in prefixes {
            for (i, _) in text.match_indices(prefix) {
                let before = text[..i].chars().last();
                if before.is_some_and(|c| c.is_alphanumeric() || c == '_' || c == ':') {
                    continue; // `super::super::`, `x::super::`
                }
                let rest = &text[i + prefix.len()..];
                for name in names(rest) {
                    let is_module = root.join(format!("{name}.rs")).exists()
                        || root.join(&name).join("mod.rs").exists();
                    if name != module && is_module {
                        deps.insert(name);
                    }
                }
            }
        }
    }
    out
}

/// The module names after a path prefix: `x::…` or `{x, y::…}`.
fn names(rest: &str) -> Vec<String> {
    let ident = |s: &str| -> String {
        s.chars()
            .take_while(|c| c.is_alphanumeric() || *c == '_')
            .collect()
    };
    if let Some(group) = rest.strip_prefix('{') {
        let end = group.find('}').unwrap_or(group.len());
        group[..end]
            .split(',')
            .map(|p| ident(p.trim()))
            .filter(|n| !n.is_empty())
            .collect()
    } else {
        vec![ident(rest)]
    }
}

/// The top-level modules of the crate each module (its file and folder) names as `crate::x`.
fn crate_graph() -> BTreeMap<String, BTreeSet<String>> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let modules: Vec<String> = std::fs::read_dir(&src)
        .unwrap()
        .filter_map(|e| {
            let path = e.unwrap().path();
            let name = path.file_name()?.to_str()?;
            match name.strip_suffix(".rs") {
                Some(stem) => Some(stem.to_string()),
                None => path.join("mod.rs").exists().then(|| name.to_string()),
            }
        })
        .filter(|m| m != "lib" && m != "main")
        .collect();
    let mut out = BTreeMap::new();
    for module in &modules {
        let mut files = vec![src.join(format!("{module}.rs")), src.join(module)];
        let mut deps = BTreeSet::new();
        while let Some(path) = files.pop() {
            if path.is_dir() {
                for e in std::fs::read_dir(&path).unwrap() {
                    files.push(e.unwrap().path());
                }
                continue;
            }
            let Ok(text) = std::fs::read_to_string(&path) else {
                continue;
            };
            for line in text.lines().filter(|l| !l.trim_start().starts_with("//")) {
                for (i, _) in line.match_indices("crate::") {
                    for name in names(&line[i + "crate::".len()..]) {
                        if &name != module && modules.contains(&name) {
                            deps.insert(name);
                        }
                    }
                }
            }
        }
        out.insert(module.clone(), deps);
    }
    out
}

/// Panics naming the first import circle of `g`.
fn assert_no_circle(g: &BTreeMap<String, BTreeSet<String>>) {
    // Depth-first search for a cycle, reporting it whole.
    fn visit(
        g: &BTreeMap<String, BTreeSet<String>>,
        node: &str,
        path: &mut Vec<String>,
        done: &mut BTreeSet<String>,
    ) {
        if let Some(i) = path.iter().position(|p| p == node) {
            panic!("import circle: {} → {node}", path[i..].join(" → "));
        }
        if done.contains(node) {
            return;
        }
        path.push(node.to_string());
        for next in g.get(node).into_iter().flatten() {
            visit(g, next, path, done);
        }
        path.pop();
        done.insert(node.to_string());
    }
    let mut done = BTreeSet::new();
    for node in g.keys() {
        visit(g, node, &mut Vec::new(), &mut done);
    }
}

#[test]
fn no_module_of_the_crate_reaches_itself() {
    let g = crate_graph();
    assert!(
        g["server"].contains("sim") && g["sim"].contains("planner"),
        "{g:?}"
    );
    assert_no_circle(&g);
    // The math core knows nothing of the simulation or the server.
    for core in ["kinematics", "geometry", "planner", "frames"] {
        assert!(
            !g[core].contains("sim") && !g[core].contains("server"),
            "{core}: {g:?}"
        );
    }
}

#[test]
fn no_module_of_the_server_reaches_itself() {
    let g = graph();
    assert!(
        g.contains_key("sessions") && g.contains_key("store"),
        "{g:?}"
    );
    assert_no_circle(&g);
    // The two circles of #16, named: gone.
    assert!(!g["ws"].contains("routes"), "ws uses routes");
    assert!(!g["store"].contains("sessions"), "store uses sessions");
}
