/* A* on the 8-connected grid, the shared workspace, open list and paths. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "owmr_planner/astar.h"
#include "plan_internal.h"

/* ---- paths ---------------------------------------------------------------- */

void plan_path_init(plan_path_t *p)
{
    memset(p, 0, sizeof *p);
}

void plan_path_free(plan_path_t *p)
{
    if (p != NULL) {
        free(p->cells);
        free(p->xy);
        memset(p, 0, sizeof *p);
    }
}

int plan_path_reserve(plan_path_t *out, size_t n)
{
    if (n <= out->cap) {
        return PLAN_OK;
    }
    size_t cap = out->cap ? out->cap : 64;
    while (cap < n) {
        cap *= 2;
    }
    grid_cell_t *c = realloc(out->cells, cap * sizeof *c);
    if (c == NULL) {
        return PLAN_ENOMEM;
    }
    out->cells = c;
    double *xy = realloc(out->xy, 2 * cap * sizeof *xy);
    if (xy == NULL) {
        return PLAN_ENOMEM;
    }
    out->xy = xy;
    out->cap = cap;
    return PLAN_OK;
}

void plan_path_finish(plan_path_t *p, const grid_t *g)
{
    double cost = 0.0;
    for (size_t i = 0; i < p->n; i++) {
        grid_cell_to_world(g, p->cells[i], &p->xy[2 * i], &p->xy[2 * i + 1]);
        if (i > 0) {
            int32_t dx = abs(p->cells[i].x - p->cells[i - 1].x);
            int32_t dy = abs(p->cells[i].y - p->cells[i - 1].y);
            if (dx + dy == 1) {
                cost += 1.0;
            } else if (dx == 1 && dy == 1) {
                cost += PLAN_SQRT2;
            } else {
                cost += sqrt((double)dx * dx + (double)dy * dy);
            }
        }
    }
    p->cost = cost;
    p->length_m = cost * g->resolution;
}

/* ---- workspace -------------------------------------------------------------- */

plan_ws_t *plan_ws_create(void)
{
    return calloc(1, sizeof(plan_ws_t));
}

void plan_ws_destroy(plan_ws_t *ws)
{
    if (ws != NULL) {
        free(ws->pad);
        free(ws->node);
        free(ws->heap);
        free(ws->tmp);
        free(ws->rbits);
        free(ws->tbits);
        free(ws);
    }
}

/* Grows *buf to at least n words. */
static int grow_words(uint64_t **buf, size_t *cap, size_t n)
{
    if (n <= *cap) {
        return PLAN_OK;
    }
    free(*buf);
    *buf = malloc(n * sizeof **buf);
    *cap = *buf != NULL ? n : 0;
    return *buf != NULL ? PLAN_OK : PLAN_ENOMEM;
}

/* Bit i of the result is set when byte i of the 8 bytes at p is non-zero. */
static inline uint64_t pack8(const uint8_t *p)
{
    uint64_t x;
    memcpy(&x, p, sizeof x);
    const uint64_t lo7 = 0x7f7f7f7f7f7f7f7full;
    x = (((x & lo7) + lo7) | x) & ~lo7;              /* high bit of each non-zero byte */
    return ((x >> 7) * 0x0102040810204080ull) >> 56; /* byte i's bit -> bit i */
}

/* In-place transpose of a 64 x 64 bit matrix: bit j of a[i] <-> bit i of a[j]. */
static void transpose64(uint64_t a[64])
{
    uint64_t m = 0x00000000ffffffffull;
    for (int j = 32; j != 0; j >>= 1, m ^= m << j) {
        for (int k = 0; k < 64; k = ((k | j) + 1) & ~j) {
            const uint64_t t = ((a[k] >> j) ^ a[k | j]) & m;
            a[k] ^= t << j;
            a[k | j] ^= t;
        }
    }
}

/* Row and column bit maps of the padded grid: bit set = blocked. Each line
 * has one extra all-ones word after its last cell so the scans can read one
 * word past the end. Rows are packed 8 cells per step; the column map is
 * the row map transposed in 64 x 64 blocks. */
static int build_bits(plan_ws_t *ws, const grid_t *g)
{
    const int32_t pw = ws->pw, ph = ws->ph;
    const int32_t wr = pw / 64 + 2, wt = ph / 64 + 2;
    if (grow_words(&ws->rbits, &ws->rbits_cap, (size_t)wr * (size_t)ph) != PLAN_OK ||
        grow_words(&ws->tbits, &ws->tbits_cap, (size_t)wt * (size_t)pw) != PLAN_OK) {
        return PLAN_ENOMEM;
    }
    ws->wr = wr;
    ws->wt = wt;
    uint64_t *R = ws->rbits, *T = ws->tbits;
    memset(R, 0xff, (size_t)wr * sizeof *R);                         /* bottom border */
    memset(R + (size_t)(ph - 1) * wr, 0xff, (size_t)wr * sizeof *R); /* top border */
    const int32_t w = g->width;
    for (int32_t y = 0; y < g->height; y++) {
        const uint8_t *src = g->cells + (size_t)y * w;
        uint64_t *line = R + (size_t)(y + 1) * wr;
        /* bit x of the unshifted row is cell x; cells past the width blocked */
        uint64_t prev = ~0ull; /* the unshifted word before word 0: its top bit is the border */
        for (int32_t k = 0; k < wr; k++) {
            uint64_t word = ~0ull;
            const int32_t x0 = k * 64;
            if (x0 + 64 <= w) {
                word = 0;
                for (int b = 0; b < 8; b++) {
                    word |= pack8(src + x0 + 8 * b) << (8 * b);
                }
            } else if (x0 < w) {
                word = 0;
                for (int32_t x = x0; x < x0 + 64; x++) {
                    if (x >= w || src[x] != 0) {
                        word |= 1ull << (x - x0);
                    }
                }
            }
            line[k] = (word << 1) | (prev >> 63);
            prev = word;
        }
    }
    /* Columns: transpose 64 x 64 blocks of the row map. */
    memset(T, 0xff, (size_t)wt * (size_t)pw * sizeof *T);
    uint64_t blk[64];
    for (int32_t Y = 0; Y * 64 < ph; Y++) {
        for (int32_t X = 0; X * 64 < pw; X++) {
            for (int32_t i = 0; i < 64; i++) {
                const int32_t y = Y * 64 + i;
                blk[i] = y < ph ? R[(size_t)y * wr + X] : ~0ull;
            }
            transpose64(blk);
            for (int32_t j = 0; j < 64 && X * 64 + j < pw; j++) {
                T[(size_t)(X * 64 + j) * wt + Y] = blk[j];
            }
        }
    }
    return PLAN_OK;
}

int plan_ws_prepare(plan_ws_t *ws, const grid_t *g, unsigned what)
{
    const int32_t pw = g->width + 2, ph = g->height + 2;
    const size_t n = (size_t)pw * (size_t)ph;
    if (n > (size_t)INT32_MAX) {
        return PLAN_ENOMEM;
    }
    if (n > ws->cap) {
        free(ws->pad);
        free(ws->node);
        free(ws->tmp);
        ws->pad = malloc(n);
        ws->node = calloc(n, sizeof *ws->node); /* stamps 0: untouched */
        ws->tmp = malloc(n * sizeof *ws->tmp);
        ws->gen = 0;
        if (ws->pad == NULL || ws->node == NULL || ws->tmp == NULL) {
            free(ws->pad), free(ws->node), free(ws->tmp);
            ws->pad = NULL, ws->node = NULL, ws->tmp = NULL, ws->cap = 0;
            return PLAN_ENOMEM;
        }
        ws->cap = n;
    }
    if (ws->heap == NULL) {
        ws->heap_cap = 4096;
        ws->heap = malloc(ws->heap_cap * sizeof *ws->heap);
        if (ws->heap == NULL) {
            ws->heap_cap = 0;
            return PLAN_ENOMEM;
        }
    }
    ws->gen++;
    if (ws->gen == 0) { /* wrapped after 2^32 searches: forget every stamp */
        for (size_t i = 0; i < ws->cap; i++) {
            ws->node[i].stamp = 0;
        }
        ws->gen = 1;
    }
    ws->pw = pw;
    ws->ph = ph;
    ws->heap_n = 0;
    if (what & PLAN_PREP_PAD) {
        memset(ws->pad, 1, (size_t)pw);
        memset(ws->pad + (size_t)(ph - 1) * pw, 1, (size_t)pw);
        for (int32_t y = 0; y < g->height; y++) {
            uint8_t *row = ws->pad + (size_t)(y + 1) * pw;
            row[0] = 1;
            row[pw - 1] = 1;
            const uint8_t *src = g->cells + (size_t)y * g->width;
            for (int32_t x = 0; x < g->width; x++) {
                row[x + 1] = src[x] != 0;
            }
        }
    }
    if (what & PLAN_PREP_BITS) {
        return build_bits(ws, g);
    }
    return PLAN_OK;
}

/* ---- open list: binary min-heap with positions (decrease-key) ------------- */

static inline int heap_less(const plan_heap_t *a, const plan_heap_t *b)
{
    return a->f < b->f || (a->f == b->f && a->g > b->g);
}

static inline void heap_place(plan_ws_t *ws, size_t i, plan_heap_t e)
{
    ws->heap[i] = e;
    ws->node[e.idx].hpos = (int32_t)i;
}

static void heap_up(plan_ws_t *ws, size_t i)
{
    plan_heap_t e = ws->heap[i];
    while (i > 0) {
        size_t p = (i - 1) / 2;
        if (!heap_less(&e, &ws->heap[p])) {
            break;
        }
        heap_place(ws, i, ws->heap[p]);
        i = p;
    }
    heap_place(ws, i, e);
}

int plan_heap_push_or_decrease(plan_ws_t *ws, int32_t idx, double f, double g)
{
    plan_node_t *nd = &ws->node[idx];
    size_t i;
    if (nd->stamp == ws->gen && nd->hpos >= 0) {
        i = (size_t)nd->hpos;
    } else {
        if (ws->heap_n == ws->heap_cap) {
            size_t cap = ws->heap_cap * 2;
            plan_heap_t *h = realloc(ws->heap, cap * sizeof *h);
            if (h == NULL) {
                return PLAN_ENOMEM;
            }
            ws->heap = h;
            ws->heap_cap = cap;
        }
        i = ws->heap_n++;
    }
    ws->heap[i] = (plan_heap_t){f, g, idx};
    heap_up(ws, i);
    return PLAN_OK;
}

int32_t plan_heap_pop(plan_ws_t *ws)
{
    plan_heap_t top = ws->heap[0];
    plan_heap_t last = ws->heap[--ws->heap_n];
    size_t n = ws->heap_n, i = 0;
    if (n > 0) {
        for (;;) {
            size_t c = 2 * i + 1;
            if (c >= n) {
                break;
            }
            if (c + 1 < n && heap_less(&ws->heap[c + 1], &ws->heap[c])) {
                c++;
            }
            if (!heap_less(&ws->heap[c], &last)) {
                break;
            }
            heap_place(ws, i, ws->heap[c]);
            i = c;
        }
        heap_place(ws, i, last);
    }
    ws->node[top.idx].hpos = -1;
    return top.idx;
}

/* ---- path reconstruction ---------------------------------------------------- */

int plan_build_path(plan_ws_t *ws, const grid_t *g, int32_t goal_idx, plan_path_t *out)
{
    const int32_t pw = ws->pw;
    /* Jump points (or cells) from the goal back to the start. */
    size_t m = 0, n = 1;
    for (int32_t i = goal_idx; i >= 0; i = ws->node[i].parent) {
        int32_t p = ws->node[i].parent;
        ws->tmp[m++] = i;
        if (p >= 0) {
            int32_t dx = abs(i % pw - p % pw), dy = abs(i / pw - p / pw);
            n += (size_t)(dx > dy ? dx : dy);
        }
    }
    int rc = plan_path_reserve(out, n);
    if (rc != PLAN_OK) {
        return rc;
    }
    size_t k = 0;
    int32_t x = ws->tmp[m - 1] % pw - 1, y = ws->tmp[m - 1] / pw - 1;
    out->cells[k++] = (grid_cell_t){x, y};
    for (size_t j = m - 1; j-- > 0;) {
        int32_t tx = ws->tmp[j] % pw - 1, ty = ws->tmp[j] / pw - 1;
        int32_t sx = (tx > x) - (tx < x), sy = (ty > y) - (ty < y);
        while (x != tx || y != ty) {
            x += (x != tx) ? sx : 0;
            y += (y != ty) ? sy : 0;
            out->cells[k++] = (grid_cell_t){x, y};
        }
    }
    out->n = k;
    plan_path_finish(out, g);
    return PLAN_OK;
}

/* ---- endpoints ------------------------------------------------------------------ */

int plan_check_endpoints(const grid_t *g, grid_cell_t start, grid_cell_t goal)
{
    if (!grid_in_bounds(g, start.x, start.y)) {
        return PLAN_ESTART_OUTSIDE;
    }
    if (!grid_in_bounds(g, goal.x, goal.y)) {
        return PLAN_EGOAL_OUTSIDE;
    }
    if (grid_blocked(g, start.x, start.y)) {
        return PLAN_ESTART_BLOCKED;
    }
    if (grid_blocked(g, goal.x, goal.y)) {
        return PLAN_EGOAL_BLOCKED;
    }
    return PLAN_OK;
}

/* ---- A* --------------------------------------------------------------------------- */

int astar_plan(const grid_t *g, grid_cell_t start, grid_cell_t goal, plan_ws_t *ws,
               plan_path_t *out)
{
    if (g == NULL || g->cells == NULL || out == NULL) {
        return PLAN_EINVAL;
    }
    const double t0 = plan_now_ms();
    out->n = 0;
    out->cost = 0.0;
    out->length_m = 0.0;
    out->expanded = 0;
    out->time_ms = 0.0;
    int rc = plan_check_endpoints(g, start, goal);
    if (rc != PLAN_OK) {
        return rc;
    }
    plan_ws_t *own = NULL;
    if (ws == NULL) {
        ws = own = plan_ws_create();
        if (ws == NULL) {
            return PLAN_ENOMEM;
        }
    }
    rc = plan_ws_prepare(ws, g, PLAN_PREP_PAD);
    if (rc != PLAN_OK) {
        plan_ws_destroy(own);
        return rc;
    }
    const int32_t pw = ws->pw;
    const uint8_t *pad = ws->pad;
    plan_node_t *node = ws->node;
    const uint32_t gen = ws->gen;
    const int32_t s = (start.y + 1) * pw + start.x + 1;
    const int32_t t = (goal.y + 1) * pw + goal.x + 1;
    const int32_t gx = t % pw, gy = t / pw;
    /* E, N, W, S, NE, NW, SW, SE */
    const int32_t off[8] = {1, pw, -1, -pw, pw + 1, pw - 1, -pw - 1, -pw + 1};
    node[s] = (plan_node_t){0.0, -1, -1, gen};
    rc = plan_heap_push_or_decrease(ws, s, plan_octile(pw, s, t), 0.0);
    uint64_t expanded = 0;
    int found = 0;
    while (rc == PLAN_OK && ws->heap_n > 0) {
        const int32_t cur = plan_heap_pop(ws);
        if (cur == t) {
            found = 1;
            break;
        }
        expanded++;
        const double gc = node[cur].g;
        for (int d = 0; d < 8; d++) {
            const int32_t nb = cur + off[d];
            if (pad[nb]) {
                continue;
            }
            double step = 1.0;
            if (d >= 4) {
                /* no corner cutting: both side cells of the diagonal free */
                const int32_t ox = (d == 4 || d == 7) ? 1 : -1;
                const int32_t oy = (d == 4 || d == 5) ? pw : -pw;
                if (pad[cur + ox] || pad[cur + oy]) {
                    continue;
                }
                step = PLAN_SQRT2;
            }
            const double ng = gc + step;
            plan_node_t *nd = &node[nb];
            if (nd->stamp == gen) {
                if (nd->hpos < 0 || ng >= nd->g) {
                    continue; /* closed (consistent h: never reopened) or not better */
                }
            } else {
                nd->stamp = gen;
                nd->hpos = -2; /* seen now, not yet in the heap */
            }
            nd->g = ng;
            nd->parent = cur;
            int32_t dx = abs(nb % pw - gx), dy = abs(nb / pw - gy);
            int32_t mn = dx < dy ? dx : dy, mx = dx < dy ? dy : dx;
            double h = (double)(mx - mn) + PLAN_SQRT2 * (double)mn;
            rc = plan_heap_push_or_decrease(ws, nb, ng + h, ng);
            if (rc != PLAN_OK) {
                break;
            }
        }
    }
    out->expanded = expanded;
    if (rc == PLAN_OK) {
        rc = found ? plan_build_path(ws, g, t, out) : PLAN_ENOPATH;
    }
    plan_ws_destroy(own);
    out->time_ms = plan_now_ms() - t0;
    return rc;
}

int astar_plan_world(const grid_t *g, double sx, double sy, double gx, double gy, plan_ws_t *ws,
                     plan_path_t *out)
{
    grid_cell_t s, t;
    if (g == NULL || out == NULL) {
        return PLAN_EINVAL;
    }
    if (grid_world_to_cell(g, sx, sy, &s) != PLAN_OK) {
        return PLAN_ESTART_OUTSIDE;
    }
    if (grid_world_to_cell(g, gx, gy, &t) != PLAN_OK) {
        return PLAN_EGOAL_OUTSIDE;
    }
    return astar_plan(g, s, t, ws, out);
}
