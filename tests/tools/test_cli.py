"""The lazy ``owmr`` CLI, and what the fast commands import.

``owmr send estop`` must cost about what ``python -c "import can"`` costs, so
its path imports none of the heavy libraries; checked on the modules a fresh
interpreter holds after the command (no timing: timings are make bench-send's).
"""

import json
import os
import subprocess
import sys

import pytest

from owmr import cli

HEAVY = ("cantools", "numpy", "matplotlib", "lcm", "crccheck", "scipy", "yaml", "tqdm")

# Runs the CLI, then writes its exit status and the imported modules as JSON to the file
# named by OWMR_PROBE_OUT (stdout and stderr stay the CLI's).
PROBE = """
import json, os, sys
from owmr import cli
def report(code):
    with open(os.environ["OWMR_PROBE_OUT"], "w") as out:
        json.dump({"code": code, "modules": sorted(sys.modules)}, out)
try:
    cli.main(sys.argv[1:])
except SystemExit as done:
    report(done.code)
    raise
"""


@pytest.fixture
def imported(tmp_path):
    def run(*argv):
        out = tmp_path / "probe.json"
        env = {**os.environ, "OWMR_PROBE_OUT": str(out)}
        proc = subprocess.run([sys.executable, "-c", PROBE, *argv], capture_output=True, text=True,
                              timeout=120, env=env)
        result = json.loads(out.read_text())
        assert result["code"] == proc.returncode
        return result["code"], set(result["modules"]), proc
    return run


def heavy(modules):
    return sorted(m for m in modules if m.split(".")[0] in HEAVY)


@pytest.mark.parametrize("argv", [
    ["send", "estop", "--interface", "virtual", "--channel", "probe"],
    ["send", "mode", "pid", "--interface", "virtual", "--channel", "probe"],
    ["frame", "ModeCmd", "estop=1"],
    ["frame", "--decode", "101#0002005A"],
])
def test_fast_commands_import_no_heavy_library(argv, imported):
    code, modules, proc = imported(*argv)
    assert code == 0, proc.stderr
    assert heavy(modules) == []
    others = {f"owmr.{name}" for name in cli.COMMANDS} - {f"owmr.{argv[0]}"}
    assert not modules & others, f"other subcommand modules imported: {sorted(modules & others)}"


def test_version_imports_no_subcommand(imported):
    code, modules, proc = imported("--version")
    assert code == 0 and proc.stdout.startswith("owmr ")
    assert not modules & {f"owmr.{name}" for name in cli.COMMANDS}
    assert "can" not in modules


def test_help_lists_every_subcommand(imported):
    code, modules, proc = imported("--help")
    assert code == 0
    for name in cli.COMMANDS:
        assert f"owmr.{name}" in modules
        assert f"    {name}" in proc.stdout


@pytest.mark.parametrize("argv", [["bogus"], [], ["--debug"], ["--debug", "nosuch", "x"]])
def test_unknown_or_missing_subcommand_is_argparse_error(argv, imported):
    code, _, proc = imported(*argv)
    assert code == 2
    assert "usage: owmr" in proc.stderr
    if argv and argv[-1] != "--debug":
        assert "invalid choice" in proc.stderr and "'send'" in proc.stderr and "'frame'" in proc.stderr


def test_debug_before_the_subcommand_still_imports_only_it(imported):
    code, modules, proc = imported("--debug", "frame", "Sync", "counter=1")
    assert code == 0 and proc.stdout.strip() == "080#01"
    assert "owmr.frame" in modules and "owmr.plot" not in modules
