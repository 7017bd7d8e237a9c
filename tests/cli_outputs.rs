//! What a robotics user needs from the CLI's outputs (issue 15, items 22–25): compact
//! track.json (bodies only with `--body`), `--check-feeder`, pictures, metres, exports.

use crrt_suite::{cli, shipped_map};

/// Plans and smooths on `map`, returning the smooth.json path.
fn smoothed(dir: &std::path::Path, map: &str) -> String {
    let m = shipped_map(map).display().to_string();
    let plan = dir.join("plan.json").display().to_string();
    let smooth = dir.join("smooth.json").display().to_string();
    let (code, _, err) = cli(&["plan", "--map", &m, "--out", &plan]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = cli(&["smooth", "--map", &m, "--plan", &plan, "--out", &smooth]);
    assert_eq!(code, 0, "{err}");
    smooth
}

const FAST: [&str; 7] = [
    "--feed-step",
    "40",
    "--particles",
    "12",
    "--pso-iterations",
    "25",
    "--no-timings",
];

/// Tracks `smooth` on lab.png with `extra` flags, returning track.json parsed.
fn track(dir: &std::path::Path, smooth: &str, name: &str, extra: &[&str]) -> serde_json::Value {
    let m = shipped_map("lab.png").display().to_string();
    let out = dir.join(name).display().to_string();
    let mut args = vec!["track", "--map", &m, "--smooth", smooth, "--out", &out];
    args.extend(FAST);
    args.extend(extra);
    let (code, _, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap()
}

#[test]
fn track_json_leaves_bodies_out_unless_asked_and_they_can_be_recomputed() {
    let dir = tempfile::tempdir().unwrap();
    let smooth = smoothed(dir.path(), "lab.png");
    let lean = track(dir.path(), &smooth, "lean.json", &[]);
    let full = track(dir.path(), &smooth, "full.json", &["--body"]);
    let compat = track(dir.path(), &smooth, "compat.json", &["--no-body"]);
    assert_eq!(lean, compat, "--no-body is the default");
    assert!(lean["steps"][0].get("body").is_none());
    let mut stripped = full.clone();
    for st in stripped["steps"].as_array_mut().unwrap() {
        assert!(st.as_object_mut().unwrap().remove("body").is_some());
    }
    assert_eq!(lean["params"]["include_body"], false);
    assert_eq!(stripped["params"]["include_body"], true);
    stripped["params"]["include_body"] = false.into();
    assert_eq!(lean, stripped, "the bodies are the only difference");
    // The pictures' recomputed bodies equal the stored ones.
    let full: crrt_core::track::TrackResult = serde_json::from_value(full).unwrap();
    let mut lean_steps = full.steps.clone();
    for st in &mut lean_steps {
        st.body = None;
    }
    for (with, without) in full.steps.iter().zip(&lean_steps) {
        let a = crrt_cli::track::body_points(&full.robot, with);
        let b = crrt_cli::track::body_points(&full.robot, without);
        assert_eq!(a.len(), b.len());
        for (p, q) in a.iter().zip(&b) {
            assert!((*p - *q).norm() < 1e-9, "{p:?} vs {q:?}");
        }
    }
    let (code, _, err) = cli(&[
        "track",
        "--map",
        "x.png",
        "--smooth",
        &smooth,
        "--body",
        "--no-body",
    ]);
    assert_eq!(code, 2, "{err}");
}

#[test]
fn check_feeder_flag_reaches_the_tracker() {
    let dir = tempfile::tempdir().unwrap();
    let smooth = smoothed(dir.path(), "lab.png");
    let off = track(dir.path(), &smooth, "off.json", &[]);
    let on = track(dir.path(), &smooth, "on.json", &["--check-feeder"]);
    let explicit = track(
        dir.path(),
        &smooth,
        "explicit.json",
        &["--check-feeder", "false"],
    );
    assert_eq!(off["params"]["check_feeder"], false);
    assert_eq!(on["params"]["check_feeder"], true);
    assert_eq!(explicit, off);
}
