//! Build information: the git commit the binary was built from, as `RAILVIB_GIT_COMMIT`
//! (`git rev-parse --short HEAD`, or `unknown` outside a git checkout or without git).
//!
//! The script reruns when HEAD moves (`HEAD`, the branch ref it points to, `packed-refs`),
//! resolved through `git rev-parse --git-path` so that a linked worktree, whose `.git` is a
//! file, works too. Cargo then rebuilds the package (library and binary): it recompiles every
//! target of a package whose build script ran, whichever target reads the value, so a commit
//! costs one rebuild of this crate (incremental in the test profile), not of its
//! dependencies.

use std::path::PathBuf;
use std::process::Command;

fn git(args: &[&str]) -> Option<String> {
    let out = Command::new("git").args(args).output().ok()?;
    if !out.status.success() {
        return None;
    }
    let s = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (!s.is_empty()).then_some(s)
}

/// Marks `path` (from `git rev-parse --git-path`) as an input when it exists: a missing input
/// would make cargo rerun the script on every build.
fn watch(git_path: &str) -> Option<PathBuf> {
    let p = PathBuf::from(git(&["rev-parse", "--git-path", git_path])?);
    let p = if p.is_relative() {
        std::env::current_dir().ok()?.join(p)
    } else {
        p
    };
    if p.exists() {
        println!("cargo:rerun-if-changed={}", p.display());
        Some(p)
    } else {
        None
    }
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    println!("cargo:rerun-if-env-changed=RAILVIB_GIT_COMMIT");
    let commit = std::env::var("RAILVIB_GIT_COMMIT")
        .ok()
        .filter(|s| !s.is_empty())
        .or_else(|| {
            let head = watch("HEAD")?;
            if let Some(r) = std::fs::read_to_string(head)
                .ok()
                .and_then(|h| h.strip_prefix("ref:").map(|r| r.trim().to_string()))
            {
                watch(&r);
            }
            watch("packed-refs");
            git(&["rev-parse", "--short", "HEAD"])
        })
        .unwrap_or_else(|| "unknown".to_string());
    println!("cargo:rustc-env=RAILVIB_GIT_COMMIT={commit}");
}
