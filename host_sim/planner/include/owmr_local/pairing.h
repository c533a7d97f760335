/**
 * @file pairing.h
 * @brief Which robot of a fleet decides jointly with which: the one rule of
 * the fleet run (owmr-hybrid) and of owmr-planner on the bus
 * (docs/fahp-hybrid.md, "Several robots").
 *
 * Every robot judges from the same facts (on the bus: the shares of step
 * k-1 of the robots on its bus, its own among them, and the scenario), so
 * every robot comes to the same pairs. Two robots interact when their
 * reach circles (pair_reach_radius()) overlap (coop_overlap()). Robot i's
 * nearest interacting robot is the one at the least centre distance, a tie
 * going to the smaller name (strcmp). i and j are a pair when each is the
 * other's nearest; a robot that is not in a pair decides alone, the others
 * as obstacles. Robots that are not active (on the bus: no share of step
 * k-1, or within the goal tolerance of their goal; in the fleet run: done)
 * interact with none.
 */
#ifndef OWMR_LOCAL_PAIRING_H
#define OWMR_LOCAL_PAIRING_H

#include <stdbool.h>
#include <stddef.h>

#define PAIR_NONE ((size_t)-1)

/* How long a robot among others may stay blocked or without a path (its own
 * decisions, not the waits of a joint choice) before it stops, s: the others
 * may yet move out of its way. */
#define FLEET_PATIENCE_S 10.0

/* One robot as every robot knows it. */
typedef struct {
    const char *name; /* unique within the fleet */
    double x, y;      /* position of step k-1, m */
    double rs;        /* reach radius (pair_reach_radius()), m */
    bool active;      /* takes part (see above) */
} pair_robot_t;

/* The circle within which a robot's footprint may get in one decision:
 * the sensing radius r_s, its radius and half the safety margin (a
 * candidate lies r_s away; the joint choice keeps r_a + r_b + margin). */
double pair_reach_radius(double r_s, double radius, double safety_margin);

/* The nearest interacting robot of robot i among r[0..n), or PAIR_NONE. */
size_t pair_nearest(const pair_robot_t *r, size_t n, size_t i);

/* The partner of robot i (each the other's nearest), or PAIR_NONE. */
size_t pair_partner(const pair_robot_t *r, size_t n, size_t i);

#endif /* OWMR_LOCAL_PAIRING_H */
