"""The pure parts of `make mutate` (tools/mutate.py): the equivalents file, the
function a line is in, and the reading of universalmutator's log."""

import importlib.util
import os

import pytest

ROOT = os.path.normpath(os.path.join(os.path.dirname(__file__), "..", ".."))


def load():
    spec = importlib.util.spec_from_file_location("mutate", os.path.join(ROOT, "tools", "mutate.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


mutate = load()

SRC = """static int helper(int x)
{
    return x + 1;
}

int api_call(int *p,
             int n)
{
    if (p == NULL) {
        return -1;
    }
    return n;
}
static const int table[] = {
    1, 2,
};
"""


def test_function_of_a_line():
    lines = SRC.splitlines(True)
    where = {i + 1: mutate.function_of(lines, i) for i in range(len(lines))}
    assert where[3] == "helper"
    assert where[10] == "api_call" and where[12] == "api_call"
    assert where[5] == ""  # between functions
    assert where[15] == ""  # a table at file scope


def write(tmp_path, text):
    path = tmp_path / "equivalent.toml"
    path.write_text(text)
    return str(path)


def mutant(**kw):
    m = {"file": "a.c", "function": "f", "original": "    if (x < 0) {", "mutant": "    if (x <= 0) {"}
    m.update(kw)
    return m


def test_equivalents_match_by_text_not_line(tmp_path):
    eq = mutate.Equivalents(write(tmp_path, """
[[equivalent]]
file = "a.c"
function = "f"
line = "if (x < 0) {"
mutant = "if (x  <=  0) {"
reason = "x is never 0 here"
"""))
    assert eq.match(mutant(line=10))["reason"] == "x is never 0 here"
    assert eq.match(mutant(line=99)) is not None  # moved: still the same entry
    assert eq.match(mutant(function="g")) is None
    assert eq.match(mutant(file="b.c")) is None
    assert eq.match(mutant(mutant="    if (x > 0) {")) is None
    assert eq.used == [2]


def test_equivalent_without_a_reason_is_an_error(tmp_path):
    path = write(tmp_path, '[[equivalent]]\nfile = "a.c"\nline = "x"\nmutant = "y"\n')
    with pytest.raises(SystemExit, match="reason"):
        mutate.Equivalents(path)


def test_missing_equivalents_file_lists_nothing(tmp_path):
    assert mutate.Equivalents(str(tmp_path / "none.toml")).entries == []


def test_the_committed_equivalents_file_reads():
    eq = mutate.Equivalents(os.path.join(ROOT, "tests", "mutate", "equivalent.toml"))
    assert all(e["reason"].strip() for e in eq.entries)


def test_log_line_of_universalmutator():
    line = ("PROCESSING MUTANT: 10:     if (p == NULL) {  ==>      if (p != NULL) {...(FROM: "
            "builtin:universal.rules:34)...VALID [written to /x/m/pid.mutant.10.c] \n")
    m = mutate.Generator.LINE_RE.match(line)
    assert m.groups() == ("10", "universal.rules", "34", "VALID", "/x/m/pid.mutant.10.c")
    bad = "PROCESSING MUTANT: 12: a  ==>  b...(FROM: builtin:c_like.rules:98)...INVALID \n"
    assert mutate.Generator.LINE_RE.match(bad).group(4) == "INVALID"


def test_area_spec():
    a = mutate.Area("core;a.c b.c;t1.c t2.c;u.c;a.c b.c e.c;-Iinc -DX;-lm")
    assert (a.name, a.mutate, a.tests, a.harness) == ("core", ["a.c", "b.c"], ["t1.c", "t2.c"], ["u.c"])
    assert a.link == ["a.c", "b.c", "e.c"] and a.cflags == ["-Iinc", "-DX"] and a.libs == ["-lm"]
    with pytest.raises(SystemExit):
        mutate.Area("core;a.c")


def test_equivalent_occurrence_picks_one_of_identical_lines(tmp_path):
    src = tmp_path / "a.c"
    src.write_text("int f(int x)\n{\n    if (x) {\n        return;\n    }\n    return;\n}\n")
    eq = mutate.Equivalents(write(tmp_path, f"""
[[equivalent]]
file = "{src}"
function = "f"
line = "return;"
occurrence = 2
mutant = "/*return;*/"
reason = "the second return is the last statement"
"""))
    first = {"file": str(src), "function": "f", "line": 4, "original": "        return;", "mutant": "/*return;*/"}
    second = dict(first, line=6, original="    return;")
    assert eq.match(first) is None
    assert eq.match(second) is not None
