"""One test per fuzzing harness (tests/fuzz/fuzz.mk): its regressions replayed,
then FUZZ_SECONDS of search, through run_fuzz.py. The test fails when the run
found a crash (or a regression crashed again); its line
``fuzz NAME: N execs, K crashes`` is printed either way."""

import os
import re
import shlex
import subprocess

import pytest

NAMES = os.environ.get("OWMR_FUZZ_NAMES", "").split()
LINE_RE = re.compile(r"^fuzz (\S+): (\d+) execs, (\d+) crashes")


@pytest.mark.parametrize("name", NAMES)
def test_harness_finds_no_crash(name, capsys):
    r = subprocess.run(shlex.split(os.environ["OWMR_FUZZ_RUN"]) + [name], capture_output=True, text=True)
    with capsys.disabled():
        print(("\n" + r.stdout.rstrip()) if r.stdout else "", flush=True)
    lines = r.stdout.strip().splitlines()
    assert lines, f"run_fuzz.py printed nothing: {r.stderr}"
    m = LINE_RE.match(lines[-1])
    assert m and m.group(1) == name, f"last line is not the harness's summary: {lines[-1]!r}"
    assert int(m.group(2)) > 0, "the harness ran no input"
    assert int(m.group(3)) == 0 and r.returncode == 0, lines[-1]
