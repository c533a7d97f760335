/* Internals of the input library shared by its modules. Not installed; the
 * public API is in include/owmr_input/. */
#ifndef OWMR_INPUT_INTERNAL_H
#define OWMR_INPUT_INTERNAL_H

#include <stdio.h>

#include "owmr_input/scenario.h"

/* Opens path for reading if it is a regular file, without blocking on a FIFO
 * (input_file.c). @return the stream, or NULL with *why saying what the file
 * is ("a FIFO", "a folder", "a device", ...) or strerror's text. */
FILE *input_open_regular(const char *path, const char **why);

/* The checks across the robots of a scenario with robots: (names unique,
 * start circles apart, node ids per bus) and the node ids and buses into
 * each robot (scenario_robots.c). robots_line is the line of the robots
 * list, buses_line that of the buses key (0 when not given): a bus that
 * cannot carry its robots blames buses when it was given, else robots.
 * @return PLAN_OK or PLAN_ESCENARIO with "FILE:LINE: ..." in err. */
int scn_check_fleet(scenario_t *s, unsigned long robots_line, unsigned long buses_line, char *err);

#endif /* OWMR_INPUT_INTERNAL_H */
