/* The pairs of a fleet's joint decisions (owmr_local/pairing.h). */
#include "owmr_local/pairing.h"

#include <math.h>
#include <string.h>

#include "owmr_local/cooperate.h"

double pair_reach_radius(double r_s, double radius, double safety_margin)
{
    return r_s + radius + safety_margin / 2.0;
}

size_t pair_nearest(const pair_robot_t *r, size_t n, size_t i)
{
    if (r == NULL || i >= n || !r[i].active) {
        return PAIR_NONE;
    }
    size_t best = PAIR_NONE;
    double best_d = INFINITY;
    for (size_t j = 0; j < n; j++) {
        if (j == i || !r[j].active ||
            !coop_overlap(r[i].x, r[i].y, r[i].rs, r[j].x, r[j].y, r[j].rs)) {
            continue;
        }
        const double d = hypot(r[j].x - r[i].x, r[j].y - r[i].y);
        if (best == PAIR_NONE || d < best_d ||
            (d == best_d && strcmp(r[j].name, r[best].name) < 0)) {
            best = j;
            best_d = d;
        }
    }
    return best;
}

size_t pair_partner(const pair_robot_t *r, size_t n, size_t i)
{
    const size_t j = pair_nearest(r, n, i);
    return j != PAIR_NONE && pair_nearest(r, n, j) == i ? j : PAIR_NONE;
}
