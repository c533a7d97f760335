/* The plant model's command-line options (plant_opts.h). */
#include "plant_opts.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

static const struct option model_opts[] = {PLANT_OPT_LONGOPTS};

const char *plant_opt_name(int code)
{
    for (size_t i = 0; i < sizeof(model_opts) / sizeof(model_opts[0]); i++) {
        if (model_opts[i].val == code) {
            return model_opts[i].name;
        }
    }
    return NULL;
}

int plant_opt_apply(int code, const char *arg, plant_params_t *p)
{
    int64_t i64;
    double d, v[4];
    switch (code) {
    case PLANT_OPT_SEED:
        if (cli_parse_i64(arg, 0, INT64_MAX, &i64) != 0) {
            return -1;
        }
        p->seed = (uint64_t)i64;
        return 1;
    case PLANT_OPT_NOISE:
        if (cli_parse_double(arg, 0.0, 1.0, &d) != 0) {
            return -1;
        }
        p->noise.rel = d;
        return 1;
    case PLANT_OPT_NOISE_XY:
        if (cli_parse_double(arg, 0.0, 100.0, &d) != 0) {
            return -1;
        }
        p->noise.abs_xy = d;
        return 1;
    case PLANT_OPT_NOISE_THETA:
        if (cli_parse_double(arg, 0.0, 10.0, &d) != 0) {
            return -1;
        }
        p->noise.abs_theta = d;
        return 1;
    case PLANT_OPT_TAU:
        if (cli_parse_double(arg, 0.0, 100.0, &d) != 0) {
            return -1;
        }
        p->motor.tau = d;
        return 1;
    case PLANT_OPT_OMEGA_MAX:
        if (cli_parse_double(arg, 0.0, HUGE_VAL, &d) != 0) {
            return -1;
        }
        p->motor.omega_max = d;
        return 1;
    case PLANT_OPT_CPR:
        if (cli_parse_i64(arg, 0, 1 << 24, &i64) != 0) {
            return -1;
        }
        p->motor.cpr = (int32_t)i64;
        return 1;
    case PLANT_OPT_WHEEL_RADIUS:
        if (cli_parse_positive(arg, 10.0, &d) != 0) {
            return -1;
        }
        p->kin.wheel_radius = d;
        return 1;
    case PLANT_OPT_MOUNT_RADIUS:
        if (cli_parse_positive(arg, 100.0, &d) != 0) {
            return -1;
        }
        p->kin.mount_radius = d;
        return 1;
    case PLANT_OPT_ALPHA:
        if (cli_parse_doubles(arg, v, 4) != 0) {
            return -1;
        }
        for (int i = 0; i < 4; i++) {
            p->kin.alpha[i] = v[i] * M_PI / 180.0;
        }
        return 1;
    default:
        return 0;
    }
}
