"""The harness (tests/run_suites.py) fails a suite that ran nothing, lost a
program or a report, or skipped a test it does not declare."""

import importlib.util
import os
import subprocess
import sys
import textwrap
import tomllib

import pytest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
_spec = importlib.util.spec_from_file_location("run_suites", os.path.join(HERE, "run_suites.py"))
rs = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(rs)


def unity_block(label, file, names, ignored=(), failed=()):
    lines = [f"--- {label}"]
    for i, n in enumerate(names):
        if n in ignored:
            lines.append(f"{file}:{10 + i}:{n}:IGNORE: not on this board")
        elif n in failed:
            lines.append(f"{file}:{10 + i}:{n}:FAIL: Expected 1 Was 2")
        else:
            lines.append(f"{file}:{10 + i}:{n}:PASS")
    lines += ["", "-----------------------",
              f"{len(names)} Tests {len(failed)} Failures {len(ignored)} Ignored ", "FAIL" if failed else "OK"]
    return "\n".join(lines) + "\n"


def judge(spec, output, status=0, reports=()):
    unity, cases, problems = rs.parse_unity(output)
    return rs.check("s", spec, status, unity, cases, problems, list(reports))


def test_a_whole_suite_passes_without_problems():
    out = unity_block("build/host/tests/test_a", "tests/test_a.c", ["t1", "t2"]) + \
        unity_block("build/host/tests/test_b", "tests/test_b.c", ["t3"])
    cases, problems = judge({"unity": ["test_a", "test_b"], "min_tests": 3}, out)
    assert problems == []
    assert [c.name for c in cases] == ["test_a::t1", "test_a::t2", "test_b::t3"]


def test_zero_tests_fail_even_without_a_minimum():
    out = "--- build/t/test_a\n\n-----------------------\n0 Tests 0 Failures 0 Ignored \nOK\n"
    _, problems = judge({"unity": ["test_a"]}, out)
    assert problems == ["ran 0 tests, expects at least 1"]


def test_fewer_tests_than_declared_fail():
    out = unity_block("test_a", "tests/test_a.c", ["t1", "t2"])
    _, problems = judge({"unity": ["test_a"], "min_tests": 3}, out)
    assert problems == ["ran 2 tests, expects at least 3"]


def test_a_program_without_its_summary_fails():
    # test_b crashed before Unity printed anything: the suite's other program
    # alone reaches the minimum, but the missing summary is named.
    out = unity_block("test_a", "tests/test_a.c", ["t1", "t2", "t3"]) + "--- build/t/test_b\nSegmentation fault\n"
    _, problems = judge({"unity": ["test_a", "test_b"], "min_tests": 3}, out)
    assert problems == ["test_b: printed no Unity summary"]


def test_an_undeclared_program_fails():
    out = unity_block("test_a", "tests/test_a.c", ["t1"]) + unity_block("test_new", "tests/test_new.c", ["t2"])
    _, problems = judge({"unity": ["test_a"]}, out)
    assert problems == ["test_new: a Unity program tests/suites.toml does not list"]


def test_a_summary_outside_a_labelled_section_fails():
    out = "\n-----------------------\n4 Tests 0 Failures 0 Ignored \nOK\n"
    _, problems = judge({"unity": []}, out)
    assert "a Unity summary before any '--- LABEL' line" in problems


def test_an_ignored_unity_test_fails_unless_declared():
    out = unity_block("test_a", "tests/test_a.c", ["t1", "t2"], ignored=["t2"])
    _, problems = judge({"unity": ["test_a"]}, out)
    assert problems == ["unexpected skip: test_a::t2: not on this board"]
    declared = {"unity": ["test_a"], "skip": [{"test": "test_a::t2", "reason": "not on this board", "why": "-"}]}
    cases, problems = judge(declared, out)
    assert problems == []
    assert [c.kind for c in cases] == ["passed", "skipped"]


def test_a_failing_unity_test_counts_as_failed():
    out = unity_block("test_a", "tests/test_a.c", ["t1", "t2"], failed=["t1"])
    cases, problems = judge({"unity": ["test_a"]}, out, status=2)
    assert problems == []
    assert [c.kind for c in cases] == ["failed", "passed"]


def test_counts_without_per_test_lines_come_from_the_summary():
    # The emulated target prints the summary; its per-test lines may be lost.
    out = "--- qemu: build/x/test_a.elf\n\n-----------------------\n5 Tests 1 Failures 0 Ignored \nFAIL\n"
    cases, _ = judge({"unity": ["qemu: test_a.elf"]}, out, status=1)
    assert sorted(c.kind for c in cases) == ["failed"] + ["passed"] * 4


def test_a_non_zero_exit_without_a_failure_fails():
    out = unity_block("test_a", "tests/test_a.c", ["t1"])
    _, problems = judge({"unity": ["test_a"]}, out, status=2)
    assert problems == ["exited 2 without a failing test"]


def write_tests(tmp_path, body):
    (tmp_path / "test_sample.py").write_text(textwrap.dedent(body))
    report = tmp_path / "r.xml"
    subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", f"--junitxml={report}",
                    "-o", "junit_family=xunit2", "--rootdir", str(tmp_path), str(tmp_path / "test_sample.py")],
                   cwd=tmp_path, capture_output=True, text=True)
    return report


SAMPLE = """
    import pytest

    def test_ok():
        pass

    def test_skipped():
        pytest.skip("needs two buses")

    class TestGroup:
        @pytest.mark.parametrize("n", [1, 2])
        def test_param(self, n):
            assert n == 1
"""


def test_a_pytest_report_is_read_case_by_case(tmp_path):
    report = write_tests(tmp_path, SAMPLE)
    cases = rs.parse_junit(report)
    kinds = {c.name: c.kind for c in cases}
    assert kinds == {"test_sample::test_ok": "passed", "test_sample::test_skipped": "skipped",
                     "test_sample.TestGroup::test_param[1]": "passed",
                     "test_sample.TestGroup::test_param[2]": "failed"}
    assert [c.message for c in cases if c.kind == "skipped"] == ["needs two buses"]


def test_junit_names_are_pytests_own(tmp_path):
    report = write_tests(tmp_path, SAMPLE)
    ids = ["test_sample.py::test_ok", "test_sample.py::test_skipped",
           "test_sample.py::TestGroup::test_param[1]", "test_sample.py::TestGroup::test_param[2]"]
    assert sorted(rs.junit_name(i) for i in ids) == sorted(c.name for c in rs.parse_junit(report))


def test_an_unexpected_pytest_skip_fails(tmp_path):
    report = write_tests(tmp_path, SAMPLE)
    _, problems = rs.check("s", {"pytest": ["r"]}, 1, {}, [], [], [("r", str(report))])
    assert problems == ["unexpected skip: test_sample::test_skipped: needs two buses"]
    spec = {"pytest": ["r"], "skip": [{"test": "test_sample::*", "reason": "needs * buses", "why": "-"}]}
    _, problems = rs.check("s", spec, 1, {}, [], [], [("r", str(report))])
    assert problems == []


def test_a_missing_report_fails(tmp_path):
    _, problems = rs.check("s", {"pytest": ["r"]}, 0, {}, [], [], [("r", str(tmp_path / "r.xml"))])
    assert problems[0].startswith("r: wrote no report")


def test_the_harness_reports_skips_in_the_closing_line(tmp_path):
    manifest = tmp_path / "suites.toml"
    manifest.write_text('[suites.nosuch]\nunity = ["x"]\n')
    r = subprocess.run([sys.executable, os.path.join(HERE, "run_suites.py"), "--manifest", str(manifest),
                        "--logs", str(tmp_path), "undeclared"], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 1
    assert r.stdout.splitlines()[-1] == "0 passed, 1 failed"
    assert "undeclared: not declared in" in r.stdout


def make_suites():
    r = subprocess.run(["make", "--no-print-directory", "-s", "list-suites"], capture_output=True, text=True,
                       cwd=ROOT, check=True)
    return r.stdout.split()


def test_every_suite_of_make_test_is_declared():
    with open(os.path.join(HERE, "suites.toml"), "rb") as f:
        manifest = tomllib.load(f)["suites"]
    assert sorted(make_suites()) == sorted(manifest)
    for name, spec in manifest.items():
        assert spec.get("unity") or spec.get("pytest"), name
        assert spec.get("min_tests", 0) >= 1, name
        for entry in spec.get("skip", []):
            assert entry.get("why"), f"{name}: a declared skip needs its reason: {entry}"


@pytest.mark.parametrize("name", ["firmware-host", "can-protocol"])
def test_removing_a_program_fails_its_suite(name):
    """The declared programs are those the Makefile builds from the test sources."""
    with open(os.path.join(HERE, "suites.toml"), "rb") as f:
        spec = tomllib.load(f)["suites"][name]
    var = {"firmware-host": "FW_HOST_BINS", "can-protocol": "CAN_TESTS"}[name]
    r = subprocess.run(["make", "--no-print-directory", "-s", f"print-{var}"], capture_output=True, text=True,
                       cwd=ROOT, check=True)
    built = [os.path.basename(p) for p in r.stdout.split()]
    assert sorted(built) == sorted(spec["unity"])
    out = "".join(unity_block(b, f"tests/{b}.c", ["t"]) for b in built[1:])
    _, problems = judge(spec | {"min_tests": 1}, out)
    assert problems == [f"{built[0]}: printed no Unity summary"]


def test_an_unreadable_manifest_is_a_clear_error(tmp_path):
    bad = tmp_path / "suites.toml"
    bad.write_text("[suites.x\n")
    for manifest in (bad, tmp_path / "missing.toml"):
        r = subprocess.run([sys.executable, os.path.join(HERE, "run_suites.py"), "--manifest", str(manifest),
                            "--logs", str(tmp_path), "x"], capture_output=True, text=True, cwd=ROOT)
        assert r.returncode == 2
        assert "cannot read the suite declarations" in r.stderr and "Traceback" not in r.stderr
