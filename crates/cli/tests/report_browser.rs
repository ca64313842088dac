//! The HTML report as a reader gets it (issue 12): the A4 preset's page is under 1 MB, and in
//! headless Chromium it loads with no console message, its script runs, every figure is
//! there and the gear selector shows one gear. Where no Chromium is found and the tests run
//! as root with `apt-get` (a fresh CI machine), the test installs Debian's `chromium` first —
//! the test command installs what it needs; elsewhere the browser part is skipped with a
//! message.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The size limit for the A4 preset's page.
const MAX_REPORT_BYTES: usize = 1 << 20;

/// `$WHEELSPEED_CHROMIUM`, else the first browser of these names on the PATH.
fn find_chromium() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("WHEELSPEED_CHROMIUM") {
        return Some(PathBuf::from(p));
    }
    on_path(&["chromium", "chromium-browser", "google-chrome"])
}

fn on_path(names: &[&str]) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path).flat_map(|dir| names.iter().map(move |n| dir.join(n))).find(|p| p.is_file())
}

fn is_root() -> bool {
    Command::new("id").arg("-u").output().is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

/// Installs Debian's `chromium` (updating the package lists if the first try fails: a fresh
/// machine may have none); says why when it cannot.
fn install_chromium() {
    if on_path(&["apt-get"]).is_none() || !is_root() {
        eprintln!("no Chromium, and no root apt-get to install it");
        return;
    }
    eprintln!("installing chromium (Debian) for the report's browser check");
    let apt = |args: &[&str]| {
        Command::new("apt-get").args(args).env("DEBIAN_FRONTEND", "noninteractive").status().is_ok_and(|s| s.success())
    };
    let install = ["install", "-y", "-q", "--no-install-recommends", "chromium"];
    if !(apt(&install) || (apt(&["update", "-q"]) && apt(&install))) {
        eprintln!("installing chromium failed");
    }
}

fn chromium() -> Option<PathBuf> {
    find_chromium().or_else(|| {
        install_chromium();
        find_chromium()
    })
}

fn report(dir: &Path) -> (PathBuf, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_wheelspeed"))
        .args(["report", "a4-tdi-quattro", "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let path = dir.join("a4-tdi-quattro-report.html");
    let html = std::fs::read_to_string(&path).unwrap();
    (path, html)
}

#[test]
fn the_report_loads_cleanly_in_a_browser() {
    let dir = tempfile::tempdir().unwrap();
    let (path, html) = report(dir.path());
    assert!(html.len() < MAX_REPORT_BYTES, "{} bytes", html.len());
    let gears = 6;
    assert_eq!(html.matches("<section class=\"gear\"").count(), gears);
    assert_eq!(html.matches("<svg").count(), 2 * gears + 3, "a map and a Campbell diagram per gear, three spectra");
    let Some(browser) = chromium() else {
        eprintln!("skipped the browser check: no Chromium found (install it, or set WHEELSPEED_CHROMIUM)");
        return;
    };
    let url = format!("file://{}", path.display());
    let out = Command::new(&browser)
        .args(["--headless", "--disable-gpu", "--no-sandbox", "--enable-logging=stderr", "--v=0", "--dump-dom", &url])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let dom = String::from_utf8_lossy(&out.stdout);
    let log = String::from_utf8_lossy(&out.stderr);
    let console: Vec<&str> = log.lines().filter(|l| l.contains(":CONSOLE")).collect();
    assert!(console.is_empty(), "console messages: {console:#?}");
    assert!(dom.contains("data-report-ready=\"true\""), "the page's script did not finish");
    assert_eq!(dom.matches("<svg").count(), 2 * gears + 3, "every figure in the rendered page");
    assert_eq!(dom.matches("<section class=\"gear\"").count(), gears);
    assert_eq!(dom.matches("style=\"display: none;\"").count(), gears - 1, "the selector shows one gear");
    assert_eq!(dom.matches("aria-pressed=\"true\">").count(), 1, "one gear button pressed");
}
