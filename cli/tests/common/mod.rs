//! What the command-line tests share: where the repository is and which Python runs
//! the oracles.

use std::path::{Path, PathBuf};

/// The binary run with `args`, its output collected.
pub fn meshmorph(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_meshmorph"))
        .args(args)
        .output()
        .expect("run meshmorph")
}

/// A path as the `&str` an argument list takes.
pub fn s(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// The repository's root.
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The oracle Python: `MESHMORPH_ORACLE_PYTHON`, else the repository's `.venv`.
pub fn python() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("MESHMORPH_ORACLE_PYTHON") {
        return Some(PathBuf::from(p));
    }
    let venv = root().join(".venv/bin/python");
    venv.exists().then_some(venv)
}

/// Debian's Chromium, or `MESHMORPH_CHROMIUM`; None (the test skips, and says so)
/// when there is none, unless `MESHMORPH_REQUIRE_CHROMIUM` is set (scripts/test.sh
/// sets it once it has installed the browser): then a missing browser fails.
pub fn chromium() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("MESHMORPH_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    let found = ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .iter()
        .map(PathBuf::from)
        .find(|p| p.exists());
    if found.is_none() {
        assert!(
            std::env::var_os("MESHMORPH_REQUIRE_CHROMIUM").is_none(),
            "Chromium is required (scripts/test.sh installs Debian's chromium)"
        );
        eprintln!("skipped: no Chromium (scripts/test.sh installs it)");
    }
    found
}

/// What headless Chromium made of a page: its DOM after scripts ran, and every
/// line the page wrote to its console (errors, uncaught exceptions, failed loads).
pub struct Loaded {
    pub dom: String,
    pub console: Vec<String>,
}

/// Headless Chromium on `page` with a fresh profile in `scratch`: the flags this
/// closed network needs (no background connections), console lines logged to
/// stderr, then `extra` (a screenshot, a window size).
pub fn chromium_load(browser: &Path, page: &Path, scratch: &Path, extra: &[&str]) -> Loaded {
    let profile = scratch.join(format!("profile-{}", extra.len()));
    let o = std::process::Command::new(browser)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--hide-scrollbars",
            "--enable-logging=stderr",
            "--v=0",
            &format!("--user-data-dir={}", profile.display()),
        ])
        .args(extra)
        .arg(format!("file://{}", page.display()))
        .output()
        .expect("run chromium");
    let console = String::from_utf8_lossy(&o.stderr)
        .lines()
        .filter(|l| l.contains(":CONSOLE"))
        .map(str::to_string)
        .collect();
    Loaded {
        dom: String::from_utf8_lossy(&o.stdout).into_owned(),
        console,
    }
}
