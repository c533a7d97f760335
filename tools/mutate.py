#!/usr/bin/env python3
"""Mutation score of the firmware C against its host unit suites: `make mutate`.

universalmutator (requirements-mutate.txt) writes the mutants of each source,
one changed line each, and drops those that do not compile (its --cmd check,
a -fsyntax-only compile with the host warnings). Each remaining mutant is then
judged in a scratch directory, the tracked source never being touched:

  1. compiled with the host flags (warnings as errors, ASan/UBSan) in place of
     the original and linked with the rest of its area's sources into the
     library its Unity binaries run on; a mutant that does not build is invalid;
  2. the binaries run one after the other until one fails, crashes or times
     out: the mutant is killed;
  3. one that all of them pass is compiled at -O2 beside the original: an
     identical object is trivially compiler-equivalent (TCE), reported apart;
     any other survives.

A survivor listed in the equivalents file (file, function, the line's text and
the mutant's, with the reason) is reported apart and left out of the score's
denominator. The score is killed / (run - invalid - TCE - listed equivalents).

When the budget cannot cover every mutant, the mutants are taken in an order
shuffled by the seed until it runs out, which is a random sample of them.
Everything runs at nice 19 with at most two jobs.

Usage: mutate.py --area 'NAME;MUTATE;TESTS;HARNESS;LINK;CFLAGS;LIBS' ... [--budget S] [--files F...]
"""

import argparse
import concurrent.futures
import difflib
import hashlib
import json
import os
import random
import re
import shlex
import shutil
import signal
import subprocess
import sys
import threading
import time
import tomllib
from importlib import resources

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__))))
from owmr.progress import Progress  # noqa: E402

MAX_JOBS = 2
TOOL = "universalmutator==1.14.1"
# A test binary is given this many times its unmutated run time, at least MIN_TIMEOUT_S.
TIMEOUT_FACTOR = 20
MIN_TIMEOUT_S = 3.0
# The compile that tells a trivially equivalent mutant: same object at -O2.
TCE_CFLAGS = ["-std=c11", "-O2", "-g0", "-w"]
FUNC_RE = re.compile(r"^[A-Za-z_][\w \t\*]*?\b(\w+)\s*\(")


class Area:
    """The sources one suite judges: what is mutated, its test mains and what they link."""

    def __init__(self, spec):
        parts = spec.split(";")
        if len(parts) != 7:
            raise SystemExit(f"error: --area wants NAME;MUTATE;TESTS;HARNESS;LINK;CFLAGS;LIBS, got {spec!r}")
        self.name = parts[0].strip()
        self.mutate = parts[1].split()
        self.tests = parts[2].split()
        self.harness = parts[3].split()
        self.link = parts[4].split()
        self.cflags = shlex.split(parts[5])
        self.libs = shlex.split(parts[6])


def run(cmd, cwd=None, timeout=None, out=subprocess.DEVNULL, env=None):
    """Runs cmd in its own process group; returns its status, or None on timeout."""
    p = subprocess.Popen(cmd, cwd=cwd, stdout=out, stderr=subprocess.STDOUT, start_new_session=True, env=env)
    try:
        return p.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait()
        return None
    except BaseException:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait()
        raise


def sha256_file(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def norm(text):
    return " ".join(text.split())


def function_of(lines, index):
    """The function whose body holds line index (0-based), or "" at file scope."""
    for i in range(index, -1, -1):
        line = lines[i]
        if i < index and line.startswith("}"):
            return ""
        m = FUNC_RE.match(line)
        if m and not line.rstrip().endswith(";"):
            return m.group(1)
    return ""


def rule_texts():
    """The rule files' lines, for naming the operator that made a mutant."""
    texts = {}
    static = resources.files("universalmutator") / "static"
    for entry in static.iterdir():
        if entry.name.endswith(".rules"):
            texts[entry.name] = entry.read_text().splitlines()
    return texts


class Generator:
    """universalmutator's mutants of one source, cached by the source's and the check's hash."""

    LINE_RE = re.compile(r"^PROCESSING MUTANT: (\d+): .*\(FROM: (?:builtin:)?([\w.]+):(\d+)\)\.\.\.(VALID|INVALID|REDUNDANT)"
                         r"(?: \[written to (.+?)\])?")

    def __init__(self, args, rules):
        self.args = args
        self.rules = rules

    def check_cmd(self, area, base):
        # universalmutator puts each mutant in place of the file it mutates and
        # puts the file back: it is given a scratch copy, never the tracked source.
        warn = [f for f in self.args.cflags if f.startswith("-W") or f.startswith("-std")]
        return " ".join(shlex.quote(x) for x in [self.args.cc, *warn, "-fsyntax-only", *self.abs_flags(area), base])

    @staticmethod
    def abs_flags(area):
        flags = []
        for f in area.cflags:
            if f.startswith("-I"):
                f = "-I" + os.path.abspath(f[2:])
            flags.append(f)
        return flags

    def generate(self, area, src):
        base = os.path.splitext(os.path.basename(src))[0]
        gdir = os.path.join(self.args.build, "gen", area.name, base)
        stamp_path = os.path.join(gdir, "mutants.json")
        check = self.check_cmd(area, os.path.basename(src))
        key = {"tool": TOOL, "source": sha256_file(src), "check": check, "format": 2}
        if os.path.exists(stamp_path):
            with open(stamp_path) as f:
                cached = json.load(f)
            if cached.get("key") == key:
                return cached
        shutil.rmtree(gdir, ignore_errors=True)
        mdir = os.path.join(gdir, "mutants")
        os.makedirs(mdir)
        log_path = os.path.join(gdir, "mutate.log")
        mutate_bin = os.path.join(os.path.dirname(sys.executable), "mutate")
        shutil.copy(src, os.path.join(gdir, os.path.basename(src)))
        with open(log_path, "w") as log:
            status = run([mutate_bin, os.path.basename(src), "--mutantDir", os.path.abspath(mdir), "--showRules",
                          "--cmd", check], cwd=gdir, out=log)
        if status != 0:
            raise SystemExit(f"error: universalmutator failed on {src} (see {log_path})")
        with open(src) as f:
            orig = f.readlines()
        mutants, invalid, redundant = [], 0, 0
        # A rule's line number counts through its files in the order they were read.
        rule = []
        with open(log_path) as log:
            for line in log:
                if line.startswith("MUTATING WITH RULES:"):
                    for name in line.split(":", 1)[1].split(","):
                        rule += self.rules.get(name.strip(), [])
                m = self.LINE_RE.match(line)
                if not m:
                    continue
                lineno, rfile, rline, verdict, path = m.groups()
                if verdict == "INVALID":
                    invalid += 1
                    continue
                if verdict != "VALID" or not path:
                    redundant += 1
                    continue
                with open(path) as f:
                    mlines = f.readlines()
                n = int(lineno)
                mutants.append({
                    "file": src, "area": area.name, "path": os.path.relpath(path),
                    "line": n, "function": function_of(orig, n - 1),
                    "original": orig[n - 1].rstrip("\n"), "mutant": mlines[n - 1].rstrip("\n"),
                    "operator": rule[int(rline) - 1].strip() if int(rline) <= len(rule) else f"{rfile}:{rline}",
                    "rule": f"{rfile}:{rline}",
                })
        for i, m in enumerate(mutants):
            m["id"] = f"{src}#{i}"
        data = {"key": key, "file": src, "mutants": mutants, "invalid": invalid, "redundant": redundant}
        with open(stamp_path, "w") as f:
            json.dump(data, f, indent=1)
        return data


class Equivalents:
    """The committed list of survivors judged equivalent, matched by text, not by line number."""

    def __init__(self, path):
        self.path = path
        self.entries = []
        if os.path.exists(path):
            with open(path, "rb") as f:
                data = tomllib.load(f)
            for e in data.get("equivalent", []):
                for k in ("file", "line", "mutant", "reason"):
                    if not e.get(k):
                        raise SystemExit(f"error: {path}: an [[equivalent]] entry lacks '{k}': {e}")
                self.entries.append(e)
        self.used = [0] * len(self.entries)
        self.sources = {}

    def occurrence(self, m):
        """Which identical line of its function m's line is (1 for the first)."""
        if m["file"] not in self.sources:
            with open(m["file"]) as f:
                self.sources[m["file"]] = f.readlines()
        lines = self.sources[m["file"]]
        text = norm(m["original"])
        return sum(1 for i in range(m["line"]) if norm(lines[i]) == text and function_of(lines, i) == m["function"])

    def match(self, m):
        for i, e in enumerate(self.entries):
            if (e["file"] == m["file"] and norm(e["line"]) == norm(m["original"])
                    and norm(e["mutant"]) == norm(m["mutant"])
                    and e.get("function", m["function"]) == m["function"]
                    and ("occurrence" not in e or e["occurrence"] == self.occurrence(m))):
                self.used[i] += 1
                return e
        return None


class Judge:
    """Builds and runs each mutant's test binaries in a scratch directory of its own.

    An area's sources are linked into one shared library, and its test mains
    (with the harness, Unity) are linked once against it: a mutant costs one
    compile and one link of the library, whatever the number of binaries.
    The library has a fixed soname; each run finds the mutant's by
    LD_LIBRARY_PATH. Objects are position-independent without semantic
    interposition (calls inside the library bind as in a static link) and
    without debug information; the other flags are the suites'.
    """

    LIB = "libowmr_mut.so"
    # The dynamic loader's status when a symbol is missing (LD_BIND_NOW):
    # the mutant removed a definition, so it is invalid, not killed.
    LOADER_FAILED = 127

    def __init__(self, args, areas):
        self.args = args
        self.areas = {a.name: a for a in areas}
        self.root = os.path.abspath(os.path.join(args.build, "work", str(os.getpid())))
        self.slots = []
        self.lock = threading.Lock()
        self.baseline = {}
        self.cflags = [f for f in args.cflags if not (f.startswith("-g") and f[2:3] in ("", "1", "2", "3"))]
        self.cflags += ["-g0", "-fPIC", "-fno-semantic-interposition"]

    def bin_dir(self, area):
        return os.path.abspath(os.path.join(self.args.build, "bin", area.name))

    def obj_path(self, area, src):
        return os.path.abspath(os.path.join(self.args.build, "obj", area.name, src.replace("/", "_") + ".o"))

    def exe_path(self, area, test):
        return os.path.join(self.bin_dir(area), os.path.splitext(os.path.basename(test))[0])

    def link_lib(self, area, objs, lib, out=subprocess.DEVNULL):
        return run([self.args.cc, *self.cflags, "-shared", "-Wl,--no-undefined", f"-Wl,-soname,{self.LIB}",
                    "-o", lib, *objs, *area.libs], out=out)

    def run_test(self, exe, libdir, timeout, out=subprocess.DEVNULL):
        env = dict(os.environ, LD_LIBRARY_PATH=libdir, LD_BIND_NOW="1")
        return run([exe], timeout=timeout, out=out, env=env)

    def prepare(self):
        """The unmutated objects and binaries; every test must pass before a mutant is judged."""
        for area in self.areas.values():
            os.makedirs(os.path.join(self.args.build, "obj", area.name), exist_ok=True)
            bdir = self.bin_dir(area)
            os.makedirs(bdir, exist_ok=True)
            # Rebuilt every run: a few seconds, and no header is missed.
            for src in dict.fromkeys(area.link + area.harness + area.tests):
                obj = self.obj_path(area, src)
                log = obj + ".log"
                with open(log, "w") as out:
                    st = run([self.args.cc, *self.cflags, *area.cflags, "-c", src, "-o", obj], out=out)
                if st != 0:
                    raise SystemExit(f"error: {src} does not compile unmutated (see {log})")
            lib = os.path.join(bdir, self.LIB)
            if self.link_lib(area, [self.obj_path(area, s) for s in area.link], lib) != 0:
                raise SystemExit(f"error: the {area.name} sources do not link unmutated")
            for test in area.tests:
                exe = self.exe_path(area, test)
                objs = [self.obj_path(area, s) for s in [test, *area.harness]]
                if run([self.args.cc, *self.cflags, "-o", exe, *objs, lib, *area.libs]) != 0:
                    raise SystemExit(f"error: {test} does not link unmutated")
                t0 = time.monotonic()
                log = exe + ".log"
                with open(log, "w") as out:
                    st = self.run_test(exe, bdir, 120, out=out)
                if st != 0:
                    raise SystemExit(f"error: {exe} fails unmutated (see {log}); fix the tests first")
                self.baseline[test] = time.monotonic() - t0
            for src in area.mutate:
                # The original's -O2 object, for the TCE comparison, compiled as the mutants are.
                d = os.path.join(self.args.build, "tce", area.name)
                os.makedirs(d, exist_ok=True)
                base = os.path.basename(src)
                shutil.copy(src, os.path.join(d, base))
                run([self.args.cc, *TCE_CFLAGS, *Generator.abs_flags(area), "-c", base, "-o", base + ".o"], cwd=d)

    def slot(self):
        with self.lock:
            for i, busy in enumerate(self.slots):
                if not busy:
                    self.slots[i] = True
                    return i
            self.slots.append(True)
            return len(self.slots) - 1

    def release(self, i):
        with self.lock:
            self.slots[i] = False

    def judge(self, m):
        area = self.areas[m["area"]]
        i = self.slot()
        try:
            return self._judge(area, m, os.path.join(self.root, str(i)))
        finally:
            self.release(i)

    def _judge(self, area, m, wdir):
        shutil.rmtree(wdir, ignore_errors=True)
        os.makedirs(wdir)
        base = os.path.basename(m["file"])
        shutil.copy(m["path"], os.path.join(wdir, base))
        t0 = time.monotonic()
        obj = os.path.join(wdir, "mutant.o")
        if run([self.args.cc, *self.cflags, *Generator.abs_flags(area), "-c", base, "-o", obj], cwd=wdir) != 0:
            return {"status": "invalid", "seconds": time.monotonic() - t0, "why": "does not compile"}
        objs = [obj if s == m["file"] else self.obj_path(area, s) for s in area.link]
        if self.link_lib(area, objs, os.path.join(wdir, self.LIB)) != 0:
            return {"status": "invalid", "seconds": time.monotonic() - t0, "why": "does not link"}
        # The mutated module's own test first: it is the likeliest to kill.
        stem = os.path.splitext(base)[0]
        tests = sorted(area.tests, key=lambda t: 0 if stem in os.path.basename(t) else 1)
        for test in tests:
            timeout = max(MIN_TIMEOUT_S, TIMEOUT_FACTOR * self.baseline[test])
            st = self.run_test(self.exe_path(area, test), wdir, timeout)
            if st == self.LOADER_FAILED:
                return {"status": "invalid", "seconds": time.monotonic() - t0, "why": "does not load"}
            if st != 0:
                how = "timeout" if st is None else (f"signal {-st}" if st < 0 else f"exit {st}")
                return {"status": "killed", "seconds": time.monotonic() - t0,
                        "by": os.path.basename(test), "how": how}
        # Only a survivor can be TCE (same object, same behaviour), so only
        # survivors pay for the -O2 compile.
        if not self.args.no_tce and self.tce(area, base, wdir):
            return {"status": "tce", "seconds": time.monotonic() - t0}
        return {"status": "survived", "seconds": time.monotonic() - t0}

    def tce(self, area, base, wdir):
        st = run([self.args.cc, *TCE_CFLAGS, *Generator.abs_flags(area), "-c", base, "-o", base + ".o"], cwd=wdir)
        orig = os.path.join(self.args.build, "tce", area.name, base + ".o")
        if st != 0 or not os.path.exists(orig):
            return False
        with open(orig, "rb") as a, open(os.path.join(wdir, base + ".o"), "rb") as b:
            return a.read() == b.read()


def diff_of(m):
    return "".join(difflib.unified_diff([m["original"] + "\n"], [m["mutant"] + "\n"],
                                        f"a/{m['file']}:{m['line']}", f"b/{m['file']}:{m['line']}", n=0))


def toml_str(s):
    return json.dumps(s)


def report(args, areas, selected, results, gens, equivalents, elapsed, total_valid, rerun_note,
           interrupted=False):
    from tabulate import tabulate  # requirements-mutate.txt, like the tool itself

    os.makedirs(args.out, exist_ok=True)
    rows, per_area = [], {}
    files = [src for a in areas for src in a.mutate if src in gens]
    for src in files:
        ms = [m for m in selected if m["file"] == src]
        c = {k: 0 for k in ("killed", "survived", "equivalent", "tce", "invalid", "untested")}
        for m in ms:
            r = results.get(m["id"])
            c[r["status"] if r else "untested"] += 1
        gen = gens[src]
        scored = c["killed"] + c["survived"]
        pct = f"{100.0 * c['killed'] / scored:.1f}" if scored else "-"
        rows.append([src, len(gen["mutants"]) + gen["invalid"], gen["invalid"], len(ms), c["invalid"], c["tce"],
                     c["equivalent"], c["killed"], c["survived"], pct])
        a = per_area.setdefault(gen["mutants"][0]["area"] if gen["mutants"] else "?", [0, 0])
        a[0] += c["killed"]
        a[1] += scored
    headers = ["file", "generated", "not compiling", "judged", "invalid", "TCE", "equivalent", "killed",
               "survived", "score %"]
    print()
    print(tabulate(rows, headers=headers, tablefmt="simple"))
    survivors = [m for m in selected if results.get(m["id"], {}).get("status") == "survived"]
    equiv = [m for m in selected if results.get(m["id"], {}).get("status") == "equivalent"]
    wrong = [m for m in selected if results.get(m["id"], {}).get("listed") and results[m["id"]]["status"] == "killed"]
    with open(os.path.join(args.out, "survivors.txt"), "w") as f:
        f.write(f"# {len(survivors)} surviving mutants. To list one as equivalent, copy its entry to "
                f"{args.equivalent} and give the reason.\n\n")
        for m in survivors:
            f.write(f"{m['file']}:{m['line']}: in {m['function'] or '(file scope)'}: {m['operator']}\n")
            f.write(diff_of(m))
            f.write("[[equivalent]]\n")
            f.write(f"file = {toml_str(m['file'])}\nfunction = {toml_str(m['function'])}\n")
            f.write(f"line = {toml_str(m['original'].strip())}\nmutant = {toml_str(m['mutant'].strip())}\n")
            f.write('reason = ""\n\n')
    with open(os.path.join(args.out, "results.json"), "w") as f:
        json.dump({"seed": args.seed, "budget_s": args.budget, "elapsed_s": round(elapsed, 1),
                   "valid_mutants": total_valid, "judged": len(selected),
                   "mutants": [dict(m, **results.get(m["id"], {"status": "untested"})) for m in selected],
                   "sources": {src: gens[src]["key"]["source"] for src in gens}}, f, indent=1)
    print()
    for m in wrong:
        print(f"warning: listed as equivalent but killed: {m['file']}:{m['line']}: {m['mutant'].strip()}")
    # Only a complete run of an entry's file can show the entry is stale.
    complete = {src for src in gens if all(m["id"] in results for m in gens[src]["mutants"])}
    unused = [e for e, n in zip(equivalents.entries, equivalents.used) if n == 0 and e["file"] in complete]
    if unused:
        for e in unused:
            print(f"warning: {args.equivalent}: no mutant matches: {e['file']}: {e['line']} => {e['mutant']}")
    tce = sum(1 for r in results.values() if r["status"] == "tce")
    inv = sum(1 for r in results.values() if r["status"] == "invalid")
    untested = sum(1 for m in selected if m["id"] not in results)
    print(f"{len(survivors)} survivors in {os.path.join(args.out, 'survivors.txt')}, "
          f"all results in {os.path.join(args.out, 'results.json')}")
    print(f"excluded from the score: {len(equiv)} listed equivalent ({args.equivalent}), "
          f"{tce} trivially compiler-equivalent, {inv} invalid")
    if len(selected) < total_valid or untested:
        why = "before the interruption" if interrupted else f"within {args.budget:.0f} s"
        print(f"sample: {len(selected) - untested} of {total_valid} mutants judged {why} "
              f"(seed {args.seed}); `make mutate MUTATE_BUDGET=...` for more")
    if rerun_note:
        print(rerun_note)
    print(f"time: {elapsed:.0f} s, {args.jobs} job(s) at nice 19")
    killed = scored = 0
    for name, (k, n) in per_area.items():
        killed += k
        scored += n
        print(f"{name}: {k} of {n} killed ({100.0 * k / n:.1f} %)" if n else f"{name}: nothing judged")
    print(f"mutation: {killed} of {scored} killed")
    return 0


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--area", action="append", required=True,
                        help="NAME;MUTATE;TESTS;HARNESS;LINK;CFLAGS;LIBS (space-separated lists)")
    parser.add_argument("--cc", default="cc")
    parser.add_argument("--cflags", default="", help="the host flags every object is built with")
    parser.add_argument("--build", default="build/mutate")
    parser.add_argument("--out", default="out/mutate")
    parser.add_argument("--equivalent", default="tests/mutate/equivalent.toml")
    parser.add_argument("--budget", type=float, default=1800.0, help="seconds (default 1800)")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--jobs", type=int, default=MAX_JOBS, help=f"parallel jobs, at most {MAX_JOBS}")
    parser.add_argument("--files", default="", help="only these sources (space-separated)")
    parser.add_argument("--rerun-survivors", action="store_true",
                        help="judge again only the last run's survivors and listed equivalents")
    parser.add_argument("--no-tce", action="store_true", help="skip the trivially-equivalent check")
    args = parser.parse_args(argv)
    args.cflags = shlex.split(args.cflags)
    if not 1 <= args.jobs <= MAX_JOBS:
        parser.error(f"--jobs must be 1 to {MAX_JOBS}")
    os.nice(max(0, 19 - os.nice(0)))
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    t_start = time.monotonic()
    areas = [Area(s) for s in args.area]
    only = args.files.split()
    for f in only:
        if not any(f in a.mutate for a in areas):
            parser.error(f"{f} is not a mutated source: " + " ".join(s for a in areas for s in a.mutate))
    os.makedirs(args.build, exist_ok=True)

    equivalents = Equivalents(args.equivalent)
    judge = Judge(args, areas)
    print(f"mutate: building the unmutated suites in {args.build}", flush=True)
    judge.prepare()

    gen = Generator(args, rule_texts())
    todo = [(a, s) for a in areas for s in a.mutate if not only or s in only]
    print(f"mutate: generating mutants of {len(todo)} source(s) with {TOOL} (cached per source)", flush=True)
    gens = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        for (a, s), data in zip(todo, pool.map(lambda t: gen.generate(*t), todo)):
            gens[s] = data
    mutants = [m for s in gens for m in gens[s]["mutants"]]
    total_valid = len(mutants)

    results, rerun_note = {}, ""
    prev_path = os.path.join(args.out, "results.json")
    if args.rerun_survivors:
        if not os.path.exists(prev_path):
            parser.error("--rerun-survivors: no earlier results in " + prev_path)
        with open(prev_path) as f:
            prev = json.load(f)
        same = {s for s, h in prev["sources"].items() if s in gens and gens[s]["key"]["source"] == h}
        byid = {m["id"]: m for m in mutants}
        keep = {}
        for pm in prev["mutants"]:
            if pm["file"] in same and pm["id"] in byid and pm["status"] not in ("survived", "equivalent", "untested"):
                keep[pm["id"]] = {k: pm[k] for k in ("status", "seconds", "by", "how", "why") if k in pm}
        prev_ids = {pm["id"] for pm in prev["mutants"] if pm["file"] in same}
        results.update(keep)
        selected = [m for m in mutants if m["id"] in prev_ids]
        order = [m for m in selected if m["id"] not in keep]
        rerun_note = (f"rerun: {len(order)} earlier survivors and equivalents judged again; "
                      f"the other {len(keep)} results are the last run's (sources unchanged)")
    else:
        order = list(mutants)
        random.Random(args.seed).shuffle(order)
        selected = mutants

    print(f"mutate: {len(order)} mutants to judge, budget {args.budget:.0f} s, {args.jobs} job(s), "
          f"seed {args.seed}", flush=True)
    counts = {"killed": 0, "survived": 0}
    done = 0
    interrupted = False
    # Each verdict as it comes, one JSON line each: survivors can be read
    # while a long run goes on.
    os.makedirs(args.out, exist_ok=True)
    live = open(os.path.join(args.out, "judged.jsonl"), "w")
    with Progress(total=len(order), unit="mutant") as progress, \
            concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        it = iter(order)
        running = {}
        try:
            while True:
                while len(running) < args.jobs and time.monotonic() - t_start < args.budget:
                    m = next(it, None)
                    if m is None:
                        break
                    running[pool.submit(judge.judge, m)] = m
                if not running:
                    break
                finished, _ = concurrent.futures.wait(running, return_when=concurrent.futures.FIRST_COMPLETED)
                for fut in finished:
                    m = running.pop(fut)
                    r = fut.result()
                    e = equivalents.match(m)
                    if e is not None:
                        r["listed"] = True
                        if r["status"] == "survived":
                            r["status"] = "equivalent"
                            r["reason"] = e["reason"]
                    results[m["id"]] = r
                    live.write(json.dumps(dict(m, **r)) + "\n")
                    live.flush()
                    done += 1
                    if r["status"] in counts:
                        counts[r["status"]] += 1
                    progress.update(done, f"{counts['killed']} killed, {counts['survived']} survived")
        except KeyboardInterrupt:
            interrupted = True
            for fut in running:
                fut.cancel()
            print("\nmutate: interrupted; reporting what was judged", file=sys.stderr)
    live.close()
    if not args.rerun_survivors:
        judged = {m["id"] for m in order if m["id"] in results}
        selected = [m for m in mutants if m["id"] in judged]
    shutil.rmtree(judge.root, ignore_errors=True)
    report(args, areas, selected, results, gens, equivalents, time.monotonic() - t_start, total_valid, rerun_note,
           interrupted)
    return 130 if interrupted else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
