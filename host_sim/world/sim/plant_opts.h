/**
 * @file plant_opts.h
 * @brief The plant model's command-line options, one parser for every program
 * that runs the plant: owmr-world (the plant on CAN buses) and owmr-sil (the
 * run in one process) take them with the same names, ranges and help, so a
 * scenario's model keys mean the same in both (tools/owmr/procs.py builds
 * both command lines from one list).
 *
 * A program puts PLANT_OPT_LONGOPTS into its getopt_long table and
 * PLANT_OPT_HELP into its help, and hands every option code to
 * plant_opt_apply() before its own switch. The codes start at
 * PLANT_OPT_FIRST, above any program's own.
 */
#ifndef OWMR_PLANT_OPTS_H
#define OWMR_PLANT_OPTS_H

#include <getopt.h>

#include "cli.h"
#include "plant.h"

#define PLANT_OPT_STR_(x) #x
#define PLANT_OPT_STR(x) PLANT_OPT_STR_(x)

enum {
    PLANT_OPT_FIRST = 1024,
    PLANT_OPT_SEED = PLANT_OPT_FIRST,
    PLANT_OPT_NOISE,
    PLANT_OPT_NOISE_XY,
    PLANT_OPT_NOISE_THETA,
    PLANT_OPT_TAU,
    PLANT_OPT_OMEGA_MAX,
    PLANT_OPT_CPR,
    PLANT_OPT_WHEEL_RADIUS,
    PLANT_OPT_MOUNT_RADIUS,
    PLANT_OPT_ALPHA,
    PLANT_OPT_END,
};

/* clang-format off */
/** The model options' getopt_long entries, for a program's own table. */
#define PLANT_OPT_LONGOPTS                                                   \
    {"seed", required_argument, NULL, PLANT_OPT_SEED},                       \
    {"noise", required_argument, NULL, PLANT_OPT_NOISE},                     \
    {"noise-xy", required_argument, NULL, PLANT_OPT_NOISE_XY},               \
    {"noise-theta", required_argument, NULL, PLANT_OPT_NOISE_THETA},         \
    {"tau", required_argument, NULL, PLANT_OPT_TAU},                         \
    {"omega-max", required_argument, NULL, PLANT_OPT_OMEGA_MAX},             \
    {"cpr", required_argument, NULL, PLANT_OPT_CPR},                         \
    {"wheel-radius", required_argument, NULL, PLANT_OPT_WHEEL_RADIUS},       \
    {"mount-radius", required_argument, NULL, PLANT_OPT_MOUNT_RADIUS},       \
    {"alpha", required_argument, NULL, PLANT_OPT_ALPHA}

/** Their help lines (cli_opt_t), with the defaults of plant_default_params(). */
#define PLANT_OPT_HELP                                                       \
    {0, "seed", "N", "noise seed (default 1)"},                              \
    {0, "noise", "F",                                                        \
     "localisation uncertainty: sd = F x displacement from start,\n"         \
     "per axis (default 0.03, i.e. 3%)"},                                    \
    {0, "noise-xy", "M", "constant sd floor of x and y, m (default 0)"},     \
    {0, "noise-theta", "RAD", "constant sd floor of theta, rad (default 0)"},\
    {0, "tau", "S", "motor time constant, s (default 0.02; 0 = no lag)"},    \
    {0, "omega-max", "RAD/S", "wheel speed saturation (default 60; 0 = none)"}, \
    {0, "cpr", "N", "encoder counts per wheel revolution (default 4096;\n"   \
     "0 = exact)"},                                                          \
    {0, "wheel-radius", "M", "the plant's true r, m (default "               \
     PLANT_OPT_STR(PLANT_DEFAULT_WHEEL_RADIUS) "; the firmware keeps its\n"  \
     "nominal r)"},                                                          \
    {0, "mount-radius", "M", "the plant's true R, m (default "               \
     PLANT_OPT_STR(PLANT_DEFAULT_MOUNT_RADIUS) ")"},                         \
    {0, "alpha", "A1,A2,A3,A4", "wheel angles, degrees (default 45,135,225,315)"}
/* clang-format on */

/**
 * Applies the model option with getopt code @p code and value @p arg to @p p.
 * @return 1 if it was applied, 0 if @p code is not a model option, -1 for a
 *         value out of the option's range (p is left as it was).
 */
int plant_opt_apply(int code, const char *arg, plant_params_t *p);

/** The long name of model option @p code ("wheel-radius"), or NULL for another code. */
const char *plant_opt_name(int code);

#endif
