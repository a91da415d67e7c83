//! Words for users (issue 13): papers are cited by author and year, never by an internal file
//! number (the word "seed" and a three-digit number mean nothing to a reader), and no file
//! points to a file outside the repository (a design note that users do not have). Checked over
//! every tracked text file; the needles are assembled from pieces so that this file does not
//! match itself.

use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the repository")
        .to_owned()
}

/// Tracked files, from git; `None` outside a git checkout (a source tarball), where the check
/// cannot list the project's files and says so.
fn tracked() -> Option<Vec<PathBuf>> {
    let root = repo();
    let out = Command::new("git")
        .args(["ls-files", "-z"])
        .current_dir(&root)
        .output()
        .ok()
        .filter(|o| o.status.success())?;
    Some(
        out.stdout
            .split(|b| *b == 0)
            .filter(|p| !p.is_empty())
            .map(|p| root.join(String::from_utf8_lossy(p).as_ref()))
            .collect(),
    )
}

/// Lower-cased `file:line: text` of every line matching one of `needles` (lower case).
fn hits(needles: &[&str]) -> Vec<String> {
    let Some(files) = tracked() else {
        eprintln!("not a git checkout: the word check has no file list and is skipped");
        return Vec::new();
    };
    let mut found = Vec::new();
    for f in files {
        let Ok(text) = std::fs::read_to_string(&f) else {
            continue; // binary (images, logs)
        };
        for (n, line) in text.lines().enumerate() {
            let l = line.to_lowercase();
            if needles.iter().any(|w| l.contains(w)) {
                found.push(format!("{}:{}: {}", f.display(), n + 1, line.trim()));
            }
        }
    }
    found
}

#[test]
fn papers_are_cited_by_author_and_year() {
    let mut needles = Vec::new();
    for n in ["000", "001", "002"] {
        for sep in [" ", "-", "_", ""] {
            needles.push(format!("seed{sep}{n}"));
        }
    }
    let needles: Vec<&str> = needles.iter().map(String::as_str).collect();
    let found = hits(&needles);
    assert!(
        found.is_empty(),
        "cite by author and year:\n{}",
        found.join("\n")
    );
}

#[test]
fn no_file_points_outside_the_repository() {
    let needles = [
        ["design", ".md"].concat(),
        ["..", "/shared"].concat(),
        ["shared", "/seeds"].concat(),
    ];
    let needles: Vec<&str> = needles.iter().map(String::as_str).collect();
    let found = hits(&needles);
    assert!(
        found.is_empty(),
        "points outside the project:\n{}",
        found.join("\n")
    );
}
