"""Instructions per call of the fx and kin functions on the Cortex-M4.

Runs measure_fx_cost.elf on qemu with one instruction per translation block
(-singlestep) and the exec log (-d exec,nochain), counts the log lines
between consecutive calls of mark() and prints instructions per call with
the empty loop subtracted.

usage: measure_fx_cost.py --elf X.elf --nm arm-none-eabi-nm --qemu "qemu-system-arm ..."
"""

import argparse
import os
import re
import shlex
import subprocess
import sys

NAMES = ["(loop)", "fx_add", "fx_mul", "fx_div", "fx_sqrt", "fx_hypot", "fx_sin", "fx_cos",
         "fx_sincos", "fx_atan2", "fx_exp", "fx_sigmoid", "fx_wrap_angle", "kin_inverse",
         "kin_forward", "kin_init"]
CALLS = 64


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--elf", required=True)
    ap.add_argument("--nm", default="arm-none-eabi-nm")
    ap.add_argument("--qemu", required=True)
    args = ap.parse_args()
    syms = subprocess.run([args.nm, args.elf], check=True, capture_output=True, text=True).stdout
    mark = next((int(l.split()[0], 16) for l in syms.splitlines() if l.endswith(" mark")), None)
    if mark is None:
        sys.exit("error: no symbol 'mark' in " + args.elf)
    mark &= ~1
    rfd, wfd = os.pipe()
    cmd = shlex.split(args.qemu) + ["-kernel", args.elf, "-singlestep", "-d", "exec,nochain",
                                    "-D", f"/dev/fd/{wfd}"]
    proc = subprocess.Popen(cmd, pass_fds=(wfd,), stdout=subprocess.DEVNULL)
    os.close(wfd)
    pc = re.compile(r"/([0-9a-f]{8})/")
    n = 0
    hits = []
    with os.fdopen(rfd) as log:
        for line in log:
            if not line.startswith("Trace"):
                continue
            n += 1
            m = pc.search(line)
            if m and int(m.group(1), 16) == mark:
                hits.append(n)
    if proc.wait() != 0:
        sys.exit("error: qemu exited with status %d" % proc.returncode)
    segs = [hits[2 * j + 1] - hits[2 * j] for j in range(len(hits) // 2)]
    if len(segs) != len(NAMES):
        sys.exit("error: expected %d marked sections, found %d" % (len(NAMES), len(segs)))
    loop = segs[0] / CALLS
    print("Cortex-M4 instructions per call (qemu mps2-an386, -singlestep exec log; "
          "mean over %d inputs, empty loop of %.1f subtracted)" % (CALLS, loop))
    for name, s in zip(NAMES[1:], segs[1:]):
        per = s if name == "kin_init" else s / CALLS - loop
        print(f"  {name:14s} {per:10.1f}")


if __name__ == "__main__":
    main()
