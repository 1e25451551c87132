//! The README's Configuration table says what `serve --help` says: the same
//! flags, each with its environment variable and its default.

use std::collections::BTreeMap;
use std::process::Command;

/// What the table or the help says of one flag.
#[derive(Debug, PartialEq)]
struct Flag {
    env: Option<String>,
    default: Option<String>,
}

/// The rows of the table under "## Configuration", by flag.
fn readme_table() -> BTreeMap<String, Flag> {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md"))
        .expect("README.md");
    let section = readme
        .split("\n## Configuration\n")
        .nth(1)
        .expect("a Configuration section");
    let section = section.split("\n## ").next().unwrap_or(section);
    let unquote = |cell: &str| cell.trim().trim_matches('`').to_owned();
    section
        .lines()
        .filter(|line| line.starts_with("| `--"))
        .map(|line| {
            let cells: Vec<&str> = line.split('|').collect();
            assert!(cells.len() >= 5, "a row of four cells: {line}");
            let default = unquote(cells[3]);
            let flag = Flag {
                env: Some(unquote(cells[2])),
                default: (default != "none").then_some(default),
            };
            (unquote(cells[1]), flag)
        })
        .collect()
}

/// The flags of `serve --help`, by flag, with the text of each one's entry.
fn help() -> BTreeMap<String, (Flag, String)> {
    let output = Command::new(env!("CARGO_BIN_EXE_implicit-goals"))
        .args(["serve", "--help"])
        // Values from this environment would show up in the help.
        .env_clear()
        .output()
        .expect("the binary runs");
    assert!(output.status.success(), "serve --help fails");
    let text = String::from_utf8(output.stdout).expect("UTF-8 help");
    let mut flags = BTreeMap::new();
    let mut current: Option<(String, Flag, String)> = None;
    for line in text.lines() {
        let trimmed = line.trim();
        // Clap indents a flag by a few columns and its text by ten.
        let indent = line.len() - line.trim_start().len();
        let name = (indent < 8 && trimmed.starts_with('-'))
            .then(|| trimmed.split(' ').find(|word| word.starts_with("--")))
            .flatten();
        if let Some(name) = name {
            flags.extend(current.take().map(|(n, f, t)| (n, (f, t))));
            let flag = Flag {
                env: None,
                default: None,
            };
            current = Some((name.to_owned(), flag, String::new()));
            continue;
        }
        let Some((_, flag, entry)) = current.as_mut() else {
            continue;
        };
        if let Some(env) = trimmed.strip_prefix("[env: ") {
            let env = env.trim_end_matches(']');
            flag.env = Some(env.split('=').next().unwrap_or(env).to_owned());
        } else if let Some(default) = trimmed.strip_prefix("[default: ") {
            flag.default = Some(default.trim_end_matches(']').to_owned());
        } else {
            entry.push_str(trimmed);
            entry.push(' ');
        }
    }
    flags.extend(current.map(|(n, f, t)| (n, (f, t))));
    flags.remove("--help");
    flags
}

#[test]
fn the_readme_lists_every_serve_flag_with_its_environment_and_default() {
    let table = readme_table();
    let help = help();
    assert!(
        help.len() > 10,
        "too few flags read from the help: {help:?}"
    );
    for name in help.keys() {
        assert!(
            table.contains_key(name),
            "{name} is missing from the README's Configuration table"
        );
    }
    for (name, row) in &table {
        let Some((flag, entry)) = help.get(name) else {
            panic!("the README lists {name}, which `serve --help` does not have");
        };
        assert_eq!(row.env, flag.env, "{name}: the environment variable");
        match (&row.default, &flag.default) {
            // A default in words (one per core, say) is the one the help's
            // text gives.
            (Some(words), None) => assert!(
                entry.contains(&format!("(default: {words})")),
                "{name}: the README's default {words:?} is not in its help: {entry}"
            ),
            (row_default, help_default) => {
                assert_eq!(row_default, help_default, "{name}: the default")
            }
        }
    }
}
