#!/usr/bin/env python3
"""Mutation check of the code that runs on many MPI ranks only
(docs/validation.md, "Mutation testing"): B15's criterion, the same bits on
one and on many ranks, applied to each mutant.

cargo-mutants runs `cargo test`, and B15 needs `mpirun` and the `mpi`
feature; the unit tests run on one rank, where the many-rank code returns
at once. This applies cargo-mutants' own mutants (`cargo mutants -f FILE
--package cpm --list --json`, filtered) to a clone of the tree one at a
time, builds `cpm` with `--features mpi` (the release profile at opt-level
1, incremental, to keep a rebuild short: the bits are the same on any
rank count at any optimisation, which is what is compared), runs each
case on the ranks given and compares every output file with the unmutated
binary's one-rank run (made first): `summary.json` without its wall-clock,
rate, thread, rank and profile fields, `report.md` without its wall-time
line, every other file byte for byte. The first case that differs, fails
or runs over its time catches the mutant. A mutant that does not build is
unviable. The file is restored after each mutant.

Usage: mutants_on_ranks.py TREE MUTANTS OUT [--ranks 3 2] [--only REGEX]

  TREE     a clone of the repository (its own target directory)
  MUTANTS  the JSON list above
  OUT      lines "caught|missed|unviable<TAB>seconds<TAB>mutant<TAB>how", appended
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from mutants_before_after import mutated  # noqa: E402

# The cases: the 2D bar (elastic: the halo, prescribed velocities), the B9
# plate shortened (fracture under the tip rule, traction loads) and the B5
# ring while its cracks form and open (fracture, zones, fragments).
CASES = [
    ("bar", ["examples/bar-wave.toml", "--set", "time.end=10e-6"]),
    ("b9", ["examples/b9-branching.toml", "--set", "time.end=40e-6"]),
    ("b5", ["examples/b5-ring-1e5.toml", "--set", "time.end=8e-8"]),
]

ENV = dict(
    os.environ,
    CARGO_PROFILE_RELEASE_OPT_LEVEL="1",
    CARGO_PROFILE_RELEASE_INCREMENTAL="true",
    CARGO_PROFILE_RELEASE_DEBUG="0",
    OMPI_ALLOW_RUN_AS_ROOT="1",
    OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1",
    OMPI_MCA_rmaps_base_oversubscribe="1",
    OMPI_MCA_btl_vader_single_copy_mechanism="none",
)


def build(tree):
    p = subprocess.run(
        ["cargo", "build", "--release", "--features", "mpi", "-p", "cpm-cli"],
        cwd=tree,
        capture_output=True,
        text=True,
        env=ENV,
    )
    return p.returncode == 0


def run(tree, ranks, args, out, timeout):
    """Runs `cpm run ARGS --out OUT --threads 1` on `ranks` ranks (0: no mpirun)."""
    shutil.rmtree(out, ignore_errors=True)
    exe = os.path.join(tree, "target", "release", "cpm")
    cmd = ([] if ranks == 0 else ["mpirun", "-n", str(ranks)]) + [exe, "run"] + args
    cmd += ["--out", out, "--threads", "1"]
    try:
        p = subprocess.run(cmd, cwd=tree, capture_output=True, text=True, env=ENV, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timed out"
    return None if p.returncode == 0 else f"exit {p.returncode}: {(p.stdout + p.stderr)[-300:]}"


def summary(path):
    v = json.load(open(path))
    for k in ["wall_seconds", "particle_steps_per_second", "threads", "ranks", "profile"]:
        v.pop(k, None)
    return v


def differences(a, b):
    na = sorted(f for f in os.listdir(a) if f != "checkpoint.bin")
    nb = sorted(f for f in os.listdir(b) if f != "checkpoint.bin")
    if na != nb:
        return [f"file lists {na} {nb}"]
    out = []
    for f in na:
        x, y = os.path.join(a, f), os.path.join(b, f)
        if f == "summary.json":
            same = summary(x) == summary(y)
        elif f == "report.md":
            keep = lambda p: [l for l in open(p).read().splitlines() if "wall time" not in l]  # noqa: E731
            same = keep(x) == keep(y)
        else:
            same = open(x, "rb").read() == open(y, "rb").read()
        if not same:
            out.append(f)
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("tree")
    ap.add_argument("mutants")
    ap.add_argument("out")
    ap.add_argument("--ranks", type=int, nargs="+", default=[3, 2])
    ap.add_argument("--only")
    a = ap.parse_args()
    tree = os.path.abspath(a.tree)
    work = os.path.join(tree, "target", "mutants-on-ranks")
    mutants = json.load(open(a.mutants))
    if a.only:
        mutants = [m for m in mutants if re.search(a.only, m["name"])]
    if not build(tree):
        sys.exit("the unmutated tree does not build")
    base = {}
    for name, args in CASES:
        t = time.time()
        d = os.path.join(work, "base", name)
        err = run(tree, 0, args, d, 600)
        if err:
            sys.exit(f"the unmutated {name} run failed: {err}")
        base[name] = (d, 10 * (time.time() - t) + 60)
        print(f"baseline {name}: {time.time() - t:.1f} s", flush=True)
    for m in mutants:
        path = os.path.join(tree, m["file"])
        original = open(path).read()
        t = time.time()
        try:
            open(path, "w").write(mutated(original, m["span"], m["replacement"]))
            if not build(tree):
                verdict, how = "unviable", ""
            else:
                verdict, how = "missed", ""
                for name, args in CASES:
                    for r in a.ranks:
                        d = os.path.join(work, "mutant", f"{name}-{r}")
                        err = run(tree, r, args, d, base[name][1])
                        diff = None if err else differences(base[name][0], d)
                        if err or diff:
                            verdict, how = "caught", f"{name} on {r} ranks: {err or diff}"
                            break
                    if verdict == "caught":
                        break
        finally:
            open(path, "w").write(original)
        line = f"{verdict}\t{time.time() - t:.0f}\t{m['name']}\t{how}"
        print(line, flush=True)
        with open(a.out, "a") as f:
            f.write(line.replace("\n", " ") + "\n")


if __name__ == "__main__":
    main()
