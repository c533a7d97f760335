#!/usr/bin/env python3
"""Checks and figures for the Cortex-M4 target build (used by firmware/target.mk).

Subcommands:
  size       flash and RAM of the whole image, of the core archive, and of the
             part of the core the image links (from the linker map)
  softfloat  fails if an object or image references a soft-float helper or libm
  checksums  compares the CHECKSUM lines of a host run and a target run
  bench      instructions per control step on the target (qemu, one instruction
             per translation block, exec log) and on the host (callgrind)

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


# ---- instruction counting --------------------------------------------------------

TRACE_RE = re.compile(r"^Trace \d+: 0x[0-9a-f]+ \[[0-9a-f]+/([0-9a-f]+)/[0-9a-f]+/[0-9a-f]+\] (\S*)")


def count_segments(lines):
    """{segment: [instructions per occurrence]} between bench_begin_<segment> and bench_end.

    Every log line is one executed instruction (-singlestep); the marker
    functions' own instructions are not counted.
    """
    segments = {}
    per_fn = {}
    current = None
    count = 0
    for line in lines:
        m = TRACE_RE.match(line)
        if not m:
            continue
        sym = m.group(2)
        if sym.startswith("bench_begin_"):
            current = sym[len("bench_begin_"):]
            count = 0
        elif sym == "bench_end":
            if current is not None:
                segments.setdefault(current, []).append(count)
            current = None
        elif current is not None:
            count += 1
            fns = per_fn.setdefault(current, {})
            fns[sym] = fns.get(sym, 0) + 1
    return segments, per_fn


def run_qemu_count(qemu, elf):
    """Runs the bench ELF with the exec log streamed through a pipe (it is
    about 100 bytes per executed instruction, too big for a file)."""
    rfd, wfd = os.pipe()
    cmd = shlex.split(qemu) + ["-kernel", elf, "-singlestep", "-d", "exec,nochain", "-D", f"/dev/fd/{wfd}"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, pass_fds=(wfd,))
    os.close(wfd)
    with os.fdopen(rfd, errors="replace") as log:
        segs, per_fn = count_segments(log)
    out = proc.stdout.read()
    rc = proc.wait()
    if rc != 0:
        raise SystemExit(f"error: bench ELF exited {rc} under qemu:\n{out}")
    return segs, per_fn, out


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
    ("bls_step", "bls_step alone, one channel", "bls", "bls_step"),
    ("pidc_step", "pidc_step alone, one channel", "pid", "pidc_step"),
    ("kin_inverse", "kin_inverse alone", "kin", "kin_inverse"),
]


def target_block(qemu, elf, label):
    """Counts one bench ELF; prints its block; returns {segment: median}."""
    segs, per_fn, out = run_qemu_count(qemu, elf)
    sys.stdout.write("".join("  target run: " + line + "\n" for line in out.splitlines()))
    empty = segs.get("empty", [])
    overhead = statistics.median(empty) if empty else 0
    print(f"TARGET: Cortex-M4, {label} (qemu mps2-an386, one instruction per block; "
          f"marker overhead {overhead:.0f} subtracted)")
    medians = {}
    for name, desc, _, _ in SEGMENTS:
        counts = [c - overhead for c in segs.get(name, [])]
        if not counts:
            print(f"  {name:12s} no samples")
            continue
        med = statistics.median(counts)
        medians[name] = med
        print(f"  {name:12s} median {med:7.0f}  mean {statistics.mean(counts):7.0f}  min {min(counts):6.0f}  "
              f"max {max(counts):6.0f}  (n={len(counts)})  {desc}")
    for name in ("motion_bls", "motion_pid"):
        fns = per_fn.get(name, {})
        n = len(segs.get(name, [])) or 1
        top = sorted(fns.items(), key=lambda kv: -kv[1])[:8]
        print(f"  {name} by function (own instructions per step): " +
              ", ".join(f"{fn or '?'} {c / n:.0f}" for fn, c in top))
    return medians


def budget_line(label, medians):
    if "motion_bls" in medians:
        t = medians["motion_bls"]
        verdict = "within" if t <= STEP_BUDGET else "over"
        print(f"budget ({label}): one BLS step with kinematics <= {STEP_BUDGET} Cortex-M4 instructions: "
              f"median {t:.0f} = {t / STEP_BUDGET:.0%} of budget ({verdict}, {t - STEP_BUDGET:+.0f})")


def cmd_bench(args):
    os.makedirs(args.work, exist_ok=True)
    print(f"instructions per control step: {args.steps} steps of the closed-loop run "
          f"(0,0,0) -> (12 m, 11 m, 2 pi/3) for each controller, then {args.steps} steps of each function alone")
    target = target_block(args.qemu, args.elf, f"arm-none-eabi-gcc {args.opt}, core linked from its archive")
    target_lto = {}
    if args.elf_lto:
        target_lto = target_block(args.qemu, args.elf_lto, f"arm-none-eabi-gcc {args.opt} -flto (core and bench)")
    print(f"HOST: x86-64 (gcc {args.opt}, valgrind --tool=callgrind: inclusive instructions of the function "
          f"/ calls, so a mean)")
    host = {}
    for name, _, mode, fn in SEGMENTS:
        host[name] = callgrind_count(args.host, mode, args.steps, fn, args.work)
        print(f"  {name:12s} mean   {host[name]:7.0f}")
    budget_line(args.opt, target)
    if target_lto:
        budget_line(f"{args.opt} -flto", target_lto)
    for name in ("motion_bls", "motion_pid"):
        if name in target and host.get(name):
            print(f"ratio {name}: target median / host mean {target[name] / host[name]:.2f}"
                  + (f"; -flto / plain on target {target_lto[name] / target[name]:.2f}" if name in target_lto else ""))
    if "motion_bls" in target and "motion_pid" in target:
        print(f"ratio BLS / PID step on target: {target['motion_bls'] / target['motion_pid']:.2f}")
    return 0


# ---- smoke run of the firmware image on an emulated STM32F405 -------------------------

class Qmp:
    """Minimal QMP client: reads guest memory through the human monitor."""

    def __init__(self, path, deadline):
        import json
        import socket
        import time
        self.json = json
        while True:
            try:
                self.sock = socket.socket(socket.AF_UNIX)
                self.sock.connect(path)
                break
            except OSError:
                self.sock.close()
                if time.monotonic() > deadline:
                    raise SystemExit(f"error: no QMP socket at {path}")
                time.sleep(0.1)
        self.buf = b""
        self._read()  # greeting
        self._call({"execute": "qmp_capabilities"})

    def _read(self):
        while b"\n" not in self.buf:
            chunk = self.sock.recv(65536)
            if not chunk:
                raise SystemExit("error: QMP connection closed")
            self.buf += chunk
        line, self.buf = self.buf.split(b"\n", 1)
        return self.json.loads(line)

    def _call(self, msg):
        self.sock.sendall(self.json.dumps(msg).encode() + b"\n")
        while True:
            reply = self._read()
            if "return" in reply or "error" in reply:
                return reply

    def word(self, addr, size=4):
        fmt = {4: "w", 1: "b"}[size]
        reply = self._call({"execute": "human-monitor-command",
                            "arguments": {"command-line": f"xp /1{fmt}x {addr:#x}"}})
        text = reply.get("return", "")
        m = re.search(r":\s*0x([0-9a-fA-F]+)", text)
        if not m:
            raise SystemExit(f"error: cannot read {addr:#x}: {reply}")
        v = int(m.group(1), 16)
        return v - (1 << 32) if size == 4 and v >= 1 << 31 else v

    def quit(self):
        try:
            self._call({"execute": "quit"})
        except SystemExit:
            pass
        self.sock.close()


def cmd_smoke(args):
    """Boots the firmware image on qemu's netduinoplus2 (an STM32F405 without
    RCC or CAN models) and checks through the monitor that it runs: the clock
    and CAN start-up time out instead of hanging, SysTick fires, the control
    core is stepped once per dt, and the dead-reckoned pose reaches the target."""
    import time
    syms = {}
    out = subprocess.run([args.nm, args.elf], check=True, capture_output=True, text=True).stdout
    for line in out.splitlines():
        f = line.split()
        if len(f) == 3:
            syms[f[2]] = int(f[0], 16)
    need = ("ticks", "control_steps", "motion_divider", "can_up", "pose")
    missing = [n for n in need if n not in syms]
    if missing:
        return unity_summary([("smoke:symbols", False, "image lacks " + ", ".join(missing))])
    sock = os.path.join(args.work, "smoke-qmp.sock")
    os.makedirs(args.work, exist_ok=True)
    if os.path.exists(sock):
        os.remove(sock)
    cmd = shlex.split(args.qemu) + ["-kernel", args.elf, "-qmp", f"unix:{sock},server=on,wait=off"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    results = []
    try:
        deadline = time.monotonic() + args.timeout
        q = Qmp(sock, deadline)
        first = q.word(syms["control_steps"])
        steps = first
        while steps < args.steps and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.2)
            steps = q.word(syms["control_steps"])
        ticks = q.word(syms["ticks"])
        steps = q.word(syms["control_steps"])
        divider = q.word(syms["motion_divider"])
        can_up = q.word(syms["can_up"], 1)
        x, y, th = (q.word(syms["pose"] + 4 * i) / 65536.0 for i in range(3))
        q.quit()
        results.append(("smoke:control_core_stepped_from_systick", steps >= args.steps,
                        f"{steps} control steps (wanted {args.steps}) before the time limit"))
        results.append(("smoke:one_step_per_dt", divider > 0 and abs(ticks // max(divider, 1) - steps) <= 1,
                        f"ticks {ticks}, divider {divider}, steps {steps}"))
        results.append(("smoke:can_start_times_out_without_a_bus", can_up == 0,
                        f"can_up {can_up}: the emulated board has no bxCAN, so start-up must fail"))
        err = max(abs(x - 12.0), abs(y - 11.0))
        results.append(("smoke:pose_reaches_target", err < 0.01 and abs(th - 2.0943951) < 0.01,
                         f"pose ({x:.4f}, {y:.4f}, {th:.4f}) after {steps} steps"))
        print(f"smoke: {steps} steps, {ticks} ticks, divider {divider}, can_up {can_up}, "
              f"pose ({x:.4f} m, {y:.4f} m, {th:.4f} rad)")
    finally:
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
        if os.path.exists(sock):
            os.remove(sock)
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
    p.add_argument("--qemu", required=True)
    p.add_argument("--nm", default="arm-none-eabi-nm")
    p.add_argument("--elf", required=True)
    p.add_argument("--work", required=True)
    p.add_argument("--steps", type=int, default=2000, help="control steps to wait for")
    p.add_argument("--timeout", type=float, default=120.0, help="wall-clock limit in seconds")
    p.set_defaults(func=cmd_smoke)
    args = ap.parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
