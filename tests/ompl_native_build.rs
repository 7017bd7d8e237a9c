//! `benches/ompl_native/build.sh` skips cleanly (exit 3, one line naming what is
//! missing, nothing written) where OMPL or a compiler is absent, as in CI. These runs
//! never compile anything, so they cost nothing where OMPL is installed either.
#![cfg(unix)]

use std::path::Path;
use std::process::Command;

fn build_sh(envs: &[(&str, &str)], out: &Path) -> (Option<i32>, String) {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("benches/ompl_native/build.sh");
    let mut cmd = Command::new("bash");
    cmd.arg(&script).arg(out);
    for (k, v) in envs {
        cmd.env(k, v);
    }
    let o = cmd.output().expect("bash runs");
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn build_script_skips_without_a_compiler() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("harness");
    let (code, err) = build_sh(&[("CXX", "/nonexistent/c++")], &out);
    assert_eq!(code, Some(3), "{err}");
    assert!(
        err.contains("skipped") && err.contains("C++ compiler"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn build_script_skips_when_pkg_config_finds_no_ompl() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("harness");
    let empty = dir.path().join("no-pc-files");
    std::fs::create_dir(&empty).unwrap();
    let empty = empty.to_str().unwrap();
    // A compiler that exists (never called) and a pkg-config search path without ompl.pc.
    let (code, err) = build_sh(
        &[
            ("CXX", "true"),
            ("PKG_CONFIG_LIBDIR", empty),
            ("PKG_CONFIG_PATH", empty),
        ],
        &out,
    );
    assert_eq!(code, Some(3), "{err}");
    assert!(err.contains("skipped") && err.contains("OMPL"), "{err}");
    assert!(!out.exists());
}
