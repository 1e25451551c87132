//! Imports run one way: in each crate, no module uses an item of a module
//! that uses it back, directly or through others. One file: the reader of
//! imports and the checks over what it read are one idea. A module is a file; a
//! parent's `mod.rs` counts as a module of its own, so a child reaching up
//! into its parent with `super::` while the parent uses the child is a
//! cycle too. Unit tests (`#[cfg(test)] mod …`) are left out: they sit above
//! everything by nature.
//!
//! The README draws each crate's layers, bottom row last; every import
//! must go to a module on its own row or below, and every top-level module
//! must be on exactly one row, so the drawing stays true to the tree.
//!
//! The source is read as text: comments, strings and character literals are
//! blanked, then every path that starts at `crate`, `super`, `self` or a
//! child module the file declares is resolved to the deepest module it
//! names.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use petgraph::algo::tarjan_scc;
use petgraph::graph::DiGraph;

/// One crate's modules and who uses whom, with a path that shows it.
struct Crate {
    modules: BTreeSet<Vec<String>>,
    uses: BTreeMap<(Vec<String>, Vec<String>), String>,
}

#[test]
fn the_cores_modules_import_one_way() {
    assert_acyclic("crates/core/src");
}

#[test]
fn the_services_modules_import_one_way() {
    assert_acyclic("src");
}

#[test]
fn the_cores_imports_follow_the_readmes_drawing() {
    assert_follows_drawing("crates/core/src");
}

#[test]
fn the_services_imports_follow_the_readmes_drawing() {
    assert_follows_drawing("src");
}

/// The drawing's rows and the checker: an import up a row is found, one
/// sideways or down is not, and a module missing from the drawing is named.
#[test]
fn an_import_up_the_drawing_is_found() {
    let readme = "<!-- layers: x -->\n```\nb/ │ top\n   │ more of it\na c │ bottom\n```\n";
    let rows = drawing(readme, "x");
    assert_eq!(
        rows,
        vec![vec!["b".to_string()], vec!["a".into(), "c".into()]]
    );
    let module = |m: &str| vec![m.to_string()];
    let krate = Crate {
        modules: [vec![], module("a"), module("b"), module("c"), module("d")].into(),
        uses: [
            ((module("b"), module("a")), "crate::a::X".to_string()),
            ((module("c"), module("a")), "crate::a::Y".to_string()),
            ((module("a"), module("b")), "crate::b::Z".to_string()),
        ]
        .into(),
    };
    assert_eq!(
        drawing_errors(&krate, &rows),
        vec![
            "crate::a uses crate::b, drawn above it: crate::b::Z".to_string(),
            "crate::d is on no row".to_string(),
        ]
    );
}

fn assert_follows_drawing(root: &str) {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(manifest.join("README.md")).unwrap();
    let rows = drawing(&readme, root);
    assert!(
        !rows.is_empty(),
        "README.md has no drawing of {root}'s layers"
    );
    let errors = drawing_errors(&read_crate(&manifest.join(root)), &rows);
    assert!(
        errors.is_empty(),
        "{root} against the README's drawing:\n  {}",
        errors.join("\n  ")
    );
}

/// The module names of each row of the drawing after
/// `<!-- layers: root -->`, top row first: the words before `│`, on
/// lines that have any.
fn drawing(readme: &str, root: &str) -> Vec<Vec<String>> {
    let marker = format!("<!-- layers: {root} -->");
    let Some(at) = readme.find(&marker) else {
        return Vec::new();
    };
    readme[at + marker.len()..]
        .lines()
        .skip_while(|line| !line.starts_with("```"))
        .skip(1)
        .take_while(|line| !line.starts_with("```"))
        .map(|line| {
            let names = line.split('│').next().unwrap_or_default();
            names
                .split_whitespace()
                .map(|name| name.trim_end_matches('/').to_string())
                .collect::<Vec<_>>()
        })
        // A line of description alone goes on with the row above.
        .filter(|names| !names.is_empty())
        .collect()
}

/// Every import that goes up a row, every module on no row or on two, and
/// every name on a row that is not a module.
fn drawing_errors(krate: &Crate, rows: &[Vec<String>]) -> Vec<String> {
    let mut errors = Vec::new();
    let mut row_of = BTreeMap::new();
    for (row, names) in rows.iter().enumerate() {
        for name in names {
            if row_of.insert(vec![name.clone()], row + 1).is_some() {
                errors.push(format!("crate::{name} is on two rows"));
            }
        }
    }
    let top_level: BTreeSet<&[String]> = krate
        .modules
        .iter()
        .map(|m| Grain::TopLevel.of(m))
        .filter(|m| !m.is_empty())
        .collect();
    for drawn in row_of.keys() {
        if !top_level.contains(drawn.as_slice()) {
            errors.push(format!("{} is drawn but is no module", name(drawn)));
        }
    }
    for ((from, to), via) in &krate.uses {
        let (from, to) = (Grain::TopLevel.of(from), Grain::TopLevel.of(to));
        if let (Some(&user), Some(&used)) = (row_of.get(from), row_of.get(to)) {
            // Rows count from the top.
            if used < user {
                errors.push(format!(
                    "{} uses {}, drawn above it: {via}",
                    name(from),
                    name(to)
                ));
            }
        }
    }
    for module in top_level {
        if !row_of.contains_key(module) {
            errors.push(format!("{} is on no row", name(module)));
        }
    }
    errors
}

/// The checker itself finds a cycle, one through a parent's `mod.rs` and
/// one that a re-export at the crate root hides.
#[test]
fn a_cycle_is_found() {
    let dir = tempfile::tempdir().unwrap();
    let write = |path: &str, text: &str| {
        let path = dir.path().join(path);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, text).unwrap();
    };
    write(
        "lib.rs",
        "pub mod a;\npub mod b;\npub mod p;\npub use b::Thing;\n",
    );
    write(
        "a.rs",
        "// crate::b::Ignored in a comment\nuse crate::Thing;\npub const S: &str = \"crate::p::X\";\n",
    );
    write(
        "b.rs",
        "pub struct Thing;\nfn f() -> usize { crate::a::S.len() }\n",
    );
    write(
        "p/mod.rs",
        "mod c;\npub struct Shared;\nfn f() { c::g(); }\n",
    );
    write("p/c.rs", "use super::{Shared};\npub fn g() {}\n");
    write(
        "p/d.rs",
        "#[cfg(test)]\nmod tests {\n    use crate::p::Shared;\n}\n",
    );
    let krate = read_crate(dir.path());
    let names = |list: &[&str]| list.iter().map(|s| s.to_string()).collect::<Vec<_>>();
    assert_eq!(
        cycles(&krate, Grain::File),
        vec![
            names(&["crate", "crate::a", "crate::b"]),
            names(&["crate::p", "crate::p::c"]),
        ],
        "the cycle through the root's re-export and the parent/child one, \
         not the comment, the string or the unit test"
    );
    assert_eq!(
        cycles(&krate, Grain::TopLevel),
        vec![names(&["crate", "crate::a", "crate::b"])],
        "a parent and its child are one top-level module"
    );
}

fn assert_acyclic(root: &str) {
    let krate = read_crate(&Path::new(env!("CARGO_MANIFEST_DIR")).join(root));
    assert!(
        krate.modules.len() > 5,
        "{root}: too few modules found ({})",
        krate.modules.len()
    );
    let mut report = String::new();
    for grain in [Grain::File, Grain::TopLevel] {
        for cycle in cycles(&krate, grain) {
            report.push_str(&format!(
                "\ncycle among {} ({grain:?}):\n",
                cycle.join(", ")
            ));
            for ((from, to), via) in &krate.uses {
                let (from, to) = (name(grain.of(from)), name(grain.of(to)));
                if from != to && cycle.contains(&from) && cycle.contains(&to) {
                    report.push_str(&format!("  {from} uses {to} ({via})\n"));
                }
            }
        }
    }
    assert!(report.is_empty(), "{root}: imports run back up{report}");
}

/// Modules as files, or each top-level module with everything under it.
#[derive(Debug, Clone, Copy)]
enum Grain {
    File,
    TopLevel,
}

impl Grain {
    fn of(self, module: &[String]) -> &[String] {
        match self {
            Grain::File => module,
            Grain::TopLevel => &module[..module.len().min(1)],
        }
    }
}

/// Every strongly connected set of more than one module at `grain`, as
/// sorted names.
fn cycles(krate: &Crate, grain: Grain) -> Vec<Vec<String>> {
    let mut graph = DiGraph::<&[String], ()>::new();
    let mut nodes = BTreeMap::new();
    for module in &krate.modules {
        let module = grain.of(module);
        nodes
            .entry(module)
            .or_insert_with(|| graph.add_node(module));
    }
    for (from, to) in krate.uses.keys() {
        let (from, to) = (grain.of(from), grain.of(to));
        if from != to {
            graph.update_edge(nodes[from], nodes[to], ());
        }
    }
    let mut found: Vec<Vec<String>> = tarjan_scc(&graph)
        .into_iter()
        .filter(|scc| scc.len() > 1)
        .map(|scc| {
            let mut names: Vec<String> = scc.iter().map(|&n| name(graph[n])).collect();
            names.sort();
            names
        })
        .collect();
    found.sort();
    found
}

fn name(module: &[String]) -> String {
    std::iter::once("crate")
        .chain(module.iter().map(String::as_str))
        .collect::<Vec<_>>()
        .join("::")
}

fn read_crate(root: &Path) -> Crate {
    let mut files = Vec::new();
    collect_files(root, &mut files);
    let sources: Vec<(Vec<String>, String)> = files
        .iter()
        .filter(|path| path.file_name().is_some_and(|n| n != "main.rs"))
        .map(|path| {
            let text = std::fs::read_to_string(path).unwrap();
            (module_of(root, path), without_unit_tests(&blank(&text)))
        })
        .collect();
    let modules: BTreeSet<Vec<String>> = sources.iter().map(|(m, _)| m.clone()).collect();
    let mut uses = BTreeMap::new();
    for (module, code) in &sources {
        let children = declared_children(code);
        for path in paths(code, &children) {
            let Some(absolute) = absolute(module, &path, &children) else {
                continue;
            };
            let target = (0..=absolute.len())
                .rev()
                .map(|n| absolute[..n].to_vec())
                .find(|prefix| modules.contains(prefix))
                .expect("the root is a module");
            if &target != module {
                uses.entry((module.clone(), target))
                    .or_insert_with(|| path.join("::"));
            }
        }
    }
    Crate { modules, uses }
}

fn collect_files(dir: &Path, files: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            collect_files(&path, files);
        } else if path.extension().is_some_and(|e| e == "rs") {
            files.push(path);
        }
    }
}

/// `a/b.rs` and `a/b/mod.rs` are `a::b`; `lib.rs` is the root.
fn module_of(root: &Path, path: &Path) -> Vec<String> {
    let relative = path.strip_prefix(root).unwrap().with_extension("");
    let mut segments: Vec<String> = relative
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if matches!(segments.last().map(String::as_str), Some("mod" | "lib")) {
        segments.pop();
    }
    segments
}

/// The text with comments, strings and character literals replaced by
/// spaces, so that only code is left to read.
fn blank(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < chars.len() {
        let rest = &chars[i..];
        if rest.starts_with(&['/', '/']) {
            while i < chars.len() && chars[i] != '\n' {
                i += 1;
            }
        } else if rest.starts_with(&['/', '*']) {
            let mut depth = 0;
            while i < chars.len() {
                if chars[i..].starts_with(&['/', '*']) {
                    depth += 1;
                    i += 2;
                } else if chars[i..].starts_with(&['*', '/']) {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
            out.push(' ');
        } else if let Some(hashes) = raw_string_start(rest) {
            let close: Vec<char> = std::iter::once('"')
                .chain(std::iter::repeat_n('#', hashes))
                .collect();
            i += hashes + 2;
            while i < chars.len() && !chars[i..].starts_with(&close) {
                i += 1;
            }
            i += close.len();
            out.push_str("\"\"");
        } else if chars[i] == '"' {
            i += 1;
            while i < chars.len() && chars[i] != '"' {
                i += if chars[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("\"\"");
        } else if chars[i] == '\'' && is_char_literal(rest) {
            i += 1;
            while i < chars.len() && chars[i] != '\'' {
                i += if chars[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
            out.push_str("' '");
        } else {
            out.push(chars[i]);
            i += 1;
        }
    }
    out
}

/// `r"`, `r#"`, `br##"` …: the number of hashes.
fn raw_string_start(rest: &[char]) -> Option<usize> {
    let rest = rest.strip_prefix(&['b']).unwrap_or(rest);
    let rest = rest.strip_prefix(&['r'])?;
    let hashes = rest.iter().take_while(|&&c| c == '#').count();
    (rest.get(hashes) == Some(&'"')).then_some(hashes)
}

/// `'x'` or `'\n'`, as against a lifetime `'a`.
fn is_char_literal(rest: &[char]) -> bool {
    match rest.get(1) {
        Some('\\') => true,
        Some(_) => rest.get(2) == Some(&'\''),
        None => false,
    }
}

/// The code without `#[cfg(test)]` modules written inline.
fn without_unit_tests(code: &str) -> String {
    let mut code = code.to_string();
    while let Some(start) = code.find("#[cfg(test)]") {
        let after = &code[start..];
        let Some(brace) = after.find('{') else { break };
        let end = after
            .find(';')
            .filter(|&semi| semi < brace)
            .map(|semi| semi + 1);
        let end = end.unwrap_or_else(|| {
            let mut depth = 0;
            for (offset, c) in after[brace..].char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' => {
                        depth -= 1;
                        if depth == 0 {
                            return brace + offset + 1;
                        }
                    }
                    _ => {}
                }
            }
            after.len()
        });
        code.replace_range(start..start + end, "");
    }
    code
}

/// The names of `mod x;` and `mod x { … }` in this file.
fn declared_children(code: &str) -> BTreeSet<String> {
    let words = words(code);
    words
        .windows(2)
        .filter(|pair| pair[0].1 == "mod")
        .map(|pair| pair[1].1.clone())
        .collect()
}

/// The identifiers and `::`, `{`, `}`, `,`, `;`, `*` of the code, each with
/// its byte offset.
fn words(code: &str) -> Vec<(usize, String)> {
    let mut words = Vec::new();
    let bytes = code.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        if c.is_ascii_alphabetic() || c == b'_' {
            let start = i;
            while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                i += 1;
            }
            // `r#type` and `br"…"` leftovers are not paths.
            words.push((start, code[start..i].to_string()));
        } else if code[i..].starts_with("::") {
            words.push((i, "::".to_string()));
            i += 2;
        } else {
            if matches!(c, b'{' | b'}' | b',' | b';' | b'*') {
                words.push((i, (c as char).to_string()));
            } else if !c.is_ascii_whitespace() {
                words.push((i, "·".to_string()));
            }
            i += 1;
        }
    }
    words
}

/// Every path the code names that starts inside the crate: each `use` tree
/// expanded, and every `crate::…`, `super::…`, `self::…` or `child::…`
/// path elsewhere.
fn paths(code: &str, children: &BTreeSet<String>) -> Vec<Vec<String>> {
    let words: Vec<String> = words(code).into_iter().map(|(_, w)| w).collect();
    let mut found = Vec::new();
    let mut i = 0;
    while i < words.len() {
        if words[i] == "use" {
            let end = words[i..]
                .iter()
                .position(|w| w == ";")
                .map_or(words.len(), |p| i + p);
            expand_use(&words[i + 1..end], &[], &mut found);
            i = end;
            continue;
        }
        let starts_path = i == 0 || words[i - 1] != "::";
        let local =
            matches!(words[i].as_str(), "crate" | "super" | "self") || children.contains(&words[i]);
        if starts_path && local && words.get(i + 1).is_some_and(|w| w == "::") {
            let mut path = vec![words[i].clone()];
            let mut j = i + 1;
            while words.get(j).is_some_and(|w| w == "::")
                && words.get(j + 1).is_some_and(|w| is_identifier(w))
            {
                path.push(words[j + 1].clone());
                j += 2;
            }
            found.push(path);
            i = j;
            continue;
        }
        i += 1;
    }
    found
}

fn is_identifier(word: &str) -> bool {
    word.chars()
        .next()
        .is_some_and(|c| c.is_alphabetic() || c == '_')
}

/// Expands one `use` tree (`a::{b, c::{d, e}}`) into its paths.
fn expand_use(tree: &[String], prefix: &[String], found: &mut Vec<Vec<String>>) {
    let mut path = prefix.to_vec();
    let mut i = 0;
    while i < tree.len() {
        match tree[i].as_str() {
            "::" => i += 1,
            "{" => {
                let close = matching_brace(tree, i);
                for part in split_top_level(&tree[i + 1..close]) {
                    expand_use(part, &path, found);
                }
                return;
            }
            "*" | "as" => break,
            word if is_identifier(word) => {
                path.push(word.to_string());
                i += 1;
            }
            _ => i += 1,
        }
    }
    if !path.is_empty() {
        found.push(path);
    }
}

fn matching_brace(tree: &[String], open: usize) -> usize {
    let mut depth = 0;
    for (i, word) in tree.iter().enumerate().skip(open) {
        match word.as_str() {
            "{" => depth += 1,
            "}" => {
                depth -= 1;
                if depth == 0 {
                    return i;
                }
            }
            _ => {}
        }
    }
    tree.len()
}

fn split_top_level(tree: &[String]) -> Vec<&[String]> {
    let mut parts = Vec::new();
    let (mut depth, mut start) = (0, 0);
    for (i, word) in tree.iter().enumerate() {
        match word.as_str() {
            "{" => depth += 1,
            "}" => depth -= 1,
            "," if depth == 0 => {
                parts.push(&tree[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&tree[start..]);
    parts
}

/// The path from the crate root, or `None` for a path into another crate.
/// A path that starts at neither `crate`, `self` nor `super` names a child
/// module of the file, or else another crate (`std`, `serde`, …).
fn absolute(
    module: &[String],
    path: &[String],
    children: &BTreeSet<String>,
) -> Option<Vec<String>> {
    let mut at = module.to_vec();
    let mut rest = path;
    match path.first().map(String::as_str) {
        Some("crate") => {
            at.clear();
            rest = &path[1..];
        }
        Some("self") => rest = &path[1..],
        Some("super") => {
            while rest.first().is_some_and(|w| w == "super") {
                at.pop()?;
                rest = &rest[1..];
            }
        }
        Some(first) if children.contains(first) => {}
        _ => return None,
    }
    at.extend(rest.iter().cloned());
    Some(at)
}
