"""FAHP weights, lambda_max, CI and CR of owmr-fahp (the C library) against
an independent numpy implementation and hand-computed values."""

import json
import math
import os
import subprocess

import numpy as np
import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), os.pardir, os.pardir, os.pardir))
TOOL = os.path.join(ROOT, "build", "host_sim", "owmr-fahp")
SANTOOL = os.path.join(ROOT, "build", "host_sim", "planner", "asan", "owmr-fahp")
RI3 = 0.58  # Saaty's random index for n = 3


def run(*args, tool=TOOL):
    if not os.access(tool, os.X_OK):
        pytest.fail(f"{tool} is not built: run `make fahp`")
    return subprocess.run([tool, *map(str, args)], capture_output=True, text=True, timeout=60)


def fahp(a, b, c, d, method="chang"):
    p = run("--a", a, "--b", b, "--c", c, "--d", d, "--method", method, "--json")
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)


# ---- the independent reference ------------------------------------------------

def ref_matrix(a, b, c):
    return np.array([[1, a, b], [1 / a, 1, c], [1 / b, 1 / c, 1]], dtype=float)


def ref_fuzzy(a, b, c, d):
    """Eq. 16 as an array [i, j, (l, m, u)]."""
    f = np.ones((3, 3, 3))
    for (i, j), x in {(0, 1): a, (0, 2): b, (1, 2): c}.items():
        f[i, j] = (x - d, x, x + d)
        f[j, i] = (1 / (x + d), 1 / x, 1 / (x - d))
    return f


def ref_chang(a, b, c, d):
    f = ref_fuzzy(a, b, c, d)
    rows = f.sum(axis=1)                     # (3, 3): l, m, u of each row sum
    tot = rows.sum(axis=0)                   # L, M, U
    ext = np.stack([rows[:, 0] / tot[2], rows[:, 1] / tot[1], rows[:, 2] / tot[0]], axis=1)

    def v(si, sj):  # V(S_i >= S_j)
        if si[1] >= sj[1]:
            return 1.0
        if sj[0] >= si[2]:
            return 0.0
        return (sj[0] - si[2]) / ((si[1] - si[2]) - (sj[1] - sj[0]))

    dp = np.array([min(v(ext[i], ext[j]) for j in range(3) if j != i) for i in range(3)])
    return ext, dp / dp.sum()


def ref_buckley(a, b, c, d):
    f = ref_fuzzy(a, b, c, d)
    g = np.prod(f, axis=1) ** (1 / 3)        # geometric mean of each row, (3, 3)
    tot = g.sum(axis=0)
    w = np.stack([g[:, 0] / tot[2], g[:, 1] / tot[1], g[:, 2] / tot[0]], axis=1)
    crisp = w.mean(axis=1)
    return w, crisp / crisp.sum()


def ref_lambda(a, b, c):
    return max(np.linalg.eigvals(ref_matrix(a, b, c)).real)


CASES = [(2, 3, 2, 1), (3, 5, 2, 1), (2, 4, 2, 0.5), (1, 1, 1, 0), (4, 7, 2, 1.5), (1.5, 2, 1.5, 0.25)]


@pytest.mark.parametrize("a,b,c,d", CASES)
@pytest.mark.parametrize("method", ["chang", "buckley"])
def test_weights_match_numpy(a, b, c, d, method):
    got = fahp(a, b, c, d, method)
    ext, w = (ref_chang if method == "chang" else ref_buckley)(a, b, c, d)
    assert np.allclose(got["matrix"], ref_matrix(a, b, c), rtol=0, atol=1e-15)
    assert np.allclose(got["fuzzy_matrix"], ref_fuzzy(a, b, c, d), rtol=0, atol=1e-15)
    assert np.allclose(got["extents"], ext, rtol=0, atol=1e-12)
    assert np.allclose(got["weights"], w, rtol=0, atol=1e-12)
    assert math.isclose(sum(got["weights"]), 1.0, abs_tol=1e-12)


@pytest.mark.parametrize("a,b,c,d", CASES)
def test_consistency_matches_numpy(a, b, c, d):
    got = fahp(a, b, c, d)
    lam = ref_lambda(a, b, c)
    # Closed form for a 3x3 reciprocal matrix: 1 + t + 1/t, t = (ac/b)^(1/3).
    t = (a * c / b) ** (1 / 3)
    assert math.isclose(lam, 1 + t + 1 / t, abs_tol=1e-9)
    assert math.isclose(got["lambda_max"], lam, abs_tol=1e-9)
    assert math.isclose(got["ci"], (lam - 3) / 2, abs_tol=1e-9)
    assert got["ri"] == RI3
    assert math.isclose(got["cr"], (lam - 3) / 2 / RI3, abs_tol=1e-9)


def test_hand_computed_paper_like_case():
    """a=2, b=3, c=2, d=1, by hand:
    row sums O1 (4, 6, 8), O2 (7/3, 3.5, 5), O3 (19/12, 11/6, 2.5);
    total (L, M, U) = (7.9167, 11.3333, 15.5);
    S1 = (0.2581, 0.5294, 1.0105), S2 = (0.1505, 0.3088, 0.6316),
    S3 = (0.1022, 0.1618, 0.3158);
    V(S2>=S1) = (0.2581-0.6316)/((0.3088-0.6316)-(0.5294-0.2581)) = 0.6287,
    V(S3>=S1) = (0.2581-0.3158)/((0.1618-0.3158)-(0.5294-0.2581)) = 0.1357,
    V(S3>=S2) = 0.5293; d' = (1, 0.6287, 0.1357), sum 1.7644;
    W = (0.5668, 0.3563, 0.0769).
    lambda_max = 1 + t + 1/t with t = (4/3)^(1/3) = 1.1006: 3.0092,
    CI = 0.0046, CR = 0.0079."""
    got = fahp(2, 3, 2, 1)
    assert np.allclose(got["extents"], [[0.2581, 0.5294, 1.0105], [0.1505, 0.3088, 0.6316],
                                        [0.1022, 0.1618, 0.3158]], atol=6e-5)
    assert np.allclose(got["dprime"], [1, 0.6287, 0.1357], atol=1e-4)
    assert np.allclose(got["weights"], [0.5668, 0.3563, 0.0769], atol=1e-4)
    assert math.isclose(got["lambda_max"], 3.0092, abs_tol=1e-4)
    assert math.isclose(got["ci"], 0.0046, abs_tol=1e-4)
    assert math.isclose(got["cr"], 0.0079, abs_tol=1e-4)


def test_consistent_matrix_has_zero_ci():
    got = fahp(3, 6, 2, 1)  # b = a * c: perfectly consistent
    assert abs(got["lambda_max"] - 3) < 1e-12 and abs(got["cr"]) < 1e-12
    # Its eigenvector is (a*c, c, 1) normalised: (6, 2, 1) / 9.
    assert np.allclose(got["eigen_weights"], [6 / 9, 2 / 9, 1 / 9], atol=1e-12)


def test_chang_degenerate_zero_weight():
    """a=3, b=9, c=3, d=1: S2 and S3 lie wholly below S1 (u_2 = 0.3526 <
    l_1 = 0.4972, u_3 = 0.1042 < l_1), so V(S2>=S1) = V(S3>=S1) = 0 and
    Chang gives (1, 0, 0); Buckley keeps every weight positive."""
    got = fahp(3, 9, 3, 1)
    ext = np.array(got["extents"])
    assert ext[1][2] < ext[0][0] and ext[2][2] < ext[0][0]
    assert got["possibility"][1][0] == 0 and got["possibility"][2][0] == 0
    assert got["weights"] == [1, 0, 0]
    bk = fahp(3, 9, 3, 1, "buckley")
    assert all(w > 0.05 for w in bk["weights"])
    assert np.allclose(bk["weights"], ref_buckley(3, 9, 3, 1)[1], atol=1e-12)


def test_chang_single_zero_weight():
    """a=1.5, b=3, c=2, d=0.5 (consistent, b = a*c): only O3's extent misses
    S1, so O3 alone gets weight 0 while O2 keeps a positive one."""
    got = fahp(1.5, 3, 2, 0.5)
    _, w = ref_chang(1.5, 3, 2, 0.5)
    assert w[2] == 0 and w[1] > 0
    assert got["weights"][2] == 0 and got["weights"][1] > 0
    assert np.allclose(got["weights"], w, atol=1e-12)


def test_text_output_names_the_zero_weight():
    p = run("--a", 3, "--b", 9, "--c", 3, "--d", 1)
    assert p.returncode == 0
    assert "weight 0" in p.stdout and "buckley" in p.stdout


# ---- refused and bad input -------------------------------------------------------

def test_inconsistent_matrix_refused_with_cr():
    p = run("--a", 9, "--b", 1, "--c", 9, "--json", tool=SANTOOL)
    lam = ref_lambda(9, 1, 9)
    cr = (lam - 3) / 2 / RI3
    assert p.returncode == 1 and p.stdout == ""
    assert "inconsistent" in p.stderr and f"CR = {cr:.4f}" in p.stderr


def test_cr_limit_is_a_boundary():
    # a=2, b=9, c=2: t = (4/9)^(1/3), CR = 0.0634 -- accepted at 0.1, refused at 0.05.
    lam = ref_lambda(2, 9, 2)
    cr = (lam - 3) / 2 / RI3
    assert 0.05 < cr < 0.1
    assert run("--a", 2, "--b", 9, "--c", 2, "--d", 1, tool=SANTOOL).returncode == 0
    p = run("--a", 2, "--b", 9, "--c", 2, "--d", 1, "--cr-max", 0.05, tool=SANTOOL)
    assert p.returncode == 1 and f"CR = {cr:.4f}" in p.stderr


@pytest.mark.parametrize("d", [2, 2.5])
def test_spread_too_large(d):
    p = run("--a", 2, "--b", 3, "--c", 2, "--d", d, tool=SANTOOL)
    assert p.returncode == 1
    assert "fuzzy spread" in p.stderr and "x-d <= 0" in p.stderr


@pytest.mark.parametrize("args,needle", [
    (["--a", "0"], "a, b and c must be finite numbers > 0"),
    (["--b", "-3"], "a, b and c must be finite numbers > 0"),
    (["--d", "-1"], "d must be a finite number >= 0"),
    (["--a", "two"], "--a needs a finite number"),
    (["--c", "inf"], "--c needs a finite number"),
    (["--a", "nan"], "--a needs a finite number"),
    (["--method", "saaty"], "unknown method 'saaty'"),
    (["--method"], "--method needs a value"),
    (["--d"], "--d needs a value"),
    (["--bogus"], "unknown argument '--bogus'"),
    (["--cr-max", "-0.1"], "CR limit must be"),
])
def test_bad_arguments(args, needle):
    p = run(*args, tool=SANTOOL)
    assert p.returncode == 2, p.stderr
    assert needle in p.stderr
    assert "runtime error" not in p.stderr and "AddressSanitizer" not in p.stderr


# ---- the owmr command --------------------------------------------------------------

def owmr(*args):
    return subprocess.run([os.path.join(ROOT, ".venv", "bin", "owmr"), *map(str, args)],
                          capture_output=True, text=True, timeout=60)


def test_owmr_fahp_json_equals_the_c_tool():
    p = owmr("fahp", "--a", 2, "--b", 3, "--c", 2, "--d", 1, "--method", "chang", "--json")
    assert p.returncode == 0, p.stderr
    got = json.loads(p.stdout)
    assert got == fahp(2, 3, 2, 1)
    assert isinstance(got["weights"], list) and len(got["weights"]) == 3


def test_owmr_fahp_errors():
    p = owmr("fahp", "--a", 9, "--b", 1, "--c", 9)
    assert p.returncode == 1 and p.stderr.startswith("error: ") and "CR = " in p.stderr
    p = owmr("fahp", "--a", "x")
    assert p.returncode == 2 and "error: " in p.stderr
    p = owmr("fahp", "--method", "foo")
    assert p.returncode == 2 and "unknown method" in p.stderr
