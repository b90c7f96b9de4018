//! The library stays `no_std` and allocation-free: `#![no_std]` at the top of `lib.rs`, and no
//! `extern crate std` or `extern crate alloc` (nor `alloc::`/`std::` paths) anywhere in `src/`.
//! (`cargo build -p device-link` would fail on a `std::` path without `extern crate std`; this
//! catches the `extern crate` that would make it build, and any `cfg_attr` that turns `no_std`
//! off.)

#![allow(clippy::unwrap_used)] // tests: a failed unwrap is a failed test

use std::path::Path;

fn sources() -> Vec<(String, String)> {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    let mut dirs = vec![src];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                files.push((
                    path.display().to_string(),
                    std::fs::read_to_string(&path).unwrap(),
                ));
            }
        }
    }
    files
}

#[test]
fn lib_declares_no_std_unconditionally() {
    let lib =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/lib.rs")).unwrap();
    assert!(
        lib.lines().any(|l| l.trim() == "#![no_std]"),
        "lib.rs lost #![no_std]"
    );
    assert!(
        !lib.contains("cfg_attr"),
        "lib.rs makes an attribute conditional"
    );
}

#[test]
fn no_source_file_pulls_in_std_or_alloc() {
    let files = sources();
    assert!(files.len() >= 5, "found only {} source files", files.len());
    for (path, text) in files {
        for (n, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for banned in ["extern crate std", "extern crate alloc", "std::", "alloc::"] {
                // `core::` paths are what we want; `std::`/`alloc::` as a path prefix are not.
                let hit = code
                    .match_indices(banned)
                    .any(|(i, _)| !code[..i].ends_with(|c: char| c.is_alphanumeric() || c == '_'));
                assert!(!hit, "{path}:{}: `{banned}` in `{}`", n + 1, line.trim());
            }
        }
    }
}
