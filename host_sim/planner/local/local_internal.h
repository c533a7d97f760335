/* Internals of the planner instance shared by its modules (planner.c,
 * known_map.c, move_check.c, reference_path.c, fahp_choice.c and the three
 * methods). Not installed; the public API is in include/owmr_local/. */
#ifndef OWMR_LOCAL_INTERNAL_H
#define OWMR_LOCAL_INTERNAL_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "owmr_local/candidates.h"
#include "owmr_local/cooperate.h"
#include "owmr_local/hybrid.h"
#include "owmr_search/downscale.h"

/* Alternative start/goal cells tried when downscaling blocks one. */
#define HYB_ALT_TRIES 6

/* A cell offset and its squared length in cells. */
typedef struct {
    int32_t dx;
    int32_t dy;
    double d2;
} hyb_offset_t;

struct hyb_planner {
    hyb_params_t p;
    grid_t map;    /* static map */
    grid_t infl;   /* static map inflated by the robot radius: valid starts and goals */
    grid_t base;   /* static map inflated by the path radius (hyb_path_radius()) */
    grid_t known;  /* configuration space as now known: base | cnt > 0 */
    uint8_t *obs;  /* observed obstacle cells (not in the static map) */
    uint16_t *cnt; /* observed cells within the path radius of each cell */
    uint32_t *hit; /* scan number that last returned from each cell */
    uint32_t scan_no;
    hyb_offset_t *disk; /* cell offsets within the path radius */
    size_t n_disk;
    hyb_offset_t *ring; /* cell offsets within r_s, by distance */
    size_t n_ring;
    double gx, gy;
    grid_cell_t goal_cell;
    plan_ws_t *ws;
    plan_path_t path;
    bool has_path;
    bool dirty;  /* known map changed since the path was checked */
    size_t prog; /* path index reached */
    bool has_dir;
    double last_dir; /* FAHP alone: direction of the last step */
    hyb_plan_t *plans;
    size_t n_plans, cap_plans;
    hyb_other_t *others; /* other robots' shared states (hyb_set_others()) */
    size_t n_others, cap_others;
    uint32_t waited; /* consecutive waits committed (hyb_commit()) */
    /* The decision being made (hyb_decide()): the FAHP candidates it chose
     * from (n_cand == 0: a single point, the goal or the follower's), the
     * best of them; the position it is made from. */
    size_t n_cand, best;
    double dec_x, dec_y;
    bool offered; /* hyb_offer() made a decision not yet committed */
    cand_t cand[CAND_MAX];
};

/* Index of cell (x, y) in g's cells. */
static inline size_t hyb_cell_index(const grid_t *g, int32_t x, int32_t y)
{
    return (size_t)y * (size_t)g->width + (size_t)x;
}

/* segment_distance.c: exact distance from a point to a segment, and
 * between two segments. */
double hyb_point_segment(double px, double py, double x0, double y0, double x1, double y1);
double hyb_segment_segment(double ax0, double ay0, double ax1, double ay1, double bx0, double by0,
                           double bx1, double by1);

/* decision.c: everything hyb_next() does up to committing the choice: the
 * decision in *what and, on HYB_NEXT_OK, the chosen point (*sx, *sy); the
 * FAHP candidates it chose from stay in h->cand[0 .. h->n_cand), h->best. */
int hyb_decide(hyb_planner_t *h, double x, double y, double t, const double *ranges, size_t n_rays,
               double max_range, hyb_next_t *what, double *sx, double *sy);

/* known_map.c: true when the segment, sampled every half cell, crosses no
 * obstacle cell (static or observed; not the inflation around them). */
bool hyb_segment_crosses_nothing(const hyb_planner_t *h, double x0, double y0, double x1,
                                 double y1);

/* reference_path.c: (re)plans when there is no path, when a scan has shown
 * an obstacle on the rest of it, or when the robot has left it, and finds
 * the path point *j nearest the robot (*dist away). *what is HYB_NEXT_OK
 * with a path, HYB_NEXT_NOPATH without one. */
int hyb_track_path(hyb_planner_t *h, double x, double y, double t, hyb_next_t *what, size_t *j,
                   double *dist);

/* reference_path.c: where the path leaves the circle of radius r around
 * (x, y), after index j; false when the path ends inside the circle (*ox,
 * *oy then is its last point). */
bool hyb_crossing(const hyb_planner_t *h, size_t j, double x, double y, double r, double *ox,
                  double *oy);

/* fahp_choice.c: FAHP over the half-circle centred on `ahead`, O1 towards
 * (ox, oy). */
int hyb_fahp_choose(hyb_planner_t *h, double x, double y, double ahead, double ox, double oy,
                    const double *ranges, size_t n_rays, double max_range, hyb_next_t *what,
                    double *sx, double *sy);

/* The three methods' decisions (hybrid.c, fahp_alone.c, follower.c). */
int hyb_next_hybrid(hyb_planner_t *h, double x, double y, double t, const double *ranges,
                    size_t n_rays, double max_range, hyb_next_t *what, double *sx, double *sy);
int hyb_next_fahp(hyb_planner_t *h, double x, double y, const double *ranges, size_t n_rays,
                  double max_range, hyb_next_t *what, double *sx, double *sy);
int hyb_next_astar(hyb_planner_t *h, double x, double y, double t, hyb_next_t *what, double *sx,
                   double *sy);

#endif /* OWMR_LOCAL_INTERNAL_H */
