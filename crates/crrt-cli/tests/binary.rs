//! The `crrt` binary as a process: help and version, bad input (exit 2, exactly one
//! line on stderr, never a panic trace), and determinism of the written files across
//! runs and thread counts (`RAYON_NUM_THREADS=1` vs `=2`).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const CRRT: &str = env!("CARGO_BIN_EXE_crrt");

/// A fresh folder under the target's temporary directory, one per test.
fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("crrt-binary-tests")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn map(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../maps")
        .join(name)
        .display()
        .to_string()
}

/// Runs `crrt args…` with `RAYON_NUM_THREADS=threads` (if given) in folder `cwd`.
fn crrt_in(cwd: &Path, threads: Option<usize>, args: &[&str]) -> Output {
    let mut c = Command::new(CRRT);
    c.args(args).current_dir(cwd);
    match threads {
        Some(n) => c.env("RAYON_NUM_THREADS", n.to_string()),
        None => c.env_remove("RAYON_NUM_THREADS"),
    };
    c.output().expect("run crrt")
}

fn crrt(args: &[&str]) -> Output {
    crrt_in(Path::new(env!("CARGO_TARGET_TMPDIR")), None, args)
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn has_subcommand(name: &str) -> bool {
    crrt(&[name, "--help"]).status.success()
}

#[test]
fn help_and_version_exit_0() {
    let v = crrt(&["--version"]);
    assert_eq!(v.status.code(), Some(0));
    assert_eq!(
        text(&v.stdout).trim(),
        format!("crrt {}", env!("CARGO_PKG_VERSION"))
    );
    let h = crrt(&["--help"]);
    assert_eq!(h.status.code(), Some(0), "{}", text(&h.stderr));
    let help = text(&h.stdout);
    assert!(help.contains("Usage: crrt"), "{help}");
    for sub in ["plan", "smooth", "run", "gen-map", "bench"] {
        assert!(help.contains(sub), "--help does not list {sub}");
    }
    let mut subs = vec!["plan", "smooth", "run", "gen-map", "bench"];
    if has_subcommand("track") {
        subs.push("track");
    }
    for sub in subs {
        for flag in ["--help", "-h"] {
            let o = crrt(&[sub, flag]);
            assert_eq!(
                o.status.code(),
                Some(0),
                "{sub} {flag}: {}",
                text(&o.stderr)
            );
            assert!(
                text(&o.stdout).contains(&format!("Usage: crrt {sub}")),
                "{sub} {flag}"
            );
            assert!(o.stderr.is_empty(), "{sub} {flag}: {}", text(&o.stderr));
        }
    }
}

#[test]
fn bad_input_exits_2_with_exactly_one_stderr_line() {
    let d = scratch("bad");
    let txt = d.join("text.png");
    std::fs::write(&txt, "not an image\n").unwrap();
    let huge = d.join("huge.pgm");
    std::fs::write(&huge, "P5\n60000 60000\n255\n").unwrap();
    let badplan = d.join("bad.json");
    std::fs::write(&badplan, "{\"success\": tru").unwrap();
    let (txt, huge, badplan) = (
        txt.display().to_string(),
        huge.display().to_string(),
        badplan.display().to_string(),
    );
    let out = d.join("out.json");
    let o = out.display().to_string();
    let lab = map("lab.png");
    let cases: Vec<Vec<&str>> = vec![
        vec!["frobnicate"],
        vec!["plan", "--no-such-flag"],
        vec!["plan", "--map", "/no/such/map.png", "--out", &o],
        vec!["plan", "--map", &txt, "--out", &o],
        vec!["plan", "--map", &huge, "--out", &o],
        vec!["plan", "--map", &lab, "--step", "nan", "--out", &o],
        vec!["plan", "--map", &lab, "--goal", "abc", "--out", &o],
        vec!["plan", "--map", &lab, "--start", "500,450", "--out", &o],
        vec![
            "plan",
            "--map",
            &lab,
            "--algorithm",
            "dijkstra",
            "--out",
            &o,
        ],
        vec![
            "smooth",
            "--map",
            &lab,
            "--plan",
            "/no/such/plan.json",
            "--out",
            &o,
        ],
        vec!["smooth", "--map", &lab, "--plan", &badplan, "--out", &o],
        vec!["gen-map", "--width", "3", "--out", &o],
        vec!["run", "--map", &huge, "--out-dir", &o],
        vec!["run", "--map", &lab, "--ds", "-1", "--out-dir", &o],
    ];
    for args in cases {
        let r = crrt(&args);
        let err = text(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: not one line: {err}");
        assert!(
            err.ends_with('\n') && err.starts_with("error:"),
            "{args:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(r.stdout.is_empty(), "{args:?}: stdout {}", text(&r.stdout));
        assert!(!out.exists(), "{args:?}: wrote {o}");
    }
    // No subcommand at all: usage on stderr, exit 2, no panic.
    let r = crrt(&[]);
    assert_eq!(r.status.code(), Some(2));
    assert!(text(&r.stderr).contains("Usage: crrt"));
    assert!(!text(&r.stderr).contains("panicked"));
}

/// Reads every file of a folder (sorted by name).
fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                if p.is_file() {
                    std::fs::read(&p).unwrap()
                } else {
                    Vec::new()
                },
            )
        })
        .collect();
    v.sort();
    v
}

/// Runs `args` (with `{out}` replaced by a fresh folder) three times — with the default
/// thread count, then with 1 and with 2 threads — and asserts identical files.
fn assert_deterministic(name: &str, args: &[&str]) -> Vec<(String, Vec<u8>)> {
    let mut runs = Vec::new();
    for (k, threads) in [None, Some(1), Some(2)].into_iter().enumerate() {
        let d = scratch(&format!("{name}-{k}"));
        let ds = d.display().to_string();
        let a: Vec<String> = args.iter().map(|s| s.replace("{out}", &ds)).collect();
        let refs: Vec<&str> = a.iter().map(String::as_str).collect();
        let r = crrt_in(&d, threads, &refs);
        assert_eq!(
            r.status.code(),
            Some(0),
            "{name} {threads:?}: {}",
            text(&r.stderr)
        );
        let f = files(&d);
        assert!(!f.is_empty(), "{name}: no output");
        assert!(
            f.iter().all(|(n, _)| !n.contains(".tmp")),
            "{name}: temporary file left: {f:?}",
            f = f.iter().map(|x| &x.0).collect::<Vec<_>>()
        );
        runs.push((threads, f));
    }
    let (_, first) = &runs[0];
    for (threads, f) in &runs[1..] {
        assert_eq!(
            f.iter().map(|x| &x.0).collect::<Vec<_>>(),
            first.iter().map(|x| &x.0).collect::<Vec<_>>(),
            "{name}: different files with RAYON_NUM_THREADS={threads:?}"
        );
        for ((n, a), (_, b)) in first.iter().zip(f) {
            assert!(
                a == b,
                "{name}: {n} differs with RAYON_NUM_THREADS={threads:?}"
            );
        }
    }
    runs.swap_remove(0).1
}

/// Options of `sub` that make tracking cheap (a smaller swarm, longer feed steps), when
/// `sub --help` lists them: determinism does not need the default effort.
fn small_track_options(sub: &str) -> Vec<&'static str> {
    let help = text(&crrt(&[sub, "--help"]).stdout);
    let mut v = Vec::new();
    for (flag, val) in [
        ("--particles", "12"),
        ("--pso-iterations", "15"),
        ("--feed-step", "25"),
    ] {
        if help.contains(flag) {
            v.extend([flag, val]);
        }
    }
    // Determinism, not whole-body safety, is tested here: a touching track exits 0.
    if help.contains("--allow-contact") {
        v.push("--allow-contact");
    }
    v
}

fn get<'a>(files: &'a [(String, Vec<u8>)], name: &str) -> &'a [u8] {
    &files
        .iter()
        .find(|f| f.0 == name)
        .unwrap_or_else(|| panic!("{name} not written"))
        .1
}

#[test]
fn plan_smooth_and_run_are_byte_identical_across_runs_and_threads() {
    let lab = map("lab.png");
    let f = assert_deterministic(
        "plan",
        &[
            "plan",
            "--map",
            &lab,
            "--seed",
            "11",
            "--no-timings",
            "--tree",
            "--out",
            "{out}/plan.json",
            "--png",
            "{out}/plan.png",
        ],
    );
    let plan: serde_json::Value = serde_json::from_slice(get(&f, "plan.json")).unwrap();
    assert_eq!(plan["success"], true);
    assert_eq!(plan["stats"]["time_s"], 0.0);
    // smooth reads a fixed plan.json (written once here).
    let d = scratch("smooth-input");
    let plan_path = d.join("plan.json");
    std::fs::write(&plan_path, get(&f, "plan.json")).unwrap();
    let p = plan_path.display().to_string();
    for method_args in [vec!["--method", "bspline"], vec!["--m", "17"]] {
        let mut args = vec![
            "smooth",
            "--map",
            &lab,
            "--plan",
            &p,
            "--out",
            "{out}/smooth.json",
            "--png",
            "{out}/smooth.png",
        ];
        args.extend(method_args);
        let f = assert_deterministic("smooth", &args);
        let v: serde_json::Value = serde_json::from_slice(get(&f, "smooth.json")).unwrap();
        assert_eq!(v["collision_free"], true);
    }
    let narrow = map("narrow.png");
    let mut run = vec![
        "run",
        "--map",
        &narrow,
        "--seed",
        "2",
        "--no-timings",
        "--out-dir",
        "{out}",
    ];
    run.extend(small_track_options("run"));
    let f = assert_deterministic("run", &run);
    let names: Vec<&str> = f.iter().map(|x| x.0.as_str()).collect();
    assert!(names.contains(&"plan.json") && names.contains(&"smooth.json"));
    assert_deterministic(
        "gen-map",
        &[
            "gen-map",
            "--seed",
            "9",
            "--width",
            "300",
            "--height",
            "200",
            "--out",
            "{out}/g.png",
        ],
    );
}

/// `crrt track` and `crrt bench table2` (as they land) are deterministic too.
#[test]
fn track_and_bench_are_byte_identical_when_they_exist() {
    let lab = map("lab.png");
    if has_subcommand("track") {
        let d = scratch("track-input");
        let (plan, smooth) = (d.join("plan.json"), d.join("smooth.json"));
        let (plan, smooth) = (plan.display().to_string(), smooth.display().to_string());
        let r = crrt(&["plan", "--map", &lab, "--no-timings", "--out", &plan]);
        assert!(r.status.success(), "{}", text(&r.stderr));
        let r = crrt(&["smooth", "--map", &lab, "--plan", &plan, "--out", &smooth]);
        assert!(r.status.success(), "{}", text(&r.stderr));
        let help = text(&crrt(&["track", "--help"]).stdout);
        let mut args = vec![
            "track",
            "--map",
            &lab,
            "--smooth",
            &smooth,
            "--out",
            "{out}/track.json",
        ];
        if help.contains("--no-timings") {
            args.push("--no-timings");
        }
        args.extend(small_track_options("track"));
        let f = assert_deterministic("track", &args);
        let v: serde_json::Value = serde_json::from_slice(get(&f, "track.json")).unwrap();
        assert!(v["steps"].as_array().is_some_and(|s| s.len() > 10));
    }
    let help = crrt(&["bench", "table2", "--help"]);
    if help.status.success() {
        let help = text(&help.stdout);
        let mut args = vec!["bench", "table2", "--no-timings"];
        // Keep it small when the experiment lets us.
        for (flag, val) in [("--maps", "2"), ("--count", "2"), ("--runs", "1")] {
            if help.contains(flag) {
                args.extend([flag, val]);
            }
        }
        if help.contains("--out-dir") {
            args.extend(["--out-dir", "{out}"]);
        } else if help.contains("--out ") {
            args.extend(["--out", "{out}/table2.json"]);
        }
        assert_deterministic("bench-table2", &args);
    }
}

/// Unknown sidecar and YAML keys are ignored with one warning line on stderr naming
/// them (SPEC §1); the plan itself succeeds.
#[test]
fn unknown_map_keys_are_a_warning_naming_them() {
    let d = scratch("unknown-keys");
    std::fs::copy(map("lab.png"), d.join("lab.png")).unwrap();
    let side = std::fs::read_to_string(map("lab.json")).unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&side).unwrap();
    v["generator"] = serde_json::json!({"seed": 7});
    v["speed"] = serde_json::json!(3);
    std::fs::write(d.join("lab.json"), v.to_string()).unwrap();
    let o = crrt_in(&d, None, &["plan", "--map", "lab.png", "--out", "p.json"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let err = text(&o.stderr);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("warning:") && err.contains("generator") && err.contains("speed"),
        "{err}"
    );
    std::fs::write(
        d.join("lab.yaml"),
        "image: lab.png\nresolution: 0.001\norigin: [0, 0, 0]\nmap_id: 4\n",
    )
    .unwrap();
    let o = crrt_in(
        &d,
        None,
        &[
            "plan", "--map", "lab.yaml", "--start", "70,70", "--goal", "1020,800", "--out",
            "q.json",
        ],
    );
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.starts_with("warning:") && err.contains("map_id"),
        "{err}"
    );
}

/// Ctrl-C during `bench table2 --save-maps` exits 130 like `track` and `run` (not 1,
/// the "no path" code), and does not claim that nothing was written when maps were.
#[cfg(unix)]
#[test]
fn bench_table2_interrupted_exits_130() {
    let d = scratch("table2-sigint");
    let saved = d.join("maps");
    let mut child = Command::new(CRRT)
        .args([
            "bench",
            "table2",
            "--maps",
            "2000",
            "--no-timings",
            "--save-maps",
        ])
        .arg(&saved)
        .current_dir(&d)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run crrt");
    // Wait (without sleeping) until the first map is saved: the Ctrl-C handler is
    // installed by then.
    let saved_one = || {
        std::fs::read_dir(&saved).is_ok_and(|mut r| {
            r.any(|e| e.is_ok_and(|e| e.file_name().to_string_lossy().ends_with(".json")))
        })
    };
    while !saved_one() {
        assert!(child.try_wait().unwrap().is_none(), "bench ended early");
        std::thread::yield_now();
    }
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let o = child.wait_with_output().unwrap();
    let err = text(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("interrupted"), "{err}");
    assert!(!err.contains("nothing written"), "{err}");
    assert!(err.contains("maps saved so far"), "{err}");
    assert!(o.stdout.is_empty(), "{}", text(&o.stdout));
    // Every saved map is complete, and no temporary file is left.
    for e in std::fs::read_dir(&saved).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.starts_with('.'), "temporary file {name} left");
    }
}

/// A start and goal given in metres on a metre-scale ROS map (a 34 mm path on a 55 m
/// map) get a warning that coordinates are in mm; the same points in mm do not.
#[test]
fn metre_coordinates_on_a_ros_map_get_a_units_hint() {
    let d = scratch("units-hint");
    std::fs::copy(map("lab.png"), d.join("lab.png")).unwrap();
    std::fs::write(
        d.join("site.yaml"),
        "image: lab.png\nresolution: 0.05\norigin: [-10.0, -20.0, 0.0]\n",
    )
    .unwrap();
    let plan = |start: &str, goal: &str| {
        let o = crrt_in(
            &d,
            None,
            &[
                "plan",
                "--map",
                "site.yaml",
                "--start",
                start,
                "--goal",
                goal,
                "--out",
                "p.json",
            ],
        );
        text(&o.stderr)
    };
    let err = plan("-5.5,-16.8", "-4.0,-15.0");
    assert!(
        err.contains("warning:") && err.contains("coordinates are in mm"),
        "{err}"
    );
    assert!(
        err.contains("--start -5500,-16800 --goal -4000,-15000"),
        "{err}"
    );
    let err = plan("-5500,-16800", "-4000,-15000");
    assert!(!err.contains("coordinates are in mm"), "{err}");
}
