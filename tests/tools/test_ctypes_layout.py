"""owmr.ctypes_layout: ctypes mirrors checked against the layout tables the
shared libraries export (host_runtime/ctypes_layout.h). A deliberately wrong
mirror of a planner structure must be caught, naming the structure and field."""

import ctypes
import os

import pytest

from owmr import ctypes_layout
from owmr.errors import OwmrError

ROOT = os.path.normpath(os.path.join(os.path.dirname(__file__), os.pardir, os.pardir))
LIBS = {
    "core_layout": "build/host/libowmr_core.so",
    "plant_layout": "build/host_sim/libowmr_plant.so",
    "proto_layout": "build/host_sim/libowmr_plant_proto.so",
    "planner_layout": "build/host_sim/libowmr_planner.so",
}


def load(symbol):
    path = os.path.join(ROOT, LIBS[symbol])
    if not os.path.isfile(path):
        pytest.fail(f"{path} not built; run `make {LIBS[symbol]}`")
    return ctypes.CDLL(path)


class Cell(ctypes.Structure):
    _fields_ = [("x", ctypes.c_int32), ("y", ctypes.c_int32)]


class Grid(ctypes.Structure):
    _fields_ = [("width", ctypes.c_int32), ("height", ctypes.c_int32),
                ("resolution", ctypes.c_double), ("origin_x", ctypes.c_double),
                ("origin_y", ctypes.c_double), ("cells", ctypes.POINTER(ctypes.c_uint8))]


@pytest.fixture(scope="module")
def planner():
    return load("planner_layout")


def raised(lib, structs):
    with pytest.raises(ctypes_layout.LayoutError) as e:
        ctypes_layout.check(lib, "planner_layout", structs)
    return str(e.value)


@pytest.mark.parametrize("symbol", sorted(LIBS))
def test_every_table_has_a_size_per_structure(symbol):
    table = ctypes_layout.read_table(load(symbol), symbol)
    assert table
    for c_type, fields in table.items():
        size = fields[None]
        assert len(fields) > 1, c_type
        for field, (offset, fsize) in ((f, v) for f, v in fields.items() if f is not None):
            assert 0 < fsize and offset + fsize <= size, f"{c_type}.{field}"


def test_correct_mirrors_pass(planner):
    ctypes_layout.check(planner, "planner_layout", {"grid_cell_t": Cell, "grid_t": Grid})


def test_wrong_field_type_is_caught(planner):
    class WideCell(ctypes.Structure):
        _fields_ = [("x", ctypes.c_int64), ("y", ctypes.c_int32)]

    msg = raised(planner, {"grid_cell_t": WideCell})
    assert "grid_cell_t.x: ctypes offset 0 size 8, C offset 0 size 4" in msg
    assert "grid_cell_t.y: ctypes offset 8 size 4, C offset 4 size 4" in msg
    assert "sizeof 16 in ctypes, 8 in C" in msg


def test_swapped_fields_of_different_size_are_caught(planner):
    class Swapped(ctypes.Structure):
        _fields_ = [("width", ctypes.c_int32), ("height", ctypes.c_int32),
                    ("cells", ctypes.POINTER(ctypes.c_uint8)), ("resolution", ctypes.c_double),
                    ("origin_x", ctypes.c_double), ("origin_y", ctypes.c_double)]

    msg = raised(planner, {"grid_t": Swapped})
    assert "grid_t.cells: ctypes offset 8" in msg and "grid_t.origin_y" in msg


def test_unknown_member_and_type_are_caught(planner):
    class Renamed(ctypes.Structure):
        _fields_ = [("col", ctypes.c_int32), ("y", ctypes.c_int32)]

    assert "grid_cell_t.col: no such member in C" in raised(planner, {"grid_cell_t": Renamed})
    msg = raised(planner, {"grid_point_t": Cell})
    assert "grid_point_t (Cell): not in the C layout table" in msg


def test_missing_table_is_an_owmr_error(planner):
    with pytest.raises(OwmrError, match="exports no layout table no_such_layout"):
        ctypes_layout.check(planner, "no_such_layout", {"grid_cell_t": Cell})
