#!/usr/bin/env python3
"""Checks and figures for the Cortex-M4 target build (used by firmware/target.mk).

Subcommands:
  size       flash and RAM of the whole image, of the core archive, and of the
             part of the core the image links (from the linker map)
  softfloat  fails if an object or image references a soft-float helper or libm
  checksums  compares the CHECKSUM lines of a host run and a target run
  budget     flash and RAM of whole images against their budgets
  objects    two images share every input object but the transport (by sha256)
  bench      instructions per control step on the target, counted twice on qemu
             (exec log of one instruction per block, and -icount), worst case
             and median; and on the host (callgrind)

Results of softfloat and checksums are printed in Unity's format
("name:PASS", "N Tests N Failures N Ignored") so tests/run_suites.py counts
them; the exit status is non-zero on any failure.
"""

import argparse
import os
import re
import shlex
import statistics
import subprocess
import sys
import tempfile

# Soft-float helpers of the ARM EABI run-time (RTABI 4.1.2) and their libgcc
# names, plus the libm entry points the core could reach for by mistake.
SOFTFLOAT_RE = re.compile(
    r"^(__aeabi_[fd]\w*"
    r"|__aeabi_u?[il]2[fd]|__aeabi_ul2[fd]"
    r"|__(add|sub|mul|div|neg)[sd]f3"
    r"|__(eq|ne|lt|le|gt|ge|unord|cmp)[sd]f2"
    r"|__fix(uns)?[sd]f[sd]i|__float(un)?[sd]i[sd]f"
    r"|__extendsfdf2|__truncdfsf2)$"
)
LIBM_RE = re.compile(
    r"^(sin|cos|tan|asin|acos|atan|atan2|sinh|cosh|tanh|exp|exp2|expm1|log|log2|log10|log1p"
    r"|pow|sqrt|cbrt|hypot|fabs|floor|ceil|round|lround|trunc|fmod|modf|frexp|ldexp)f?$"
)

TOTAL_LINE = "-----------------------"


def unity_summary(results):
    """Prints Unity-style result lines; returns the number of failures."""
    failures = 0
    for name, ok, detail in results:
        if ok:
            print(f"{name}:PASS")
        else:
            failures += 1
            print(f"{name}:FAIL: {detail}")
    print(TOTAL_LINE)
    print(f"{len(results)} Tests {failures} Failures 0 Ignored")
    print("OK" if failures == 0 else "FAIL")
    return failures


def nm_symbols(nm, path):
    """(undefined, defined) symbol names of an object, archive or ELF."""
    out = subprocess.run([nm, "-A", path], check=True, capture_output=True, text=True).stdout
    undefined, defined = set(), set()
    for line in out.splitlines():
        fields = line.split()
        if len(fields) >= 2 and fields[-2] == "U":
            undefined.add(fields[-1])
        elif len(fields) >= 3:
            defined.add(fields[-1])
    return undefined, defined


def float_refs(nm, path):
    undefined, defined = nm_symbols(nm, path)
    return sorted(s for s in undefined | defined if SOFTFLOAT_RE.match(s) or (s in undefined and LIBM_RE.match(s)))


def cmd_softfloat(args):
    results = []
    for path in args.files:
        bad = float_refs(args.nm, path)
        results.append((f"softfloat:{os.path.basename(path)}", not bad, "references " + ", ".join(bad)))
    if args.self_test:
        # The check itself must catch a float: compile a probe that uses one.
        with tempfile.TemporaryDirectory() as tmp:
            src = os.path.join(tmp, "probe.c")
            obj = os.path.join(tmp, "probe.o")
            with open(src, "w") as f:
                f.write("int probe(int a) { return (int)((float)a * 1.5f); }\n"
                        "long long probe_d(long long a) { return (long long)((double)a / 3.0); }\n")
            subprocess.run([args.self_test, "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=soft", "-O2",
                            "-c", "-o", obj, src], check=True)
            bad = float_refs(args.nm, obj)
            caught = any(s.startswith("__aeabi_f") for s in bad) and any(s.startswith("__aeabi_d") or
                                                                           s.startswith("__aeabi_l2d") for s in bad)
            results.append(("softfloat:self-test-probe-is-caught", caught, f"probe flagged only {bad}"))
    return 1 if unity_summary(results) else 0


CHECKSUM_RE = re.compile(r"^CHECKSUM (\S+) (0x[0-9a-fA-F]{8})\s*$", re.M)


def read_checksums(path):
    try:
        with open(path) as f:
            text = f.read()
    except OSError as e:
        return None, str(e)
    found = {}
    for name, value in CHECKSUM_RE.findall(text):
        found[name] = value.lower()
    return found, None


def cmd_checksums(args):
    host, herr = read_checksums(args.host_log)
    target, terr = read_checksums(args.target_log)
    results = []
    if host is None or target is None:
        results.append(("checksum:logs", False, herr or terr))
    elif not host or not target:
        results.append(("checksum:logs", False, f"no CHECKSUM lines (host {len(host)}, target {len(target)})"))
    else:
        for name in sorted(set(host) | set(target)):
            h, t = host.get(name), target.get(name)
            results.append((f"checksum:{name}", h == t, f"host {h} target {t}"))
            print(f"checksum {name}: host {h} target {t}")
    return 1 if unity_summary(results) else 0


def size_sections(size_tool, path):
    """{section: size} from `size -A`."""
    out = subprocess.run([size_tool, "-A", path], check=True, capture_output=True, text=True).stdout
    sections = {}
    for line in out.splitlines():
        fields = line.split()
        if len(fields) >= 3 and fields[0].startswith(".") and fields[1].isdigit():
            sections[fields[0]] = int(fields[1])
    return sections


def archive_size(size_tool, path):
    """(flash, ram) of all objects of an archive: text+data, data+bss."""
    out = subprocess.run([size_tool, "-B", "-t", path], check=True, capture_output=True, text=True).stdout
    for line in out.splitlines():
        fields = line.split()
        if "(TOTALS)" in line and len(fields) >= 3:
            text, data, bss = int(fields[0]), int(fields[1]), int(fields[2])
            return text + data, data + bss
    raise SystemExit(f"error: no totals from {size_tool} -t {path}")


MAP_ENTRY_RE = re.compile(r"^ (\.[\w.$]+)\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S+)$")


def map_core_usage(map_path, archive_name):
    """(flash, ram, per-object flash) of the input sections the image took from the core archive."""
    with open(map_path) as f:
        text = f.read()
    start = text.find("Linker script and memory map")
    lines = text[start:].splitlines()
    joined = []
    for line in lines:
        # ld wraps long section names onto their own line.
        if joined and re.match(r"^ \.[\w.$]+$", joined[-1]) and re.match(r"^\s+0x", line):
            joined[-1] = joined[-1] + " " + line.strip()
        else:
            joined.append(line)
    flash = ram = 0
    per_obj = {}
    for line in joined:
        m = MAP_ENTRY_RE.match(line)
        if not m or archive_name not in m.group(4):
            continue
        name, size = m.group(1), int(m.group(3), 16)
        obj = m.group(4).rsplit("(", 1)[-1].rstrip(")")
        if name.startswith((".text", ".rodata")):
            flash += size
            per_obj[obj] = per_obj.get(obj, 0) + size
        elif name.startswith(".data"):
            flash += size
            ram += size
        elif name.startswith(".bss") or name.startswith("COMMON"):
            ram += size
    return flash, ram, per_obj


CI_NODE_RE = re.compile(r'^node: \{ title: "([^"]+)" label: "([^"]*)"')
CI_EDGE_RE = re.compile(r'^edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')
CI_BYTES_RE = re.compile(r"\\n(\d+) bytes \((static|dynamic[^)]*)\)")


def worst_stack(ci_files, root, indirect=()):
    """Deepest stack from root through the call graphs gcc wrote
    (-fcallgraph-info=su): (bytes, path, functions without a size).
    gcc records a call through a pointer as __indirect_call; `indirect` names
    the functions such a call can reach (the dispatch table's entries)."""
    frame, callees = {}, {}
    for path in ci_files:
        if not os.path.exists(path):
            print(f"  note: no call graph {path} (built without -fcallgraph-info?)")
            continue
        with open(path) as f:
            for line in f:
                m = CI_NODE_RE.match(line)
                if m:
                    b = CI_BYTES_RE.search(m.group(2))
                    if b:
                        frame[m.group(1)] = int(b.group(1))
                    continue
                m = CI_EDGE_RE.match(line)
                if m:
                    callees.setdefault(m.group(1), set()).add(m.group(2))
    targets = [t for t in frame if t in indirect or t.split(":")[-1] in indirect]
    if indirect and len(targets) < len(indirect):
        print(f"  warning: indirect-call targets not all found: {', '.join(indirect)}")
    if targets:
        frame["__indirect_call"] = 0
        for src in callees:
            callees[src] = set(callees[src])
        callees["__indirect_call"] = set(targets)
    unknown = set()
    best = {}

    def depth(fn, seen):
        # The core has no recursion (a rule of the project); a cycle would be reported, not followed.
        if fn in seen:
            raise SystemExit(f"error: recursion through {fn} in the core's call graph")
        if fn in best:
            return best[fn]
        if fn not in frame:
            unknown.add(fn.split(":")[-1])
        own = frame.get(fn, 0)
        deepest, path = 0, []
        for c in sorted(callees.get(fn, ())):
            d, p = depth(c, seen | {fn})
            if d > deepest:
                deepest, path = d, p
        best[fn] = (own + deepest, [fn.split(":")[-1]] + path)
        return best[fn]

    total, path = depth(root, frozenset())
    return total, path, sorted(unknown)


def symbol_size(nm, elf, name):
    out = subprocess.run([nm, "-S", elf], check=True, capture_output=True, text=True).stdout
    for line in out.splitlines():
        fields = line.split()
        if len(fields) == 4 and fields[3] == name:
            return int(fields[1], 16)
    return None


FLASH_BUDGET = 16 * 1024
RAM_BUDGET = 2 * 1024


def cmd_size(args):
    sec = size_sections(args.size, args.elf)
    flash = sum(sec.get(s, 0) for s in (".isr_vector", ".text", ".ARM.exidx", ".data"))
    stack = sec.get(".stack", 0)
    ram = stack + sec.get(".data", 0) + sec.get(".bss", 0)
    print(f"firmware image {args.elf}:")
    print(f"  flash {flash} B ({flash / 1024:.1f} KiB of 1024 KiB)")
    print(f"  RAM   {ram} B ({ram / 1024:.1f} KiB of 128 KiB: stack {stack} B, .data {sec.get('.data', 0)} B, "
          f".bss {sec.get('.bss', 0)} B)")
    cflash, cram = archive_size(args.size, args.core)
    print(f"core archive {args.core} (every function, before --gc-sections):")
    print(f"  flash {cflash} B ({cflash / 1024:.1f} KiB; budget 16 KiB: {cflash / FLASH_BUDGET:.0%})")
    print(f"  RAM   {cram} B (static; budget 2 KiB)")
    if args.map:
        lflash, lram, per_obj = map_core_usage(args.map, os.path.basename(args.core))
        objs = ", ".join(f"{o} {n}" for o, n in sorted(per_obj.items()))
        print(f"core as linked into the image (from {args.map}):")
        print(f"  flash {lflash} B ({lflash / 1024:.1f} KiB; budget 16 KiB: {lflash / FLASH_BUDGET:.0%})  [{objs}]")
        print(f"  RAM   {lram} B static (the core has no file-scope state)")
    if args.instance:
        inst = symbol_size(args.nm, args.elf, args.instance)
        stack, path, unknown = (worst_stack(args.callgraph, args.root, tuple(args.indirect or ()))
                                if args.callgraph else (0, [], []))
        if inst is not None:
            total = inst + stack
            print(f"core RAM at run time: instance '{args.instance}' {inst} B + deepest stack of {args.root} "
                  f"{stack} B = {total} B (budget 2 KiB: {total / RAM_BUDGET:.0%})")
            print(f"  deepest call path: {' > '.join(path)}")
            if unknown:
                print(f"  frames not in the call graph (libgcc/libc helpers, counted as 0): {', '.join(unknown)}")
    return 0


def image_use(size_tool, elf):
    """(flash, ram) of an image: vectors, code, unwind table and .data's load image; stack, .data,
    .bss and .noinit."""
    sec = size_sections(size_tool, elf)
    flash = sum(sec.get(s, 0) for s in (".isr_vector", ".text", ".ARM.exidx", ".data"))
    ram = sum(sec.get(s, 0) for s in (".stack", ".data", ".bss", ".noinit"))
    return flash, ram


def cmd_budget(args):
    """Prints each image's flash and RAM against the budgets; fails if one is over."""
    over = []
    for elf in args.elfs:
        flash, ram = image_use(args.size, elf)
        print(f"image {os.path.basename(elf)}: flash {flash} B ({flash / 1024:.1f} of {args.flash / 1024:.0f} KiB, "
              f"{flash / args.flash:.0%}), RAM {ram} B ({ram / 1024:.1f} of {args.ram / 1024:.0f} KiB, "
              f"{ram / args.ram:.0%}, stack included)")
        if flash > args.flash:
            over.append(f"{elf}: flash {flash} B > {args.flash} B")
        if ram > args.ram:
            over.append(f"{elf}: RAM {ram} B > {args.ram} B")
    for line in over:
        print(f"error: over budget: {line}", file=sys.stderr)
    return 1 if over else 0


def map_inputs(map_path):
    """The input files whose sections a link kept, from its map: 'file.o' or 'lib.a(member.o)'."""
    with open(map_path) as f:
        text = f.read()
    start = text.find("Linker script and memory map")
    if start < 0:
        raise SystemExit(f"error: {map_path} is not a GNU ld map file")
    inputs = set()
    pending = False
    for line in text[start:].splitlines():
        # ld wraps long section names: the address, size and file follow on the next line.
        m = MAP_ENTRY_RE.match(line)
        if m:
            inputs.add(m.group(4))
            continue
        if pending:
            m = re.match(r"^\s+0x[0-9a-f]+\s+0x[0-9a-f]+\s+(\S+)$", line)
            if m:
                inputs.add(m.group(1))
        pending = bool(re.match(r"^ \.[\w.$]+$", line))
    return inputs


def input_hash(ar, name):
    """sha256 of an input object: the file, or the member of an archive (ar p)."""
    import hashlib
    m = re.match(r"^(.*\.a)\((.+)\)$", name)
    if m:
        data = subprocess.run([ar, "p", m.group(1), m.group(2)], check=True, capture_output=True).stdout
    else:
        with open(name, "rb") as f:
            data = f.read()
    return hashlib.sha256(data).hexdigest()


def cmd_objects(args):
    """Checks that two images were linked from the same objects apart from the transport:
    the same input objects (minus those named --transport) with the same sha256."""
    import hashlib

    def is_transport(name):
        base = os.path.basename(name.rsplit("(", 1)[-1].rstrip(")"))
        return base in args.transport

    sets = []
    for path in args.maps:
        kept = {n: input_hash(args.ar, n) for n in map_inputs(path) if not is_transport(n)}
        digest = hashlib.sha256("".join(f"{n} {h}\n" for n, h in sorted(kept.items())).encode()).hexdigest()
        print(f"{os.path.basename(path)}: {len(kept)} input objects besides the transport, sha256 {digest}")
        sets.append(kept)
    first = sets[0]
    bad = []
    for path, other in zip(args.maps[1:], sets[1:]):
        for name in sorted(set(first) ^ set(other)):
            bad.append(f"{name} is linked into only one of {args.maps[0]} and {path}")
        for name in sorted(set(first) & set(other)):
            if first[name] != other[name]:
                bad.append(f"{name} differs between {args.maps[0]} and {path}")
    for line in bad:
        print(f"error: {line}", file=sys.stderr)
    if not bad:
        print("images share every core, node and port object except the transport")
    return 1 if bad else 0


# ---- instruction counting --------------------------------------------------------
#
# Two counts of the same calls, which must agree call for call:
#  - the exec log: qemu runs one instruction per translation block
#    (-singlestep) and logs every executed block (-d exec,nochain), so the
#    log lines between the markers are the call's instructions, and their
#    symbols say where they went;
#  - -icount: the virtual clock advances 2^ICOUNT_SHIFT ns per executed
#    instruction, and the markers read the MPS2 FPGA counter, which runs at
#    FPGA_COUNTER_HZ of that clock (bench_steps.c prints the differences).
# Both count instructions, not cycles (qemu has no pipeline model).

TRACE_RE = re.compile(r"^Trace \d+: 0x[0-9a-f]+ \[[0-9a-f]+/([0-9a-f]+)/[0-9a-f]+/[0-9a-f]+\] (\S*)")
ICOUNT_RE = re.compile(r"^ICOUNT (\w+) (\d+)((?: \d+)*)\s*$")
ICOUNT_SHIFT = 10
FPGA_COUNTER_HZ = 25_000_000  # qemu's mps2 FPGAIO prescaler clock (hw/arm/mps2.c)


def count_segments(lines):
    """{segment: [{function: own instructions}, one per call]} between
    bench_begin_<segment> and bench_end.

    Every log line is one executed instruction (-singlestep); the marker
    functions' own instructions are not counted.
    """
    segments = {}
    current = None
    fns = None
    for line in lines:
        m = TRACE_RE.match(line)
        if not m:
            continue
        sym = m.group(2)
        if sym.startswith("bench_begin_"):
            current = sym[len("bench_begin_"):]
            fns = {}
        elif sym == "bench_end":
            if current is not None:
                segments.setdefault(current, []).append(fns)
            current = None
        elif current is not None:
            fns[sym] = fns.get(sym, 0) + 1
    return segments


def run_exec_log(qemu, elf):
    """Runs the bench ELF with the exec log streamed through a pipe (it is
    about 100 bytes per executed instruction, too big for a file)."""
    rfd, wfd = os.pipe()
    cmd = shlex.split(qemu) + ["-kernel", elf, "-singlestep", "-d", "exec,nochain", "-D", f"/dev/fd/{wfd}"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, pass_fds=(wfd,))
    os.close(wfd)
    with os.fdopen(rfd, errors="replace") as log:
        segs = count_segments(log)
    out = proc.stdout.read()
    rc = proc.wait()
    if rc != 0:
        raise SystemExit(f"error: bench ELF exited {rc} under qemu:\n{out}")
    return segs, out


def ticks_to_instructions(ticks, shift=ICOUNT_SHIFT, hz=FPGA_COUNTER_HZ):
    """Instructions between two counter reads; the counter ticks 2^shift * hz / 1e9
    times per instruction (25.6), so a difference is a whole number of
    instructions to within one tick of rounding at each end."""
    per = (1 << shift) * hz / 1e9
    n = round(ticks / per)
    if abs(ticks - n * per) > 2:
        raise SystemExit(f"error: {ticks} counter ticks are no whole number of instructions "
                         f"({per} ticks each): is the FPGA counter at {hz} Hz?")
    return n


def parse_icount(text):
    """{segment: [instructions per call]} from the bench's ICOUNT lines."""
    segs = {}
    for line in text.splitlines():
        m = ICOUNT_RE.match(line)
        if not m:
            continue
        calls = segs.setdefault(m.group(1), [])
        if int(m.group(2)) != len(calls):
            raise SystemExit(f"error: ICOUNT lines of {m.group(1)} out of order at {m.group(2)}")
        calls.extend(ticks_to_instructions(int(t)) for t in m.group(3).split())
    return segs


def run_icount(qemu, elf):
    cmd = shlex.split(qemu) + ["-kernel", elf, "-icount", f"shift={ICOUNT_SHIFT},sleep=off"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    if proc.returncode != 0:
        raise SystemExit(f"error: bench ELF exited {proc.returncode} under qemu -icount:\n{proc.stdout}{proc.stderr}")
    segs = parse_icount(proc.stdout)
    if not segs:
        raise SystemExit("error: no ICOUNT lines from the bench ELF under -icount")
    return segs


def net_counts(segs, label):
    """{segment: [instructions]} with the marker overhead (the empty pair, which
    must cost the same every time) subtracted; returns (counts, overhead)."""
    empty = segs.get("empty", [])
    if not empty or len(set(empty)) != 1:
        raise SystemExit(f"error: {label}: the empty marker pair cost {sorted(set(empty))} instructions")
    overhead = empty[0]
    return {name: [c - overhead for c in calls] for name, calls in segs.items() if name != "empty"}, overhead


def compare_counts(log_counts, icount_counts):
    """Names of segments where the two counts differ, with the first call that differs."""
    bad = []
    for name in sorted(set(log_counts) | set(icount_counts)):
        a, b = log_counts.get(name, []), icount_counts.get(name, [])
        if a != b:
            first = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), min(len(a), len(b)))
            bad.append(f"{name}: call {first}: exec log {a[first] if first < len(a) else '-'}, "
                       f"icount {b[first] if first < len(b) else '-'} (calls {len(a)} / {len(b)})")
    return bad


def callgrind_count(host_bin, mode, steps, fn, work):
    out = os.path.join(work, f"callgrind.{mode}.out")
    cmd = ["valgrind", "--tool=callgrind", f"--callgrind-out-file={out}", "--collect-atstart=no",
           f"--toggle-collect={fn}", host_bin, mode, str(steps)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    if proc.returncode != 0:
        raise SystemExit(f"error: {' '.join(cmd)} exited {proc.returncode}:\n{proc.stderr}")
    total = None
    with open(out) as f:
        for line in f:
            if line.startswith("summary:") or line.startswith("totals:"):
                total = int(line.split()[1])
    os.remove(out)
    if total is None:
        raise SystemExit(f"error: no totals in callgrind output for {mode}")
    return total / steps


STEP_BUDGET = 1500

# Bench segments: name in bench_steps.c -> (description, host mode, host function)
SEGMENTS = [
    ("motion_bls", "motion_step, BLS selected (errors, BLS x2, limits, rotation, inverse kinematics, wheel scaling)",
     "motion-bls", "motion_step"),
    ("motion_pid", "motion_step, PID selected (same pipeline with the PID)", "motion-pid", "motion_step"),
    ("motion_bls_all", "motion_step, BLS, the limits together (tight limits, feed-forward, random poses)",
     "motion-bls-all", "motion_step"),
    ("bls_step", "bls_step alone, one channel", "bls", "bls_step"),
    ("pidc_step", "pidc_step alone, one channel", "pid", "pidc_step"),
    ("kin_inverse", "kin_inverse alone", "kin", "kin_inverse"),
]
# Segments whose worst call is broken down by function.
BREAKDOWN = ("motion_bls", "motion_pid", "motion_bls_all")


def target_block(qemu, elf, label):
    """Counts one bench ELF both ways; prints its block; returns {segment: [instructions per call]}."""
    log_segs, out = run_exec_log(qemu, elf)
    sys.stdout.write("".join("  target run: " + line + "\n" for line in out.splitlines()
                             if not line.startswith("ICOUNT ")))
    counts, log_overhead = net_counts({n: [sum(f.values()) for f in calls] for n, calls in log_segs.items()},
                                      "exec log")
    icounts, ic_overhead = net_counts(run_icount(qemu, elf), "icount")
    print(f"TARGET: Cortex-M4, {label} (qemu mps2-an386; marker overhead {log_overhead} (exec log) and "
          f"{ic_overhead} (icount) instructions subtracted)")
    bad = compare_counts(counts, icounts)
    for line in bad:
        print(f"error: the two counts differ: {line}", file=sys.stderr)
    if bad:
        raise SystemExit(1)
    total = sum(len(c) for c in counts.values())
    print(f"  exec log (-singlestep -d exec,nochain) and -icount shift={ICOUNT_SHIFT}: "
          f"the same count for each of the {total} calls")
    for name, desc, _, _ in SEGMENTS:
        calls = counts.get(name, [])
        if not calls:
            print(f"  {name:14s} no samples")
            continue
        worst = max(calls)
        print(f"  {name:14s} worst {worst:5d} (call {calls.index(worst)})  median {statistics.median(calls):6.0f}  "
              f"mean {statistics.mean(calls):6.0f}  min {min(calls):5d}  (n={len(calls)})  {desc}")
    for name in BREAKDOWN:
        calls = counts.get(name, [])
        if not calls:
            continue
        fns = log_segs[name][calls.index(max(calls))]
        top = sorted(fns.items(), key=lambda kv: -kv[1])[:10]
        print(f"  {name} worst call by function (own instructions): " +
              ", ".join(f"{fn or '?'} {c}" for fn, c in top))
    return counts


def budget_lines(label, counts):
    for name, what in (("motion_bls", "the closed-loop run"), ("motion_bls_all", "the limits together")):
        calls = counts.get(name)
        if not calls:
            continue
        worst, med = max(calls), statistics.median(calls)
        verdict = "within" if worst <= STEP_BUDGET else "over"
        print(f"budget ({label}, {what}): one BLS step with kinematics <= {STEP_BUDGET} Cortex-M4 instructions: "
              f"worst case {worst} = {worst / STEP_BUDGET:.0%} of budget ({verdict}, {worst - STEP_BUDGET:+d}); "
              f"median {med:.0f}")


def cmd_bench(args):
    os.makedirs(args.work, exist_ok=True)
    print(f"instructions per control step: {args.steps} steps of the closed-loop run "
          f"(0,0,0) -> (12 m, 11 m, 2 pi/3) for each controller, {args.steps} steps with motion_step's "
          f"limits acting together, then {args.steps} steps of each function alone")
    target = target_block(args.qemu, args.elf, f"arm-none-eabi-gcc {args.opt}, core linked from its archive")
    target_lto = {}
    if args.elf_lto:
        target_lto = target_block(args.qemu, args.elf_lto, f"arm-none-eabi-gcc {args.opt} -flto (core and bench)")
    print(f"HOST: x86-64 (gcc {args.opt}, valgrind --tool=callgrind: inclusive instructions of the function "
          f"/ calls, so a mean)")
    host = {}
    for name, _, mode, fn in SEGMENTS:
        host[name] = callgrind_count(args.host, mode, args.steps, fn, args.work)
        print(f"  {name:14s} mean   {host[name]:7.0f}")
    budget_lines(args.opt, target)
    if target_lto:
        budget_lines(f"{args.opt} -flto", target_lto)
    for name in ("motion_bls", "motion_pid"):
        if target.get(name) and host.get(name):
            med = statistics.median(target[name])
            print(f"ratio {name}: target median / host mean {med / host[name]:.2f}"
                  + (f"; -flto / plain on target {statistics.median(target_lto[name]) / med:.2f}"
                     if target_lto.get(name) else ""))
    if target.get("motion_bls") and target.get("motion_pid"):
        print(f"ratio BLS / PID step on target: worst {max(target['motion_bls']) / max(target['motion_pid']):.2f}, "
              f"median {statistics.median(target['motion_bls']) / statistics.median(target['motion_pid']):.2f}")
    return 0


# ---- the serial-line image on an emulated STM32F405 ----------------------------------

# CANopen NMT (docs/can-protocol.md): command specifiers and the heartbeat's states.
NMT_START, NMT_STOP = 1, 2
HB_BOOT_UP, HB_PRE_OPERATIONAL, HB_OPERATIONAL, HB_STOPPED = 0, 0x7F, 5, 4
NODE_STATE_FAULT = 4
SAFE_STOP_ROUNDS = 2      # zero WheelCmd frames per wheel from the fault handler (main.c)
FAULT_PC = 0xFFFFFFF0     # the System region is execute-never: a fetch there faults
# Lines the image must refuse, answer with '\a' and count (FwDiag.can_errors).
BAD_LINES = (
    ("corrupt", b"tXYZ0\r"),                   # not hex
    ("truncated", b"t0002AB\r"),               # DLC 2, one data byte
    ("extended", b"T0000000120000\r"),         # 29-bit identifier
    ("remote", b"r0000\r"),                    # remote frame
    ("overlong", b"t0008" + b"0" * 60 + b"\r"),  # longer than the line buffer
)


class GdbStub:
    """Just enough of the GDB remote protocol to halt qemu's CPU, rewrite its registers and let
    it go on (``-gdb unix:PATH,server=on,wait=off``): the smoke test's way to make a fault."""

    def __init__(self, path, timeout=5.0):
        import socket
        import time
        deadline = time.monotonic() + timeout
        while True:
            self.sock = socket.socket(socket.AF_UNIX)
            try:
                self.sock.connect(path)
                break
            except OSError:
                self.sock.close()
                if time.monotonic() > deadline:
                    raise SystemExit(f"error: no gdb stub at {path}")
                time.sleep(0.05)
        self.sock.settimeout(timeout)
        self.buf = b""
        # Halt (qemu may already have stopped the CPU on the connection, and then ignores
        # the interrupt byte), and ask why it stopped: the answer is a stop reply either way.
        self.sock.sendall(b"\x03")
        self.command("?", want_stop=True)

    def _packet(self):
        """The next packet's payload (acknowledged); '+' acks are skipped."""
        while True:
            start = self.buf.find(b"$")
            end = self.buf.find(b"#", start + 1) if start >= 0 else -1
            if start >= 0 and end >= 0 and len(self.buf) >= end + 3:
                body = self.buf[start + 1:end]
                self.buf = self.buf[end + 3:]
                self.sock.sendall(b"+")
                return body.decode()
            chunk = self.sock.recv(65536)
            if not chunk:
                raise SystemExit("error: gdb stub closed the connection")
            self.buf += chunk

    def _send(self, data):
        body = data.encode()
        self.sock.sendall(b"$" + body + b"#%02x" % (sum(body) & 0xFF))

    def command(self, data, want_stop=False, tries=3):
        """The reply to one packet; stray stop replies (of the halt above) are skipped unless
        want_stop. A packet without an answer within the timeout is sent again (a busy machine)."""
        for attempt in range(tries):
            self._send(data)
            try:
                while True:
                    reply = self._packet()
                    if reply.startswith(("T", "S")) == want_stop:
                        return reply
            except TimeoutError:
                if attempt == tries - 1:
                    raise
        raise AssertionError("unreachable")

    def set_pc(self, pc):
        """Writes the program counter (r15) of the halted CPU."""
        regs = self.command("g")
        if len(regs) < 128:
            raise SystemExit(f"error: short register dump from the gdb stub: {regs!r}")
        reply = self.command("G" + regs[:120] + pc.to_bytes(4, "little").hex() + regs[128:])
        if reply != "OK":
            raise SystemExit(f"error: the gdb stub refused the registers: {reply!r}")

    def read_word(self, addr):
        """A 32-bit little-endian word of the target's memory."""
        reply = self.command(f"m{addr:x},4")
        if len(reply) != 8:
            raise SystemExit(f"error: cannot read 0x{addr:08x} through the gdb stub: {reply!r}")
        return int.from_bytes(bytes.fromhex(reply), "little")

    def resume(self):
        self.sock.sendall(b"$c#63")

    def close(self):
        self.sock.close()


def _owmr_modules():
    """owmr.mcu and owmr.protocol from the tree's tools/ folder."""
    root = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
    sys.path.insert(0, os.path.join(root, "tools"))
    from owmr import mcu, protocol
    return mcu, protocol


class NodeOnLine:
    """Frames of one node on the serial link, decoded with the DBC."""

    def __init__(self, link, proto, node=1):
        self.link, self.proto, self.node = link, proto, node
        self.nmt = 0
        self.frames = []    # (monotonic time, name, values)
        self.replies = []   # b"\r" / b"\a" lines

    def pump(self, seconds, mcu):
        self.feed(self.link.lines(seconds), mcu)

    def feed(self, lines, mcu):
        for now, line in lines:
            body = line[:-1]
            if body == b"":
                self.replies.append(line)
                continue
            parsed = mcu.parse_slcan_line(body)
            if parsed is None:
                self.frames.append((now, None, {"line": line}))
                continue
            fid, data = parsed
            try:
                name, values = self.proto.decode(fid, data)
            except Exception as exc:  # a frame the DBC does not know, or a bad CRC, is a finding
                name, values = None, {"error": str(exc), "id": fid}
            self.frames.append((now, name, values))

    def last(self, name):
        found = [v for _, n, v in self.frames if n == name]
        return found[-1] if found else None

    def send_nmt(self, mcu, command):
        data = self.proto.encode("Nmt", {"command": command, "node_id": self.node}, counter=self.nmt)
        self.nmt = (self.nmt + 1) % 16
        self.link.send(mcu.slcan_line(self.proto.frame_id("Nmt"), data))

    def clear(self):
        self.frames, self.replies = [], []


def cmd_smoke(args):
    """Boots the serial-line image on qemu's netduinoplus2 with USART1 on a unix socket and
    checks that it is the node: silent until the host opens the channel, then the node's
    heartbeat at its period (wall clock), NMT start and stop change its state in the
    heartbeat and FwStatus, and corrupt, truncated, extended, remote and overlong lines are
    answered with an error, counted in FwDiag.can_errors, and do not stop it answering."""
    import statistics as st
    mcu, protocol = _owmr_modules()
    proto = protocol.Protocol()
    os.makedirs(args.work, exist_ok=True)
    cfg = os.path.join(args.work, "smoke-config.bin")
    with open(cfg, "wb") as f:
        f.write(mcu.config_blob([]))
    link = mcu.SerialLink(os.path.join(args.work, "smoke-usart1.sock"))
    gdb_path = os.path.join(args.work, "smoke-gdb.sock")
    argv = mcu.qemu_argv(args.elf, cfg, f"socket,path={link.path}") + ["-gdb", f"unix:{gdb_path},server=on,wait=off"]
    log = open(os.path.join(args.work, "smoke-qemu.log"), "wb")
    proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=log, stderr=log)
    results = []
    try:
        link.accept(args.timeout)
        node = NodeOnLine(link, proto)
        node.pump(0.5, mcu)
        results.append(("smoke:silent_until_open", not node.frames and not node.replies,
                        f"{len(node.frames)} frames before the channel was opened"))
        link.send(b"O\r")
        node.pump(1.2, mcu)
        results.append(("smoke:open_answered_ok", node.replies[:1] == [b"\r"], f"replies {node.replies[:3]}"))
        hb = [(t, v) for t, n, v in node.frames if n == "HbFw"]
        results.append(("smoke:heartbeat_pre_operational",
                        bool(hb) and all(v["nmt_state"] == HB_PRE_OPERATIONAL for _, v in hb),
                        f"{len(hb)} heartbeats, states {sorted({v['nmt_state'] for _, v in hb})}"))
        gaps = [1000.0 * (b[0] - a[0]) for a, b in zip(hb, hb[1:])]
        med = st.median(gaps) if gaps else 0.0
        # 100 ms of the node's clock; the HSI-for-168-MHz mistake would make it 10 ms.
        results.append(("smoke:heartbeat_period_is_wall_clock", 50.0 <= med <= 200.0,
                        f"median heartbeat interval {med:.1f} ms over {len(gaps)} intervals (node: 100 ms)"))
        unknown = [v for _, n, v in node.frames if n is None]
        results.append(("smoke:every_line_is_a_valid_frame", not unknown, f"{len(unknown)} bad: {unknown[:3]}"))
        diag0 = node.last("FwDiag")

        node.clear()
        node.send_nmt(mcu, NMT_START)
        node.pump(0.5, mcu)
        status, beat = node.last("FwStatus"), node.last("HbFw")
        results.append(("smoke:nmt_start_operational",
                        beat is not None and beat["nmt_state"] == HB_OPERATIONAL and status is not None
                        and status["node_state"] == beat["node_state"],
                        f"heartbeat {beat}, FwStatus node_state {status and status['node_state']}"))

        node.clear()
        for _, line in BAD_LINES:
            link.send(line)
        node.pump(0.5, mcu)
        results.append(("smoke:bad_lines_answered_with_error",
                        node.replies.count(b"\a") == len(BAD_LINES), f"replies {node.replies}"))
        diag = node.last("FwDiag")
        before = diag0["can_errors"] if diag0 else 0
        results.append(("smoke:bad_lines_counted_in_fwdiag",
                        diag is not None and diag["can_errors"] - before == len(BAD_LINES),
                        f"FwDiag.can_errors {before} -> {diag and diag['can_errors']} "
                        f"after {len(BAD_LINES)} bad lines ({', '.join(n for n, _ in BAD_LINES)})"))

        node.clear()
        node.send_nmt(mcu, NMT_STOP)
        node.pump(0.5, mcu)
        beat = node.last("HbFw")
        results.append(("smoke:still_answers_after_bad_lines",
                        beat is not None and beat["nmt_state"] == HB_STOPPED, f"heartbeat after NMT stop {beat}"))

        # A fault: the CPU's PC is pointed at execute-never memory through the gdb stub.
        node.send_nmt(mcu, NMT_START)
        node.pump(0.3, mcu)
        wheels = ("WheelCmd1", "WheelCmd2", "WheelCmd3", "WheelCmd4")
        before = {w: node.last(w) for w in wheels}
        node.clear()
        with link.reading() as lines:
            gdb = GdbStub(gdb_path)
            gdb.set_pc(FAULT_PC)
            gdb.resume()
            gdb.close()
        node.feed(lines, mcu)
        node.pump(1.0, mcu)
        names = [n for _, n, _ in node.frames]
        first = next((i for i, (_, n, v) in enumerate(node.frames)
                      if n in wheels and v["node_state"] == NODE_STATE_FAULT), None)
        stop = node.frames[first:first + 4 * SAFE_STOP_ROUNDS] if first is not None else []
        for _, n, v in node.frames[:first or 0]:
            if n in wheels:  # steps that went out between the last look and the halt
                before[n] = v
        got = [(n, v["counter"]) for _, n, v in stop]
        # Each wheel's rounds carry consecutive E2E counters after the last one seen: frames
        # the node had counted but the fault cut off are lost (a step of at most 2 is accepted;
        # a larger jump resynchronises the plant's receiver on the first round, and it takes
        # the second).
        first_round = {n: c for n, c in got[:4]}
        order_ok = [n for n, _ in got] == list(wheels) * SAFE_STOP_ROUNDS and all(
            c == (first_round[n] + i // 4) % 16 for i, (n, c) in enumerate(got))
        follows = all(before[w] is not None and (first_round.get(w, -1) - before[w]["counter"]) % 16 != 0
                      for w in wheels)
        results.append(("smoke:fault_sends_zero_wheel_commands",
                        len(got) == 4 * SAFE_STOP_ROUNDS and order_ok and follows
                        and all(v["speed"] == 0 and v["node_state"] == NODE_STATE_FAULT for _, _, v in stop),
                        f"after the fault: {names[:12]}; wheel frames {got}; last counters before "
                        f"{ {w: before[w] and before[w]['counter'] for w in wheels} }"))
        after = [v for _, n, v in node.frames[(first or 0) + len(stop):] if n == "HbFw"]
        results.append(("smoke:fault_resets_into_boot_up",
                        len(after) >= 2 and after[0]["nmt_state"] == HB_BOOT_UP
                        and after[1]["nmt_state"] == HB_PRE_OPERATIONAL,
                        f"heartbeats after the zero wheel commands: {[v['nmt_state'] for v in after[:4]]}"))
        print(f"smoke: heartbeat median {med:.1f} ms, FwDiag.can_errors {diag and diag['can_errors']}, "
              f"{len(stop)} zero wheel commands on the fault, then heartbeats {[v['nmt_state'] for v in after[:3]]}")
    except Exception as exc:  # the emulator died or never connected: one failed check, not a traceback
        import traceback
        where = traceback.extract_tb(exc.__traceback__)[-1]
        results.append(("smoke:run", False, f"{exc!r} at {os.path.basename(where.filename)}:{where.lineno}"))
    finally:
        if os.path.exists(gdb_path):
            os.remove(gdb_path)
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
        link.close()
        log.close()
    return 1 if unity_summary(results) else 0


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("softfloat")
    p.add_argument("--nm", default="arm-none-eabi-nm")
    p.add_argument("--self-test", metavar="CC", help="also check that a float-using probe built with CC is caught")
    p.add_argument("files", nargs="+")
    p.set_defaults(func=cmd_softfloat)
    p = sub.add_parser("checksums")
    p.add_argument("host_log")
    p.add_argument("target_log")
    p.set_defaults(func=cmd_checksums)
    p = sub.add_parser("size")
    p.add_argument("--size", default="arm-none-eabi-size")
    p.add_argument("--elf", required=True)
    p.add_argument("--core", required=True)
    p.add_argument("--map")
    p.add_argument("--nm", default="arm-none-eabi-nm")
    p.add_argument("--instance", help="symbol of the controller instance in the image")
    p.add_argument("--root", default="motion_step", help="entry point for the stack depth")
    p.add_argument("--callgraph", nargs="*", help="gcc -fcallgraph-info=su files of the core")
    p.add_argument("--indirect", nargs="*", help="functions a call through a pointer can reach")
    p.set_defaults(func=cmd_size)
    p = sub.add_parser("budget")
    p.add_argument("--size", default="arm-none-eabi-size")
    p.add_argument("--flash", type=int, required=True, help="flash budget in bytes")
    p.add_argument("--ram", type=int, required=True, help="RAM budget in bytes")
    p.add_argument("elfs", nargs="+")
    p.set_defaults(func=cmd_budget)
    p = sub.add_parser("objects")
    p.add_argument("--ar", default="arm-none-eabi-ar")
    p.add_argument("--transport", action="append", required=True, help="object file name of a transport (repeat)")
    p.add_argument("maps", nargs="+")
    p.set_defaults(func=cmd_objects)
    p = sub.add_parser("bench")
    p.add_argument("--qemu", required=True)
    p.add_argument("--elf", required=True)
    p.add_argument("--elf-lto")
    p.add_argument("--host", required=True)
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--work", required=True)
    p.add_argument("--opt", default="-O2")
    p.set_defaults(func=cmd_bench)
    p = sub.add_parser("smoke")
    p.add_argument("--elf", required=True, help="the serial-line image")
    p.add_argument("--work", required=True)
    p.add_argument("--timeout", type=float, default=20.0, help="seconds to wait for the emulator")
    p.set_defaults(func=cmd_smoke)
    args = ap.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
