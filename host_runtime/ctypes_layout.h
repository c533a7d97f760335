/*
 * Layout tables for the ctypes bindings: a shared library that Python loads
 * through ctypes exports, for each C structure Python mirrors, one row with
 * the structure's size and one row per member with its offset and size, as
 * the C compiler laid them out. owmr.ctypes_layout (tools/owmr) compares the
 * ctypes classes against the table when it loads the library, so a header
 * change that the Python side misses fails at load time instead of reading
 * garbage.
 *
 * A table is a plain list:
 *
 *     static const layout_entry_t rows[] = {
 *         LAYOUT_TYPE(grid_cell_t),
 *         LAYOUT_FIELD(grid_cell_t, x),
 *         LAYOUT_FIELD(grid_cell_t, y),
 *         LAYOUT_TYPE(grid_t),
 *         ...
 *     };
 *
 * exported by a function of the shape of layout_fn, returning the table and
 * storing its length in *count. In the tables, a comment line naming the
 * structure and its header comes before each structure's rows (it also keeps
 * clang-format from packing the rows into columns). Header only, no heap: the
 * rows are constant data.
 */
#ifndef OWMR_HOST_CTYPES_LAYOUT_H
#define OWMR_HOST_CTYPES_LAYOUT_H

#include <stddef.h>

/* One row: field NULL for the structure itself (size = sizeof), else one member. */
typedef struct {
    const char *type;  /* the typedef name, e.g. "grid_t" */
    const char *field; /* the member name, or NULL for the row of the whole structure */
    size_t offset;     /* offsetof(type, field); 0 for the structure's row */
    size_t size;       /* sizeof the member (arrays whole), or sizeof(type) */
} layout_entry_t;

/* The export: returns the table and stores its number of rows in *count. */
typedef const layout_entry_t *(*layout_fn)(size_t *count);

/* The row of structure T. */
#define LAYOUT_TYPE(T)                                                                             \
    {                                                                                              \
#T, NULL, 0, sizeof(T)                                                                     \
    }

/* The row of member f of structure T. */
#define LAYOUT_FIELD(T, f)                                                                         \
    {                                                                                              \
#T, #f, offsetof(T, f), sizeof(((T *)0)->f)                                                \
    }

/* Number of rows of a table defined as an array in the same file. */
#define LAYOUT_COUNT(rows) (sizeof(rows) / sizeof((rows)[0]))

#endif /* OWMR_HOST_CTYPES_LAYOUT_H */
