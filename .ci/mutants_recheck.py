#!/usr/bin/env python3
"""Re-test the mutants a `cargo mutants` run missed against the working tree as it is now.

Usage: python3 .ci/mutants_recheck.py MUTANTS_OUT [CARGO_TEST_ARGS...]
  MUTANTS_OUT  the run's output folder (the one holding missed.txt and diff/)
  default test arguments: --profile mutants --lib --test oracle -- verdict

Each missed mutant's diff is patched into the tree (patch finds it when lines have moved), the
tests run, and the patch is reverted; it prints CAUGHT or survives for each. Run it after adding
the tests a run's survivors call for, to show which they kill. It edits files in place: run it on
a tree nothing else is editing.
"""
import glob
import os
import subprocess
import sys

out = sys.argv[1]
test_args = sys.argv[2:] or ["--profile", "mutants", "--lib", "--test", "oracle", "--", "verdict"]
missed = [l.strip() for l in open(os.path.join(out, "missed.txt")) if l.strip()]
files = glob.glob(os.path.join(out, "diff", "*.diff"))
for m in missed:
    path, line, col, desc = m.split(":", 3)
    desc = desc.strip()
    stem = path.replace("/", "__") + f"_line_{line}_col_{col}"
    found = [
        f
        for f in files
        if (os.path.basename(f) == stem + ".diff" or os.path.basename(f).startswith(stem + "_"))
        and open(f).read().split("\n")[1][4:] == desc
    ]
    if len(found) != 1:
        print((m, "no unique diff"), flush=True)
        continue
    patch = ["patch", "--no-backup-if-mismatch", "-s", "-F", "3", path, found[0]]
    if subprocess.run(patch, capture_output=True).returncode != 0:
        subprocess.run(["git", "checkout", path])
        print((m, "does not apply"), flush=True)
        continue
    tested = subprocess.run(["cargo", "test", *test_args], capture_output=True)
    subprocess.run(["patch", "--no-backup-if-mismatch", "-s", "-R", "-F", "3", path, found[0]])
    print((m, "CAUGHT" if tested.returncode != 0 else "survives"), flush=True)
