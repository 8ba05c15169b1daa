//! Every example line of `meshmorph --help` and of each command's `--help` pastes into
//! a shell as it is and works: each runs under `bash -c` in a folder where `fixtures/`
//! and `examples/` are the repository's (so outputs land in the folder, never in the
//! repository), and exits 0, or 1 where a check is the point (an audit that fails a
//! threshold). Lines that need a tool this machine lacks (jq, man) or write under `~`
//! are skipped, and said.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .canonicalize()
        .expect("root")
}

fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_meshmorph"))
}

/// The example lines of one `--help` text.
fn examples(help: &str) -> Vec<String> {
    help.lines()
        .skip_while(|l| !l.starts_with("Examples"))
        .skip(1)
        .take_while(|l| !l.trim().is_empty())
        .map(|l| l.trim().to_string())
        .collect()
}

/// The `meshmorph` lines of a README's `sh` blocks (continuations joined).
fn readme_examples(readme: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(readme).expect("README");
    let mut out = Vec::new();
    let mut in_block = false;
    let mut pending = String::new();
    for line in text.lines() {
        if line.starts_with("```") {
            in_block = line == "```sh";
            continue;
        }
        if !in_block {
            continue;
        }
        let joined = format!("{pending}{}", line.trim());
        match joined.strip_suffix('\\') {
            Some(head) => pending = format!("{head} "),
            None => {
                pending.clear();
                if joined.starts_with("meshmorph ") {
                    out.push(joined);
                }
            }
        }
    }
    out
}

fn help(args: &[&str]) -> String {
    let o = Command::new(bin())
        .args(args)
        .arg("--help")
        .output()
        .expect("help");
    String::from_utf8(o.stdout).expect("utf-8")
}

fn on_path(tool: &str) -> bool {
    Command::new("sh")
        .args(["-c", &format!("command -v {tool}")])
        .output()
        .is_ok_and(|o| o.status.success())
}

#[cfg(unix)]
#[test]
fn every_help_example_runs_as_written() {
    let commands = [
        "",
        "convert",
        "info",
        "morph",
        "study",
        "quality",
        "audit",
        "completions",
        "man",
        "verify",
        "render",
    ];
    // `verify` needs a Python with pyvista and meshio: the oracle venv's.
    let oracle = std::env::var("MESHMORPH_ORACLE_PYTHON")
        .ok()
        .map(PathBuf::from)
        .or_else(|| {
            let venv = root().join(".venv/bin/python");
            venv.exists().then_some(venv)
        });
    let bin_dir = bin().parent().expect("bin dir").to_path_buf();
    let path = format!(
        "{}:{}",
        bin_dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut ran = 0;
    let mut sources: Vec<(String, Vec<String>)> = commands
        .iter()
        .map(|c| {
            let args: Vec<&str> = if c.is_empty() { vec![] } else { vec![*c] };
            let lines = examples(&help(&args));
            assert!(!lines.is_empty(), "`meshmorph {c} --help` has examples");
            (c.to_string(), lines)
        })
        .collect();
    sources.push(("README".into(), readme_examples(&root().join("README.md"))));
    // Each example's README: its morph, then the pictures of it.
    let mut example_readmes: Vec<PathBuf> = std::fs::read_dir(root().join("examples"))
        .expect("examples")
        .filter_map(|e| Some(e.ok()?.path().join("README.md")))
        .filter(|p| p.exists())
        .collect();
    example_readmes.sort();
    assert!(example_readmes.len() >= 8, "every example has a README");
    for readme in example_readmes {
        let lines = readme_examples(&readme);
        assert!(
            lines.len() >= 3,
            "{}: a morph and two pictures",
            readme.display()
        );
        sources.push(("README".into(), lines));
    }
    for (command, lines) in sources {
        // The README's lines follow on from each other (plate.vtu, then plate.bdf
        // from it), so they share one folder; each --help line stands alone.
        let shared = tempfile::tempdir().expect("tempdir");
        for linked in ["fixtures", "examples"] {
            std::os::unix::fs::symlink(root().join(linked), shared.path().join(linked))
                .expect("link");
        }
        for line in lines {
            let needs = ["jq", "man"].iter().find(|t| {
                line.split(['|', '&', ';'])
                    .any(|part| part.split_whitespace().next() == Some(**t))
            });
            let needs_python = line.contains("meshmorph verify") && oracle.is_none();
            if line.contains('~') || needs.is_some_and(|t| !on_path(t)) || needs_python {
                eprintln!("skipped: {line}");
                continue;
            }
            let own = tempfile::tempdir().expect("tempdir");
            for linked in ["fixtures", "examples"] {
                std::os::unix::fs::symlink(root().join(linked), own.path().join(linked))
                    .expect("link");
            }
            let dir = if command == "README" {
                shared.path()
            } else {
                own.path()
            };
            let o = Command::new("bash")
                .args(["-c", &line])
                .current_dir(dir)
                .env("PATH", &path)
                .env(
                    "MESHMORPH_PYTHON",
                    oracle.as_deref().unwrap_or(Path::new("python3")),
                )
                .env("MANPAGER", "cat")
                .env("PAGER", "cat")
                .output()
                .expect("sh");
            let code = o.status.code();
            let stderr = String::from_utf8_lossy(&o.stderr);
            let checks = line.contains("--fail-if") || line.contains("meshmorph study");
            assert!(
                code == Some(0) || (checks && code == Some(1)),
                "`{line}` ({command}) exited {code:?}: {stderr}"
            );
            ran += 1;
        }
    }
    assert!(ran >= 35, "{ran} examples ran");
}
