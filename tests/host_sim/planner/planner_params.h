/* The planner parameters the Unity tests of the local planner start from:
 * plain A* at scale 1, candidates every 10 degrees, goal tolerance 0.05 m,
 * the FAHP weights of the paper's judgements (Chang); the sizes vary. */
#ifndef TESTS_PLANNER_PARAMS_H
#define TESTS_PLANNER_PARAMS_H

#include <string.h>

#include "owmr_local/hybrid.h"

static inline hyb_params_t test_params(hyb_method_t m, double radius, double margin, double r_s)
{
    hyb_params_t p;
    memset(&p, 0, sizeof(p));
    p.method = m;
    p.search = HYB_SEARCH_ASTAR;
    p.scale = 1;
    p.robot_radius = radius;
    p.safety_margin = margin;
    p.r_s = r_s;
    p.dtheta_deg = 10.0;
    p.goal_tol = 0.05;
    p.weights[0] = 0.5668;
    p.weights[1] = 0.3563;
    p.weights[2] = 0.0769;
    return p;
}

#endif /* TESTS_PLANNER_PARAMS_H */
