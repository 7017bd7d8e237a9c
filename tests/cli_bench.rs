//! `crrt bench` in-process: table2's JSON keys and thread-count independence, the OMPL
//! benchmark log checked against the format's grammar by an independent parser, the
//! bias sweep's JSON, the whole-body safety bench's report and switches, and bad
//! arguments (exit code 2, one line, no output file).

use std::collections::BTreeMap;
use std::path::Path;

use crrt_suite::{assert_bad_input, cli};
use serde_json::Value;

fn s(p: &Path) -> String {
    p.display().to_string()
}

/// `crrt bench table2 --maps 3 --no-timings ...` with `extra` arguments.
fn table2(extra: &[&str]) -> (i32, String, String) {
    let mut args = vec![
        "bench",
        "table2",
        "--maps",
        "3",
        "--seed",
        "5",
        "--no-timings",
    ];
    args.extend_from_slice(extra);
    cli(&args)
}

#[test]
fn table2_json_has_the_rows_and_is_identical_for_one_and_two_threads() {
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.json"), dir.path().join("b.json"));
    let (code, out, err) = table2(&["--threads", "1", "--out", &s(&a)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("Table II") && out.contains("paper"), "{out}");
    let (code, _, err) = table2(&["--threads", "2", "--out", &s(&b)]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&a).unwrap();
    assert!(
        text == std::fs::read_to_string(&b).unwrap(),
        "table2 JSON differs between 1 and 2 threads"
    );
    let v: Value = serde_json::from_str(&text).unwrap();
    let rows = v["rows"].as_array().unwrap();
    let names: Vec<&str> = rows
        .iter()
        .map(|r| r["algorithm"].as_str().unwrap())
        .collect();
    // crrt's defaults and the paper preset side by side, then the baselines.
    assert_eq!(
        names,
        [
            "continuum-rrt-star",
            "continuum-rrt-star-paper",
            "rrt-star",
            "rrt"
        ]
    );
    for r in rows {
        for key in [
            "mean_path_length_mm",
            "mean_raw_path_length_mm",
            "mean_iterations",
            "mean_tree_nodes",
            "mean_time_s",
            "median_time_s",
            "success_rate",
            "mean_max_turn_rad",
        ] {
            assert!(r.get(key).is_some(), "row lacks {key}: {r}");
        }
        assert_eq!(r["mean_time_s"], 0.0, "--no-timings keeps a time");
        let rate = r["success_rate"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&rate));
    }
    let cuts = v["cuts"].as_array().unwrap();
    assert_eq!(cuts.len(), 4);
    for (c, (of, against)) in cuts.iter().zip([
        ("continuum-rrt-star", "rrt-star"),
        ("continuum-rrt-star", "rrt"),
        ("continuum-rrt-star-paper", "rrt-star"),
        ("continuum-rrt-star-paper", "rrt"),
    ]) {
        assert_eq!(
            (c["of"].as_str(), c["against"].as_str()),
            (Some(of), Some(against))
        );
    }
    assert_eq!(cuts[0]["against"], "rrt-star");
    assert_eq!(cuts[0]["paper_length_pct"], -2.21);
    assert_eq!(cuts[0]["paper_iterations_pct"], -67.76);
    assert_eq!(cuts[1]["paper_length_pct"], -11.27);
    assert_eq!(cuts[1]["paper_iterations_pct"], -69.75);
    assert_eq!(v["paper"].as_array().unwrap().len(), 3);
    assert_eq!(v["paper"][0]["path_length_mm"], 1506.56);
    // 3 maps x 4 planners, in map order; map i from seed 5 + i.
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 12);
    for (k, r) in runs.iter().enumerate() {
        assert_eq!(r["map"], (k / 4) as u64);
        assert_eq!(r["map_seed"], (5 + k / 4) as u64);
    }
    // The cuts are recomputed from the rows (rows: defaults, paper, RRT*, RRT).
    let mean = |i: usize, key: &str| rows[i][key].as_f64().unwrap();
    for (c, of, base) in [(0, 0, 2), (2, 1, 2), (3, 1, 3)] {
        for (key, cut_key) in [
            ("mean_iterations", "iterations_pct"),
            ("mean_path_length_mm", "length_pct"),
            ("mean_raw_path_length_mm", "raw_length_pct"),
        ] {
            let want = (mean(of, key) - mean(base, key)) / mean(base, key) * 100.0;
            assert!((cuts[c][cut_key].as_f64().unwrap() - want).abs() < 1e-9);
        }
    }
}

#[test]
fn table2_rejects_bad_arguments_without_writing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.json");
    let o = s(&out);
    let base = ["bench", "table2", "--out", &o];
    let with = |extra: &[&'static str]| {
        let mut v: Vec<&str> = base.to_vec();
        v.extend_from_slice(extra);
        v.iter().map(|x| x.to_string()).collect::<Vec<String>>()
    };
    for (extra, needle) in [
        (&["--maps", "0"][..], "--maps"),
        (&["--maps", "1", "--step", "NaN"][..], "step"),
        (&["--maps", "1", "--step", "-3"][..], "step"),
        (&["--maps", "1", "--radius", "-1"][..], "radius"),
        (
            &["--maps", "1", "--max-iterations", "0"][..],
            "max_iterations",
        ),
        (&["--maps", "1", "--threads", "0"][..], "--threads"),
        (&["--maps", "x"][..], "--maps"),
    ] {
        let args = with(extra);
        let refs: Vec<&str> = args.iter().map(String::as_str).collect();
        assert_bad_input(&refs, needle, &out);
    }
    // An infeasible radius fails on the first map, also before writing.
    assert_bad_input(
        &[
            "bench", "table2", "--maps", "1", "--radius", "12", "--out", &o,
        ],
        "goal",
        &out,
    );
    // Bad output paths fail up front.
    let missing = dir.path().join("no/such/dir/t.json");
    assert_bad_input(
        &["bench", "table2", "--maps", "1", "--out", &s(&missing)],
        "does not exist",
        &missing,
    );
    let log = dir.path().join("t.txt");
    assert_bad_input(
        &["bench", "table2", "--maps", "1", "--ompl-log", &s(&log)],
        ".log",
        &log,
    );
}

// ---------------------------------------------------------------------------------
// An independent parser of OMPL's benchmark log format, following the EBNF of OMPL's
// doc/markdown/benchmark.md ("The benchmark logfile format") rule by rule.

#[derive(Debug, Clone, Copy, PartialEq)]
enum Ty {
    Boolean,
    Integer,
    Real,
}

#[derive(Debug)]
struct Planner {
    name: String,
    common: BTreeMap<String, String>,
    properties: Vec<(String, Ty)>,
    runs: Vec<Vec<Option<f64>>>,
    progress_properties: Vec<(String, Ty)>,
    progress: Vec<Vec<Vec<Option<f64>>>>,
}

#[derive(Debug)]
struct Log {
    version: Option<(String, String)>,
    experiment: String,
    host: String,
    setup: Vec<String>,
    cpuinfo: Option<Vec<String>>,
    seed: u64,
    time_limit: f64,
    memory_limit: f64,
    runs_per_planner: Option<usize>,
    total_time: f64,
    planners: Vec<Planner>,
}

struct Lines<'a> {
    lines: Vec<&'a str>,
    at: usize,
}

impl<'a> Lines<'a> {
    fn peek(&self) -> Option<&'a str> {
        self.lines.get(self.at).copied()
    }
    fn next(&mut self, what: &str) -> Result<&'a str, String> {
        let l = self
            .peek()
            .ok_or_else(|| format!("end of file, expected {what}"))?;
        self.at += 1;
        Ok(l)
    }
    fn err(&self, what: &str) -> String {
        format!("line {}: expected {what}: {:?}", self.at, self.peek())
    }
}

/// `int`: optional sign and digits.
fn int(t: &str) -> Option<i128> {
    let d = t.strip_prefix('-').unwrap_or(t);
    (!d.is_empty() && d.bytes().all(|b| b.is_ascii_digit()))
        .then(|| t.parse().ok())
        .flatten()
}

/// `float`: a decimal number (optional exponent) or inf/nan.
fn float(t: &str) -> Option<f64> {
    let body = t.strip_prefix('-').unwrap_or(t);
    let ok = matches!(body, "inf" | "nan")
        || (!body.is_empty()
            && body.chars().next().is_some_and(|c| c.is_ascii_digit())
            && body
                .chars()
                .all(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '-' | '+')));
    if ok { t.parse().ok() } else { None }
}

/// `<value> <suffix>` with the value a single token.
fn suffixed<'a>(line: &'a str, suffix: &str) -> Option<&'a str> {
    let v = line.strip_suffix(suffix)?.strip_suffix(' ')?;
    (!v.is_empty() && !v.contains(char::is_whitespace)).then_some(v)
}

/// A string without whitespace characters (the grammar's undefined symbols).
fn word(t: &str) -> bool {
    !t.is_empty() && !t.contains(char::is_whitespace)
}

fn multi_line(l: &mut Lines) -> Result<Vec<String>, String> {
    if l.next("<<<|")? != "<<<|" {
        return Err(l.err("<<<|"));
    }
    let mut out = Vec::new();
    loop {
        let line = l.next("|>>>")?;
        if line == "|>>>" {
            break;
        }
        out.push(line.to_string());
    }
    if out.is_empty() {
        return Err("a multi-line string needs at least one string".into());
    }
    Ok(out)
}

fn property(line: &str) -> Result<(String, Ty), String> {
    let (name, ty) = line
        .rsplit_once(' ')
        .ok_or_else(|| format!("property without a type: {line:?}"))?;
    let ty = match ty {
        "BOOLEAN" => Ty::Boolean,
        "INTEGER" => Ty::Integer,
        "REAL" => Ty::Real,
        _ => return Err(format!("bad property type in {line:?}")),
    };
    if name.trim().is_empty() {
        return Err(format!("empty property name: {line:?}"));
    }
    Ok((name.to_string(), ty))
}

fn properties(l: &mut Lines, n: usize) -> Result<Vec<(String, Ty)>, String> {
    let props = (0..n)
        .map(|_| property(l.next("a property")?))
        .collect::<Result<Vec<_>, String>>()?;
    if props.is_empty() {
        return Err("at least one property is required".into());
    }
    Ok(props)
}

/// `data ::= num | "inf" | "nan" | ""`, checked against the declared type.
fn data(t: &str, ty: Ty) -> Result<Option<f64>, String> {
    if t.is_empty() {
        return Ok(None);
    }
    let v = match ty {
        Ty::Boolean => matches!(t, "0" | "1").then(|| if t == "1" { 1.0 } else { 0.0 }),
        Ty::Integer => int(t).map(|i| i as f64),
        Ty::Real => float(t),
    };
    v.map(Some)
        .ok_or_else(|| format!("`{t}` is not a valid {ty:?}"))
}

fn count(l: &mut Lines, suffix: &str) -> Result<usize, String> {
    let line = l.next(suffix)?;
    suffixed(line, suffix)
        .and_then(int)
        .and_then(|i| usize::try_from(i).ok())
        .ok_or_else(|| format!("expected `<int> {suffix}`, got {line:?}"))
}

fn parse_log(text: &str) -> Result<Log, String> {
    if !text.ends_with('\n') {
        return Err("the last line lacks its EOL".into());
    }
    let mut l = Lines {
        lines: text.strip_suffix('\n').unwrap().split('\n').collect(),
        at: 0,
    };
    // [version]
    let mut version = None;
    if let Some(line) = l.peek()
        && let Some((lib, v)) = line.split_once(" version ")
        && word(lib)
        && word(v)
    {
        version = Some((lib.to_string(), v.to_string()));
        l.at += 1;
    }
    let experiment = l
        .next("Experiment")?
        .strip_prefix("Experiment ")
        .filter(|n| word(n))
        .ok_or("bad experiment line")?
        .to_string();
    // [exp_property_count exp_properties]
    if let Some(n) = l.peek().and_then(|x| suffixed(x, "experiment properties")) {
        let n = int(n).ok_or("bad experiment property count")?;
        l.at += 1;
        for _ in 0..n {
            let line = l.next("an experiment property")?;
            let (lhs, num) = line
                .split_once('=')
                .ok_or("experiment property without =")?;
            property(lhs)?;
            float(num).ok_or("experiment property value is not a number")?;
        }
    }
    let host = l
        .next("Running on")?
        .strip_prefix("Running on ")
        .filter(|h| word(h))
        .ok_or("bad hostname line")?
        .to_string();
    l.next("Starting at")?
        .strip_prefix("Starting at ")
        .filter(|d| word(d))
        .ok_or("bad date line")?;
    let setup = multi_line(&mut l)?;
    let cpuinfo = if l.peek() == Some("<<<|") {
        Some(multi_line(&mut l)?)
    } else {
        None
    };
    let seed = suffixed(l.next("seed")?, "is the random seed")
        .and_then(|t| t.parse().ok())
        .ok_or("bad random seed line")?;
    let time_limit = suffixed(l.next("time limit")?, "seconds per run")
        .and_then(float)
        .ok_or("bad time limit line")?;
    let memory_limit = suffixed(l.next("memory limit")?, "MB per run")
        .and_then(float)
        .ok_or("bad memory limit line")?;
    let mut runs_per_planner = None;
    if let Some(n) = l.peek().and_then(|x| suffixed(x, "runs per planner")) {
        runs_per_planner = Some(int(n).ok_or("bad run count")? as usize);
        l.at += 1;
    }
    let total_time = suffixed(l.next("total time")?, "seconds spent to collect the data")
        .and_then(float)
        .ok_or("bad total time line")?;
    // [num_enums enums]
    if let Some(n) = l.peek().and_then(|x| suffixed(x, "enum type")) {
        let n = float(n).ok_or("bad enum count")? as usize;
        l.at += 1;
        for _ in 0..n {
            let e = l.next("an enum")?;
            if e.split('|').count() < 2 {
                return Err(format!("bad enum {e:?}"));
            }
        }
    }
    let n_planners = count(&mut l, "planners")?;
    let mut planners = Vec::new();
    for _ in 0..n_planners {
        let name = l.next("planner name")?.to_string();
        if !word(&name) {
            return Err(format!("bad planner name {name:?}"));
        }
        let n_common = count(&mut l, "common properties")?;
        let mut common = BTreeMap::new();
        for _ in 0..n_common {
            let line = l.next("a common property")?;
            let (k, v) = line
                .split_once(" = ")
                .ok_or_else(|| format!("bad planner property {line:?}"))?;
            if k.is_empty() || !word(v) {
                return Err(format!("bad planner property {line:?}"));
            }
            common.insert(k.to_string(), v.to_string());
        }
        let n_props = count(&mut l, "properties for each run")?;
        let props = properties(&mut l, n_props)?;
        let n_runs = count(&mut l, "runs")?;
        let mut runs = Vec::new();
        for _ in 0..n_runs {
            let line = l.next("a run")?;
            let body = line
                .strip_suffix("; ")
                .ok_or_else(|| format!("run line must end in `; `: {line:?}"))?;
            let fields: Vec<&str> = body.split("; ").collect();
            if fields.len() != props.len() {
                return Err(format!(
                    "run has {} values for {} properties",
                    fields.len(),
                    props.len()
                ));
            }
            runs.push(
                fields
                    .iter()
                    .zip(&props)
                    .map(|(t, (_, ty))| data(t, *ty))
                    .collect::<Result<Vec<_>, String>>()?,
            );
        }
        let mut progress_properties = Vec::new();
        let mut progress = Vec::new();
        if l.peek() != Some(".") {
            let n = count(&mut l, "progress properties for each run")?;
            progress_properties = properties(&mut l, n)?;
            let n_runs = count(&mut l, "runs")?;
            for _ in 0..n_runs {
                let line = l.next("progress of a run")?;
                let body = line
                    .strip_suffix(";")
                    .ok_or_else(|| format!("progress line must end in `;`: {line:?}"))?;
                let mut samples = Vec::new();
                for sample in body.split(';') {
                    let sample = sample
                        .strip_suffix(',')
                        .ok_or_else(|| format!("progress sample must end in `,`: {sample:?}"))?;
                    let vals: Vec<&str> = sample.split(',').collect();
                    if vals.len() != progress_properties.len() {
                        return Err(format!("progress sample {sample:?} has the wrong arity"));
                    }
                    samples.push(
                        vals.iter()
                            .zip(&progress_properties)
                            .map(|(t, (_, ty))| data(t, *ty))
                            .collect::<Result<Vec<_>, String>>()?,
                    );
                }
                progress.push(samples);
            }
        }
        if l.next(".")? != "." {
            return Err(l.err("`.` ending the planner block"));
        }
        planners.push(Planner {
            name,
            common,
            properties: props,
            runs,
            progress_properties,
            progress,
        });
    }
    if l.peek().is_some() {
        return Err(l.err("end of file"));
    }
    Ok(Log {
        version,
        experiment,
        host,
        setup,
        cpuinfo,
        seed,
        time_limit,
        memory_limit,
        runs_per_planner,
        total_time,
        planners,
    })
}

fn column(p: &Planner, name: &str) -> Vec<Option<f64>> {
    let i = p
        .properties
        .iter()
        .position(|(n, _)| n == name)
        .unwrap_or_else(|| panic!("{} lacks property {name}", p.name));
    p.runs.iter().map(|r| r[i]).collect()
}

/// Equal up to JSON's float parsing (serde_json without `float_roundtrip` may be off
/// by an ulp).
fn close(a: Option<f64>, b: Option<f64>) {
    let (a, b) = (a.unwrap(), b.unwrap());
    assert!((a - b).abs() <= 1e-12 * b.abs(), "{a} != {b}");
}

#[test]
fn the_ompl_log_follows_the_format_and_matches_the_json() {
    let dir = tempfile::tempdir().unwrap();
    let (json, log) = (dir.path().join("t.json"), dir.path().join("t.log"));
    // With timings, so that the progress section has its three samples.
    let (code, _, err) = cli(&[
        "bench",
        "table2",
        "--maps",
        "3",
        "--seed",
        "11",
        "--out",
        &s(&json),
        "--ompl-log",
        &s(&log),
    ]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&log).unwrap();
    let parsed = parse_log(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert_eq!(parsed.version.as_ref().unwrap().0, "crrt");
    assert_eq!(parsed.experiment, "crrt_table2");
    assert!(!parsed.host.is_empty());
    assert!(parsed.setup[0].contains("table2"));
    assert!(parsed.cpuinfo.is_some());
    assert_eq!(parsed.seed, 11);
    assert!(parsed.time_limit.is_infinite() && parsed.memory_limit.is_infinite());
    assert_eq!(parsed.runs_per_planner, Some(3));
    assert!(parsed.total_time > 0.0);
    let names: Vec<&str> = parsed.planners.iter().map(|p| p.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "crrt_RRT",
            "crrt_RRTstar",
            "crrt_continuum_RRTstar",
            "crrt_continuum_RRTstar_paper_preset"
        ]
    );
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let runs = v["runs"].as_array().unwrap();
    for (p, alg) in parsed.planners.iter().zip([
        "rrt",
        "rrt-star",
        "continuum-rrt-star",
        "continuum-rrt-star-paper",
    ]) {
        assert_eq!(p.common["range"], "30");
        assert_eq!(p.runs.len(), 3);
        let mine: Vec<&Value> = runs.iter().filter(|r| r["algorithm"] == alg).collect();
        let solved = column(p, "solved");
        let length = column(p, "simplified solution length");
        let iters = column(p, "iterations");
        let seeds = column(p, "map seed");
        for (k, r) in mine.iter().enumerate() {
            let ok = r["success"].as_bool().unwrap();
            assert_eq!(solved[k], Some(if ok { 1.0 } else { 0.0 }));
            assert_eq!(iters[k], r["stats"]["iterations"].as_f64());
            assert_eq!(seeds[k], Some(11.0 + k as f64));
            if ok {
                close(length[k], r["stats"]["path_length_mm"].as_f64());
            } else {
                assert_eq!(length[k], None);
            }
        }
        // Progress: time, iterations, best cost; times increase within a run and the
        // last cost is the returned path's length.
        let names: Vec<&str> = p
            .progress_properties
            .iter()
            .map(|(n, _)| n.as_str())
            .collect();
        assert_eq!(names, ["time", "iterations", "best cost"]);
        assert_eq!(p.progress.len(), 3);
        for (k, samples) in p.progress.iter().enumerate() {
            assert!(samples.len() >= 2, "{samples:?}");
            assert!(samples.windows(2).all(|w| w[0][0] < w[1][0]));
            let last = samples.last().unwrap();
            if mine[k]["success"].as_bool().unwrap() {
                close(last[2], mine[k]["stats"]["path_length_mm"].as_f64());
            }
        }
    }
    // crrt's defaults, then the paper preset.
    let (defaults, paper) = (&parsed.planners[2], &parsed.planners[3]);
    assert_eq!(defaults.common["turn_constraint"], "curvature");
    assert_eq!(defaults.common["node_scan"], "farthest");
    assert_eq!(paper.common["turn_constraint"], "angle");
    assert_eq!(paper.common["node_scan"], "forward");
    assert_eq!(paper.common["uniform_mix"], "0");
    assert_eq!(paper.common["optimize_margin"], "0");
}

#[test]
fn the_log_parser_rejects_what_the_grammar_rejects() {
    let good = "Experiment x\nRunning on h\nStarting at d\n<<<|\ns\n|>>>\n1 is the random seed\n\
                1 seconds per run\n10 MB per run\n1 seconds spent to collect the data\n1 planners\n\
                p\n0 common properties\n1 properties for each run\ntime REAL\n1 runs\n0.5; \n.\n";
    let parsed = parse_log(good).unwrap();
    assert_eq!(parsed.planners[0].runs, vec![vec![Some(0.5)]]);
    for bad in [
        good.replace("0.5; ", "0.5"),             // a run must end in "; "
        good.replace("time REAL", "time TEXT"),   // unknown type
        good.replace("1 planners", "2 planners"), // missing planner
        good.replace("\n.\n", "\n"),              // unterminated block
        good.replace("Running on h", "Running on two words"),
        good.replace("0.5; ", "abc; "),
    ] {
        assert!(parse_log(&bad).is_err(), "accepted:\n{bad}");
    }
}

#[test]
fn bias_sweep_writes_cells_for_every_group_variant_and_turn() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bias.json");
    let (code, stdout, err) = cli(&[
        "bench",
        "bias",
        "--maps",
        "2",
        "--repeats",
        "1",
        "--sigmas",
        "0.25",
        "--turns-deg",
        "60,120",
        "--max-iterations",
        "1500",
        "--no-timings",
        "--out",
        &s(&out),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        stdout.contains("bugtrap") && stdout.contains("maze"),
        "{stdout}"
    );
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let groups: Vec<&str> = v["groups"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["name"].as_str().unwrap())
        .collect();
    assert_eq!(groups, ["random", "maze", "bugtrap"]);
    let variants: Vec<&str> = v["variants"]
        .as_array()
        .unwrap()
        .iter()
        .map(|g| g["name"].as_str().unwrap())
        .collect();
    assert_eq!(variants, ["uniform", "eps=0.25", "eps=0.25 pure"]);
    let cells = v["cells"].as_array().unwrap();
    assert_eq!(cells.len(), 3 * 3 * 2);
    for c in cells {
        for key in [
            "mean_iterations",
            "mean_path_length_mm",
            "success_rate",
            "max_turn_rad",
        ] {
            assert!(c.get(key).is_some(), "{c}");
        }
        let runs = c["runs"].as_u64().unwrap();
        assert_eq!(runs, if c["group"] == "random" { 2 } else { 1 });
        assert!(c["mean_iterations"].as_f64().unwrap() <= 1500.0);
    }
    assert_bad_input(
        &[
            "bench",
            "bias",
            "--turns-deg",
            "200",
            "--out",
            &s(&out.with_extension("x.json")),
        ],
        "max_turn",
        &out.with_extension("x.json"),
    );
    assert_bad_input(
        &[
            "bench",
            "bias",
            "--sigmas",
            "0.2,nan",
            "--out",
            &s(&out.with_extension("y.json")),
        ],
        "--sigmas",
        &out.with_extension("y.json"),
    );
}

#[test]
fn tracking_reports_table3_errors_per_pipeline_identically_for_any_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let run = |threads: &str, out: &Path| {
        cli(&[
            "bench",
            "tracking",
            "--scenes",
            "2",
            "--seed",
            "4",
            "--feed-step",
            "60",
            "--particles",
            "8",
            "--pso-iterations",
            "6",
            "--no-timings",
            "--threads",
            threads,
            "--out",
            &s(out),
        ])
    };
    let (a, b) = (dir.path().join("a.json"), dir.path().join("b.json"));
    let (code, stdout, err) = run("1", &a);
    assert_eq!(code, 0, "{err}");
    assert!(stdout.contains("paper (physical)"), "{stdout}");
    let (code, _, err) = run("2", &b);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&a).unwrap();
    assert!(
        text == std::fs::read_to_string(&b).unwrap(),
        "tracking JSON differs between 1 and 2 threads"
    );
    let v: Value = serde_json::from_str(&text).unwrap();
    let rows = v["rows"].as_array().unwrap();
    let names: Vec<&str> = rows
        .iter()
        .map(|r| r["pipeline"]["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        [
            "angle+bspline",
            "curvature+bspline",
            "curvature+fillet",
            "run defaults",
            "paper preset"
        ]
    );
    assert_eq!(rows[4]["pipeline"]["preset"], "paper");
    assert_eq!(rows[0]["pipeline"]["preset"], "defaults");
    assert_eq!(v["robot_length_mm"], 1260.0);
    assert_eq!(v["paper_robot"]["connector_length"], 33.25);
    assert_eq!(v["paper_track_params"]["warm_start"], false);
    assert_eq!(v["paper_track_params"]["refine"], false);
    assert_eq!(v["paper_track_params"]["repair"], false);
    assert!(v["paper_track_params"]["pso"]["patience"].is_null());
    assert_eq!(v["paper_max_e_tip_pct_range"][0], 1.57);
    assert_eq!(v["paper_max_e_path_pct_range"][1], 3.91);
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 10); // 2 scenes x 5 pipelines
    for r in runs {
        if r["tracked"].as_bool().unwrap() {
            let tip = r["max_e_tip_pct"].as_f64().unwrap();
            let path = r["max_e_path_pct"].as_f64().unwrap();
            assert!(tip >= 0.0 && path >= 0.0 && path.is_finite(), "{r}");
            assert!(r["colliding_steps"].as_u64().unwrap() <= r["steps"].as_u64().unwrap());
        } else {
            assert!(r["failure"].is_string(), "{r}");
        }
    }
    let out = dir.path().join("bad.json");
    assert_bad_input(
        &["bench", "tracking", "--scenes", "0", "--out", &s(&out)],
        "--scenes",
        &out,
    );
    assert_bad_input(
        &["bench", "tracking", "--feed-step", "0", "--out", &s(&out)],
        "feed_step",
        &out,
    );
    assert_bad_input(
        &["bench", "tracking", "--particles", "0", "--out", &s(&out)],
        "particles",
        &out,
    );
}

#[test]
fn bench_safety_counts_the_runs_over_the_time_bound_from_the_runs_times() {
    // With timings on (times vary, the count must agree with them): map seed 14 takes
    // a few seconds (every pass runs and fails), map seed 15 well under one.
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("t.json");
    let fs = s(&f);
    let args = [
        "bench", "safety", "--maps", "2", "--seed", "14", "--out", &fs,
    ];
    let (code, out, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    let report = read(&f);
    let times: Vec<f64> = report["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["time_s"].as_f64().unwrap())
        .collect();
    assert!(times.iter().all(|&t| t > 0.0), "{times:?}");
    let over = times.iter().filter(|&&t| t > 1.0).count();
    assert_eq!(report["runs_over_time_bound"], over, "{times:?}");
    assert!(out.contains(&format!(", {over} over 1 s")), "{out}");
}

#[test]
fn bench_safety_counts_the_tight_maps_where_no_path_keeps_the_margin_at_r_min() {
    // Map seeds 13015 and 13016: a path keeps the 10 mm margin on the first; on the
    // second none keeps 10, 5 or 2.5 mm at R_min, one keeps 1.25 mm (the run's notes
    // say each halving), and its track is safe within the bound.
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("t.json");
    let fs = s(&f);
    let args = [
        "bench",
        "safety",
        "--maps",
        "2",
        "--seed",
        "13015",
        "--no-timings",
        "--out",
        &fs,
    ];
    let (code, out, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    let report = read(&f);
    let runs = report["runs"].as_array().unwrap();
    for r in runs {
        let halved = r["notes"].as_array().unwrap().iter().any(|n| {
            n.as_str()
                .unwrap()
                .contains("no path keeps the 10 mm tracking margin")
        });
        assert_eq!(halved, r["margin_mm"].as_f64().unwrap() < 10.0, "{r}");
    }
    assert_eq!(runs[0]["margin_mm"], 10.0);
    assert_eq!(runs[1]["margin_mm"], 1.25);
    assert_eq!(report["tight"], 1);
    let good = |r: &Value| r["safe"] == true && r["max_e_path_pct"].as_f64().unwrap() <= 2.51;
    assert!(good(&runs[1]), "{}", runs[1]);
    assert_eq!(report["tight_safe_within_bound"], 1);
    assert!(
        out.contains(
            "tight maps (no path keeps the 10 mm margin at R_min): 1, of which safe with max \
             path error <= 2.51 %: 1; other maps: "
        ),
        "{out}"
    );
    assert!(out.contains("margin 1.25 mm"), "{out}");
}

#[test]
fn bench_safety_reports_every_map_and_its_switches_reach_the_report() {
    // Map seeds 2 and 3 (`crrt bench safety --seed 1`'s maps 1 and 2): each run's
    // verdict, message and counts agree with the summary; `--no-open-lattice` and
    // `--turn-radii` reach the report; bad factors are refused before any map runs.
    let dir = tempfile::tempdir().unwrap();
    let (a, b) = (dir.path().join("a.json"), dir.path().join("b.json"));
    let base = [
        "bench",
        "safety",
        "--maps",
        "2",
        "--seed",
        "2",
        "--no-timings",
    ];
    let mut args = base.to_vec();
    let (a_s, b_s) = (s(&a), s(&b));
    args.extend(["--out", &a_s]);
    let (code, out, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("open lattice on"), "{out}");
    let report: Value = serde_json::from_str(&std::fs::read_to_string(&a).unwrap()).unwrap();
    let runs = report["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    let mut safe = 0;
    for (i, r) in runs.iter().enumerate() {
        assert_eq!(r["map_seed"], 2 + i as u64);
        assert_eq!(r["completed"], true, "{r}");
        let is_safe = r["safe"].as_bool().unwrap();
        safe += usize::from(is_safe);
        // A safe run has no message; an unsafe one names its touching steps.
        assert_eq!(r["message"].is_null(), is_safe, "{r}");
        let touching = r["touching_steps"].as_u64().unwrap();
        assert!(touching <= r["colliding_steps"].as_u64().unwrap());
        assert!(r["colliding_steps"].as_u64().unwrap() <= r["steps"].as_u64().unwrap());
        // Safe means no step touches beyond the contact tolerance.
        assert_eq!(touching == 0, is_safe, "{r}");
        assert_eq!(r["time_s"], 0.0);
    }
    assert_eq!(report["safe"], safe);
    assert_eq!(report["turn_infeasible"], 0);
    let within = report["safe_within_bound"].as_f64().unwrap();
    assert_eq!(
        report["safe_within_bound_pct"].as_f64(),
        Some(within * 50.0)
    );
    assert_eq!(report["safety"]["open_lattice"], true);
    assert_eq!(
        report["safety"]["turn_radii"],
        serde_json::json!([1.0, 2.0, 1.5, 3.0, 2.25, 2.5])
    );
    assert_eq!(
        report["safety"]["start_headings"],
        serde_json::json!([0.3, -0.3])
    );
    assert_eq!(report["safety"]["start_heading_turn"], 1.5);
    assert!(
        out.contains(
            "other start headings turned by 0.3, -0.3 rad at 1.5 x R_min, around \
             contacts off, long ramp 500 mm, low tip weight off, curve shaping on"
        ),
        "{out}"
    );
    assert_eq!(report["safety"]["around_contacts"], false);
    assert!(report["safety"]["low_tip_weight"].is_null());
    assert_eq!(report["safety"]["long_ramp"], 500.0);
    assert_eq!(report["safety"]["shape"], true);
    assert_eq!(report["safety"]["later_passes_max_touching"], 0.4);
    assert!(
        out.contains("later passes where the best track touches at <= 40 % of its steps"),
        "{out}"
    );
    let mut args = base.to_vec();
    args.extend([
        "--no-open-lattice",
        "--turn-radii",
        "1,2",
        "--no-start-headings",
        "--around-contacts",
        "--low-tip-weight",
        "--no-long-ramp",
        "--no-shape",
        "--later-passes-max-touching",
        "1",
    ]);
    args.extend(["--out", &b_s]);
    let (code, out, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("open lattice off") && out.contains("radii 1, 2 x"),
        "{out}"
    );
    let report: Value = serde_json::from_str(&std::fs::read_to_string(&b).unwrap()).unwrap();
    assert_eq!(report["safety"]["open_lattice"], false);
    assert_eq!(
        report["safety"]["turn_radii"],
        serde_json::json!([1.0, 2.0])
    );
    assert_eq!(report["safety"]["start_headings"], serde_json::json!([]));
    assert!(
        out.contains(
            "other start headings off, around contacts on, long ramp off, low tip weight \
             lambda = 0.2, curve shaping off"
        ),
        "{out}"
    );
    assert_eq!(report["safety"]["around_contacts"], true);
    assert_eq!(report["safety"]["low_tip_weight"], 0.2);
    assert!(report["safety"]["long_ramp"].is_null());
    assert_eq!(report["safety"]["shape"], false);
    assert_eq!(report["safety"]["later_passes_max_touching"], 1.0);
    assert!(out.contains("touches at <= 100 % of its steps"), "{out}");
    let c = dir.path().join("c.json");
    let mut args = base.to_vec();
    let c_s = s(&c);
    args.extend(["--turn-radii", "0.5", "--out", &c_s]);
    assert_bad_input(&args, "turn_radii", &c);
    let mut args = base.to_vec();
    args.extend(["--start-headings", "0.1,4", "--out", &c_s]);
    assert_bad_input(&args, "start_headings", &c);
    let mut args = base.to_vec();
    args.extend(["--later-passes-max-touching", "1.5", "--out", &c_s]);
    assert_bad_input(&args, "later_passes_max_touching", &c);
}

#[test]
fn bench_safety_puts_a_wider_body_as_close_to_the_corners_as_it_fits() {
    // A 15 mm body cannot sit at (990, 990), 10 mm from two walls: the bench starts it
    // at (30, 30) and ends it at (985, 985), r from the walls, instead of refusing.
    // The --save-maps folder does not exist yet: the bench makes it (and its parent).
    let dir = tempfile::tempdir().unwrap();
    let (out_json, maps) = (dir.path().join("r15.json"), dir.path().join("saved/maps"));
    let (o, m) = (s(&out_json), s(&maps));
    let args = [
        "bench",
        "safety",
        "--maps",
        "1",
        "--seed",
        "2",
        "--radius",
        "15",
        "--no-timings",
        "--save-maps",
        &m,
        "--out",
        &o,
    ];
    let (code, _, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    let report: Value = serde_json::from_str(&std::fs::read_to_string(&out_json).unwrap()).unwrap();
    assert_eq!(report["runs"][0]["completed"], true, "{report}");
    let sidecar: Value =
        serde_json::from_str(&std::fs::read_to_string(maps.join("map-2.json")).unwrap()).unwrap();
    assert_eq!(sidecar["start"], serde_json::json!([30.0, 30.0]));
    assert_eq!(sidecar["goal"], serde_json::json!([985.0, 985.0]));
    assert_eq!(sidecar["radius"], 15.0);
}

/// `crrt bench safety --maps 1 --seed SEED --no-timings` with `bench_args`, saving its
/// map in `dir`: the bench's report (its JSON, with its stdout under `stdout`) and the
/// saved map's path.
fn bench_one(dir: &Path, seed: &str, bench_args: &[&str]) -> (Value, String) {
    let (out_json, maps) = (dir.join("bench.json"), dir.join("maps"));
    let (o, m) = (s(&out_json), s(&maps));
    let mut args = vec![
        "bench",
        "safety",
        "--maps",
        "1",
        "--seed",
        seed,
        "--no-timings",
    ];
    args.extend(bench_args);
    args.extend(["--save-maps", &m, "--out", &o]);
    let (code, out, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    let mut report = read(&out_json);
    report["stdout"] = Value::String(out);
    (report, s(&maps.join(format!("map-{seed}.pgm"))))
}

fn read(p: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
}

/// [`bench_one`], then `crrt run` on the saved map with `run_args`: the bench's report
/// and the run's smooth.json and track.json, after checking that the bench's run has
/// the run's summary, step for step.
fn bench_then_run(seed: &str, bench_args: &[&str], run_args: &[&str]) -> [Value; 3] {
    let dir = tempfile::tempdir().unwrap();
    let (report, map) = bench_one(dir.path(), seed, bench_args);
    let bench = &report["runs"][0];
    assert_eq!(bench["completed"], true, "{bench}");
    let run_dir = dir.path().join("run");
    let r = s(&run_dir);
    let mut args = vec!["run", "--map", &map, "--no-timings"];
    args.extend(run_args);
    args.extend(["--allow-contact", "--out-dir", &r]);
    let (code, out, err) = cli(&args);
    assert_eq!(code, 0, "{err}");
    // The bench records the run's notes, those `crrt run` prints.
    let printed: Vec<&str> = out
        .lines()
        .filter_map(|l| l.strip_prefix("note: "))
        .collect();
    assert!(!printed.is_empty(), "{out}");
    assert_eq!(bench["notes"], serde_json::json!(printed), "{out}");
    let (smooth, track) = (
        read(&run_dir.join("smooth.json")),
        read(&run_dir.join("track.json")),
    );
    let summary = &track["summary"];
    for key in [
        "safe",
        "colliding_steps",
        "steps",
        "max_e_path_pct",
        "max_e_tip_pct",
        "max_penetration_mm",
    ] {
        assert_eq!(bench[key], summary[key], "{key}");
    }
    [report, smooth, track]
}

#[test]
fn bench_safety_run_seed_offset_runs_the_maps_as_crrt_run_with_that_seed() {
    // Map seed 3 with run seeds 3 + 5: the bench's run is `crrt run --seed 8` on the
    // saved map, step for step.
    let [report, _, _] = bench_then_run("3", &["--run-seed-offset", "5"], &["--seed", "8"]);
    assert!(
        report["stdout"]
            .as_str()
            .unwrap()
            .contains("from seed 3 (run seeds: map seed + 5)"),
        "{report}"
    );
    assert_eq!(report["run_seed_offset"], 5);
    assert_eq!(report["runs"][0]["map_seed"], 3);
}

#[test]
fn a_run_whose_rounds_touch_along_most_of_the_curve_says_it_gave_up_and_exits_1() {
    // Map seed 2515: the best track of the rounds at the turning radii touches at more
    // than 40 % of its steps (58 %), and every round's screen too, so `crrt run` keeps
    // it (as the quick effort does), says so and exits 1; the bench's run is the same.
    // `--effort exhaustive` does not give up (and finds no safe track either).
    let dir = tempfile::tempdir().unwrap();
    let (report, map) = bench_one(dir.path(), "2515", &[]);
    let bench = &report["runs"][0];
    let (touching, steps) = (
        bench["colliding_steps"].as_u64().unwrap(),
        bench["steps"].as_u64().unwrap(),
    );
    assert!(10 * touching > 4 * steps, "{bench}");
    let mut tracks = Vec::new();
    for effort in ["full", "quick", "exhaustive"] {
        let out = dir.path().join(effort);
        let o = s(&out);
        let args = [
            "run",
            "--map",
            &map,
            "--seed",
            "2515",
            "--no-timings",
            "--effort",
            effort,
            "--out-dir",
            &o,
        ];
        let (code, out_text, err) = cli(&args);
        assert_eq!(code, 1, "{err}");
        assert!(err.contains("error: unsafe"), "{err}");
        let said = format!("{out_text}{err}");
        let note = format!(
            "touches at {touching} of its {steps} steps, and every round's at more than 40 % \
             of them; the later passes"
        );
        assert_eq!(said.contains(&note), effort == "full", "{said}");
        // Each effort says what it did with the later passes, by name.
        let passes = "the later passes (start headings, longer ramp, curve shaping)";
        let said_of_them = match effort {
            "full" => format!("{passes} were not tried, as none made such a track safe"),
            "quick" => format!("{passes} were not tried; the full effort"),
            _ => "no later pass (start headings, longer ramp, curve shaping, where they \
                  apply) made a track safe within the path-error bound"
                .to_string(),
        };
        assert!(said.contains(&said_of_them), "{effort}: {said}");
        let track = read(&out.join("track.json"));
        assert_eq!(track["summary"]["safe"], false);
        if effort != "exhaustive" {
            assert_eq!(
                track["summary"]["colliding_steps"],
                bench["colliding_steps"]
            );
        }
        tracks.push(track);
    }
    assert_eq!(tracks[0], tracks[1]);
}

#[test]
fn bench_safety_counts_maps_without_a_path_the_robot_can_turn_along_apart() {
    // Map seed 1216 admits a path for the 10 mm body but the planner finds none with
    // turns of R_min: the run fails, is marked turn-infeasible, and the share of safe
    // runs is taken over the other maps (none here), as `crrt run` on it says.
    let dir = tempfile::tempdir().unwrap();
    let (report, map) = bench_one(dir.path(), "1216", &[]);
    let run = &report["runs"][0];
    assert_eq!(run["completed"], false, "{run}");
    assert_eq!(run["turn_infeasible"], true, "{run}");
    assert_eq!(report["turn_infeasible"], 1);
    assert!(report["safe_within_bound_pct"].is_null());
    let failure = run["failure"].as_str().unwrap();
    assert!(
        failure.contains("no path with turns of radius"),
        "{failure}"
    );
    let r = s(&dir.path().join("run"));
    let (code, _, err) = cli(&["run", "--map", &map, "--radius", "10", "--out-dir", &r]);
    assert_ne!(code, 0);
    assert!(err.contains(failure), "{err}");
}

#[test]
fn bench_safety_with_the_paper_preset_runs_the_papers_pipeline_as_crrt_run_does() {
    // `--preset paper` sets every stage (the angle test, the m = 17 B-spline, the
    // paper's robot) and no margin, as in `crrt run --preset paper`: on map seed 4 (the
    // start 10 mm from two walls) both stop at the same smoothing failure.
    let dir = tempfile::tempdir().unwrap();
    let (report, map) = bench_one(dir.path(), "4", &["--preset", "paper"]);
    let out = report["stdout"].as_str().unwrap();
    assert!(
        out.contains("preset paper, strategy Ramped, margin 0 mm"),
        "{out}"
    );
    assert_eq!(report["preset"], "paper");
    assert_eq!(report["safety"]["margin"], 0.0);
    let paper_length = report["robot"]["sections"].as_f64().unwrap()
        * (report["robot"]["arc_length"].as_f64().unwrap()
            + report["robot"]["connector_length"].as_f64().unwrap());
    assert!((paper_length - 1333.0).abs() < 1e-9, "{}", report["robot"]);
    let bench = &report["runs"][0];
    assert_eq!(bench["completed"], false, "{bench}");
    let failure = bench["failure"].as_str().unwrap();
    assert!(failure.contains("no collision-free B-spline"), "{failure}");
    let r = s(&dir.path().join("run"));
    let (code, _, err) = cli(&[
        "run",
        "--map",
        &map,
        "--seed",
        "4",
        "--preset",
        "paper",
        "--no-timings",
        "--out-dir",
        &r,
    ]);
    assert_ne!(code, 0);
    assert!(err.contains(failure), "{err}\nbench: {failure}");
}

/// [`bench_then_run`] on map seed 4 with the robot options `robot` for both, the
/// bench's printed header holding `header`.
fn robot_on_map_4(robot: &[&str], header: &str) -> [Value; 3] {
    let mut run = vec!["--seed", "4"];
    run.extend(robot);
    let out = bench_then_run("4", robot, &run);
    let stdout = out[0]["stdout"].as_str().unwrap();
    assert!(stdout.contains(header), "{stdout}");
    out
}

#[test]
fn bench_safety_runs_another_robot_as_crrt_run_does_with_its_turning_radius() {
    // Map seed 4 with a 3-section robot of 200 mm arcs (R_min = 200 / (2π/3) = 95.5
    // mm): the report records the robot, and the bench's run is `crrt run` with the
    // same robot options on the saved map, its curve bent up to the robot's curvature
    // limit (not the default robot's), step for step.
    let [report, smooth, track] = robot_on_map_4(
        &["--sections", "3", "--arc-length", "200"],
        "robot 3 sections of 200 mm (R_min 95.5 mm)",
    );
    assert_eq!(report["robot"]["sections"], 3);
    assert_eq!(report["robot"]["arc_length"], 200.0);
    assert_eq!(report["robot"]["body_radius"], 10.0);
    let limit = 2.0 * std::f64::consts::PI / 3.0 / 200.0;
    assert!(
        (smooth["curvature_limit"].as_f64().unwrap() - limit).abs() < 1e-12,
        "{}",
        smooth["curvature_limit"]
    );
    assert_eq!(track["robot"]["sections"], 3);
    // The rest of the robot options reach the bench's robot as they reach `crrt run`'s:
    // a stiffer robot (θmax 1.6 rad, so R_min = 300 / 1.6 = 187.5 mm) with 10 mm
    // connectors, step for step the same run.
    let [report, smooth, track] = robot_on_map_4(
        &["--max-bend", "1.6", "--connector-length", "10"],
        "robot 4 sections of 300 mm (R_min 187.5 mm), strategy",
    );
    assert_eq!(report["preset"], "defaults");
    assert_eq!(report["robot"]["max_bend"], 1.6);
    assert_eq!(report["robot"]["connector_length"], 10.0);
    assert!((smooth["curvature_limit"].as_f64().unwrap() - 1.6 / 300.0).abs() < 1e-12);
    assert_eq!(track["robot"]["max_bend"], 1.6);
    // A robot that cannot be built is refused before any map runs, naming the option.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bad.json");
    let o = s(&out);
    for (flag, value, needle) in [
        ("--sections", "0", "sections"),
        ("--arc-length", "-5", "arc_length"),
        ("--arc-length", "nan", "arc_length"),
        ("--max-bend", "4", "max_bend"),
        ("--connector-length", "-1", "connector_length"),
    ] {
        let args = ["bench", "safety", "--maps", "1", flag, value, "--out", &o];
        assert_bad_input(&args, needle, &out);
    }
}
