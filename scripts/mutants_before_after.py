#!/usr/bin/env python3
"""Mutation scores before and after new unit tests, from one build per
mutant (docs/validation.md, "Mutation testing").

cargo-mutants builds and tests every mutant once per run, so a score
before and after new tests costs two runs. This applies cargo-mutants' own
mutants (`cargo mutants -f FILE --package cpm --list --json > MUTANTS`:
file, span and replacement) to a clone of the tree one at a time, builds
the lib's unit-test binary once (`cargo test -p cpm --lib --no-run`,
debug), and runs it with the module's test filter twice: skipping the
named new tests (before) and with them (after). A mutant that does not
build is unviable; a test run over 120 s counts as caught. The file is
restored after each mutant.

Usage: mutants_before_after.py TREE MUTANTS FILTER OUT [--new TEST ...]
       [--stream K --streams N] [--only REGEX]

  TREE     a clone of the repository (its own target directory)
  MUTANTS  the JSON list above
  FILTER   the libtest filter of the module's tests, e.g. crack::cohesive
           (several, separated by spaces: the tests matching any)
  OUT      lines "before<TAB>after<TAB>seconds<TAB>mutant name", appended
  --new    the names of the tests added (skipped for the score before;
           without them the tests run once and both columns are theirs)
  --stream K --streams N   take every N-th mutant from the K-th (two
           clones, two streams, on two cores)
  --only   a regular expression on the mutant names
"""
import argparse
import json
import os
import re
import subprocess
import time


def built_test_binary(tree):
    """The path of the lib's unit-test binary, or None when it does not build."""
    p = subprocess.run(
        ["cargo", "test", "-p", "cpm", "--lib", "--no-run", "--message-format=json"],
        cwd=tree,
        capture_output=True,
        text=True,
        env=dict(os.environ, CARGO_BUILD_JOBS="1"),
    )
    if p.returncode != 0:
        return None
    exe = None
    for line in p.stdout.splitlines():
        try:
            j = json.loads(line)
        except json.JSONDecodeError:
            continue
        if j.get("reason") == "compiler-artifact" and j.get("executable") and j["target"]["name"] == "cpm":
            exe = j["executable"]
    return exe


def outcome(exe, filt, skips):
    """'caught' when the filtered tests fail (or time out), else 'missed'."""
    args = ["timeout", "120", exe, *filt.split(), "--test-threads", "1"]
    for s in skips:
        args += ["--skip", s]
    p = subprocess.run(args, capture_output=True, text=True)
    return "caught" if p.returncode != 0 else "missed"


def mutated(text, span, replacement):
    """`text` with the span (1-based lines and columns, end exclusive) replaced."""
    lines = text.split("\n")
    s, e = span["start"], span["end"]
    head = "\n".join(lines[: s["line"] - 1]) + ("\n" if s["line"] > 1 else "") + lines[s["line"] - 1][: s["column"] - 1]
    tail = lines[e["line"] - 1][e["column"] - 1 :] + ("\n" if e["line"] < len(lines) else "") + "\n".join(lines[e["line"] :])
    return head + replacement + tail


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("tree")
    ap.add_argument("mutants")
    ap.add_argument("filter")
    ap.add_argument("out")
    ap.add_argument("--new", nargs="*", default=[])
    ap.add_argument("--stream", type=int, default=0)
    ap.add_argument("--streams", type=int, default=1)
    ap.add_argument("--only", default="")
    a = ap.parse_args()
    mutants = [m for m in json.load(open(a.mutants)) if re.search(a.only, m["name"])]
    with open(a.out, "a") as out:
        for i, m in enumerate(mutants):
            if i % a.streams != a.stream:
                continue
            path = os.path.join(a.tree, m["file"])
            original = open(path).read()
            start = time.time()
            try:
                open(path, "w").write(mutated(original, m["span"], m["replacement"]))
                exe = built_test_binary(a.tree)
                if exe is None:
                    before = after = "unviable"
                else:
                    after = outcome(exe, a.filter, [])
                    before = outcome(exe, a.filter, a.new) if a.new else after
            finally:
                open(path, "w").write(original)
            out.write(f"{before}\t{after}\t{time.time() - start:.0f}s\t{m['name']}\n")
            out.flush()


if __name__ == "__main__":
    main()
