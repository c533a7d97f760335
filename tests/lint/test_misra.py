"""`make lint`: the firmware is clean under cppcheck's MISRA C:2012 addon,
except for the deviations written down in docs/misra.md.

The analysed sources are what goes into a firmware image: every C file under
firmware/ (core, node, both ports) but the emulator benchmark, and the E2E
receiver the node links (can_protocol/src/e2e.c), with the headers they
include. firmware/misra.supp
lists the deviations in cppcheck's suppressions format, each rule with its
scope (the whole firmware, a folder or a file). Its section "to fix" holds
findings of files that are being changed elsewhere: they are listed as
pending (a warning in the run's summary, one line per finding) until the
entry matches nothing, and then the entry must go.

A deviation that no longer matches a finding fails the check too: the list
stays as short as the code allows. Without the rule texts (which MISRA
licenses separately) cppcheck reports rule numbers only; docs/misra.md names
each deviated rule.
"""

import functools
import os
import re
import shlex
import subprocess
import tempfile
import warnings

import pytest

pytestmark = pytest.mark.lint

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
SUPPRESSIONS = "firmware/misra.supp"
DOC = "docs/misra.md"
PENDING_HEADER = "# ---- to fix"
FILES = os.environ.get("OWMR_LINT_FILES", "").split()
CPPCHECK_FLAGS = shlex.split(os.environ.get("OWMR_CPPCHECK_FLAGS", ""))


class MisraPending(UserWarning):
    """The findings of the files under "to fix": shown in the warnings summary of the run."""


FINDING = re.compile(r"^(?P<file>[^:]+):(?P<line>-?\d+): (?P<id>[\w.-]+): (?P<message>.*)$")


# Built for the emulator's instruction counts (make bench-firmware), never into an image.
NOT_IN_AN_IMAGE = ("firmware/port/cortex-m/bench_steps.c",)


def sources():
    """The C files of a firmware image: firmware/**.c and the E2E receiver."""
    return [f for f in FILES if f.endswith(".c") and f not in NOT_IN_AN_IMAGE
            and (f.startswith("firmware/") or f == "can_protocol/src/e2e.c")]


def read_suppressions():
    """(deviations, pending): the entries of firmware/misra.supp, ``id[:file[:line]]`` each,
    those after the "to fix" header apart."""
    deviations, pending, section = [], [], None
    with open(os.path.join(ROOT, SUPPRESSIONS)) as f:
        for raw in f:
            line = raw.strip()
            if line.startswith("# ----"):
                section = "pending" if line.startswith(PENDING_HEADER) else None
            if not line or line.startswith("#"):
                continue
            (pending if section == "pending" else deviations).append(line)
    return deviations, pending


def entry_matches(entry, finding):
    """True if suppression entry ``id[:file[:line]]`` covers finding (file, line, id); a file
    pattern may end in ``*``, as cppcheck's do."""
    parts = entry.split(":")
    rule, pattern, line = parts[0], parts[1] if len(parts) > 1 else "*", parts[2] if len(parts) > 2 else None
    file, at, fid = finding
    if rule != fid and not (rule.endswith("*") and fid.startswith(rule[:-1])):
        return False
    if pattern.endswith("*") and not file.startswith(pattern[:-1]) or not pattern.endswith("*") and file != pattern:
        return False
    return line is None or int(line) == at


@functools.lru_cache(maxsize=None)
def analyse():
    """(findings, unmatched deviations): one cppcheck run with the MISRA addon, the deviations
    suppressed and the pending entries not, so their findings are seen."""
    deviations, _ = read_suppressions()
    # The addon's dump files go to a folder of this run's own, not beside the sources, where a
    # second run in the same tree would overwrite them.
    with tempfile.TemporaryDirectory(prefix="owmr-misra-") as work:
        supp = os.path.join(work, "deviations.supp")
        with open(supp, "w") as f:
            f.write("\n".join(deviations) + "\n")
        done = subprocess.run(
            ["cppcheck", "--quiet", "--std=c11", "--addon=misra", "--enable=information", f"--suppressions-list={supp}",
             f"--cppcheck-build-dir={work}", "--template={file}:{line}: {id}: {message}", *CPPCHECK_FLAGS,
             *sources()],
            capture_output=True, text=True, cwd=ROOT)
    findings, unmatched = set(), []
    for line in done.stderr.splitlines():
        m = FINDING.match(line.strip())
        if not m:
            continue
        if m["id"] == "unmatchedSuppression":
            unmatched.append(m["message"])
        elif m["id"].startswith("misra-"):
            findings.add((m["file"], int(m["line"]), m["id"]))
    assert findings or done.returncode == 0, done.stderr[-2000:]
    return sorted(findings), unmatched


def test_the_sources_are_given():
    assert sources(), "OWMR_LINT_FILES has no firmware source: run the check through `make lint`"


def test_no_misra_finding_outside_the_deviations():
    findings, _ = analyse()
    _, pending = read_suppressions()
    new = [f for f in findings if not any(entry_matches(e, f) for e in pending)]
    assert not new, ("MISRA findings (fix them, or deviate with a reason in docs/misra.md and an entry in "
                     f"{SUPPRESSIONS}):\n" + "\n".join(f"{f}:{n}: [{i}]" for f, n, i in new))


def test_every_deviation_still_matches_a_finding():
    _, unmatched = analyse()
    assert not unmatched, (f"deviations in {SUPPRESSIONS} that match no finding any more: remove them "
                           "(and their line in docs/misra.md):\n" + "\n".join(unmatched))


def test_every_deviated_rule_is_documented():
    with open(os.path.join(ROOT, DOC)) as f:
        doc = f.read()
    deviations, pending = read_suppressions()
    rules = {e.split(":")[0].removeprefix("misra-c2012-") for e in deviations if e.startswith("misra-c2012-")}
    rows = {r.strip() for cell in re.findall(r"^\| ([\d., ]+) \|", doc, re.M) for r in cell.split(",")}
    missing = sorted(rules - rows)
    assert not missing, f"rules deviated in {SUPPRESSIONS} without a row in {DOC}: {', '.join(missing)}"
    files = [e.split(":")[1] for e in pending]
    assert all(f"`{f}`" in doc for f in files), f"files to fix in {SUPPRESSIONS} not named in {DOC}"


def test_pending_findings_of_files_being_changed():
    findings, _ = analyse()
    _, pending = read_suppressions()
    stale = [e for e in pending if not any(entry_matches(e, f) for f in findings)]
    assert not stale, (f"entries under '{PENDING_HEADER}' in {SUPPRESSIONS} that match no finding: fixed, "
                       "remove them (and their rows in docs/misra.md):\n" + "\n".join(stale))
    listed = [f"{f}:{n}: [{i}]" for f, n, i in findings if any(entry_matches(e, (f, n, i)) for e in pending)]
    if listed:
        warnings.warn(MisraPending(f"{len(listed)} MISRA findings to fix (firmware/misra.supp, "
                                   "section 'to fix'):\n" + "\n".join(listed)))
