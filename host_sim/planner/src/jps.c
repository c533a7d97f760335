/* Jump point search on the 8-connected grid without corner cutting.
 *
 * Straight scans (step d, side offset s perpendicular to d) stop at a cell
 * whose side neighbour (i + s or i - s) is free while the cell behind it
 * (i - d + s, resp. i - d - s) is blocked: that side cell, and the diagonal
 * beyond it, can be reached optimally only through this cell. Diagonal
 * scans need both side cells free at every step (no corner cutting) and stop
 * where one of their two straight component scans finds a jump point; with
 * that rule a diagonal move has no forced neighbours of its own. Every loop
 * ends at the padded map's blocked border, so no bounds are tested. */
#include <stdlib.h>

#include "owmr_planner/jps.h"
#include "plan_internal.h"

/* First jump point from i along d (not including i), or -1. */
static inline int32_t jump_straight(const uint8_t *pad, int32_t i, int32_t d, int32_t s,
                                    int32_t t)
{
    for (;;) {
        i += d;
        if (pad[i]) {
            return -1;
        }
        if (i == t) {
            return i;
        }
        if ((!pad[i + s] && pad[i - d + s]) || (!pad[i - s] && pad[i - d - s])) {
            return i;
        }
    }
}

/* First jump point from i along the diagonal dx + dy (dx = +-1, dy = +-pw), or -1. */
static int32_t jump_diag(const uint8_t *pad, int32_t i, int32_t dx, int32_t dy, int32_t pw,
                         int32_t t)
{
    for (;;) {
        if (pad[i + dx] || pad[i + dy] || pad[i + dx + dy]) {
            return -1;
        }
        i += dx + dy;
        if (i == t) {
            return i;
        }
        if (jump_straight(pad, i, dx, pw, t) >= 0 || jump_straight(pad, i, dy, 1, t) >= 0) {
            return i;
        }
    }
}

/* Offers jump point j (reached from cur) to the open list. */
static inline int relax(plan_ws_t *ws, int32_t cur, int32_t j, int32_t t)
{
    if (j < 0) {
        return PLAN_OK;
    }
    plan_node_t *node = ws->node;
    const double ng = node[cur].g + plan_octile(ws->pw, cur, j);
    plan_node_t *nd = &node[j];
    if (nd->stamp == ws->gen) {
        if (nd->hpos < 0 || ng >= nd->g) {
            return PLAN_OK;
        }
    } else {
        nd->stamp = ws->gen;
        nd->hpos = -2;
    }
    nd->g = ng;
    nd->parent = cur;
    return plan_heap_push_or_decrease(ws, j, ng + plan_octile(ws->pw, j, t), ng);
}

int jps_plan(const grid_t *g, grid_cell_t start, grid_cell_t goal, plan_ws_t *ws,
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
    rc = plan_ws_prepare(ws, g);
    if (rc != PLAN_OK) {
        plan_ws_destroy(own);
        return rc;
    }
    const int32_t pw = ws->pw;
    const uint8_t *pad = ws->pad;
    plan_node_t *node = ws->node;
    const int32_t s = (start.y + 1) * pw + start.x + 1;
    const int32_t t = (goal.y + 1) * pw + goal.x + 1;
    node[s] = (plan_node_t){0.0, -1, -1, ws->gen};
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
        const int32_t p = node[cur].parent;
        if (p < 0) {
            /* the start: every direction, E N W S then the diagonals */
            rc |= relax(ws, cur, jump_straight(pad, cur, 1, pw, t), t);
            rc |= relax(ws, cur, jump_straight(pad, cur, pw, 1, t), t);
            rc |= relax(ws, cur, jump_straight(pad, cur, -1, pw, t), t);
            rc |= relax(ws, cur, jump_straight(pad, cur, -pw, 1, t), t);
            rc |= relax(ws, cur, jump_diag(pad, cur, 1, pw, pw, t), t);
            rc |= relax(ws, cur, jump_diag(pad, cur, -1, pw, pw, t), t);
            rc |= relax(ws, cur, jump_diag(pad, cur, -1, -pw, pw, t), t);
            rc |= relax(ws, cur, jump_diag(pad, cur, 1, -pw, pw, t), t);
            continue;
        }
        const int32_t cx = cur % pw, cy = cur / pw, px = p % pw, py = p / pw;
        const int32_t dx = (cx > px) - (cx < px);
        const int32_t dy = ((cy > py) - (cy < py)) * pw;
        if (dx != 0 && dy != 0) {
            rc |= relax(ws, cur, jump_straight(pad, cur, dx, pw, t), t);
            rc |= relax(ws, cur, jump_straight(pad, cur, dy, 1, t), t);
            rc |= relax(ws, cur, jump_diag(pad, cur, dx, dy, pw, t), t);
            continue;
        }
        const int32_t d = dx != 0 ? dx : dy;  /* the straight direction */
        const int32_t sd = dx != 0 ? pw : 1;  /* one side, perpendicular */
        rc |= relax(ws, cur, jump_straight(pad, cur, d, sd, t), t);
        for (int k = 0; k < 2; k++) {
            const int32_t side = k == 0 ? sd : -sd;
            if (!pad[cur + side] && pad[cur - d + side]) {
                rc |= relax(ws, cur, jump_straight(pad, cur, side, dx != 0 ? 1 : pw, t), t);
                const int32_t ddx = dx != 0 ? dx : side, ddy = dx != 0 ? side : dy;
                rc |= relax(ws, cur, jump_diag(pad, cur, ddx, ddy, pw, t), t);
            }
        }
    }
    out->expanded = expanded;
    if (rc == PLAN_OK) {
        rc = found ? plan_build_path(ws, g, t, out) : PLAN_ENOPATH;
    } else {
        rc = PLAN_ENOMEM;
    }
    plan_ws_destroy(own);
    out->time_ms = plan_now_ms() - t0;
    return rc;
}
