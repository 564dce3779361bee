#!/usr/bin/env python3
"""Run the breaking wave's entrained-air test over several realizations.

    python3 tools/realizations.py 4.9e-4 5.0e-4 5.1e-4 [--jobs 2] [--out DIR]
        [--set 'two_phase.reacting_hold = 7'] [--env NAME=VALUE]

A realization is `cases/breaking_wave.toml` with another `solver.dt_max`
(the scene's is 5.0e-4 s): the same physics with a different rounding
history, so a different chaotic flow after the wave breaks (README,
"Entrained air"; docs/entrained-air.md). For each value this copies the
scene into `DIR/dt_<value>/cases/`, sets `dt_max` there, and runs the
ignored test `the_plunging_jet_entrains_air_that_then_rises` of
`tests/breaking_wave.rs` from that folder on one thread (13-16 minutes
each; `--jobs` of them at once, one per core). The test's output goes to
`DIR/dt_<value>/test.log`; a table of the verdicts is printed at the end
and written to `DIR/summary.md`.

`--set 'TABLE.KEY = VALUE'` sets a key in every copy (replacing the scene's
own value where it has one; a table that the scene lacks is appended), for
trying a setting across realizations (`--set 'particles.spacing = 0.0015'`
runs them on a finer lattice);
`--env NAME=VALUE` sets an environment variable of the runs.

Exit code 0 when every run passed the test, 1 otherwise, 2 on bad
arguments or a failed build.
"""
import argparse
import json
import os
import re
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENE = os.path.join(ROOT, "cases", "breaking_wave.toml")
TEST = "the_plunging_jet_entrains_air_that_then_rises"


def fail(message):
    print(f"realizations: {message}", file=sys.stderr)
    sys.exit(2)


def test_binary():
    """Builds the breaking_wave test in release and returns its path."""
    build = subprocess.run(
        ["cargo", "test", "--release", "--test", "breaking_wave", "--no-run",
         "--message-format=json"],
        cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if build.returncode != 0:
        sys.stderr.write(build.stderr)
        fail("cargo could not build tests/breaking_wave.rs")
    for line in build.stdout.splitlines():
        try:
            message = json.loads(line)
        except json.JSONDecodeError:
            continue
        target = message.get("target", {})
        if (message.get("reason") == "compiler-artifact"
                and target.get("name") == "breaking_wave"
                and message.get("executable")):
            return message["executable"]
    fail("cargo built no breaking_wave test executable")


def scene_text(dt_max, settings):
    """The scene with `dt_max` under [solver] and each `TABLE.KEY = VALUE`."""
    text = open(SCENE).read()
    settings = [("solver", "dt_max", repr(dt_max))] + settings
    for table, key, value in settings:
        header = re.search(rf"^\[{re.escape(table)}\]\s*$", text, re.M)
        if header:
            # The table's own lines: up to the next table header.
            body = re.split(r"^\[", text[header.end():], maxsplit=1, flags=re.M)[0]
            line = re.search(rf"^{re.escape(key)}\s*=.*$", body, re.M)
            if line:
                # The scene's own value is replaced, not doubled (a key twice
                # is an error in TOML).
                start, end = header.end() + line.start(), header.end() + line.end()
                text = f"{text[:start]}{key} = {value}{text[end:]}"
                continue
            at = header.end()
            text = f"{text[:at]}\n{key} = {value}{text[at:]}"
        else:
            text = f"{text.rstrip()}\n\n[{table}]\n{key} = {value}\n"
    return text


def parse(log):
    """The test's printed figures, or None where it did not get that far."""
    result = {"passed": "test result: ok. 1 passed" in log}
    count = re.search(r"reacting gas: ([\d.]+) particles on average over .*?, "
                      r"([\d.]+) over .*?; (\d+) particles entrained into (\d+)", log)
    if count:
        result["shoaling"], result["entrained"] = float(count[1]), float(count[2])
        result["air"], result["water"] = int(count[3]), int(count[4])
    rise = re.search(r"over its water: ([-+\d.]+) mm, then ([-+\d.]+) mm", log)
    if rise:
        result["early"], result["late"] = float(rise[1]), float(rise[2])
    seed = re.search(r"over the seed's window, .*? s: ([-+\d.]+) mm, then ([-+\d.]+) mm", log)
    if seed:
        result["seed_from"], result["seed_to"] = float(seed[1]), float(seed[2])
    stop = re.search(r"the run: (.*)", log)
    if stop:
        result["stopped"] = stop[1].strip()
    return result


def run_one(binary, out, dt_max, settings, env):
    folder = os.path.join(out, f"dt_{dt_max:g}")
    os.makedirs(os.path.join(folder, "cases"), exist_ok=True)
    with open(os.path.join(folder, "cases", "breaking_wave.toml"), "w") as f:
        f.write(scene_text(dt_max, settings))
    log_path = os.path.join(folder, "test.log")
    run_env = {**os.environ, "RAYON_NUM_THREADS": "1", **env}
    with open(log_path, "w") as log:
        subprocess.run([binary, "--ignored", TEST, "--exact", "--nocapture"],
                       cwd=folder, stdout=log, stderr=subprocess.STDOUT, env=run_env)
    print(f"realizations: dt_max {dt_max:g} s done ({log_path})", file=sys.stderr)
    return dt_max, parse(open(log_path).read())


def table(rows):
    lines = ["| dt_max [s] | reacting, shoaling / entrained | air in water | "
             "air over its water, 2.08-2.10 / 2.14-2.16 s (the seed's window) [mm] | "
             "gain [mm] | first / last 50 ms (the test's) [mm] | gain [mm] | test |",
             "|---|---|---|---|---|---|---|---|"]
    for dt_max, r in rows:
        count = (f"{r['shoaling']:.2f} / {r['entrained']:.2f}"
                 if "shoaling" in r else "–")
        air = f"{r['air']} in {r['water']}" if "air" in r else "–"
        if "seed_from" in r:
            seed = f"{r['seed_from']:+.2f} / {r['seed_to']:+.2f}"
            seed_gain = f"{r['seed_to'] - r['seed_from']:+.2f}"
        else:
            seed, seed_gain = "–", "–"
        if "early" in r:
            rise = f"{r['early']:+.2f} / {r['late']:+.2f}"
            gain = f"{r['late'] - r['early']:+.2f}"
        else:
            rise, gain = "–", "–"
        verdict = "passes" if r["passed"] else r.get("stopped", "fails")
        lines.append(f"| {dt_max:g} | {count} | {air} | {seed} | {seed_gain} | {rise} | "
                     f"{gain} | {verdict} |")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dt_max", nargs="+", type=float, help="dt_max values [s]")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--out", default=os.path.join(ROOT, "out", "realizations"))
    parser.add_argument("--set", action="append", default=[], metavar="'TABLE.KEY = VALUE'")
    parser.add_argument("--env", action="append", default=[], metavar="NAME=VALUE")
    args = parser.parse_args()
    if any(not (0.0 < v < 1.0) for v in args.dt_max):
        fail("every dt_max must be a time step in seconds, between 0 and 1")
    if len(set(args.dt_max)) != len(args.dt_max):
        fail("a dt_max is given twice")
    if args.jobs < 1:
        fail("--jobs must be at least 1")
    settings = []
    for s in args.set:
        m = re.fullmatch(r"\s*([A-Za-z_]+)\.([A-Za-z_0-9]+)\s*=\s*(.+?)\s*", s)
        if not m:
            fail(f"--set {s!r}: expected 'TABLE.KEY = VALUE'")
        settings.append((m[1], m[2], m[3]))
    env = {}
    for e in args.env:
        name, sep, value = e.partition("=")
        if not sep or not name:
            fail(f"--env {e!r}: expected NAME=VALUE")
        env[name] = value
    scene_text(args.dt_max[0], settings)  # refuse a bad --set before any build
    binary = test_binary()
    os.makedirs(args.out, exist_ok=True)
    with ThreadPoolExecutor(max_workers=args.jobs) as pool:
        rows = list(pool.map(lambda v: run_one(binary, args.out, v, settings, env),
                             args.dt_max))
    summary = table(rows)
    with open(os.path.join(args.out, "summary.md"), "w") as f:
        f.write(summary + "\n")
    print(summary)
    sys.exit(0 if all(r["passed"] for _, r in rows) else 1)


if __name__ == "__main__":
    main()
