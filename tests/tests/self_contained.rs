//! The repository stands alone: no tracked file names a path outside it. Every
//! relative path written as `../name...` in a tracked text file (docs, scenes,
//! sources, scripts) must resolve, from that file's folder, to a place inside
//! the repository (and, in documents and scenes, to a file that exists), so a
//! clone anywhere has everything its tests, scenes and documents refer to.

use std::path::{Component, Path, PathBuf};
use std::process::Command;

use wcsph_tests::root;

/// `path` with `.` and `..` folded, without touching the disk.
fn fold(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

/// The relative paths in `text` that climb out of the folder they are written
/// in: `../` one or more times, then a name.
fn climbing_paths(text: &str) -> Vec<String> {
    let mut found = Vec::new();
    let bytes = text.as_bytes();
    let mut i = 0;
    while let Some(k) = text[i..].find("../") {
        let start = i + k;
        // Only where a path starts: not inside a longer word like `a../`.
        let before = start.checked_sub(1).map(|b| bytes[b]);
        if before.is_some_and(|b| b == b'.' || b.is_ascii_alphanumeric()) {
            i = start + 3;
            continue;
        }
        let mut end = start;
        while end < bytes.len()
            && (bytes[end].is_ascii_alphanumeric() || b"._-/".contains(&bytes[end]))
        {
            end += 1;
        }
        let path = &text[start..end];
        if path
            .trim_start_matches("../")
            .chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphanumeric())
        {
            found.push(path.to_string());
        }
        i = end.max(start + 3);
    }
    found
}

#[test]
fn no_tracked_file_names_a_path_outside_the_repository() {
    let root = fold(&std::fs::canonicalize(root()).unwrap());
    let listed = Command::new("git")
        .current_dir(&root)
        .args(["ls-files", "-z"])
        .output()
        .expect("git is needed to list the tracked files");
    assert!(listed.status.success(), "git ls-files failed");
    let files: Vec<String> = String::from_utf8(listed.stdout)
        .unwrap()
        .split('\0')
        .filter(|f| !f.is_empty())
        .map(str::to_string)
        .collect();
    assert!(files.len() > 50, "{} tracked files", files.len());
    let mut outside = Vec::new();
    for file in &files {
        let Ok(text) = std::fs::read_to_string(root.join(file)) else {
            continue; // images, GIFs: no paths to follow
        };
        let folder = root.join(file).parent().unwrap().to_path_buf();
        for p in climbing_paths(&text) {
            let target = fold(&folder.join(&p));
            if !target.starts_with(&root) {
                outside.push(format!("{file}: {p} (outside the repository)"));
            } else if (file.ends_with(".md") || file.ends_with(".toml")) && !target.exists() {
                // Documents and scenes name paths from their own folder; code
                // often from its crate's (`CARGO_MANIFEST_DIR`), so only the
                // first must exist as written.
                outside.push(format!("{file}: {p} (no such file in the repository)"));
            }
        }
    }
    assert!(
        outside.is_empty(),
        "tracked files name paths outside the repository (copy what they need into it):\n  {}",
        outside.join("\n  ")
    );
}

#[test]
fn the_path_scanner_finds_what_climbs_out() {
    assert_eq!(
        climbing_paths("see ../shared/x.csv and `../../a/b.md`, not a../b or x.../y"),
        vec!["../shared/x.csv", "../../a/b.md"]
    );
    let root = Path::new("/r");
    assert!(!fold(&root.join("docs").join("../../shared/x")).starts_with(root));
    assert!(fold(&root.join("src/study").join("../../scenes/a.csv")).starts_with(root));
}
