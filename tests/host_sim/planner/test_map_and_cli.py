"""Map loading (YAML, PGM, PNG, frames, thresholds) and the owmr-plan /
owmr plan commands, including every bad-input case: each gives a clear
message naming the problem and a non-zero exit, never a crash or a hang.
The tool under test is the ASan/UBSan build."""

import json
import os
import struct
import subprocess
import sys
import zlib

import numpy as np
import pytest
from PIL import Image

from planner_refs import REPO, SAN_TOOL, TOOL, check_path, dijkstra_all

OWMR = [sys.executable, "-m", "owmr.cli"]


def write_pgm(path, pixels, maxval=255):
    h, w = pixels.shape
    with open(path, "wb") as f:
        f.write(b"P5\n# test\n%d %d\n%d\n" % (w, h, maxval))
        f.write(pixels.astype(">u2" if maxval > 255 else np.uint8).tobytes())


def write_yaml(path, image, resolution=0.5, origin=(0.0, 0.0, 0.0), negate=0, occ=0.65,
               free=0.196, extra=""):
    with open(path, "w") as f:
        f.write(f"image: {image}\nresolution: {resolution}\n"
                f"origin: [{origin[0]}, {origin[1]}, {origin[2]}]\n"
                f"negate: {negate}\noccupied_thresh: {occ}\nfree_thresh: {free}\n{extra}")
    return str(path)


def image_of(blocked_bottom_up):
    """Image rows (top first) of a blocked[y, x] array: black obstacles on white."""
    return np.where(np.flipud(blocked_bottom_up), 0, 255).astype(np.uint8)


def run_tool(args, tool=SAN_TOOL, timeout=60):
    assert os.access(tool, os.X_OK), f"{tool} is not built: run `make planner`"
    return subprocess.run([tool, *args], capture_output=True, text=True, timeout=timeout)


def no_sanitizer_report(proc):
    assert "Sanitizer" not in proc.stderr and "runtime error" not in proc.stderr, proc.stderr


@pytest.fixture
def small_map(tmp_path):
    """10 x 8 cells of 0.5 m at origin (-2, 1): a wall at y = 4 from x = 0 to 7."""
    b = np.zeros((8, 10), dtype=bool)
    b[4, 0:8] = True
    write_pgm(tmp_path / "m.pgm", image_of(b))
    return write_yaml(tmp_path / "m.yaml", "m.pgm", 0.5, (-2.0, 1.0, 0.0)), b


# ---- loading --------------------------------------------------------------------

def test_pgm_and_png_load_the_same_grid_bottom_row_first(planner, tmp_path):
    rng = np.random.default_rng(3)
    b = rng.random((13, 17)) < 0.3
    write_pgm(tmp_path / "a.pgm", image_of(b))
    Image.fromarray(image_of(b), mode="L").save(tmp_path / "a.png")
    Image.fromarray(np.stack([image_of(b)] * 3, axis=-1), mode="RGB").save(tmp_path / "c.png")
    for img in ("a.pgm", "a.png", "c.png"):
        g, res, origin = planner.load_map(write_yaml(tmp_path / f"{img}.yaml", img, 0.25,
                                                     (1.5, -3.0, 0.0)))
        assert np.array_equal(g, b), img
        assert res == 0.25 and origin == (1.5, -3.0)


def test_16_bit_pgm(planner, tmp_path):
    b = np.zeros((4, 5), dtype=bool)
    b[1, 2] = True
    write_pgm(tmp_path / "w.pgm", np.where(np.flipud(b), 0, 65535), maxval=65535)
    g, _, _ = planner.load_map(write_yaml(tmp_path / "w.yaml", "w.pgm"))
    assert np.array_equal(g, b)


def test_thresholds_unknown_and_negate(planner, tmp_path):
    # grey 0 (p=1, occupied), 100 (p=0.61, unknown), 230 (p=0.10, free), 255 (free)
    px = np.array([[0, 100, 230, 255]], dtype=np.uint8)
    write_pgm(tmp_path / "t.pgm", px)
    g, _, _ = planner.load_map(write_yaml(tmp_path / "t.yaml", "t.pgm"))
    assert g.tolist() == [[True, True, False, False]]  # unknown counts as blocked
    g, _, _ = planner.load_map(write_yaml(tmp_path / "n.yaml", "t.pgm", negate=1))
    # negate: p = v/255 -> 0 free, 0.39 unknown, 0.90 occupied, 1 occupied
    assert g.tolist() == [[False, True, True, True]]
    rgba = np.zeros((1, 2, 4), dtype=np.uint8)
    rgba[..., :3] = 255
    rgba[0, 0, 3] = 255  # opaque white free, transparent white unknown
    Image.fromarray(rgba, mode="RGBA").save(tmp_path / "a.png")
    g, _, _ = planner.load_map(write_yaml(tmp_path / "a.yaml", "a.png"))
    assert g.tolist() == [[False, True]]


def test_astar_json_path_through_cell_centres_in_the_map_frame(small_map):
    yaml_path, b = small_map
    # start (-1.9, 1.1) is cell (0, 0); goal (0.3, 4.9) is cell (4, 7)
    p = run_tool([yaml_path, "--start", "-1.9,1.1", "--goal", "0.3,4.9", "--json"])
    assert p.returncode == 0, p.stderr
    res = json.loads(p.stdout)
    assert res["method"] == "astar" and res["start_cell"] == [0, 0] and res["goal_cell"] == [4, 7]
    cells = np.array(res["path_cells"])
    cost = check_path(b, cells, (0, 0), (4, 7))
    ref = dijkstra_all(b, (0, 0))[7, 4]
    assert abs(cost - ref) < 1e-9 and abs(res["length_m"] - 0.5 * ref) < 1e-9
    xy = np.array(res["path"])
    assert np.allclose(xy, np.column_stack([-2.0 + (cells[:, 0] + 0.5) * 0.5,
                                            1.0 + (cells[:, 1] + 0.5) * 0.5]))
    assert res["expanded"] > 0 and res["time_ms"] >= 0
    no_sanitizer_report(p)


def test_owmr_plan_json_and_png(small_map, tmp_path):
    yaml_path, b = small_map
    png = tmp_path / "out.png"
    env = dict(os.environ, OWMR_PLAN=TOOL)
    p = subprocess.run(OWMR + ["plan", yaml_path, "--start=-1.9,1.1", "--goal", "0.3,4.9",
                               "--method", "jps", "--json", "--raw-png", str(png)],
                       capture_output=True, text=True, env=env, timeout=60)
    assert p.returncode == 0, p.stderr
    res = json.loads(p.stdout)
    for key in ("path", "length_m", "expanded", "time_ms", "method"):
        assert key in res
    assert res["method"] == "jps" and len(res["path"]) >= 2
    im = np.array(Image.open(png).convert("RGB"))
    assert im.shape == (8, 10, 3)
    assert (im[:, :, 0] > 200).any()  # something red: the path
    p = subprocess.run(OWMR + ["plan", yaml_path, "--start=-1.9,1.1", "--goal", "0.3,4.9"],
                       capture_output=True, text=True, env=env, timeout=60)
    assert p.returncode == 0 and "astar:" in p.stdout and " m " in p.stdout


def test_robot_radius_inflates(small_map):
    yaml_path, _ = small_map
    # With a 1 m radius (2 cells) the gap right of the wall (x = 8, 9) closes.
    p = run_tool([yaml_path, "--start", "-1.9,1.1", "--goal", "0.3,4.9", "--robot-radius", "1"])
    assert p.returncode != 0
    no_sanitizer_report(p)


# ---- bad input: (arguments, exit status, words the message must contain) -----

def bad_cases(tmp_path, yaml_path):
    d = tmp_path
    (d / "syntax.yaml").write_text("image: [unclosed\nresolution: 0.1\n")
    (d / "list.yaml").write_text("- a\n- b\n")
    write_yaml(d / "noimage.yaml", "missing.pgm")
    (d / "nokey.yaml").write_text("resolution: 0.1\norigin: [0, 0, 0]\n")
    write_yaml(d / "badres.yaml", "m.pgm", resolution=-1)
    write_yaml(d / "badres2.yaml", "m.pgm", resolution="abc")
    write_yaml(d / "yaw.yaml", "m.pgm", origin=(0, 0, 0.5))
    (d / "origin.yaml").write_text("image: m.pgm\nresolution: 0.1\norigin: [0, 0]\n"
                                   "occupied_thresh: 0.65\nfree_thresh: 0.2\n")
    write_yaml(d / "thresh.yaml", "m.pgm", occ=0.1, free=0.5)
    (d / "trunc.pgm").write_bytes(b"P5\n10 10\n255\n" + b"\xff" * 20)
    write_yaml(d / "trunc.yaml", "trunc.pgm")
    (d / "hdr.pgm").write_bytes(b"P5\n10 x\n255\n")
    write_yaml(d / "hdr.yaml", "hdr.pgm")
    (d / "bad.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"garbage" * 10)
    write_yaml(d / "badpng.yaml", "bad.png")
    (d / "text.pgm").write_text("hello")
    write_yaml(d / "text.yaml", "text.pgm")
    (d / "bin.yaml").write_bytes(b"\x00\xff\xfe\x01" * 64)
    y = yaml_path
    s, g = ["--start", "-1.9,1.1"], ["--goal", "0.3,4.9"]
    return [
        ([str(d / "nosuch.yaml"), *s, *g], 3, ["nosuch.yaml", "cannot open"]),
        ([str(d), *s, *g], 3, ["cannot"]),
        ([str(d / "syntax.yaml"), *s, *g], 3, ["syntax"]),
        ([str(d / "bin.yaml"), *s, *g], 3, ["bin.yaml"]),
        ([str(d / "list.yaml"), *s, *g], 3, ["mapping"]),
        ([str(d / "noimage.yaml"), *s, *g], 3, ["missing.pgm", "cannot open"]),
        ([str(d / "nokey.yaml"), *s, *g], 3, ["image"]),
        ([str(d / "badres.yaml"), *s, *g], 3, ["resolution"]),
        ([str(d / "badres2.yaml"), *s, *g], 3, ["resolution"]),
        ([str(d / "yaw.yaml"), *s, *g], 3, ["yaw"]),
        ([str(d / "origin.yaml"), *s, *g], 3, ["origin"]),
        ([str(d / "thresh.yaml"), *s, *g], 3, ["thresh"]),
        ([str(d / "trunc.yaml"), *s, *g], 3, ["truncated"]),
        ([str(d / "hdr.yaml"), *s, *g], 3, ["header"]),
        ([str(d / "badpng.yaml"), *s, *g], 3, ["PNG"]),
        ([str(d / "text.yaml"), *s, *g], 3, ["unsupported"]),
        ([y, "--start", "-9,1.1", *g], 4, ["start", "outside the map"]),
        ([y, *s, "--goal", "0.3,40"], 4, ["goal", "outside the map"]),
        ([y, "--start", "-1.9,3.1", *g], 4, ["start", "obstacle"]),  # cell (0, 4): the wall
        ([y, *s, "--goal", "1.6,3.1"], 4, ["goal", "obstacle"]),     # cell (7, 4)
        ([y, *s, *g, "--scale", "0"], 2, ["--scale"]),
        ([y, *s, *g, "--scale", "x"], 2, ["--scale"]),
        ([y, *s, *g, "--robot-radius", "-1"], 2, ["--robot-radius"]),
        ([y, *s, *g, "--robot-radius", "nan"], 2, ["--robot-radius"]),
        ([y, "--start", "1;2", *g], 2, ["--start"]),
        ([y, *s], 2, ["--goal"]),
        ([y, *s, *g, "--method", "dijkstra"], 2, ["--method"]),
        ([*s, *g], 2, ["map"]),
        ([y, *s, *g, "--bogus"], 2, ["--bogus"]),
    ]


def test_bad_input_each_gives_its_error(small_map, tmp_path):
    yaml_path, _ = small_map
    for args, code, words in bad_cases(tmp_path, yaml_path):
        p = run_tool(args)
        no_sanitizer_report(p)
        assert p.returncode == code, (args, p.returncode, p.stderr)
        err = p.stderr.lower()
        assert "error:" in err, (args, p.stderr)
        for w in words:
            assert w.lower() in err, (args, w, p.stderr)


# ---- hostile input: the cell budget, regular files only ------------------------

def png_header_only(w, h):
    """A PNG whose IHDR claims w x h grey pixels, followed by an empty IDAT."""
    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0))
            + chunk(b"IDAT", b""))


def test_cell_budget_is_checked_from_the_header(small_map, tmp_path):
    yaml_path, _ = small_map
    s, g = ["--start", "-1.9,1.1"], ["--goal", "0.3,4.9"]
    # 12000 x 10000 = 1.2e8 cells, above the default budget of 1e8: refused
    # from the header alone (the files hold no pixels at all).
    (tmp_path / "big.pgm").write_bytes(b"P5\n12000 10000\n255\n")
    (tmp_path / "big.png").write_bytes(png_header_only(12000, 10000))
    for image in ("big.pgm", "big.png"):
        y = write_yaml(tmp_path / f"{image}.yaml", image)
        p = run_tool([y, *s, *g])
        no_sanitizer_report(p)
        assert p.returncode == 3, p.stderr
        assert "120000000 cells, more than the budget of 100000000" in p.stderr, p.stderr
        # Raised, the budget lets the header through to the pixel data, which is missing.
        p = run_tool([y, *s, *g, "--max-cells", "200000000"])
        no_sanitizer_report(p)
        assert p.returncode == 3 and "more than the budget" not in p.stderr, p.stderr
    # The small map is 10 x 8 = 80 cells: a budget of 79 refuses it, 80 plans.
    p = run_tool([yaml_path, *s, *g, "--max-cells", "79"])
    assert p.returncode == 3 and "80 cells, more than the budget of 79" in p.stderr, p.stderr
    p = run_tool([yaml_path, *s, *g, "--max-cells", "80"])
    assert p.returncode == 0, p.stderr
    for bad in ("0", "-5", "268435457", "1e6", "x"):
        p = run_tool([yaml_path, *s, *g, "--max-cells", bad])
        assert p.returncode == 2 and "--max-cells" in p.stderr, (bad, p.stderr)


def test_fifo_or_folder_as_map_or_image_refused_without_blocking(small_map, tmp_path):
    s, g = ["--start", "-1.9,1.1"], ["--goal", "0.3,4.9"]
    os.mkfifo(tmp_path / "fifo.yaml")
    os.mkfifo(tmp_path / "fifo.pgm")
    (tmp_path / "dir.pgm").mkdir()
    cases = [(str(tmp_path / "fifo.yaml"), "fifo.yaml: cannot open map YAML: a FIFO"),
             (write_yaml(tmp_path / "f.yaml", "fifo.pgm"), "fifo.pgm: cannot open map image: a FIFO"),
             (write_yaml(tmp_path / "d.yaml", "dir.pgm"), "dir.pgm: cannot open map image: a folder"),
             (str(tmp_path), "cannot open map YAML: a folder")]
    for y, want in cases:
        # Opening a FIFO with no writer would block: the timeout fails the test.
        p = run_tool([y, *s, *g], timeout=20)
        no_sanitizer_report(p)
        assert p.returncode == 3 and want in p.stderr, (y, p.stderr)


def test_unreachable_goal(tmp_path):
    b = np.zeros((9, 9), dtype=bool)
    b[:, 4] = True  # a full wall
    write_pgm(tmp_path / "u.pgm", image_of(b))
    y = write_yaml(tmp_path / "u.yaml", "u.pgm", 1.0)
    for method in ("astar", "jps"):
        for scale in ("1", "2"):
            p = run_tool([y, "--start", "1,1", "--goal", "7,7", "--method", method, "--scale", scale])
            no_sanitizer_report(p)
            assert p.returncode == 5 and "unreachable" in p.stderr, p.stderr


def test_owmr_plan_errors_without_traceback(small_map, tmp_path):
    yaml_path, _ = small_map
    env = dict(os.environ, OWMR_PLAN=TOOL)
    for args, code in (
        ([str(tmp_path / "nosuch.yaml"), "--start", "0,0", "--goal", "1,1"], 3),
        ([yaml_path, "--start", "-9,1.1", "--goal", "0.3,4.9"], 4),
        ([yaml_path, "--start", "a,b", "--goal", "0.3,4.9"], 2),
        ([yaml_path, "--start", "1,1", "--goal", "0.3,4.9", "--scale", "0"], 2),
    ):
        p = subprocess.run(OWMR + ["plan", *args], capture_output=True, text=True, env=env,
                           timeout=60)
        assert p.returncode == code, (args, p.stderr)
        assert p.stderr.startswith("error: ") and "Traceback" not in p.stderr, p.stderr
    p = subprocess.run(OWMR + ["plan", yaml_path, "--start", "0,0", "--goal", "1,1"],
                       capture_output=True, text=True, timeout=60,
                       env=dict(os.environ, OWMR_PLAN=str(tmp_path / "none")))
    assert p.returncode != 0 and "make setup" in p.stderr


def test_sanitized_tool_on_the_warehouse_png():
    y = os.path.join(REPO, "host_sim", "maps", "warehouse.yaml")
    res = {}
    for method in ("astar", "jps"):
        for scale in ("1", "15"):
            p = run_tool([y, "--start", "4,4", "--goal", "76,56", "--method", method,
                          "--scale", scale, "--robot-radius", "0.3", "--json", "--no-path"])
            no_sanitizer_report(p)
            assert p.returncode == 0, p.stderr
            res[method, scale] = json.loads(p.stdout)["cost_cells"]
    assert abs(res["astar", "1"] - res["jps", "1"]) < 1e-9
    assert abs(res["astar", "15"] - res["jps", "15"]) < 1e-9
    assert res["astar", "15"] >= res["astar", "1"]


def test_damaged_map_files_never_crash(tmp_path):
    """Truncated and bit-flipped PNG/PGM images and garbage YAML: exit 0 or 3,
    never a signal, a hang or a sanitizer report."""
    rng = np.random.default_rng(11)
    png = open(os.path.join(REPO, "host_sim", "maps", "warehouse.png"), "rb").read()
    b = np.zeros((30, 40), dtype=bool)
    b[10:12, 5:35] = True
    write_pgm(tmp_path / "ok.pgm", image_of(b))
    pgm = (tmp_path / "ok.pgm").read_bytes()
    cases = []
    for i in range(8):
        cut = int(rng.integers(1, len(png)))
        cases.append((f"t{i}.png", png[:cut]))
        flipped = bytearray(png)
        for _ in range(3):
            flipped[int(rng.integers(8, len(png)))] ^= 1 << int(rng.integers(8))
        cases.append((f"f{i}.png", bytes(flipped)))
        cut = int(rng.integers(1, len(pgm)))
        cases.append((f"t{i}.pgm", pgm[:cut]))
        hdr = bytearray(pgm)
        hdr[int(rng.integers(2, 14))] = int(rng.integers(0, 256))
        cases.append((f"h{i}.pgm", bytes(hdr)))
    for name, data in cases:
        (tmp_path / name).write_bytes(data)
        y = write_yaml(tmp_path / f"{name}.yaml", name, 0.5)
        p = run_tool([y, "--start", "0.6,0.6", "--goal", "19,14"])
        no_sanitizer_report(p)
        assert p.returncode in (0, 3, 4, 5), (name, p.returncode, p.stderr)
        if p.returncode == 3:
            assert name in p.stderr, p.stderr
    for i in range(10):
        junk = bytes(rng.integers(0, 256, int(rng.integers(1, 300)), dtype=np.uint8))
        (tmp_path / f"j{i}.yaml").write_bytes(junk)
        p = run_tool([str(tmp_path / f"j{i}.yaml"), "--start", "0,0", "--goal", "1,1"])
        no_sanitizer_report(p)
        assert p.returncode == 3 and "error:" in p.stderr, p.stderr


def test_committed_warehouse_is_what_the_generator_makes(tmp_path):
    gen = os.path.join(REPO, "host_sim", "maps", "make_maps.py")
    p = subprocess.run([sys.executable, gen, "--out", str(tmp_path)], capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    made = np.array(Image.open(tmp_path / "warehouse.png"))
    shipped = np.array(Image.open(os.path.join(REPO, "host_sim", "maps", "warehouse.png")))
    assert made.shape == (600, 800) and np.array_equal(made, shipped)
    assert (tmp_path / "warehouse.yaml").read_text() == open(
        os.path.join(REPO, "host_sim", "maps", "warehouse.yaml")).read()
