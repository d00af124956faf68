//! Helpers shared by the integration tests of the `bpm` binary.

#![allow(dead_code)] // each test binary uses a different subset

use assert_cmd::Command;
use std::path::PathBuf;

/// The `bpm` binary under test.
pub fn bpm() -> Command {
    Command::cargo_bin("bpm").unwrap()
}

/// What `bpm ARGS…` prints on stdout, the command asserted to succeed.
pub fn bpm_stdout(args: &[&str]) -> String {
    let out = bpm()
        .args(args)
        .assert()
        .success()
        .get_output()
        .stdout
        .clone();
    String::from_utf8(out).unwrap()
}

/// The JSON `bpm ARGS…` prints on stdout, the command asserted to succeed.
pub fn bpm_json(args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&bpm_stdout(args)).unwrap()
}

/// A fresh temporary folder, removed when dropped.
pub struct TempDir(pub PathBuf);

impl TempDir {
    /// A new empty folder named after `tag` and the process.
    pub fn new(tag: &str) -> TempDir {
        let p = std::env::temp_dir().join(format!("bpm-test-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&p);
        std::fs::create_dir_all(&p).unwrap();
        TempDir(p)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A report page with the content of its run block (`<script type="application/json"
/// id="bpm-run">`, elapsed time and threads) removed: the rest must not depend on the run.
pub fn without_run_block(html: &str) -> String {
    const OPEN: &str = "<script type=\"application/json\" id=\"bpm-run\">";
    let Some(i) = html.find(OPEN) else {
        panic!("no run block in the page");
    };
    let start = i + OPEN.len();
    let end = start + html[start..].find("</script>").expect("run block closed");
    format!("{}{}", &html[..start], &html[end..])
}
