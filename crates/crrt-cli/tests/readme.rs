//! The README's example commands run as documented: every `crrt …` line of its `bash`
//! blocks is run, in the README's order, by the debug binary in one scratch folder
//! (holding a link to `maps/`), and must exit with the code its comment states
//! (`# … exit 1 …`; no such comment: 0) and leave the files it names (`--out`, `--png`,
//! `--gif`, `--csv`, `--path-yaml`, `--plot`, `--out-dir`).
//!
//! The normal suite runs the fast part (`plan`, `smooth`, `track`, `gen-map`, a few
//! seconds); `CRRT_README=1` runs every line, `crrt run` and `crrt bench` too (many
//! minutes).
//!
//! Two names in the examples stand for the user's own files; the scratch folder
//! provides them: `my.yaml` (a ROS YAML of `maps/lab.png` at 1 mm per cell) and
//! `curv.json` (a plan made with `--turn-constraint curvature`, as its comment asks).

use std::path::{Path, PathBuf};
use std::process::Command;

const CRRT: &str = env!("CARGO_BIN_EXE_crrt");

/// One example: its arguments (after `crrt`), the exit code the README states and the
/// line itself (for messages).
struct Example {
    args: Vec<String>,
    exit: i32,
    line: String,
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// Every `crrt …` line of the README's ```bash blocks, in order.
fn examples(readme: &str) -> Vec<Example> {
    let mut out = Vec::new();
    let mut in_bash = false;
    for line in readme.lines() {
        let t = line.trim();
        if t.starts_with("```") {
            in_bash = t == "```bash";
            continue;
        }
        if !in_bash || !t.starts_with("crrt ") && t != "crrt" {
            continue;
        }
        let (command, comment) = t.split_once('#').unwrap_or((t, ""));
        let args: Vec<String> = command
            .split_whitespace()
            .skip(1)
            .map(String::from)
            .collect();
        out.push(Example {
            args,
            exit: stated_exit(comment),
            line: t.to_string(),
        });
    }
    out
}

/// The exit code a comment states (`exit N`), else 0.
fn stated_exit(comment: &str) -> i32 {
    comment
        .split("exit ")
        .nth(1)
        .and_then(|rest| {
            let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
            digits.parse().ok()
        })
        .unwrap_or(0)
}

/// The files an example says it writes (relative to the folder it runs in).
fn named_outputs(e: &Example) -> Vec<PathBuf> {
    let value = |flag: &str| {
        let i = e.args.iter().position(|a| a == flag)?;
        e.args.get(i + 1).map(PathBuf::from)
    };
    let command = e.args.first().map(String::as_str).unwrap_or_default();
    if command == "run" {
        let dir = value("--out-dir").unwrap_or_else(|| PathBuf::from("out"));
        let mut files = ["plan.json", "smooth.json", "track.json"]
            .map(|f| dir.join(f))
            .to_vec();
        if e.args.iter().any(|a| a == "--gif") {
            files.push(dir.join("track.gif"));
        }
        return files;
    }
    let mut files: Vec<PathBuf> = ["--png", "--gif", "--csv", "--path-yaml", "--plot"]
        .iter()
        .filter_map(|f| value(f))
        .collect();
    match value("--out") {
        Some(out) => files.push(out),
        // The default output of plan, smooth and track.
        None if ["plan", "smooth", "track"].contains(&command) => {
            files.push(PathBuf::from(format!("{command}.json")));
        }
        None => {}
    }
    files
}

/// The scratch folder: a link (or copy) of `maps/` and the stand-ins for the user's
/// files.
fn scratch() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("crrt-readme-examples");
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let maps = root().join("maps");
    #[cfg(unix)]
    std::os::unix::fs::symlink(std::fs::canonicalize(&maps).unwrap(), d.join("maps")).unwrap();
    #[cfg(not(unix))]
    copy_dir(&maps, &d.join("maps"));
    std::fs::write(
        d.join("my.yaml"),
        "image: maps/lab.png\nresolution: 0.001\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n\
         occupied_thresh: 0.65\nfree_thresh: 0.196\n",
    )
    .unwrap();
    let made = crrt_in(
        &d,
        &[
            "plan",
            "--map",
            "maps/lab.png",
            "--turn-constraint",
            "curvature",
            "--out",
            "curv.json",
        ],
    );
    assert_eq!(made.0, 0, "making curv.json: {}", made.1);
    d
}

#[cfg(not(unix))]
fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &to.join(e.file_name()));
        } else {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

/// Runs `crrt args…` in `cwd`; (exit code, stderr).
fn crrt_in<S: AsRef<std::ffi::OsStr>>(cwd: &Path, args: &[S]) -> (i32, String) {
    let out = Command::new(CRRT)
        .args(args)
        .current_dir(cwd)
        .output()
        .expect("run crrt");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Whether `CRRT_README=1` asks for every example.
fn all_examples() -> bool {
    std::env::var("CRRT_README").is_ok_and(|v| v == "1")
}

#[test]
fn readme_examples_run_as_documented() {
    let readme = std::fs::read_to_string(root().join("README.md")).expect("README.md");
    let all = examples(&readme);
    // The README documents every subcommand with examples.
    for c in ["plan", "smooth", "track", "run", "gen-map", "bench"] {
        assert!(
            all.iter().any(|e| e.args.first().is_some_and(|a| a == c)),
            "no `crrt {c}` example found"
        );
    }
    let fast = ["plan", "smooth", "track", "gen-map"];
    let chosen: Vec<&Example> = all
        .iter()
        .filter(|e| all_examples() || e.args.first().is_some_and(|c| fast.contains(&c.as_str())))
        .collect();
    let dir = scratch();
    let mut failures = Vec::new();
    for e in &chosen {
        let (code, err) = crrt_in(&dir, &e.args);
        if code != e.exit {
            failures.push(format!(
                "`{}`: exit {code}, the README says {}: {err}",
                e.line, e.exit
            ));
            continue;
        }
        for f in named_outputs(e) {
            if !dir.join(&f).is_file() {
                failures.push(format!("`{}`: did not write {}", e.line, f.display()));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_example_parser_reads_commands_and_stated_exit_codes() {
    let text = "intro\n```bash\ncrrt plan --map m.png --png p.png   # picture\n\
                crrt track --smooth s.json   # exit 1 here: see below\n\
                cargo run -- run\n```\n```python\ncrrt run\n```\n```bash\ncrrt run --out-dir d \
                --gif  # (exit 1: not safe)\n```\n";
    let e = examples(text);
    assert_eq!(e.len(), 3);
    assert_eq!(e[0].args, ["plan", "--map", "m.png", "--png", "p.png"]);
    assert_eq!((e[0].exit, e[1].exit, e[2].exit), (0, 1, 1));
    assert_eq!(
        named_outputs(&e[0]),
        [PathBuf::from("p.png"), PathBuf::from("plan.json")]
    );
    assert_eq!(named_outputs(&e[1]), [PathBuf::from("track.json")]);
    assert_eq!(
        named_outputs(&e[2]),
        [
            "d/plan.json",
            "d/smooth.json",
            "d/track.json",
            "d/track.gif"
        ]
        .map(PathBuf::from)
    );
}
