/* libFuzzer harness: map_load() (host_sim/planner/include/owmr_input/map.h),
 * a map_server YAML and its image, and map_load_image() on the image alone.
 *
 * Input: two bytes (little-endian) giving the YAML's length, the YAML, then
 * the image's bytes. The image is written to the file `image` beside the
 * YAML, so a YAML saying `image: image` reads it. The harness loads with a
 * budget of FUZZ_MAP_CELLS cells: the budget check itself is what is tested,
 * and a full-size image would only slow the search down.
 *
 * Invariants: a load that succeeds gives a grid of width * height <= the
 * budget with every cell 0 or 1 and a positive resolution; one that fails
 * leaves the grid zeroed and a message in err. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fuzz_files.h"
#include "owmr_input/map.h"

#define FUZZ_MAP_CELLS (1u << 16)

static void violated(const char *what)
{
    fprintf(stderr, "invariant violated: %s\n", what);
    abort();
}

static void check(int rc, grid_t *g, const char *err)
{
    if (rc == PLAN_OK) {
        if (g->cells == NULL || g->width <= 0 || g->height <= 0 ||
            (size_t)g->width * (size_t)g->height > FUZZ_MAP_CELLS || !(g->resolution > 0.0)) {
            violated("a loaded grid out of its bounds");
        }
        for (size_t i = 0; i < (size_t)g->width * (size_t)g->height; i++) {
            if (g->cells[i] > 1u) {
                violated("a cell neither free nor blocked");
            }
        }
        grid_free(g);
    } else if (g->cells != NULL || err[0] == '\0' || memchr(err, '\0', PLAN_DETAIL_LEN) == NULL) {
        violated("a failed load left a grid or no message");
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *in, size_t size)
{
    if (size < 2u) {
        return 0;
    }
    size_t ylen = (size_t)(in[0] | in[1] << 8);
    if (ylen > size - 2u) {
        ylen = size - 2u;
    }
    const char *image = fuzz_write("image", in + 2 + ylen, size - 2u - ylen);
    const char *yaml = fuzz_write("map.yaml", in + 2, ylen);
    char err[PLAN_DETAIL_LEN] = "";
    grid_t g;
    check(map_load_budget(yaml, FUZZ_MAP_CELLS, &g, err), &g, err);
    err[0] = '\0';
    check(map_load_image_budget(image, 0.65, 0.196, ylen & 1u, FUZZ_MAP_CELLS, &g, err), &g, err);
    return 0;
}
