//! Export of crrt's benchmark runs in OMPL's benchmark log format, the text `.log`
//! read by `ompl_benchmark_statistics.py` (which builds the SQLite database Planner
//! Arena shows).
//!
//! The grammar (OMPL's `doc/markdown/benchmark.md`, "The benchmark logfile format"):
//!
//! ```text
//! logfile       ::= preamble planners_data
//! preamble      ::= [version] experiment [exp_property_count exp_properties] hostname
//!                   date setup [cpuinfo] random_seed time_limit memory_limit [num_runs]
//!                   total_time [num_enums enums] num_planners
//! version       ::= library_name " version " version_number EOL
//! experiment    ::= "Experiment " experiment_name EOL
//! hostname      ::= "Running on " host EOL
//! date          ::= "Starting at " date_string EOL
//! setup, cpuinfo::= "<<<|" EOL strings "|>>>" EOL
//! random_seed   ::= int " is the random seed" EOL
//! time_limit    ::= float " seconds per run" EOL
//! memory_limit  ::= float " MB per run" EOL
//! num_runs      ::= int " runs per planner" EOL
//! total_time    ::= float " seconds spent to collect the data" EOL
//! num_planners  ::= int " planners" EOL
//! planner_data  ::= planner_name EOL int " common properties" EOL planner_properties
//!                   int " properties for each run" EOL run_properties
//!                   int " runs" EOL run_measurements
//!                   [int " progress properties for each run" EOL progress_properties
//!                    int " runs" EOL progress_measurements] "." EOL
//! planner_property ::= property_name " = " property_value EOL
//! property      ::= property_name " " ("BOOLEAN" | "INTEGER" | "REAL") EOL
//! run_measurement ::= (data "; ")+ EOL          data ::= num | "inf" | "nan" | ""
//! progress_measurement ::= (data "," )+ ";" ... EOL   (one line per run)
//! ```
//!
//! What crrt writes: no experiment properties and no enums (both optional, and the
//! parser shipped with OMPL 1.x does not read experiment properties); the set-up and
//! the CPU as the two multi-line strings; no time or memory limit (`inf`: crrt's
//! planners stop after an iteration budget, not a clock). Per run: `time`, `solved`,
//! `approximate solution` (always 0), the raw tree path as `solution length`, the
//! returned (node-optimised for continuum-RRT\*) path as `simplified solution length`
//! / `segments`, node optimisation as `simplification time`, tree nodes as
//! `graph states`, plus crrt's `iterations`, `search time`, `solution max turn` and
//! `map seed`. Progress: `time`, `iterations`, `best cost` at the start, at the first
//! solution and after node optimisation (one sample at time 0 with `--no-timings`, so
//! that the (run, time) keys stay unique).

use std::fmt::Write as _;
use std::time::{SystemTime, UNIX_EPOCH};

use super::table2::{Table2Cmd, Table2Report};
use crrt_core::planner::Algorithm;

/// A property's declared type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum PropType {
    /// 0 or 1.
    Boolean,
    /// An integer.
    Integer,
    /// A float (`inf`, `nan` allowed).
    Real,
}

impl PropType {
    fn name(self) -> &'static str {
        match self {
            PropType::Boolean => "BOOLEAN",
            PropType::Integer => "INTEGER",
            PropType::Real => "REAL",
        }
    }
}

/// One measured value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Value {
    /// A boolean, written 0 or 1.
    Bool(bool),
    /// An integer.
    Int(u64),
    /// A float (`inf` / `nan` for non-finite values).
    Real(f64),
    /// No data (written as the empty string).
    Missing,
}

impl std::fmt::Display for Value {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Value::Bool(b) => write!(f, "{}", u8::from(b)),
            Value::Int(i) => write!(f, "{i}"),
            Value::Real(x) => write!(f, "{}", real(x)),
            Value::Missing => Ok(()),
        }
    }
}

/// A float as the log writes it: Rust's shortest round-trip decimal, `inf`, `-inf`, `nan`.
fn real(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf".into() } else { "-inf".into() }
    } else {
        format!("{x}")
    }
}

/// One planner's block.
#[derive(Debug, Clone)]
pub(crate) struct PlannerData {
    /// Name (no whitespace; becomes a planner configuration in the database).
    pub name: String,
    /// Settings `name = value` (values without whitespace).
    pub common: Vec<(String, String)>,
    /// Declared per-run properties.
    pub properties: Vec<(&'static str, PropType)>,
    /// One row of values per run, in the order of `properties`.
    pub runs: Vec<Vec<Value>>,
    /// Declared progress properties (empty: no progress section).
    pub progress_properties: Vec<(&'static str, PropType)>,
    /// Per run, the progress samples, each in the order of `progress_properties`.
    pub progress: Vec<Vec<Vec<Value>>>,
}

/// A whole log file.
#[derive(Debug, Clone)]
pub(crate) struct BenchmarkLog {
    /// Experiment name (no whitespace).
    pub experiment: String,
    /// Host name (no whitespace).
    pub hostname: String,
    /// Start date, ISO 8601.
    pub date: String,
    /// Set-up description lines.
    pub setup: Vec<String>,
    /// CPU description lines.
    pub cpuinfo: Vec<String>,
    /// Random seed.
    pub seed: u64,
    /// Seconds per run (`inf`: none).
    pub time_limit: f64,
    /// MB per run (`inf`: none).
    pub memory_limit: f64,
    /// Runs per planner.
    pub runs_per_planner: usize,
    /// Seconds spent to collect the data.
    pub total_time: f64,
    /// Planner blocks.
    pub planners: Vec<PlannerData>,
}

/// Replaces whitespace (and an empty string) so a token stays one token.
fn token(s: &str) -> String {
    let t: String = s
        .chars()
        .map(|c| if c.is_whitespace() { '_' } else { c })
        .collect();
    if t.is_empty() { "UNKNOWN".into() } else { t }
}

/// A multi-line string's lines must not end it early.
fn safe_line(s: &str) -> String {
    let s = s.replace(['\n', '\r'], " ");
    if s.starts_with("|>>>") || s.starts_with("<<<|") {
        format!(" {s}")
    } else {
        s
    }
}

impl BenchmarkLog {
    /// The log text.
    pub fn render(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "crrt version {}", env!("CARGO_PKG_VERSION"));
        let _ = writeln!(s, "Experiment {}", token(&self.experiment));
        let _ = writeln!(s, "Running on {}", token(&self.hostname));
        let _ = writeln!(s, "Starting at {}", token(&self.date));
        for block in [&self.setup, &self.cpuinfo] {
            s.push_str("<<<|\n");
            for line in block {
                let _ = writeln!(s, "{}", safe_line(line));
            }
            s.push_str("|>>>\n");
        }
        let _ = writeln!(s, "{} is the random seed", self.seed);
        let _ = writeln!(s, "{} seconds per run", real(self.time_limit));
        let _ = writeln!(s, "{} MB per run", real(self.memory_limit));
        let _ = writeln!(s, "{} runs per planner", self.runs_per_planner);
        let _ = writeln!(
            s,
            "{} seconds spent to collect the data",
            real(self.total_time)
        );
        let _ = writeln!(s, "{} planners", self.planners.len());
        for p in &self.planners {
            let _ = writeln!(s, "{}", token(&p.name));
            let _ = writeln!(s, "{} common properties", p.common.len());
            for (k, v) in &p.common {
                let _ = writeln!(s, "{} = {}", safe_line(k), token(v));
            }
            let _ = writeln!(s, "{} properties for each run", p.properties.len());
            for (name, ty) in &p.properties {
                let _ = writeln!(s, "{name} {}", ty.name());
            }
            let _ = writeln!(s, "{} runs", p.runs.len());
            for run in &p.runs {
                for v in run {
                    let _ = write!(s, "{v}; ");
                }
                s.push('\n');
            }
            if !p.progress_properties.is_empty() {
                let _ = writeln!(
                    s,
                    "{} progress properties for each run",
                    p.progress_properties.len()
                );
                for (name, ty) in &p.progress_properties {
                    let _ = writeln!(s, "{name} {}", ty.name());
                }
                let _ = writeln!(s, "{} runs", p.progress.len());
                for run in &p.progress {
                    for sample in run {
                        for v in sample {
                            let _ = write!(s, "{v},");
                        }
                        s.push(';');
                    }
                    s.push('\n');
                }
            }
            s.push_str(".\n");
        }
        s
    }
}

const RUN_PROPERTIES: [(&str, PropType); 12] = [
    ("time", PropType::Real),
    ("solved", PropType::Boolean),
    ("approximate solution", PropType::Boolean),
    ("solution length", PropType::Real),
    ("simplified solution length", PropType::Real),
    ("simplified solution segments", PropType::Integer),
    ("simplification time", PropType::Real),
    ("graph states", PropType::Integer),
    ("iterations", PropType::Integer),
    ("search time", PropType::Real),
    ("solution max turn", PropType::Real),
    ("map seed", PropType::Integer),
];

const PROGRESS_PROPERTIES: [(&str, PropType); 3] = [
    ("time", PropType::Real),
    ("iterations", PropType::Integer),
    ("best cost", PropType::Real),
];

/// The log of a `crrt bench table2` run.
pub(crate) fn table2_log(c: &Table2Cmd, r: &Table2Report, started: &str) -> String {
    let s = &r.setup;
    let setup = vec![
        format!(
            "crrt bench table2: {} seeded random {}x{} maps at 1 mm (map i from seed {}+i), start ({}, {}), goal ({}, {})",
            s.maps,
            s.map_size[0],
            s.map_size[1],
            s.seed,
            s.start[0],
            s.start[1],
            s.goal[0],
            s.goal[1]
        ),
        format!(
            "step (range) {} mm, body radius {} mm, max iterations {}, stop at the first solution",
            s.step, s.radius, s.max_iterations
        ),
        "run j of every planner is on map j; lengths in mm, times in s, turns in rad".into(),
        format!("rayon threads: {}", r.threads),
    ];
    let mut planners = Vec::new();
    for v in super::table2::variants(c) {
        let p = v.params;
        let alg = p.algorithm;
        let mut common = vec![
            ("range".to_string(), real(p.step)),
            ("goal_bias".to_string(), real(p.goal_bias)),
            ("body_radius".to_string(), real(p.radius)),
            ("max_iterations".to_string(), p.max_iterations.to_string()),
            ("goal_tolerance".to_string(), real(p.goal_tolerance())),
            ("optimize".to_string(), u8::from(p.optimize()).to_string()),
        ];
        if alg != Algorithm::Rrt {
            common.push(("rewire_radius".into(), real(p.rewire_radius())));
        }
        if let Some(t) = p.turn_test() {
            let d = (crrt_core::geom::v2(s.goal[0], s.goal[1])
                - crrt_core::geom::v2(s.start[0], s.start[1]))
            .norm();
            common.push(("bias_sigma".into(), real(p.bias_sigma.unwrap_or(0.25 * d))));
            common.push(("uniform_mix".into(), real(p.uniform_mix)));
            common.push(("adaptive_mix".into(), u8::from(p.adaptive_mix).to_string()));
            common.push(("max_turn".into(), real(t.max_turn)));
            common.push(("turn_constraint".into(), t.kind.name().to_string()));
            common.push(("optimize_margin".into(), real(p.optimize_margin)));
            common.push((
                "node_scan".into(),
                if p.node_scan.is_farthest() {
                    "farthest"
                } else {
                    "forward"
                }
                .into(),
            ));
        }
        common.sort();
        let mine: Vec<_> = r.runs.iter().filter(|x| x.algorithm == v.name).collect();
        let timed = r.total_time_s > 0.0;
        let runs = mine
            .iter()
            .map(|x| {
                let st = &x.stats;
                let ok = x.success;
                let when = |v: Value| if ok { v } else { Value::Missing };
                vec![
                    Value::Real(st.time_s),
                    Value::Bool(ok),
                    Value::Bool(false),
                    when(Value::Real(st.raw_path_length_mm)),
                    when(Value::Real(st.path_length_mm)),
                    when(Value::Int(st.path_nodes.saturating_sub(1) as u64)),
                    Value::Real(st.optimize_time_s),
                    Value::Int(st.tree_nodes as u64),
                    Value::Int(st.iterations as u64),
                    Value::Real(st.search_time_s),
                    when(Value::Real(st.max_turn_rad)),
                    Value::Int(x.map_seed),
                ]
            })
            .collect();
        let progress = mine
            .iter()
            .map(|x| {
                let st = &x.stats;
                let it = Value::Int(st.iterations as u64);
                let cost = |v: f64| Value::Real(if x.success { v } else { f64::INFINITY });
                if !timed {
                    return vec![vec![Value::Real(0.0), it, cost(st.path_length_mm)]];
                }
                let mut samples = vec![
                    vec![Value::Real(0.0), Value::Int(0), Value::Real(f64::INFINITY)],
                    vec![
                        Value::Real(st.search_time_s),
                        it,
                        cost(st.raw_path_length_mm),
                    ],
                ];
                if st.time_s > st.search_time_s {
                    samples.push(vec![Value::Real(st.time_s), it, cost(st.path_length_mm)]);
                }
                samples
            })
            .collect();
        planners.push(PlannerData {
            name: v.log_name.into(),
            common,
            properties: RUN_PROPERTIES.to_vec(),
            runs,
            progress_properties: PROGRESS_PROPERTIES.to_vec(),
            progress,
        });
    }
    BenchmarkLog {
        experiment: "crrt_table2".into(),
        hostname: hostname(),
        date: started.into(),
        setup,
        cpuinfo: cpuinfo(),
        seed: c.common.seed,
        time_limit: f64::INFINITY,
        memory_limit: f64::INFINITY,
        runs_per_planner: c.maps,
        total_time: r.total_time_s,
        planners,
    }
    .render()
}

/// The machine's host name (Linux), else `UNKNOWN`.
fn hostname() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| std::fs::read_to_string("/etc/hostname"))
        .map(|s| token(s.trim()))
        .unwrap_or_else(|_| "UNKNOWN".into())
}

/// CPU model and core count (Linux `/proc/cpuinfo`), best effort.
fn cpuinfo() -> Vec<String> {
    let model = std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into());
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    vec![
        format!("CPU: {model}"),
        format!("available parallelism: {cores}"),
        format!("OS: {} {}", std::env::consts::OS, std::env::consts::ARCH),
    ]
}

/// The current UTC time as `YYYY-MM-DDTHH:MM:SS` (like boost's `to_iso_extended_string`).
pub(crate) fn now_iso8601() -> String {
    let secs = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    iso8601(secs)
}

/// `secs` after the Unix epoch as an ISO 8601 UTC date-time (civil-from-days).
fn iso8601(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates() {
        assert_eq!(iso8601(0), "1970-01-01T00:00:00");
        assert_eq!(iso8601(951_782_400), "2000-02-29T00:00:00");
        assert_eq!(iso8601(1_700_000_000), "2023-11-14T22:13:20");
    }

    #[test]
    fn values_and_tokens() {
        assert_eq!(Value::Real(f64::INFINITY).to_string(), "inf");
        assert_eq!(Value::Real(f64::NAN).to_string(), "nan");
        assert_eq!(Value::Real(0.5).to_string(), "0.5");
        assert_eq!(Value::Bool(true).to_string(), "1");
        assert_eq!(Value::Missing.to_string(), "");
        assert_eq!(token("a b\tc"), "a_b_c");
        assert_eq!(safe_line("|>>> x"), " |>>> x");
    }
}
