//! Every example of `docs/motion-spec.md` runs as the page says: each ```toml block is
//! written to a spec file (with the files its `# files:` line names beside it) and
//! morphed onto the mesh its `# mesh:` line names; it exits 0, or with the code and
//! the message its `# expect:` line gives.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

struct Example {
    line: usize,
    text: String,
}

fn examples() -> Vec<Example> {
    let page = std::fs::read_to_string(root().join("docs/motion-spec.md")).expect("the page");
    let mut out = Vec::new();
    let mut current: Option<Example> = None;
    for (i, line) in page.lines().enumerate() {
        match (&mut current, line.trim_end()) {
            (None, "```toml") => {
                current = Some(Example {
                    line: i + 1,
                    text: String::new(),
                })
            }
            (Some(_), "```") => out.extend(current.take()),
            (Some(e), l) => {
                e.text.push_str(l);
                e.text.push('\n');
            }
            _ => {}
        }
    }
    out
}

/// The value of a `# key: value` line.
fn directive<'a>(text: &'a str, key: &str) -> Option<&'a str> {
    text.lines()
        .find_map(|l| l.strip_prefix(&format!("# {key}: ")))
        .map(str::trim)
}

#[test]
fn every_example_of_the_motion_spec_page_runs_as_it_says() {
    let all = examples();
    assert!(all.len() >= 10, "{} examples", all.len());
    for e in all {
        let at = format!("docs/motion-spec.md:{}", e.line);
        let mesh = directive(&e.text, "mesh").unwrap_or_else(|| panic!("{at}: no # mesh:"));
        let dir = tempfile::tempdir().expect("tempdir");
        let spec = dir.path().join("spec.toml");
        std::fs::write(&spec, &e.text).expect("spec");
        for f in directive(&e.text, "files")
            .into_iter()
            .flat_map(str::split_whitespace)
        {
            let from = root().join(f);
            let name = from.file_name().expect("a file name");
            std::fs::copy(&from, dir.path().join(name)).unwrap_or_else(|e| panic!("{f}: {e}"));
        }
        let out = dir.path().join("out.vtu");
        let run = Command::new(env!("CARGO_BIN_EXE_meshmorph"))
            .arg("morph")
            .arg(root().join(mesh))
            .arg("-o")
            .arg(&out)
            .arg("--motion")
            .arg(&spec)
            .output()
            .expect("run");
        let stderr = String::from_utf8_lossy(&run.stderr);
        match directive(&e.text, "expect") {
            None => {
                assert_eq!(run.status.code(), Some(0), "{at}: {stderr}");
                assert!(out.exists(), "{at}: no output");
            }
            Some(expect) => {
                let (code, said) = expect.split_once(' ').unwrap_or((expect, ""));
                let said = said.trim_start_matches('(').trim_end_matches(')');
                assert_eq!(
                    run.status.code(),
                    code.parse().ok(),
                    "{at}: exit code; {stderr}"
                );
                for part in said.split("; ") {
                    assert!(stderr.contains(part), "{at}: {part:?} not in {stderr}");
                }
                assert!(!out.exists(), "{at}: a refused spec writes nothing");
            }
        }
    }
}
