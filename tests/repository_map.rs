//! The README's repository map and the architecture page name the tree as it is: every path they
//! give exists, and every top-level directory and workspace member has its row in the map.

use std::collections::BTreeSet;
use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn read(rel: &str) -> String {
    std::fs::read_to_string(root().join(rel)).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

/// The first column of every row of the table under `## Repository`, split into its
/// backticked paths.
fn map_paths(readme: &str) -> Vec<String> {
    let section = readme
        .split("\n## Repository\n")
        .nth(1)
        .expect("README.md has a `## Repository` section");
    let section = section.split("\n## ").next().unwrap_or(section);
    section
        .lines()
        .filter(|l| l.starts_with("| `"))
        .flat_map(|l| {
            let first = l.split('|').nth(1).unwrap_or_default();
            first
                .split('`')
                .skip(1)
                .step_by(2)
                .map(str::to_owned)
                .collect::<Vec<_>>()
        })
        .collect()
}

/// Every backticked token that looks like a path into the tree (`dir/…`, or a file with an
/// extension the project keeps), skipping placeholders.
fn path_tokens(text: &str) -> BTreeSet<String> {
    text.split('`')
        .skip(1)
        .step_by(2)
        .filter(|t| {
            !t.contains(' ')
                && !t.contains('<')
                && !t.contains('*')
                && !t.starts_with('-')
                && !t.starts_with('/')
                && (t.ends_with(".rs")
                    || t.ends_with(".toml")
                    || t.ends_with(".md")
                    || t.ends_with('/'))
                && t.contains('/')
        })
        .map(str::to_owned)
        .collect()
}

fn top_level_dirs() -> BTreeSet<String> {
    std::fs::read_dir(root())
        .expect("the repository root")
        .filter_map(Result::ok)
        .filter(|e| e.file_type().is_ok_and(|t| t.is_dir()))
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| !n.starts_with('.') && n != "target" && n != "notes")
        .collect()
}

fn workspace_members() -> Vec<String> {
    let manifest: toml::Table = read("Cargo.toml").parse().expect("Cargo.toml parses");
    manifest["workspace"]["members"]
        .as_array()
        .expect("workspace.members")
        .iter()
        .filter_map(|m| m.as_str().map(str::to_owned))
        .collect()
}

#[test]
fn every_path_of_the_readme_map_exists() {
    let paths = map_paths(&read("README.md"));
    assert!(paths.len() > 10, "the map has its rows: {paths:?}");
    let missing: Vec<_> = paths.iter().filter(|p| !root().join(p).exists()).collect();
    assert!(
        missing.is_empty(),
        "README map names paths not in the tree: {missing:?}"
    );
}

#[test]
fn every_top_level_directory_and_workspace_member_has_its_row() {
    let paths = map_paths(&read("README.md"));
    let named = |dir: &str| {
        paths
            .iter()
            .any(|p| p.trim_end_matches('/') == dir || p.starts_with(&format!("{dir}/")))
    };
    let mut absent: BTreeSet<String> = top_level_dirs().into_iter().filter(|d| !named(d)).collect();
    absent.extend(
        workspace_members()
            .into_iter()
            .filter(|m| !m.contains('/') && !named(m)),
    );
    assert!(
        absent.is_empty(),
        "no row in the README's repository map for: {absent:?}"
    );
}

#[test]
fn every_file_the_architecture_page_and_the_map_name_exists() {
    for doc in ["docs/architecture.md", "README.md"] {
        let text = read(doc);
        let missing: Vec<_> = path_tokens(&text)
            .into_iter()
            .filter(|p| !root().join(p).exists())
            .collect();
        assert!(
            missing.is_empty(),
            "{doc} names files not in the tree: {missing:?}"
        );
    }
}
