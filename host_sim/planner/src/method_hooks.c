/* Placeholders for the methods built on the grid search: FAHP alone and the
 * A*-FAHP hybrid. Their implementation replaces these definitions. */
#include "owmr_planner/plan.h"

int plan_method_fahp(const plan_request_t *rq, plan_path_t *out)
{
    (void)rq;
    (void)out;
    return PLAN_ENOSYS;
}

int plan_method_hybrid(const plan_request_t *rq, plan_path_t *out)
{
    (void)rq;
    (void)out;
    return PLAN_ENOSYS;
}
