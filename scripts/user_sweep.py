#!/usr/bin/env python3
"""Random runs as a user would make them, checked for what must never happen.

Each case draws a map (`crrt gen-map`: 600-1500 x 600-1000 cells of 0.5-2 mm, 5-50
obstacles or the default count, a body radius of 2-25 mm, start and goal r + 2 to 60 mm
from two corners or near the middle of two sides), then runs `crrt run` on it with that
radius (or a little less) and one of seven robots (2 x 400 to 6 x 150 mm). A case is
bad when a command panics, exits with anything but 0, 1 or 2, or exits 0 with an unsafe
track. Prints one line per case and a tally; exits 1 if any case was bad.

    cargo build --release --bin crrt
    python3 scripts/user_sweep.py --cases 60 --seed 1 --out /tmp/sweep

Standard library only. Cases whose runs are good keep only their map (the outputs of
bad ones stay for a look).
"""

import argparse
import json
import os
import random
import shutil
import subprocess
import sys


def case(rng: random.Random, binary: str, out: str, seed: int, i: int) -> dict:
    w, h = rng.choice([600, 800, 1000, 1500]), rng.choice([600, 800, 1000])
    res = rng.choice([1.0, 1.0, 2.0, 0.5])
    r = rng.choice([3, 5, 8, 10, 15, 20, 25])
    sections, arc = rng.choice([(4, 300), (4, 300), (3, 300), (6, 150), (5, 200), (2, 400), (4, 200)])
    wmm, hmm = w * res, h * res
    off = rng.choice([r + 2, r + 10, 30, 60])
    start, goal = (off, off), (wmm - off, hmm - off)
    if rng.random() < 0.3:
        start, goal = (off, hmm / 2), (wmm - off, hmm / 2 + rng.uniform(-100, 100))
    obstacles = rng.choice([None, 5, 15, 30, 50])
    d = os.path.join(out, f"case-{seed}-{i}")
    os.makedirs(d, exist_ok=True)
    gen = ["gen-map", "--seed", str(seed * 1000 + i), "--width", str(w), "--height", str(h),
           "--resolution", str(res), "--radius", str(r), "--start", f"{start[0]},{start[1]}",
           "--goal", f"{goal[0]},{goal[1]}", "--out", os.path.join(d, "map.png")]
    if obstacles is not None:
        gen += ["--obstacles", str(obstacles)]
    g = subprocess.run([binary] + gen, capture_output=True, text=True, timeout=600)
    c = {"case": i, "gen": gen, "gen_exit": g.returncode}
    if g.returncode != 0:
        # A layout the generator cannot make solvable (exit 1) or refuses (2): a clear
        # error is the right answer.
        c["bad"] = "panick" in g.stderr or g.returncode not in (1, 2)
        c["message"] = g.stderr.strip().splitlines()[-1:]
        return c
    run = ["run", "--map", os.path.join(d, "map.png"), "--radius", str(rng.choice([r, r, max(1, r - 3)])),
           "--sections", str(sections), "--arc-length", str(arc), "--seed", str(i),
           "--out-dir", os.path.join(d, "out")]
    try:
        p = subprocess.run([binary] + run, capture_output=True, text=True, timeout=600)
        code, err, said = p.returncode, p.stderr, p.stdout
    except subprocess.TimeoutExpired:
        code, err, said = "timeout", "", ""
    c.update(run=run, exit=code)
    track = os.path.join(d, "out", "track.json")
    safe = json.load(open(track))["summary"].get("safe") if os.path.exists(track) else None
    c["safe"] = safe
    c["bad"] = "panick" in err or code not in (0, 1, 2) or (code == 0 and safe is False)
    errors = [line for line in err.splitlines() if line.startswith("error")]
    c["message"] = errors[-1:]
    if code == 1:
        # What the run noted on its way (fallbacks, passes, a tight endpoint).
        c["notes"] = [line for line in said.splitlines() if line.startswith("note:")]
    if not c["bad"]:
        shutil.rmtree(os.path.join(d, "out"), ignore_errors=True)
    return c


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--binary", default="target/release/crrt")
    ap.add_argument("--cases", type=int, default=60)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default="sweep-out")
    a = ap.parse_args()
    rng = random.Random(a.seed)
    os.makedirs(a.out, exist_ok=True)
    bad = exits = 0
    for i in range(a.cases):
        c = case(rng, a.binary, a.out, a.seed, i)
        bad += bool(c["bad"])
        exits += c.get("exit") == 1
        print(json.dumps(c), flush=True)
    print(f"{a.cases} cases, {exits} exit 1 (no path or an unsafe track, said so), {bad} bad", file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
