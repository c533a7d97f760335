#!/usr/bin/env python3
"""Runs owmr's test suites, checks each against what it declares, and prints
one closing line "N passed, N failed" (", N skipped" when there are skips).

Usage: run_suites.py [--manifest FILE] [--logs DIR] [--all] SUITE...

Each SUITE is a make target ``suite-SUITE`` (defined by a layer's .mk file).
Its output is streamed and kept in LOGS/SUITE.log. tests/suites.toml says what
each suite must report (docs/testing.md):

- ``unity``: the Unity programs it runs. Each one's output follows a line
  ``--- LABEL`` printed by the make rule; LABEL with every path shortened to
  its file name is the program's key. Each must print exactly one summary
  ("N Tests N Failures N Ignored").
- ``pytest``: the JUnit XML reports its pytest runs write to LOGS/NAME.xml
  (``--junitxml``, the Makefile's PYTEST_REPORT). Reports left from an earlier
  run are deleted first, so a run that wrote none cannot pass.
- ``min_tests``: fewer tests than this fails the suite.
- ``skip``: the skips it may report, each a test pattern, a reason pattern
  (fnmatch) and why. Any other skip, or ignored Unity test, is a failure.

A suite also fails when it exits non-zero without a failing test. With --all
(``make test``), every suite of the manifest must be among SUITE..., and every
test marked ``bus`` that pytest collects must have run in some suite.
Everything the suites ran is also written to LOGS/junit.xml.
"""

import argparse
import fnmatch
import os
import re
import subprocess
import sys
import tomllib
import xml.etree.ElementTree as ET

HERE = os.path.dirname(os.path.abspath(__file__))
UNITY_SUMMARY_RE = re.compile(r"^(\d+) Tests (\d+) Failures (\d+) Ignored\s*$")
UNITY_CASE_RE = re.compile(r"^(?P<file>[^:\s]+):(?P<line>\d+):(?P<name>\w+):(?P<result>PASS|FAIL|IGNORE)(?::\s?(?P<msg>.*))?$")
LABEL_RE = re.compile(r"^--- (.+?)\s*$")


class Case:
    """One test's outcome: kind is passed, failed or skipped."""

    def __init__(self, suite, name, kind, message=""):
        self.suite, self.name, self.kind, self.message = suite, name, kind, message


def label_key(label):
    """A section label with every path shortened to its file name."""
    return " ".join(os.path.basename(t) if "/" in t else t for t in label.split())


def unity_sections(output):
    """Splits a suite's output at '--- LABEL' lines: [(key or None, [lines])]."""
    sections = [(None, [])]
    for line in output.splitlines():
        m = LABEL_RE.match(line)
        if m:
            sections.append((label_key(m.group(1)), []))
        else:
            sections[-1][1].append(line)
    return sections


def parse_unity(output):
    """Returns ({key: (tests, failures, ignored)}, [Case], [problem]) from a suite's output.

    A key seen twice, a section with more than one summary, or a summary before
    any label is a problem."""
    programs, cases, problems = {}, [], []
    for key, lines in unity_sections(output):
        summaries = [m for m in map(UNITY_SUMMARY_RE.match, lines) if m]
        if not summaries:
            continue
        if key is None:
            problems.append("a Unity summary before any '--- LABEL' line")
            continue
        if len(summaries) > 1:
            problems.append(f"{key}: {len(summaries)} Unity summaries in one section")
        if key in programs:
            problems.append(f"{key}: ran twice")
        tests, failures, ignored = (int(x) for x in summaries[-1].groups())
        programs[key] = (tests, failures, ignored)
        named = []
        for m in filter(None, map(UNITY_CASE_RE.match, lines)):
            kind = {"PASS": "passed", "FAIL": "failed", "IGNORE": "skipped"}[m.group("result")]
            named.append(Case(key, f"{key}::{m.group('name')}", kind, m.group("msg") or ""))
        # Unity prints a line per test on the host; where it does not, the
        # summary's counts stand for the unnamed tests.
        for kind, n in (("failed", failures), ("skipped", ignored), ("passed", tests - failures - ignored)):
            have = sum(1 for c in named if c.kind == kind)
            named += [Case(key, f"{key}::#{i}", kind, "") for i in range(have, n)]
        cases += named
    return programs, cases, problems


def parse_junit(path):
    """Returns [Case] from a pytest JUnit XML report."""
    cases = []
    root = ET.parse(path).getroot()
    for tc in root.iter("testcase"):
        name = f"{tc.get('classname', '')}::{tc.get('name', '')}"
        kind, message = "passed", ""
        for child in tc:
            if child.tag in ("failure", "error"):
                kind, message = "failed", child.get("message", "")
                break
            if child.tag == "skipped":
                kind, message = "skipped", child.get("message", "")
        cases.append(Case(os.path.basename(path), name, kind, message))
    return cases


def junit_name(nodeid):
    """A pytest node id as its JUnit classname::name (pytest's own mangling)."""
    parts = nodeid.split("::")
    parts[0] = parts[0].replace("/", ".")
    if parts[0].endswith(".py"):
        parts[0] = parts[0][:-3]
    return ".".join(parts[:-1]) + "::" + parts[-1]


def expected_skip(spec, case):
    """The manifest's skip entry that allows this case, or None."""
    for entry in spec.get("skip", []):
        if fnmatch.fnmatchcase(case.name, entry["test"]) and fnmatch.fnmatchcase(case.message, entry["reason"]):
            return entry
    return None


def check(name, spec, status, unity, unity_cases, unity_problems, reports):
    """Judges one suite. Returns (cases, problems)."""
    problems = list(unity_problems)
    for key in spec.get("unity", []):
        if key not in unity:
            problems.append(f"{key}: printed no Unity summary")
    for key in unity:
        if key not in spec.get("unity", []):
            problems.append(f"{key}: a Unity program tests/suites.toml does not list")
    cases = list(unity_cases)
    for report, path in reports:
        if not os.path.exists(path):
            problems.append(f"{report}: wrote no report ({path})")
            continue
        try:
            cases += parse_junit(path)
        except ET.ParseError as e:
            problems.append(f"{report}: unreadable report {path}: {e}")
    for case in cases:
        if case.kind == "skipped" and expected_skip(spec, case) is None:
            problems.append(f"unexpected skip: {case.name}: {case.message}")
    minimum = spec.get("min_tests", 1)
    if len(cases) < max(minimum, 1):
        problems.append(f"ran {len(cases)} tests, expects at least {minimum}")
    failed = sum(1 for c in cases if c.kind == "failed")
    if status != 0 and failed == 0:
        problems.append(f"exited {status} without a failing test")
    return cases, problems


def run_suite(name, spec, log_dir):
    reports = [(r, os.path.join(log_dir, f"{r}.xml")) for r in spec.get("pytest", [])]
    for _, path in reports:
        if os.path.exists(path):
            os.remove(path)
    cmd = [os.environ.get("MAKE", "make"), "--no-print-directory", f"suite-{name}", f"TEST_LOGS={log_dir}"]
    print(f"==> suite {name}", flush=True)
    chunks = []
    with open(os.path.join(log_dir, f"{name}.log"), "w") as log:
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, bufsize=1)
        for line in proc.stdout:
            sys.stdout.write(line)
            log.write(line)
            chunks.append(line)
        status = proc.wait()
    unity, unity_cases, unity_problems = parse_unity("".join(chunks))
    return check(name, spec, status, unity, unity_cases, unity_problems, reports)


def collected_bus_tests():
    """Node ids of every test marked `bus` (pytest --collect-only)."""
    r = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-m", "bus"],
                       capture_output=True, text=True)
    ids = [line.strip() for line in r.stdout.splitlines() if "::" in line and not line.startswith(" ")]
    if r.returncode not in (0, 5) or not ids:
        return None, r.stdout[-2000:] + r.stderr[-2000:]
    return ids, ""


def write_junit(path, results):
    """Every suite's cases as one JUnit XML file."""
    root = ET.Element("testsuites")
    for name, cases, problems in results:
        ts = ET.SubElement(root, "testsuite", name=name, tests=str(len(cases) + len(problems)),
                           failures=str(sum(c.kind == "failed" for c in cases) + len(problems)),
                           skipped=str(sum(c.kind == "skipped" for c in cases)))
        for c in cases:
            tc = ET.SubElement(ts, "testcase", classname=name, name=c.name)
            if c.kind == "failed":
                ET.SubElement(tc, "failure", message=c.message)
            elif c.kind == "skipped":
                ET.SubElement(tc, "skipped", message=c.message)
        for p in problems:
            tc = ET.SubElement(ts, "testcase", classname=name, name="suite declaration")
            ET.SubElement(tc, "failure", message=p)
    ET.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)


def main(argv):
    ap = argparse.ArgumentParser(description="Runs test suites and checks each against tests/suites.toml.")
    ap.add_argument("--manifest", default=os.path.join(HERE, "suites.toml"))
    ap.add_argument("--logs", default=os.path.join(os.environ.get("BUILD", "build"), "test-logs"))
    ap.add_argument("--all", action="store_true", help="SUITE... is the whole of `make test`")
    ap.add_argument("suites", nargs="+", metavar="SUITE")
    args = ap.parse_args(argv)
    try:
        with open(args.manifest, "rb") as f:
            manifest = tomllib.load(f)["suites"]
    except (OSError, tomllib.TOMLDecodeError, KeyError) as e:
        print(f"run_suites.py: error: cannot read the suite declarations {args.manifest}: {e!r}", file=sys.stderr)
        return 2
    os.makedirs(args.logs, exist_ok=True)

    results = []
    for name in args.suites:
        if name not in manifest:
            print(f"==> suite {name}: not declared in {os.path.relpath(args.manifest)}")
            results.append((name, [], [f"not declared in {os.path.relpath(args.manifest)}"]))
            continue
        cases, problems = run_suite(name, manifest[name], args.logs)
        for p in problems:
            print(f"suite {name}: {p}")
        results.append((name, cases, problems))

    if args.all:
        problems = [f"suite {s} is declared but was not run" for s in manifest if s not in args.suites]
        ids, err = collected_bus_tests()
        if ids is None:
            problems.append(f"could not collect the bus tests:\n{err}")
        else:
            ran = {c.name for _, cases, _ in results for c in cases}
            problems += [f"bus test in no suite: {i}" for i in ids if junit_name(i) not in ran]
        for p in problems:
            print(f"harness: {p}")
        results.append(("harness", [], problems))

    write_junit(os.path.join(args.logs, "junit.xml"), results)
    print()
    print(f"{'suite':<20} {'passed':>7} {'failed':>7} {'skipped':>8}")
    totals = [0, 0, 0]
    for name, cases, problems in results:
        row = [sum(c.kind == "passed" for c in cases),
               sum(c.kind == "failed" for c in cases) + len(problems),
               sum(c.kind == "skipped" for c in cases)]
        totals = [t + r for t, r in zip(totals, row)]
        if cases or problems:
            print(f"{name:<20} {row[0]:>7} {row[1]:>7} {row[2]:>8}")
    skips = [(name, c) for name, cases, _ in results for c in cases if c.kind == "skipped"]
    if skips:
        print("skipped:")
        for name, c in skips:
            print(f"  {name}: {c.name}: {c.message}")
    line = f"{totals[0]} passed, {totals[1]} failed"
    if totals[2]:
        line += f", {totals[2]} skipped"
    print(line)
    return 1 if totals[1] else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
