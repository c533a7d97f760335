"""`make lint`: every C source of the firmware, the protocol, the host runtime
and the simulation is formatted by .clang-format and clean under cppcheck.

The Makefile passes the file list (OWMR_LINT_FILES) and cppcheck's include
flags (OWMR_CPPCHECK_FLAGS), so `make format` and this check read the same
list. A finding is fixed in the code, not suppressed; a deviation that must
stay is written next to the code with cppcheck's inline suppression and its
reason.
"""

import os
import shlex
import subprocess

import pytest

pytestmark = pytest.mark.lint

FILES = os.environ.get("OWMR_LINT_FILES", "").split()
CPPCHECK_FLAGS = shlex.split(os.environ.get("OWMR_CPPCHECK_FLAGS", ""))


def test_the_file_list_is_given():
    assert FILES, "OWMR_LINT_FILES is empty: run the check through `make lint`"


@pytest.mark.parametrize("path", FILES)
def test_clang_format(path):
    done = subprocess.run(["clang-format", "--dry-run", "--Werror", path], capture_output=True, text=True)
    assert done.returncode == 0, f"{path} is not formatted (run `make format`):\n{done.stderr[:2000]}"


def test_cppcheck():
    sources = [f for f in FILES if f.endswith(".c")]
    done = subprocess.run(
        ["cppcheck", "--quiet", "--std=c11", "--enable=warning,style,performance,portability",
         "--inline-suppr", "--suppress=missingIncludeSystem", "--error-exitcode=1",
         "--template={file}:{line}: {severity}: {message} [{id}]", *CPPCHECK_FLAGS, *sources],
        capture_output=True, text=True)
    findings = [line for line in done.stderr.splitlines() if ": " in line and "[" in line]
    assert done.returncode == 0 and not findings, "\n".join(findings) or done.stderr
