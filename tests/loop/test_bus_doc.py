"""Every recipe of docs/bus.md ("Working with the bus"), run as a user would type it.

A recipe is a fenced block after a `<!-- recipe: KIND -->` line. Its commands run as one
`sh -e` script from the project folder, with the project's tools first on PATH, and the
script must end with status 0. A line `#> TEXT` under a command is what the command
prints: the lines must appear, in order, in the script's output (stdout and stderr
together). KIND says where the block runs:

- host: without a bus (the pytest suite);
- bus: on a bus, in `$OWMR_CAN_CHANNEL` (the loop suite, inside `owmr vcan`); afterwards
  `owmr down` stops whatever a failed recipe left up;
- session: from the host, with `owmr vcan` sessions of its own (the vcan suite).
"""

import os
import re
import subprocess
import sys

import pytest

from owmr import paths

DOC = os.path.join(paths.ROOT, "docs", "bus.md")
KINDS = ("host", "bus", "session")
RECIPE = re.compile(r"^<!-- recipe: (\w+) -->\n```sh\n(.*?)^```", re.M | re.S)
TIMEOUT_S = {"host": 60, "bus": 300, "session": 600}


def recipes(kind):
    """(line number, script, expected lines) of every recipe of KIND, in the doc's order."""
    with open(DOC) as f:
        text = f.read()
    found = []
    for m in RECIPE.finditer(text):
        if m.group(1) not in KINDS:
            raise AssertionError(f"docs/bus.md:{text.count(chr(10), 0, m.start()) + 1}: unknown recipe kind "
                                 f"{m.group(1)!r}, not one of {', '.join(KINDS)}")
        if m.group(1) == kind:
            body = m.group(2)
            expect = [line[3:] for line in body.splitlines() if line.startswith("#> ")]
            found.append((text.count("\n", 0, m.start()) + 2, body, expect))
    return found


def ids(kind):
    return [f"line{line}" for line, _, _ in recipes(kind)]


def user_env(extra=None):
    """The environment of a user's shell: the project's tools (owmr, python) first on PATH."""
    path = os.pathsep.join((os.path.dirname(sys.executable), os.environ.get("PATH", "")))
    return {**os.environ, "PATH": path, **(extra or {})}


def sh(script, timeout, env=None):
    return subprocess.run(["sh", "-e", "-c", script], cwd=paths.ROOT, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=timeout, env=user_env(env))


def run_recipe(script, expect, kind, env=None):
    done = sh(script, TIMEOUT_S[kind], env)
    out = done.stdout
    assert done.returncode == 0, f"the recipe ended with status {done.returncode}:\n{out}"
    at = 0
    for line in expect:
        found = out.find(line, at)
        assert found >= 0, f"the recipe did not print {line!r} (after what it printed before):\n{out}"
        at = found + len(line)


def test_every_kind_has_recipes_and_every_recipe_a_check():
    for kind in KINDS:
        assert recipes(kind), f"docs/bus.md has no {kind} recipe"
        for line, body, expect in recipes(kind):
            assert expect, f"docs/bus.md:{line}: a recipe without a `#> ` line checks only its status"


@pytest.mark.parametrize("recipe", recipes("host"), ids=ids("host"))
def test_host_recipe(recipe):
    _, script, expect = recipe
    run_recipe(script, expect, "host")


@pytest.mark.bus
@pytest.mark.parametrize("recipe", recipes("bus"), ids=ids("bus"))
def test_bus_recipe(recipe, channel, tmp_path):
    _, script, expect = recipe
    env = {"OWMR_UP_DIR": str(tmp_path / "up")}
    try:
        run_recipe(script, expect, "bus", env)
    finally:
        sh("owmr down || true", 60, env)


@pytest.mark.bus
@pytest.mark.parametrize("recipe", recipes("session"), ids=ids("session"))
def test_session_recipe(recipe):
    if os.environ.get("OWMR_VCAN"):
        pytest.skip("already inside `owmr vcan`: a session recipe starts a bus session of its own")
    _, script, expect = recipe
    try:
        run_recipe(script, expect, "session")
    finally:
        sh("owmr vcan down --name doc || true", 120)
