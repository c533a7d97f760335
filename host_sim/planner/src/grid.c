/* Occupancy grid: allocation, frames, inflation by a Euclidean distance
 * transform, conservative downscaling. */
#include "owmr_planner/grid.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "plan_internal.h"

static const char *const status_msg[PLAN_ESTATUS_COUNT] = {
    [-PLAN_OK] = "ok",
    [-PLAN_EINVAL] = "invalid argument",
    [-PLAN_ENOMEM] = "out of memory",
    [-PLAN_EMAP] = "map file unreadable or malformed",
    [-PLAN_ESTART_OUTSIDE] = "start is outside the map",
    [-PLAN_ESTART_BLOCKED] = "start is inside an obstacle",
    [-PLAN_EGOAL_OUTSIDE] = "goal is outside the map",
    [-PLAN_EGOAL_BLOCKED] = "goal is inside an obstacle",
    [-PLAN_ENOPATH] = "goal is unreachable from start",
    [-PLAN_ENOSYS] = "method not available in this build",
    [-PLAN_EINCONSISTENT] = "relative importance matrix is inconsistent (CR above the limit)",
    [-PLAN_ESPREAD] = "fuzzy spread is not smaller than the judgements",
    [-PLAN_EBLOCKED] = "every candidate is blocked",
    [-PLAN_ESCENARIO] = "scenario file unreadable or malformed",
};

const char *plan_strerror(int status)
{
    if (status > 0 || status <= -PLAN_ESTATUS_COUNT) {
        return "unknown status";
    }
    return status_msg[-status];
}

void plan_set_detail(char *detail, const char *fmt, ...)
{
    if (detail != NULL) {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(detail, PLAN_DETAIL_LEN, fmt, ap);
        va_end(ap);
    }
}

int grid_init(grid_t *g, int32_t width, int32_t height, double resolution, double origin_x,
              double origin_y)
{
    if (g == NULL) {
        return PLAN_EINVAL;
    }
    memset(g, 0, sizeof *g);
    if (width <= 0 || height <= 0 || !isfinite(resolution) || resolution <= 0.0 ||
        !isfinite(origin_x) || !isfinite(origin_y)) {
        return PLAN_EINVAL;
    }
    if ((int64_t)width * (int64_t)height > GRID_MAX_CELLS) {
        return PLAN_ENOMEM;
    }
    g->cells = calloc((size_t)width * (size_t)height, 1);
    if (g->cells == NULL) {
        return PLAN_ENOMEM;
    }
    g->width = width;
    g->height = height;
    g->resolution = resolution;
    g->origin_x = origin_x;
    g->origin_y = origin_y;
    return PLAN_OK;
}

void grid_free(grid_t *g)
{
    if (g != NULL) {
        free(g->cells);
        memset(g, 0, sizeof *g);
    }
}

int grid_copy(grid_t *dst, const grid_t *src)
{
    if (src == NULL || src->cells == NULL) {
        return PLAN_EINVAL;
    }
    int rc = grid_init(dst, src->width, src->height, src->resolution, src->origin_x, src->origin_y);
    if (rc == PLAN_OK) {
        memcpy(dst->cells, src->cells, (size_t)src->width * (size_t)src->height);
    }
    return rc;
}

int grid_world_to_cell(const grid_t *g, double wx, double wy, grid_cell_t *c)
{
    if (g == NULL || c == NULL || !isfinite(wx) || !isfinite(wy)) {
        return PLAN_EINVAL;
    }
    double fx = floor((wx - g->origin_x) / g->resolution);
    double fy = floor((wy - g->origin_y) / g->resolution);
    if (fx < 0.0 || fy < 0.0 || fx >= (double)g->width || fy >= (double)g->height) {
        return PLAN_EINVAL;
    }
    c->x = (int32_t)fx;
    c->y = (int32_t)fy;
    return PLAN_OK;
}

void grid_cell_to_world(const grid_t *g, grid_cell_t c, double *wx, double *wy)
{
    *wx = g->origin_x + ((double)c.x + 0.5) * g->resolution;
    *wy = g->origin_y + ((double)c.y + 0.5) * g->resolution;
}

/* "Infinite" squared distance: far above any real one (< 2^31 cells^2),
 * finite so the parabola intersections below never produce NaN. */
#define EDT_FAR 1e20

/* One-dimensional squared distance transform of f[0..n) into d[0..n)
 * (Felzenszwalb & Huttenlocher 2012); v and z are scratch of n and n+1. */
static void edt_1d(const double *f, double *d, int32_t n, int32_t *v, double *z)
{
    int32_t k = 0;
    v[0] = 0;
    z[0] = -INFINITY;
    z[1] = INFINITY;
    for (int32_t q = 1; q < n; q++) {
        double s;
        for (;;) {
            int32_t p = v[k];
            s = ((f[q] + (double)q * q) - (f[p] + (double)p * p)) / (2.0 * (double)(q - p));
            if (s > z[k]) {
                break;
            }
            k--; /* z[0] is -inf, so k never goes below 0 */
        }
        k++;
        v[k] = q;
        z[k] = s;
        z[k + 1] = INFINITY;
    }
    k = 0;
    for (int32_t q = 0; q < n; q++) {
        while (z[k + 1] < (double)q) {
            k++;
        }
        int32_t p = v[k];
        d[q] = (double)(q - p) * (double)(q - p) + f[p];
    }
}

int grid_inflate(grid_t *dst, const grid_t *src, double radius_m)
{
    if (dst == NULL || src == NULL || src->cells == NULL || !isfinite(radius_m) || radius_m < 0.0) {
        return PLAN_EINVAL;
    }
    int rc = grid_copy(dst, src);
    if (rc != PLAN_OK || radius_m == 0.0) {
        return rc;
    }
    const int32_t w = src->width, h = src->height;
    const size_t n = (size_t)w * (size_t)h;
    const int32_t m = w > h ? w : h;
    double *dist = malloc(n * sizeof *dist);
    double *f = calloc((size_t)m, sizeof *f);
    double *d = calloc((size_t)m, sizeof *d);
    double *z = malloc(((size_t)m + 1) * sizeof *z);
    int32_t *v = malloc((size_t)m * sizeof *v);
    if (dist == NULL || f == NULL || d == NULL || z == NULL || v == NULL) {
        free(dist), free(f), free(d), free(z), free(v);
        grid_free(dst);
        return PLAN_ENOMEM;
    }
    for (int32_t x = 0; x < w; x++) { /* columns */
        for (int32_t y = 0; y < h; y++) {
            f[y] = src->cells[(size_t)y * w + x] ? 0.0 : EDT_FAR;
        }
        edt_1d(f, d, h, v, z);
        for (int32_t y = 0; y < h; y++) {
            dist[(size_t)y * w + x] = d[y];
        }
    }
    const double r = radius_m / src->resolution;
    const double r2 = r * r * (1.0 + 1e-12) + 1e-9; /* cells exactly at r are inside */
    for (int32_t y = 0; y < h; y++) {               /* rows */
        double *row = dist + (size_t)y * w;
        edt_1d(row, d, w, v, z);
        for (int32_t x = 0; x < w; x++) {
            if (d[x] <= r2) {
                dst->cells[(size_t)y * w + x] = 1;
            }
        }
    }
    free(dist), free(f), free(d), free(z), free(v);
    return PLAN_OK;
}

int grid_downscale(grid_t *dst, const grid_t *src, int32_t k)
{
    if (dst == NULL || src == NULL || src->cells == NULL || k < 1) {
        return PLAN_EINVAL;
    }
    const int32_t cw = (src->width + k - 1) / k, ch = (src->height + k - 1) / k;
    int rc = grid_init(dst, cw, ch, src->resolution * (double)k, src->origin_x, src->origin_y);
    if (rc != PLAN_OK) {
        return rc;
    }
    for (int32_t y = 0; y < src->height; y++) {
        const uint8_t *row = src->cells + (size_t)y * src->width;
        uint8_t *crow = dst->cells + (size_t)(y / k) * cw;
        for (int32_t cx = 0, x0 = 0; cx < cw; cx++, x0 += k) {
            if (crow[cx]) {
                continue; /* already blocked by an earlier row */
            }
            const int32_t x1 = x0 + k < src->width ? x0 + k : src->width;
            for (int32_t x = x0; x < x1; x++) {
                if (row[x]) {
                    crow[cx] = 1;
                    break;
                }
            }
        }
    }
    return PLAN_OK;
}

size_t grid_count_blocked(const grid_t *g)
{
    size_t c = 0, n = (size_t)g->width * (size_t)g->height;
    for (size_t i = 0; i < n; i++) {
        c += g->cells[i] != 0;
    }
    return c;
}
