"""Checks ctypes mirrors of C structures against the layout the C compiler chose.

Every shared library that Python loads through ctypes exports a layout table
(host_runtime/ctypes_layout.h): a function ``const layout_entry_t *NAME(size_t
*count)`` whose rows give, per structure, its sizeof (field NULL) and, per
member, its offsetof and sizeof. ``check(lib, symbol, structs)`` compares
ctypes Structure classes with that table when the library is loaded:

- the structure's sizeof is the same;
- every ctypes field is a member in C, at the same offset, with the same size.

Any mismatch raises LayoutError (an OwmrError) that names the structure and
the field, e.g. ``grid_cell_t.x: ctypes offset 0 size 8, C offset 0 size 4``,
so a header change the Python side misses fails at once instead of reading
garbage. The exported symbols: ``core_layout`` (build/host/libowmr_core.so),
``plant_layout`` (libowmr_plant.so), ``proto_layout`` (libowmr_plant_proto.so)
and ``planner_layout`` (libowmr_planner.so).
"""

import ctypes

from .errors import OwmrError


class LayoutError(OwmrError):
    """A ctypes structure that disagrees with C, or a library without its table."""


class _Entry(ctypes.Structure):
    # layout_entry_t
    _fields_ = [("type", ctypes.c_char_p), ("field", ctypes.c_char_p),
                ("offset", ctypes.c_size_t), ("size", ctypes.c_size_t)]


def _libname(lib):
    return getattr(lib, "_name", None) or repr(lib)


def read_table(lib, symbol):
    """The table `symbol` of the loaded CDLL `lib`, as
    ``{type: {None: sizeof, field: (offset, size), ...}}``."""
    try:
        fn = getattr(lib, symbol)
    except AttributeError:
        raise LayoutError(f"{_libname(lib)} exports no layout table {symbol}(): "
                          "rebuild it") from None
    fn.restype = ctypes.POINTER(_Entry)
    fn.argtypes = [ctypes.POINTER(ctypes.c_size_t)]
    count = ctypes.c_size_t(0)
    rows = fn(ctypes.byref(count))
    table = {}
    for i in range(count.value):
        row = rows[i]
        fields = table.setdefault(row.type.decode(), {})
        if row.field is None:
            fields[None] = row.size
        else:
            fields[row.field.decode()] = (row.offset, row.size)
    return table


def problems(table, c_type, cls):
    """The mismatches of ctypes class `cls` against C type `c_type` in `table`, as strings."""
    name = f"{c_type} ({cls.__name__})"
    c = table.get(c_type)
    if c is None:
        return [f"{name}: not in the C layout table"]
    out = []
    if None not in c:
        out.append(f"{name}: the C layout table has no sizeof row")
    elif c[None] != ctypes.sizeof(cls):
        out.append(f"{name}: sizeof {ctypes.sizeof(cls)} in ctypes, {c[None]} in C")
    for spec in cls._fields_:
        field = spec[0]
        desc = getattr(cls, field)
        got = (desc.offset, desc.size)
        want = c.get(field)
        if want is None:
            out.append(f"{c_type}.{field}: no such member in C")
        elif got != want:
            out.append(f"{c_type}.{field}: ctypes offset {got[0]} size {got[1]}, "
                       f"C offset {want[0]} size {want[1]}")
    return out


def check(lib, symbol, structs):
    """Checks ctypes Structure classes against the layout table `symbol` of `lib`.

    `structs` maps each C type name to its ctypes class, e.g.
    ``{"grid_cell_t": Cell, "grid_t": Grid}``. Raises LayoutError listing
    every mismatch; returns None when all agree.
    """
    table = read_table(lib, symbol)
    found = []
    for c_type, cls in structs.items():
        found += problems(table, c_type, cls)
    if found:
        raise LayoutError(f"ctypes layout disagrees with C in {_libname(lib)} ({symbol}):\n  "
                          + "\n  ".join(found))
