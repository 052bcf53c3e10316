//! Conventions a user meets first: `railvib --version` and every `summary.json` name the
//! version and the git commit of the build, and the summary carries its layout version.

mod common;

use std::path::Path;

/// The commit the tests expect: `git rev-parse --short HEAD` of the checkout, or `unknown`
/// where git or the checkout is missing (as `build.rs` decides).
fn expected_commit() -> String {
    if let Ok(c) = std::env::var("RAILVIB_GIT_COMMIT") {
        if !c.is_empty() {
            return c;
        }
    }
    std::process::Command::new("git")
        .args(["rev-parse", "--short", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .filter(|s| !s.is_empty())
        .unwrap_or_else(|| "unknown".into())
}

#[test]
fn version_names_the_release_and_the_commit() {
    let o = common::railvib().arg("--version").output().unwrap();
    assert!(o.status.success());
    let line = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        line.trim(),
        format!(
            "railvib {} (git {})",
            env!("CARGO_PKG_VERSION"),
            expected_commit()
        )
    );
}

#[test]
fn summary_carries_schema_version_and_build() {
    let dir = common::temp_dir("conventions-summary");
    let out = dir.join("run");
    let mut args = vec!["--no-ros"];
    args.extend_from_slice(common::SHORT);
    common::run_ok(&args, &out);
    let text = std::fs::read_to_string(out.join("summary.json")).unwrap();
    let s: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(s["schema_version"], 1);
    assert_eq!(s["railvib_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(s["git_commit"], expected_commit().as_str());
    // They come first, before the run's figures.
    assert!(
        text.trim_start()
            .starts_with("{\n  \"schema_version\": 1,\n  \"railvib_version\""),
        "{}",
        &text[..120]
    );
    assert!(Path::new(&out.join("summary.json")).exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
