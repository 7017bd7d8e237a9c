//! Bad input across the subcommands, beyond the cases of `cli_plan.rs` and
//! `cli_smooth.rs`: ROS YAML edge cases, image headers declaring enormous or zero
//! sizes, sidecars, non-UTF-8 files, folders passed as files, `gen-map` and `run`
//! options. Every case must exit 2 with one line on stderr naming the problem, no panic
//! and no output file. Also: atomic outputs (old file untouched or fully replaced, no
//! temporary files left) and the replay of the fuzzers' regression inputs.

use std::path::{Path, PathBuf};

use crrt_suite::{assert_bad_input, cli};

#[path = "../fuzz/src/lib.rs"]
mod harness;

/// A scratch folder with a 200 x 150 map `free.png` (too small for the default
/// `curvature` turn test, so its plans use `--turn-constraint angle`; one obstacle block in the
/// middle) and its sidecar, plus helpers to write more files.
struct Scratch {
    dir: tempfile::TempDir,
}

impl Scratch {
    fn new() -> Self {
        let s = Scratch {
            dir: tempfile::tempdir().unwrap(),
        };
        s.write("free.png", &block_png(200, 150));
        s.write("free.json", br#"{"start": [20, 20], "goal": [180, 130]}"#);
        s
    }
    fn path(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }
    fn p(&self, name: &str) -> String {
        self.path(name).display().to_string()
    }
    fn write(&self, name: &str, bytes: &[u8]) -> String {
        std::fs::write(self.path(name), bytes).unwrap();
        self.p(name)
    }
    fn mkdir(&self, name: &str) -> String {
        std::fs::create_dir_all(self.path(name)).unwrap();
        self.p(name)
    }
    /// Names in the folder (sorted), to spot leftovers and temporary files.
    fn names(&self, sub: &str) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(self.path(sub))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}

/// A `w` x `h` free PNG with an obstacle block in the middle third.
fn block_png(w: u32, h: u32) -> Vec<u8> {
    let px: Vec<u8> = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            if (w / 3..2 * w / 3).contains(&x) && (h / 3..2 * h / 3).contains(&y) {
                0
            } else {
                255
            }
        })
        .collect();
    harness::grey_png(w, h, &px)
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// `assert_bad_input` for owned arguments.
fn bad(args: &[String], needle: &str, out: &Path) {
    let refs: Vec<&str> = args.iter().map(String::as_str).collect();
    assert_bad_input(&refs, needle, out);
}

/// `crrt plan --map MAP [extra] --out OUT` is refused with `needle`.
fn plan_refused(s: &Scratch, map: &str, extra: &[&str], needle: &str) {
    let out = s.path("plan-out.json");
    let mut args = strings(&["plan", "--map", map, "--out", &out.display().to_string()]);
    args.extend(strings(extra));
    bad(&args, needle, &out);
}

#[test]
fn ros_yaml_corpus() {
    let s = Scratch::new();
    s.write("img.png", &block_png(40, 30));
    s.mkdir("adir");
    s.write("notimage.png", b"definitely not a picture");
    s.write("huge.pgm", b"P5\n10001 10000\n255\n");
    let base = "image: img.png\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n";
    let with = |extra: &str| format!("{base}{extra}");
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "nores",
            "image: img.png\norigin: [0, 0, 0]\n".into(),
            "resolution",
        ),
        (
            "res0",
            "image: img.png\nresolution: 0\n".into(),
            "resolution",
        ),
        (
            "resneg",
            "image: img.png\nresolution: -0.05\n".into(),
            "resolution",
        ),
        (
            "resnan",
            "image: img.png\nresolution: .nan\n".into(),
            "resolution",
        ),
        (
            "resinf",
            "image: img.png\nresolution: .inf\n".into(),
            "resolution",
        ),
        (
            "restext",
            "image: img.png\nresolution: fine\n".into(),
            "YAML",
        ),
        ("dir", "image: adir\nresolution: 0.05\n".into(), "adir"),
        ("emptyname", "image: ''\nresolution: 0.05\n".into(), "image"),
        (
            "notimg",
            "image: notimage.png\nresolution: 0.05\n".into(),
            "PNG",
        ),
        (
            "selfref",
            "image: selfref.yaml\nresolution: 0.05\n".into(),
            "PNG",
        ),
        (
            "huge",
            "image: huge.pgm\nresolution: 0.05\n".into(),
            "limit",
        ),
        (
            "yawneg",
            "image: img.png\nresolution: 0.05\norigin: [0, 0, -1.5708]\n".into(),
            "yaw",
        ),
        (
            "yawnan",
            "image: img.png\nresolution: 0.05\norigin: [0, 0, .nan]\n".into(),
            "origin",
        ),
        (
            "origin2",
            "image: img.png\nresolution: 0.05\norigin: [1, 2]\n".into(),
            "origin",
        ),
        (
            "origininf",
            "image: img.png\nresolution: 0.05\norigin: [.inf, 0, 0]\n".into(),
            "origin",
        ),
        (
            "originhuge",
            "image: img.png\nresolution: 0.05\norigin: [1e306, 0, 0]\n".into(),
            "origin",
        ),
        ("occ>1", with("occupied_thresh: 1.5\n"), "thresholds"),
        ("free<0", with("free_thresh: -0.1\n"), "thresholds"),
        (
            "free>occ",
            with("occupied_thresh: 0.3\nfree_thresh: 0.6\n"),
            "thresholds",
        ),
        ("occnan", with("occupied_thresh: .nan\n"), "thresholds"),
        ("occtext", with("occupied_thresh: high\n"), "YAML"),
        ("negate-word", with("negate: maybe\n"), "negate"),
        ("negate-list", with("negate: [1]\n"), "negate"),
        ("mode", with("mode: fancy\n"), "mode"),
        (
            "startnan",
            with("start: [.nan, 3]\ngoal: [1500, 1000]\n"),
            "finite",
        ),
        ("start3", with("start: [1, 2, 3]\n"), "YAML"),
        ("list", "- image\n- resolution\n".into(), "YAML"),
        ("scalar", "just a string\n".into(), "YAML"),
        ("empty", String::new(), "YAML"),
        ("tabs", "image:\timg.png\n\tresolution: [\n".into(), "YAML"),
    ];
    for (name, text, needle) in cases {
        let file = s.write(&format!("{name}.yaml"), text.as_bytes());
        plan_refused(
            &s,
            &file,
            &["--start", "100,100", "--goal", "1500,1000"],
            needle,
        );
    }
    // Non-UTF-8 YAML, and a folder named like a YAML file.
    let latin1 = s.write("latin1.yaml", b"image: caf\xe9.png\nresolution: 0.05\n");
    plan_refused(&s, &latin1, &[], "UTF-8");
    let ydir = s.mkdir("folder.yaml");
    plan_refused(&s, &ydir, &[], "folder.yaml");
    // The same YAML without the bad key loads and plans (the corpus tests the key).
    let good = s.write("good.yaml", base.as_bytes());
    let out = s.p("good.json");
    let (code, _, err) = cli(&[
        "plan",
        "--map",
        &good,
        "--start",
        "100,100",
        "--goal",
        "1900,1400",
        "--out",
        &out,
    ]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn image_headers_declaring_enormous_or_zero_sizes() {
    let s = Scratch::new();
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("wide.pgm", b"P5\n50001 1\n255\n".to_vec(), "limit"),
        ("cells.pgm", b"P5\n10000 10001\n255\n".to_vec(), "limit"),
        (
            "ascii.pgm",
            b"P2\n100000 100000\n255\n0 0 0\n".to_vec(),
            "limit",
        ),
        (
            "u32.pgm",
            b"P5\n4294967295 4294967295\n255\n".to_vec(),
            "limit",
        ),
        (
            "overflow.pgm",
            b"P5\n99999999999999999999 1\n255\n".to_vec(),
            "header",
        ),
        ("zero.pgm", b"P5\n0 0\n255\n".to_vec(), "map"),
        ("zerow.pgm", b"P5\n0 10\n255\n".to_vec(), "map"),
        ("maxval.pgm", b"P5\n2 2\n0\n\0\0\0\0".to_vec(), "map"),
        (
            "short.pgm",
            b"P5\n100 100\n255\n\xff\xff".to_vec(),
            "decode",
        ),
        ("wide.png", harness::grey_png(50_001, 1, &[]), "limit"),
        ("cells.png", harness::grey_png(10_001, 10_000, &[]), "limit"),
        ("u32.png", harness::grey_png(u32::MAX, u32::MAX, &[]), "map"),
        ("zero.png", harness::grey_png(0, 0, &[]), "map"),
        ("zeroh.png", harness::grey_png(7, 0, &[]), "map"),
        ("nodata.png", harness::grey_png(300, 300, &[]), "decode"),
    ];
    for (name, bytes, needle) in cases {
        let file = s.write(name, &bytes);
        plan_refused(&s, &file, &["--start", "1,1", "--goal", "2,2"], needle);
    }
    // The largest allowed side on its own is not refused from the header.
    let thin = s.write(
        "thin.pgm",
        &[b"P5\n50000 1\n255\n".as_slice(), &[255; 50_000]].concat(),
    );
    let out = s.p("thin.json");
    let (code, _, err) = cli(&[
        "plan", "--map", &thin, "--start", "10,0.5", "--goal", "40,0.5", "--radius", "0", "--out",
        &out,
    ]);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn sidecar_corpus() {
    let s = Scratch::new();
    let png = block_png(200, 150);
    let cases: Vec<(&str, &[u8], &str)> = vec![
        ("malformed", b"{ start: [1, 2] ", "malformed sidecar"),
        (
            "nan",
            br#"{"start": [NaN, 20], "goal": [180, 130]}"#,
            "malformed sidecar",
        ),
        (
            "inf",
            br#"{"start": [1e999, 20], "goal": [180, 130]}"#,
            "malformed sidecar",
        ),
        (
            "three",
            br#"{"start": [1, 2, 3], "goal": [180, 130]}"#,
            "malformed sidecar",
        ),
        (
            "string",
            br#"{"start": "20,20", "goal": [180, 130]}"#,
            "malformed sidecar",
        ),
        ("array", b"[20, 20]", "malformed sidecar"),
        ("empty", b"", "malformed sidecar"),
        (
            "radius",
            br#"{"start": [20, 20], "goal": [180, 130], "radius": -1}"#,
            "radius",
        ),
        (
            "res0",
            br#"{"start": [20, 20], "goal": [180, 130], "resolution": 0}"#,
            "resolution",
        ),
        ("resneg", br#"{"resolution": -2}"#, "resolution"),
        (
            "latin1",
            b"{\"start\": [20, 20], \"goal\": [180, 130], \"n\xe9\": 1}",
            "UTF-8",
        ),
        (
            "outside",
            br#"{"start": [-20, 20], "goal": [180, 130]}"#,
            "outside the map",
        ),
        (
            "inblock",
            br#"{"start": [100, 75], "goal": [180, 130]}"#,
            "obstacle",
        ),
        ("nogoal", br#"{"start": [20, 20]}"#, "no goal"),
        ("nostart", br#"{"goal": [180, 130]}"#, "no start"),
        (
            "same",
            br#"{"start": [20, 20], "goal": [20, 20]}"#,
            "coincides",
        ),
    ];
    for (name, side, needle) in cases {
        let map = s.write(&format!("{name}.png"), &png);
        s.write(&format!("{name}.json"), side);
        plan_refused(&s, &map, &[], needle);
    }
    // A folder where the sidecar should be.
    let map = s.write("sidedir.png", &png);
    s.mkdir("sidedir.json");
    plan_refused(&s, &map, &[], "sidedir.json");
}

#[test]
fn files_that_are_folders_or_not_utf8() {
    let s = Scratch::new();
    let d = s.mkdir("folder.png");
    let free = s.p("free.png");
    plan_refused(&s, &d, &[], "folder.png");
    let plan = s.p("plan.json");
    let (code, _, err) = cli(&[
        "plan",
        "--turn-constraint",
        "angle",
        "--map",
        &free,
        "--out",
        &plan,
    ]);
    assert_eq!(code, 0, "{err}");
    let out = s.path("smooth-out.json");
    let o = out.display().to_string();
    let latin1 = s.write(
        "latin1.json",
        b"{\"success\": true, \"algorithm\": \"caf\xe9\"}",
    );
    let pdir = s.mkdir("plandir.json");
    for (args, needle) in [
        (
            vec!["smooth", "--map", &free, "--plan", &pdir, "--out", &o],
            "cannot read plan",
        ),
        (
            vec!["smooth", "--map", &free, "--plan", &latin1, "--out", &o],
            "UTF-8",
        ),
        (
            vec!["smooth", "--map", &d, "--plan", &plan, "--out", &o],
            "folder.png",
        ),
        (
            vec!["smooth", "--map", &free, "--plan", &plan, "--out", &d],
            "folder",
        ),
        (
            vec![
                "smooth", "--map", &free, "--plan", &plan, "--out", &o, "--png", &d,
            ],
            "folder",
        ),
        (
            vec![
                "plan",
                "--turn-constraint",
                "angle",
                "--map",
                &free,
                "--out",
                &pdir,
            ],
            "folder",
        ),
    ] {
        assert_bad_input(&args, needle, &out);
    }
    // Binary garbage where JSON and images are expected.
    let garbage = s.write("garbage.json", &[0xff, 0xfe, 0x00, 0x9c, 0x80]);
    assert_bad_input(
        &["smooth", "--map", &free, "--plan", &garbage, "--out", &o],
        "plan",
        &out,
    );
    let gpng = s.write("junk.png", &[0x89, b'P', b'N', b'G', 0xff, 0x00, 0x13]);
    plan_refused(&s, &gpng, &["--start", "1,1", "--goal", "3,3"], "junk.png");
}

#[test]
fn plan_option_corpus() {
    let s = Scratch::new();
    let free = s.p("free.png");
    for (extra, needle) in [
        (vec!["--max-iterations", "0"], "max_iterations"),
        (vec!["--max-iterations", "100000001"], "max_iterations"),
        (vec!["--max-iterations", "-5"], "-5"),
        (vec!["--goal-tolerance", "0"], "goal_tolerance"),
        (vec!["--goal-tolerance", "inf"], "goal_tolerance"),
        (vec!["--rewire-radius", "-1"], "rewire_radius"),
        (vec!["--rewire-gamma", "nan"], "rewire_gamma"),
        (vec!["--bias-sigma", "0"], "bias_sigma"),
        (vec!["--uniform-mix", "2"], "uniform_mix"),
        (vec!["--uniform-mix", "nan"], "uniform_mix"),
        (vec!["--goal-bias", "-0.1"], "goal_bias"),
        (vec!["--min-turn-radius", "0"], "min_turn_radius"),
        (vec!["--max-turn", "nan"], "max_turn"),
        (vec!["--start-heading", "nan"], "start_heading"),
        (vec!["--start-heading", "inf"], "start_heading"),
        (vec!["--optimize-margin", "-1"], "optimize_margin"),
        (vec!["--optimize", "maybe"], "optimize"),
        (vec!["--seed", "18446744073709551616"], "seed"),
        (vec!["--seed", "-1"], "-1"),
        (vec!["--goal", "1e400,3"], "finite"),
        (vec!["--goal", "20,20"], "coincides"),
        (vec!["--resolution", "nan"], "resolution"),
        (vec!["--resolution", "inf"], "resolution"),
        (vec!["--resolution", "-1"], "-1"),
        (vec!["--bogus-flag"], "bogus"),
    ] {
        plan_refused(&s, &free, &extra, needle);
    }
}

#[test]
fn gen_map_corpus() {
    let s = Scratch::new();
    let out = s.path("gen.png");
    let o = out.display().to_string();
    let pngdir = s.mkdir("dir.png");
    for (extra, needle) in [
        (vec!["--width", "0"], "width"),
        (vec!["--width", "9"], "width"),
        (vec!["--height", "5"], "width"),
        (vec!["--width", "50001"], "limit"),
        (vec!["--width", "20000", "--height", "20000"], "limit"),
        (vec!["--width", "-3"], "-3"),
        (vec!["--width", "abc"], "width"),
        (vec!["--resolution", "0"], "resolution"),
        (vec!["--resolution", "-1"], "-1"),
        (vec!["--resolution", "nan"], "resolution"),
        (vec!["--resolution", "inf"], "resolution"),
        (vec!["--radius", "-1"], "radius"),
        (vec!["--radius", "nan"], "radius"),
        (vec!["--radius", "inf"], "radius"),
        (vec!["--radius", "1e6"], "start"),
        (vec!["--start", "nan,3"], "finite"),
        (vec!["--start", "5000,50"], "start"),
        (vec!["--goal", "-10,500"], "goal"),
        (vec!["--goal", "1,2,3"], "X,Y"),
        (vec!["--obstacles", "-1"], "-1"),
        (vec!["--seed", "x"], "seed"),
        (vec!["--min-turn-radius", "0"], "min_turn_radius"),
        (vec!["--min-turn-radius", "nan"], "min_turn_radius"),
        (vec!["--min-turn-radius", "-5"], "min_turn_radius"),
    ] {
        let mut args = strings(&["gen-map", "--out", &o]);
        args.extend(strings(&extra));
        bad(&args, needle, &out);
        assert!(!s.path("gen.json").exists(), "{extra:?}: wrote a sidecar");
    }
    for (target, needle) in [
        (s.p("gen.jpg"), ".png"),
        (s.p("no/such/dir/gen.png"), "does not exist"),
        (pngdir, "folder"),
    ] {
        bad(
            &strings(&[
                "gen-map", "--width", "100", "--height", "100", "--out", &target,
            ]),
            needle,
            &out,
        );
    }
    bad(&strings(&["gen-map"]), "--out", &out);
    assert_eq!(
        s.names(""),
        ["dir.png", "free.json", "free.png"],
        "gen-map left files behind"
    );
}

#[test]
fn run_option_corpus() {
    let s = Scratch::new();
    let free = s.p("free.png");
    let out_dir = s.path("run-out");
    let od = out_dir.display().to_string();
    let file = s.write("afile", b"x");
    for (extra, needle) in [
        (vec!["--map", "/no/such/map.png"], "No such file"),
        (vec!["--map", &free, "--step", "0"], "step"),
        (vec!["--map", &free, "--radius", "nan"], "radius"),
        (vec!["--map", &free, "--algorithm", "a-star"], "algorithm"),
        (vec!["--map", &free, "--method", "bezier"], "method"),
        (vec!["--map", &free, "--ds", "0"], "ds"),
        (vec!["--map", &free, "--ds", "-5"], "ds"),
        (vec!["--map", &free, "--m", "1"], "m"),
        (vec!["--map", &free, "--m-min", "10", "--m-max", "3"], "m_"),
        (vec!["--map", &free, "--degree", "0"], "degree"),
        (vec!["--map", &free, "--degree", "99"], "degree"),
        (
            vec!["--map", &free, "--curvature-limit", "0"],
            "curvature_limit",
        ),
        (vec!["--map", &free, "--start", "-1,-1"], "outside the map"),
        (vec!["--resolution", "0"], "resolution"),
        (vec!["--map", &free, "--no-such-option"], "no-such-option"),
    ] {
        let mut args = vec!["run", "--out-dir", &od];
        args.extend(extra);
        let (code, _, err) = cli(&args);
        assert_eq!(code, 2, "{args:?}: exit {code}, {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
        assert!(
            err.contains(needle),
            "{args:?}: `{}` lacks `{needle}`",
            err.trim()
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        // The folder itself may have been created; no file may be in it.
        assert!(
            !out_dir.exists() || s.names("run-out").is_empty(),
            "{args:?}: wrote {:?}",
            s.names("run-out")
        );
    }
    // An output folder that is a file.
    let (code, _, err) = cli(&["run", "--map", &free, "--out-dir", &file]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("output folder"), "{err}");
    assert_eq!(std::fs::read(&file).unwrap(), b"x");
}

/// `crrt track` and `crrt bench` (as they land): bad files are refused like elsewhere.
#[test]
fn track_and_bench_bad_inputs_when_they_exist() {
    let s = Scratch::new();
    let free = s.p("free.png");
    let out = s.path("track-out.json");
    let o = out.display().to_string();
    if cli(&["track", "--help"]).0 == 0 {
        let plan = s.p("plan.json");
        assert_eq!(
            cli(&[
                "plan",
                "--turn-constraint",
                "angle",
                "--map",
                &free,
                "--out",
                &plan
            ])
            .0,
            0
        );
        let latin1 = s.write("latin1.json", b"{\"method\": \"caf\xe9\"}");
        let trunc = s.write("trunc.json", b"{\"method\": \"bspline\", \"samples\": [[0,");
        let dir = s.mkdir("smoothdir.json");
        let nan = s.write("nan.json", br#"{"method": "bspline", "length": NaN}"#);
        for smooth in [
            latin1.as_str(),
            &trunc,
            &dir,
            &nan,
            &plan,
            "/no/such/smooth.json",
        ] {
            let (code, _, err) = cli(&["track", "--map", &free, "--smooth", smooth, "--out", &o]);
            assert_eq!(code, 2, "{smooth}: {err}");
            assert_eq!(err.trim_end().lines().count(), 1, "{smooth}: {err}");
            assert!(
                !err.contains("panicked") && !out.exists(),
                "{smooth}: {err}"
            );
        }
    }
    if cli(&["bench", "--help"]).0 == 0 {
        for args in [
            vec!["bench", "no-such-experiment"],
            vec!["bench", "table2", "--seed", "x"],
        ] {
            let (code, _, err) = cli(&args);
            assert_eq!(code, 2, "{args:?}: {err}");
            assert!(!err.contains("panicked"), "{args:?}: {err}");
        }
    }
}

#[test]
fn bad_input_leaves_an_existing_output_untouched_and_success_replaces_it_whole() {
    let s = Scratch::new();
    let free = s.p("free.png");
    let out = s.write("plan.json", b"OLD");
    let png = s.write("plan.png", b"OLD PICTURE");
    for extra in [
        vec!["--step", "0"],
        vec!["--goal", "100,75"],
        vec!["--algorithm", "nope"],
    ] {
        let mut args = vec![
            "plan",
            "--turn-constraint",
            "angle",
            "--map",
            &free,
            "--out",
            &out,
            "--png",
            &png,
        ];
        args.extend(extra);
        let (code, _, err) = cli(&args);
        assert_eq!(code, 2, "{err}");
        assert_eq!(
            std::fs::read(&out).unwrap(),
            b"OLD",
            "bad input touched plan.json"
        );
        assert_eq!(std::fs::read(&png).unwrap(), b"OLD PICTURE");
    }
    let (code, _, err) = cli(&[
        "plan",
        "--turn-constraint",
        "angle",
        "--map",
        &free,
        "--out",
        &out,
        "--png",
        &png,
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&out).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).expect("complete JSON");
    assert_eq!(v["success"], true);
    assert!(text.ends_with("}\n"));
    // The 1000 px map view, framed with a title, axes and a legend.
    assert!(image::open(&png).unwrap().width() > 1000);
    // Smoothing over an existing smooth.json: bad plan keeps it, a good one replaces it.
    let sm = s.write("smooth.json", b"OLD SMOOTH");
    let broken = s.write("broken.json", &text.as_bytes()[..text.len() / 2]);
    assert_eq!(
        cli(&["smooth", "--map", &free, "--plan", &broken, "--out", &sm]).0,
        2
    );
    assert_eq!(std::fs::read(&sm).unwrap(), b"OLD SMOOTH");
    assert_eq!(
        cli(&["smooth", "--map", &free, "--plan", &out, "--out", &sm]).0,
        0
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&sm).unwrap()).unwrap();
    assert!(v["samples"].as_array().is_some_and(|a| a.len() > 2));
    assert_eq!(
        s.names(""),
        [
            "broken.json",
            "free.json",
            "free.png",
            "plan.json",
            "plan.png",
            "smooth.json"
        ],
        "temporary files left behind"
    );
}

/// Write failures after the temporary file exists (a folder where a later output
/// goes, an unwritable folder): exit 2, no temporary files, other files untouched.
#[test]
fn failed_writes_leave_no_temporary_files() {
    let s = Scratch::new();
    let free = s.p("free.png");
    // `run` would write plan.json, then plan.png: make plan.png a folder. The run checks
    // every output before writing any, so nothing is written and smooth.json stays.
    let od = s.mkdir("out");
    s.mkdir("out/plan.png/inner");
    s.write("out/smooth.json", b"OLD");
    let (code, _, err) = cli(&["run", "--map", &free, "--out-dir", &od]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("plan.png"), "{err}");
    assert_eq!(std::fs::read(s.path("out/smooth.json")).unwrap(), b"OLD");
    assert_eq!(s.names("out"), ["plan.png", "smooth.json"]);
    assert_eq!(s.names("out/plan.png"), ["inner"]);
    // An unwritable folder: a read-only folder where permissions apply (not as root),
    // and a pseudo-filesystem folder where they do not.
    s.mkdir("ro");
    let old = s.write("ro/plan.json", b"OLD");
    set_mode(&s.path("ro"), 0o555);
    let enforced = std::fs::write(s.path("ro/probe"), b"").is_err();
    if enforced {
        let (code, _, err) = cli(&[
            "plan",
            "--turn-constraint",
            "angle",
            "--map",
            &free,
            "--out",
            &old,
        ]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("cannot write"), "{err}");
        assert_eq!(std::fs::read(&old).unwrap(), b"OLD");
        assert_eq!(s.names("ro"), ["plan.json"]);
    }
    set_mode(&s.path("ro"), 0o755);
    if Path::new("/proc/self").is_dir() {
        let target = "/proc/crrt-bad-inputs-test.json";
        let (code, _, err) = cli(&[
            "plan",
            "--turn-constraint",
            "angle",
            "--map",
            &free,
            "--out",
            target,
        ]);
        assert_eq!(code, 2, "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains("cannot write"), "{err}");
        assert!(!Path::new(target).exists());
    }
}

#[cfg(unix)]
fn set_mode(p: &Path, mode: u32) {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(p, std::fs::Permissions::from_mode(mode)).unwrap();
}

#[cfg(not(unix))]
fn set_mode(p: &Path, _mode: u32) {
    let mut perm = std::fs::metadata(p).unwrap().permissions();
    perm.set_readonly(_mode & 0o200 == 0);
    std::fs::set_permissions(p, perm).unwrap();
}

/// The inputs under `fuzz/regressions/<target>/`, `open` ones (names starting with
/// `open-`: known bugs not fixed yet) or the others.
fn regression_inputs(open: bool) -> Vec<(&'static str, PathBuf)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/regressions");
    let mut v = Vec::new();
    for t in harness::TARGETS {
        let Ok(entries) = std::fs::read_dir(root.join(t)) else {
            continue;
        };
        for e in entries {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if name.starts_with('.') || name == "README.md" {
                continue;
            }
            if name.starts_with("open-") == open {
                v.push((t, p));
            }
        }
    }
    v.sort();
    v
}

fn replay(inputs: &[(&'static str, PathBuf)]) {
    let mut failed = Vec::new();
    for (target, path) in inputs {
        let data = std::fs::read(path).unwrap();
        if std::panic::catch_unwind(|| harness::run(target, &data)).is_err() {
            failed.push(path.display().to_string());
        }
    }
    assert!(
        failed.is_empty(),
        "regression inputs that fail: {failed:#?}"
    );
}

/// Every kept fuzz input replays through the same harness without a panic.
#[test]
fn fuzz_regressions_replay() {
    let inputs = regression_inputs(false);
    assert!(!inputs.is_empty(), "no regression inputs found");
    replay(&inputs);
}

/// Fuzz inputs for bugs in files this suite does not own (see the reports).
#[test]
#[ignore = "known bugs found by fuzzing, not fixed yet (fuzz/regressions/*/open-*)"]
fn fuzz_regressions_open() {
    replay(&regression_inputs(true));
}

/// The planner harness also runs on a few fixed, hand-made cases (a quick check that
/// its brute-force oracle agrees with the planner on ordinary input).
#[test]
fn planner_harness_on_fixed_cases() {
    for seed in 0u8..24 {
        let mut data = vec![40, 30, seed % 6, seed % 3, seed, seed / 3, seed, 90, seed];
        data.extend([0, 0, 0, 0, 0, 7, seed, 0, 20, 0, 0, 0, 0, 200, 0, 0, 230, 0]);
        data.extend((0..200u32).map(|i| if i % 17 == 3 { 0x18 } else { 0 }));
        let case = harness::planner_case(&data);
        harness::check_plan(&case);
    }
}

/// Runs the CLI in-process on a thread; `None` if it has not returned within `secs`
/// (a hang: the thread is left behind and ends with the test process).
fn cli_within(args: &[&str], secs: u64) -> Option<(i32, String, String)> {
    let args: Vec<String> = strings(args);
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let _ = tx.send(cli(&refs));
    });
    rx.recv_timeout(std::time::Duration::from_secs(secs)).ok()
}

/// Exit 2 within 10 s, one line, no panic.
fn refused_quickly(args: &[&str]) {
    let (code, _, err) = cli_within(args, 10).unwrap_or_else(|| panic!("{args:?}: hangs"));
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    assert_eq!(code, 2, "{args:?}: exit {code}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
}

// Regression tests for the bugs these tests and the fuzzers found in crrt-core and the
// CLI (fixed in 0dbff02): panics, hangs and leftovers from absurd but parseable input.

#[test]
fn gen_map_resolution_so_large_the_area_overflows_is_refused() {
    let s = Scratch::new();
    refused_quickly(&[
        "gen-map",
        "--resolution",
        "1e200",
        "--width",
        "10",
        "--height",
        "10",
        "--out",
        &s.p("g.png"),
    ]);
}

#[test]
fn gen_map_absurd_obstacle_counts_are_refused() {
    let s = Scratch::new();
    let o = s.p("g.png");
    refused_quickly(&[
        "gen-map",
        "--obstacles",
        "18446744073709551615",
        "--out",
        &o,
    ]);
    refused_quickly(&[
        "gen-map",
        "--width",
        "100",
        "--height",
        "100",
        "--obstacles",
        "100000000",
        "--out",
        &o,
    ]);
}

#[test]
fn gen_map_free_discs_covering_the_map_do_not_hang() {
    let s = Scratch::new();
    let args = [
        "gen-map",
        "--width",
        "100",
        "--height",
        "100",
        "--radius",
        "30",
        "--start",
        "50,50",
        "--goal",
        "50,50",
        "--out",
        &s.p("g.png"),
    ];
    let (code, _, err) = cli_within(&args, 10).expect("gen-map hangs");
    assert!(code == 1 || code == 2, "{code}: {err}");
}

#[test]
fn gen_map_failing_sidecar_write_leaves_no_png() {
    let s = Scratch::new();
    s.mkdir("g.json");
    let out = s.path("g.png");
    assert_bad_input(
        &[
            "gen-map",
            "--width",
            "100",
            "--height",
            "100",
            "--out",
            out.to_str().unwrap(),
        ],
        "g.json",
        &out,
    );
}

#[test]
fn plan_on_a_map_whose_size_overflows_is_not_a_panic() {
    let s = Scratch::new();
    s.write("free10.png", &harness::grey_png(10, 10, &[255; 100]));
    let (code, _, err) = cli_within(
        &[
            "plan",
            "--map",
            &s.p("free10.png"),
            "--resolution",
            "1e308",
            "--start",
            "1,1",
            "--goal",
            "1e308,1e308",
            "--radius",
            "0",
            "--max-iterations",
            "100",
            "--out",
            &s.p("p.json"),
        ],
        10,
    )
    .expect("plan hangs");
    assert!(!err.contains("panicked"), "{err}");
    assert!(code == 1 || code == 2, "{code}: {err}");
}

#[test]
fn smooth_with_a_vanishing_ds_or_an_astronomic_map_is_refused() {
    let s = Scratch::new();
    let free = s.p("free.png");
    let plan = s.p("plan.json");
    assert_eq!(
        cli(&[
            "plan",
            "--turn-constraint",
            "angle",
            "--map",
            &free,
            "--out",
            &plan
        ])
        .0,
        0
    );
    refused_quickly(&[
        "smooth",
        "--map",
        &free,
        "--plan",
        &plan,
        "--ds",
        "1e-300",
        "--out",
        &s.p("s.json"),
    ]);
    // The same plan scaled onto a 10 x 10 map of 1e150 mm cells.
    s.write("free10.png", &harness::grey_png(10, 10, &[255; 100]));
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    v["path"] = serde_json::json!([[1e150, 1e150], [9e150, 2e150], [9e150, 9e150]]);
    let huge = s.write("huge.json", v.to_string().as_bytes());
    let (code, _, err) = cli_within(
        &[
            "smooth",
            "--map",
            &s.p("free10.png"),
            "--resolution",
            "1e150",
            "--radius",
            "0",
            "--plan",
            &huge,
            "--out",
            &s.p("s.json"),
        ],
        10,
    )
    .expect("smooth hangs");
    assert!(!err.contains("panicked"), "{err}");
    assert!(code == 1 || code == 2, "{code}: {err}");
}

#[test]
fn plan_refine_iterations_are_bounded() {
    let s = Scratch::new();
    refused_quickly(&[
        "plan",
        "--map",
        &s.p("free.png"),
        "--algorithm",
        "rrt-star",
        "--refine-iterations",
        "18446744073709551615",
        "--out",
        &s.p("p.json"),
    ]);
}

#[test]
fn smooth_json_whose_curve_length_overflows_is_refused() {
    let text = r#"{"method": "bspline", "samples": [], "control_points":
        [[0, 0], [1e300, 0], [1e300, 1e300], [0, 1e300]], "max_curvature": 0,
        "peak_curvature": 0, "curvature_limit": 0.007, "collision_free": true,
        "exceeds_limit": [], "radius": 0, "m": [], "arc_radii": [], "degree": 3,
        "ds": 5, "length": 0}"#;
    let res: crrt_core::smooth::SmoothResult = serde_json::from_str(text).unwrap();
    let curve = crrt_core::smooth::SmoothCurve::from_result(&res);
    assert!(
        curve.is_err(),
        "accepted, length {}",
        curve.map(|c| c.length()).unwrap_or(0.0)
    );
}

// Hardening (issue 15).

/// Whether `p` is still a symbolic link (an output must not replace it).
fn is_symlink(p: &Path) -> bool {
    std::fs::symlink_metadata(p).is_ok_and(|m| m.file_type().is_symlink())
}

#[cfg(unix)]
#[test]
fn outputs_never_replace_devices_or_fifos() {
    use std::os::unix::fs::FileTypeExt;
    let s = Scratch::new();
    let free = s.p("free.png");
    let plan = |out: &str, png: Option<&str>| {
        let mut args = vec![
            "plan",
            "--turn-constraint",
            "angle",
            "--map",
            &free,
            "--out",
            out,
        ];
        if let Some(p) = png {
            args.extend(["--png", p]);
        }
        cli(&args)
    };
    // A link to /dev/null: written in place, the link (and /dev/null) stay.
    let null = s.path("mynull");
    std::os::unix::fs::symlink("/dev/null", &null).unwrap();
    let (code, _, err) = plan(&s.p("mynull"), None);
    assert_eq!(code, 0, "{err}");
    assert!(is_symlink(&null), "the link to /dev/null was replaced");
    let dev_null = std::fs::metadata("/dev/null").unwrap().file_type();
    assert!(dev_null.is_char_device());
    // A full device: the write fails, so the command must not succeed.
    if Path::new("/dev/full").exists() {
        let full = s.path("myfull");
        std::os::unix::fs::symlink("/dev/full", &full).unwrap();
        let (code, _, err) = plan(&s.p("myfull"), None);
        assert_eq!(code, 2, "a full device reported success: {err}");
        assert!(err.contains("myfull"), "{err}");
        assert!(is_symlink(&full));
        let fullpng = s.path("myfull.png");
        std::os::unix::fs::symlink("/dev/full", &fullpng).unwrap();
        let (code, _, err) = plan(&s.p("ok.json"), Some(&s.p("myfull.png")));
        assert_eq!(code, 2, "a full device reported success: {err}");
        assert!(is_symlink(&fullpng));
    }
    // A FIFO is refused before any work (opening it would wait for a reader).
    let fifo = s.path("fifo.json");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|st| st.success());
    if made {
        let (code, _, err) = plan(&s.p("fifo.json"), None);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("FIFO"), "{err}");
        assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    }
}

#[test]
fn an_unwritable_second_output_leaves_the_first_unwritten() {
    let s = Scratch::new();
    let free = s.p("free.png");
    let ok = s.p("ok.json");
    s.write("file", b"a regular file");
    // Root may write anywhere in a normal folder, but not under a regular file or
    // into /proc.
    let mut targets = vec![s.p("file/o.png")];
    if Path::new("/proc/self").is_dir() {
        targets.push("/proc/crrt-h15-unwritable.png".to_string());
    }
    for png in &targets {
        let (code, _, err) = cli(&[
            "plan",
            "--turn-constraint",
            "angle",
            "--map",
            &free,
            "--out",
            &ok,
            "--png",
            png,
        ]);
        assert_eq!(code, 2, "{png}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(!Path::new(&ok).exists(), "{png}: ok.json was written");
        assert!(!Path::new(png).exists());
    }
    assert_eq!(s.names(""), ["file", "free.json", "free.png"]);
}

/// Sizes from input that would size an allocation (swarm, sections, iterations) are
/// bounded with an error naming them, in `track` and in `run` before anything is written.
#[test]
fn sizes_from_input_are_bounded() {
    let s = Scratch::new();
    let free = s.p("free.png");
    let (plan, smooth) = (s.p("plan.json"), s.p("smooth.json"));
    let (code, _, err) = cli(&[
        "plan",
        "--turn-constraint",
        "angle",
        "--map",
        &free,
        "--out",
        &plan,
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = cli(&["smooth", "--map", &free, "--plan", &plan, "--out", &smooth]);
    assert_eq!(code, 0, "{err}");
    let out = s.path("track.json");
    let od = s.path("run-out");
    let cases: [(&[&str], &str); 6] = [
        (&["--particles", "4294967296"], "particles"),
        (&["--particles", "100000000"], "particles"),
        (&["--pso-iterations", "18446744073709551615"], "iterations"),
        (&["--patience", "1000000000000"], "patience"),
        (&["--sections", "4294967296"], "sections"),
        (&["--sections", "100000", "--spacing", "1e9"], "sections"),
    ];
    for (extra, needle) in cases {
        let mut args = vec![
            "track",
            "--map",
            &free,
            "--smooth",
            &smooth,
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend(extra);
        let (code, _, err) = cli_within(&args, 60).unwrap_or_else(|| panic!("{args:?} hangs"));
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out.exists());
        let mut args = vec!["run", "--map", &free, "--out-dir", od.to_str().unwrap()];
        args.extend(extra);
        let (code, _, err) = cli(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!od.exists(), "{args:?}: run created its folder");
    }
    // Stored bodies (--body): steps x body points is bounded too (before any step is
    // solved).
    let args = [
        "track",
        "--map",
        &free,
        "--smooth",
        &smooth,
        "--body",
        "--feed-step",
        "0.001",
        "--out",
        out.to_str().unwrap(),
    ];
    let (code, _, err) = cli_within(&args, 60).expect("refused up front");
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("include_body") && err.contains("body points"),
        "{err}"
    );
}

/// Sidecar keys beyond start, goal, resolution and radius are ignored (SPEC §1; the
/// warning naming them is checked on the real binary's stderr in binary.rs); a known
/// key of the wrong type stays an error, with a message saying what it must be.
#[test]
fn sidecars_ignore_unknown_keys_and_explain_wrong_types() {
    let s = Scratch::new();
    let png = block_png(200, 150);
    let out = s.path("plan-out.json");
    let plan = |map: &str| {
        cli(&[
            "plan",
            "--turn-constraint",
            "angle",
            "--map",
            map,
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let map = s.write("extra.png", &png);
    s.write(
        "extra.json",
        br#"{"start": [20, 20], "goal": [180, 130], "speed": 3, "generator": {"seed": 1}}"#,
    );
    let (code, _, err) = plan(&map);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    assert_eq!(v["start"], serde_json::json!([20.0, 20.0]));
    std::fs::remove_file(&out).unwrap();
    for (name, side, needle) in [
        (
            "three",
            &br#"{"start": [30, 30, 0], "goal": [180, 130]}"#[..],
            "`start` must be [x, y]",
        ),
        (
            "goalstr",
            br#"{"start": [20, 20], "goal": "180,130"}"#,
            "`goal` must be [x, y]",
        ),
        (
            "radiusstr",
            br#"{"start": [20, 20], "goal": [180, 130], "radius": "big"}"#,
            "`radius` must be a number",
        ),
    ] {
        let map = s.write(&format!("{name}.png"), &png);
        s.write(&format!("{name}.json"), side);
        plan_refused(&s, &map, &[], needle);
    }
}

/// A UTF-8 byte-order mark is accepted at the start of a sidecar, a YAML map, a plan
/// and a smooth file.
#[test]
fn a_byte_order_mark_is_accepted() {
    let s = Scratch::new();
    let png = block_png(200, 150);
    let bom = |text: &[u8]| [b"\xef\xbb\xbf".as_slice(), text].concat();
    let map = s.write("bom.png", &png);
    s.write(
        "bom.json",
        &bom(br#"{"start": [20, 20], "goal": [180, 130]}"#),
    );
    let plan = s.p("plan.json");
    let (code, _, err) = cli(&[
        "plan",
        "--turn-constraint",
        "angle",
        "--map",
        &map,
        "--out",
        &plan,
    ]);
    assert_eq!(code, 0, "sidecar with a BOM: {err}");
    let yaml = s.write(
        "bom.yaml",
        &bom(b"image: bom.png\nresolution: 0.001\norigin: [0, 0, 0]\n"),
    );
    let (code, _, err) = cli(&[
        "plan",
        "--turn-constraint",
        "angle",
        "--map",
        &yaml,
        "--start",
        "20,20",
        "--goal",
        "180,130",
        "--out",
        &s.p("plan2.json"),
    ]);
    assert_eq!(code, 0, "YAML with a BOM: {err}");
    let bom_plan = s.write("bomplan.json", &bom(&std::fs::read(&plan).unwrap()));
    let smooth = s.p("smooth.json");
    let (code, _, err) = cli(&[
        "smooth", "--map", &map, "--plan", &bom_plan, "--out", &smooth,
    ]);
    assert_eq!(code, 0, "plan with a BOM: {err}");
    let bom_smooth = s.write("bomsmooth.json", &bom(&std::fs::read(&smooth).unwrap()));
    let (code, _, err) = cli(&[
        "track",
        "--map",
        &map,
        "--smooth",
        &bom_smooth,
        "--feed-step",
        "50",
        "--particles",
        "5",
        "--pso-iterations",
        "5",
        // Reading the file is the point, not whole-body safety.
        "--allow-contact",
        "--out",
        &s.p("track.json"),
    ]);
    assert_eq!(code, 0, "smooth file with a BOM: {err}");
}

/// YAML: deep nesting is refused before parsing (it took the parser 49 s), and a
/// three-element start is explained.
#[test]
fn yaml_nesting_is_bounded_and_points_explained() {
    let s = Scratch::new();
    s.write("img.png", &block_png(40, 30));
    let base = "image: img.png\nresolution: 0.05\n";
    let deep = format!(
        "{base}unused: {}{}\n",
        "[".repeat(100_000),
        "]".repeat(100_000)
    );
    let file = s.write("deep.yaml", deep.as_bytes());
    let out = s.p("o.json");
    refused_quickly(&["plan", "--map", &file, "--out", &out]);
    let (_, _, err) = cli(&["plan", "--map", &file, "--out", &out]);
    assert!(err.contains("nested") && err.contains("limit"), "{err}");
    // Nesting within the limit still loads (and the unknown key is ignored).
    let ok = format!("{base}unused: {}{}\n", "[".repeat(60), "]".repeat(60));
    let file = s.write("ok.yaml", ok.as_bytes());
    let (code, _, err) = cli(&[
        "plan",
        "--map",
        &file,
        "--start",
        "100,100",
        "--goal",
        "1900,1400",
        "--out",
        &out,
    ]);
    assert_ne!(code, 2, "{err}");
    let three = format!("{base}start: [30, 30, 0]\n");
    let file = s.write("three.yaml", three.as_bytes());
    plan_refused(&s, &file, &[], "`start` must be [x, y]");
}

/// Map files are read with bounded memory: devices and FIFOs are refused without
/// reading (or blocking), an image's header is checked before the rest is read, and a
/// file longer than its header can justify is refused.
#[cfg(unix)]
#[test]
fn map_files_are_read_with_bounded_memory() {
    let s = Scratch::new();
    let out = s.p("o.json");
    let zero = s.path("zero.png");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    let z = s.p("zero.png");
    refused_quickly(&["plan", "--map", &z, "--out", &out]);
    let (_, _, err) = cli(&["plan", "--map", &z, "--out", &out]);
    assert!(err.contains("not a regular file"), "{err}");
    let yaml = s.write("zero.yaml", b"image: /dev/zero\nresolution: 0.05\n");
    refused_quickly(&["plan", "--map", &yaml, "--out", &out]);
    let fifo = s.path("fifo.png");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .is_ok_and(|st| st.success());
    if made {
        refused_quickly(&["plan", "--map", &s.p("fifo.png"), "--out", &out]);
        let yaml = s.write("fifo.yaml", b"image: fifo.png\nresolution: 0.05\n");
        refused_quickly(&["plan", "--map", &yaml, "--out", &out]);
    }
    // A sparse 3 GB file with a 60000 x 60000 header, and a 10 x 10 header followed
    // by 1 GB: both refused without reading the bulk.
    let sparse = |name: &str, header: &[u8], len: u64| {
        let p = s.path(name);
        let mut f = std::fs::File::create(&p).unwrap();
        std::io::Write::write_all(&mut f, header).unwrap();
        f.set_len(len).unwrap();
        s.p(name)
    };
    let big = sparse("big.pgm", b"P5\n60000 60000\n255\n", 3 << 30);
    refused_quickly(&["plan", "--map", &big, "--out", &out]);
    let (_, _, err) = cli(&["plan", "--map", &big, "--out", &out]);
    assert!(err.contains("above the limit"), "{err}");
    let long = sparse("long.pgm", b"P5\n10 10\n255\n", 1 << 30);
    refused_quickly(&["plan", "--map", &long, "--out", &out]);
    let (_, _, err) = cli(&["plan", "--map", &long, "--out", &out]);
    assert!(err.contains("more than a 10x10 image can hold"), "{err}");
    assert!(!Path::new(&out).exists());
}

/// An output that is one of the command's inputs (the map, its sidecar, a YAML's
/// image, the plan, the smooth file), however spelled, is refused and left intact.
#[test]
fn outputs_that_are_inputs_are_refused() {
    let s = Scratch::new();
    let free = s.p("free.png");
    let plan = s.p("plan.json");
    let (code, _, err) = cli(&[
        "plan",
        "--turn-constraint",
        "angle",
        "--map",
        &free,
        "--out",
        &plan,
    ]);
    assert_eq!(code, 0, "{err}");
    let smooth = s.p("smooth.json");
    let (code, _, err) = cli(&["smooth", "--map", &free, "--plan", &plan, "--out", &smooth]);
    assert_eq!(code, 0, "{err}");
    std::fs::hard_link(s.path("free.png"), s.path("alias.png")).unwrap();
    s.mkdir("sub");
    let respelled = s.p("sub/../free.json");
    let yaml = s.write("m.yaml", b"image: free.png\nresolution: 0.001\n");
    let inputs = [
        "free.png",
        "free.json",
        "plan.json",
        "smooth.json",
        "m.yaml",
    ];
    let before: Vec<Vec<u8>> = inputs
        .iter()
        .map(|n| std::fs::read(s.path(n)).unwrap())
        .collect();
    let cases: Vec<Vec<String>> = vec![
        strings(&["plan", "--map", &free, "--out", &free]),
        strings(&["plan", "--map", &free, "--out", &s.p("free.json")]),
        strings(&["plan", "--map", &free, "--out", &respelled]),
        strings(&["plan", "--map", &free, "--png", &s.p("alias.png")]),
        strings(&[
            "plan",
            "--map",
            &yaml,
            "--out",
            &s.p("o.json"),
            "--png",
            &free,
        ]),
        strings(&["plan", "--map", &yaml, "--out", &yaml]),
        strings(&["smooth", "--map", &free, "--plan", &plan, "--out", &plan]),
        strings(&["smooth", "--map", &free, "--plan", &plan, "--png", &free]),
        strings(&[
            "track", "--map", &free, "--smooth", &smooth, "--out", &smooth,
        ]),
        strings(&["track", "--map", &free, "--smooth", &smooth, "--png", &free]),
    ];
    for args in &cases {
        let (code, _, err) = cli(&args.iter().map(String::as_str).collect::<Vec<_>>());
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains("is the input"), "{args:?}: {err}");
    }
    let after: Vec<Vec<u8>> = inputs
        .iter()
        .map(|n| std::fs::read(s.path(n)).unwrap())
        .collect();
    assert!(before == after, "an input was changed");
    // run: a map inside the output folder, under one of run's names.
    let od = s.mkdir("out");
    std::fs::copy(s.path("free.png"), s.path("out/plan.png")).unwrap();
    std::fs::copy(s.path("free.json"), s.path("out/plan.json")).unwrap();
    let (code, _, err) = cli(&["run", "--map", &s.p("out/plan.png"), "--out-dir", &od]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("is the input"), "{err}");
    assert_eq!(std::fs::read(s.path("out/plan.png")).unwrap(), before[0]);
    // bench: --out onto a map sidecar (bias) or onto a file --save-maps writes (table2).
    let (code, _, err) = cli(&[
        "bench",
        "bias",
        "--maps",
        "1",
        "--repeats",
        "1",
        "--no-shipped",
        "--map",
        &free,
        "--out",
        &s.p("free.json"),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("is the input"), "{err}");
    let d = s.mkdir("saved");
    let (code, _, err) = cli(&[
        "bench",
        "table2",
        "--maps",
        "2",
        "--seed",
        "5",
        "--save-maps",
        &d,
        "--out",
        &s.p("saved/map-6.json"),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--save-maps"), "{err}");
    assert!(s.names("saved").is_empty());
    // The same refusal in the safety bench, before any map is run or written.
    let (code, _, err) = cli(&[
        "bench",
        "safety",
        "--maps",
        "2",
        "--seed",
        "5",
        "--save-maps",
        &d,
        "--out",
        &s.p("saved/map-5.json"),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("sidecar --save-maps writes for map seed 5"),
        "{err}"
    );
    assert!(s.names("saved").is_empty());
}

/// Messages (issue 15): huge numbers print compactly and blame the right parameter;
/// gen-map refuses a start on the goal; a huge ds is refused and a ds longer than the
/// curve still leaves both ends; a nearly reversing path is refused like a reversal.
#[test]
fn messages_for_extreme_values() {
    let s = Scratch::new();
    let free = s.p("free.png");
    let out = s.path("o.json");
    let o = out.display().to_string();
    for (args, needle) in [
        (
            vec!["plan", "--map", &free, "--radius", "1e308", "--out", &o],
            "`radius`",
        ),
        (
            vec!["plan", "--map", &free, "--step", "1e300", "--out", &o],
            "`step`",
        ),
        (
            vec![
                "run",
                "--map",
                &free,
                "--arc-length",
                "1e308",
                "--out-dir",
                &o,
            ],
            "`arc_length`",
        ),
        (
            vec![
                "run",
                "--map",
                &free,
                "--connector-length",
                "1e308",
                "--out-dir",
                &o,
            ],
            "`connector_length`",
        ),
        (
            vec!["run", "--map", &free, "--ds", "1e308", "--out-dir", &o],
            "`ds`",
        ),
        (
            vec![
                "gen-map",
                "--width",
                "100",
                "--height",
                "100",
                "--start",
                "50,50",
                "--goal",
                "50,50",
                "--out",
                &s.p("g.png"),
            ],
            "coincides",
        ),
    ] {
        assert_bad_input(&args, needle, &out);
        let (_, _, err) = cli(&args);
        assert!(err.len() < 200, "{args:?}: long message: {err}");
        assert!(!err.contains("0000000000"), "{args:?}: {err}");
    }
    assert!(!s.path("g.png").exists() && !s.path("g.json").exists());
    // A plan, then smoothing with a ds longer than the curve: both ends are sampled.
    let plan = s.p("plan.json");
    let (code, _, err) = cli(&[
        "plan",
        "--turn-constraint",
        "angle",
        "--map",
        &free,
        "--out",
        &plan,
    ]);
    assert_eq!(code, 0, "{err}");
    let sm = s.p("smooth.json");
    let (code, _, err) = cli(&[
        "smooth", "--map", &free, "--plan", &plan, "--ds", "100000", "--out", &sm,
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&sm).unwrap()).unwrap();
    let samples = v["samples"].as_array().unwrap();
    assert_eq!(samples.len(), 2, "{samples:?}");
    assert_eq!(samples[0][0], 0.0);
    assert_eq!(samples[1][0], v["length"]);
    // A path turning back by π − 2.5e-7 rad.
    let mut p: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&plan).unwrap()).unwrap();
    p["path"] = serde_json::json!([[20.0, 20.0], [180.0, 20.0], [20.0, 20.0001]]);
    let near = s.write("near.json", p.to_string().as_bytes());
    let out2 = s.path("near-smooth.json");
    assert_bad_input(
        &[
            "smooth",
            "--map",
            &free,
            "--plan",
            &near,
            "--radius",
            "5",
            "--out",
            out2.to_str().unwrap(),
        ],
        "reverses",
        &out2,
    );
}

/// `plan`, `smooth` and `track` write their JSON, pictures and exports together: when
/// one of them cannot be written (here a picture sent to a full device, which only
/// fails on writing), none of the new files appears and an existing JSON keeps its old
/// contents.
#[cfg(unix)]
#[test]
fn a_failing_output_leaves_none_of_the_new_files() {
    if !Path::new("/dev/full").exists() {
        return;
    }
    let s = Scratch::new();
    let lab = crrt_suite::shipped_map("lab.png").display().to_string();
    std::os::unix::fs::symlink("/dev/full", s.path("full.png")).unwrap();
    let full = s.p("full.png");
    // Good inputs for smooth and track, made first.
    let (plan, smooth) = (s.p("plan.json"), s.p("smooth.json"));
    let (code, _, err) = cli(&["plan", "--map", &lab, "--out", &plan]);
    assert_eq!(code, 0, "{err}");
    let (code, _, err) = cli(&["smooth", "--map", &lab, "--plan", &plan, "--out", &smooth]);
    assert_eq!(code, 0, "{err}");
    let old = s.write("old.json", b"old contents\n");
    let cases: [Vec<&str>; 3] = [
        vec![
            "plan",
            "--map",
            &lab,
            "--csv",
            "new.csv",
            "--path-yaml",
            "new.yaml",
        ],
        vec!["smooth", "--map", &lab, "--plan", &plan, "--csv", "new.csv"],
        vec![
            "track",
            "--map",
            &lab,
            "--smooth",
            &smooth,
            "--plot",
            "new.png",
            "--feed-step",
            "40",
            "--particles",
            "12",
            "--pso-iterations",
            "25",
            "--allow-contact",
        ],
    ];
    for case in cases {
        let mut args: Vec<String> = case
            .iter()
            .map(|a| match *a {
                "new.csv" | "new.yaml" | "new.png" => s.p(a),
                a => a.to_string(),
            })
            .collect();
        args.extend(strings(&["--out", &old, "--png", &full]));
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        let (code, _, err) = cli(&refs);
        assert_eq!(code, 2, "{}: {err}", case[0]);
        assert!(err.contains("full.png"), "{}: {err}", case[0]);
        assert_eq!(
            std::fs::read(&old).unwrap(),
            b"old contents\n",
            "{}: the JSON was replaced",
            case[0]
        );
        assert_eq!(
            s.names(""),
            [
                "free.json",
                "free.png",
                "full.png",
                "old.json",
                "plan.json",
                "smooth.json"
            ],
            "{}: new files were left",
            case[0]
        );
    }
}
