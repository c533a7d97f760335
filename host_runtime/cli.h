/*
 * Command lines of the owmr host programs: the --help text in the shape of
 * can-utils' print_usage (Usage line, a summary, the options, notes and an
 * Examples block), the one usage-error line, and the strict number parsers.
 *
 * A parser takes the whole string or nothing: no trailing characters, no
 * empty string, no NaN or infinity, and the range is checked. Each returns 0
 * (value in *out) or -EINVAL (not such a number) or -ERANGE (out of range);
 * *out is left alone on error.
 */
#ifndef OWMR_HOST_CLI_H
#define OWMR_HOST_CLI_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#define CLI_EXIT_USAGE 2   /* exit status of a bad command line */
#define CLI_HELP_COLUMN 26 /* where the help text of an option starts */

/* One line of the options list, or a heading (long_name and short_name unset). */
typedef struct {
    char short_name;       /* 'c' for -c; 0: long option only */
    const char *long_name; /* "channel" for --channel; NULL: a heading, help is its text */
    const char *arg;       /* "IFACE"; NULL: a flag */
    const char *help;      /* a '\n' continues the text on the next line, under CLI_HELP_COLUMN */
} cli_opt_t;

typedef struct {
    const char *prog;      /* program name, e.g. "owmr-fw" */
    const char *synopsis;  /* after the name, e.g. "[options]" */
    const char *summary;   /* what the program is, one or more lines */
    const cli_opt_t *opts; /* printed under "Options:" (unless opts[0] is a heading) */
    size_t n_opts;
    const char *notes;           /* NULL, or a paragraph after the options (exit status, ...) */
    const char *const *examples; /* argument lines, each printed as "  PROG ARGS" */
    size_t n_examples;
} cli_usage_t;

/*
 * Prints the help text:
 *
 *   Usage: PROG SYNOPSIS
 *   SUMMARY
 *
 *   Options:
 *     -c, --channel IFACE     help
 *         --long-only N       help
 *
 *   NOTES
 *
 *   Examples:
 *     PROG ARGS
 */
void cli_print_usage(FILE *out, const cli_usage_t *u);

/* Prints "PROG: error: MESSAGE" and the help text on stderr; returns CLI_EXIT_USAGE. */
int cli_usage_error(const cli_usage_t *u, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));

/*
 * Writes the CAN interface a program uses without --channel to buf (len
 * bytes) and returns buf: the first name of $OWMR_CAN_CHANNEL (a list
 * separated by commas or spaces), else "vcan0". A name that does not fit is
 * cut; a buffer longer than the longest valid name keeps it invalid.
 */
const char *cli_default_channel(char *buf, size_t len);

/* A whole decimal integer in [lo, hi]. */
int cli_parse_i64(const char *s, int64_t lo, int64_t hi, int64_t *out);

/* A finite number in [lo, hi]. */
int cli_parse_double(const char *s, double lo, double hi, double *out);

/* A finite number in (0, hi]. */
int cli_parse_positive(const char *s, double hi, double *out);

/* Exactly n finite numbers separated by commas ("1,2.5,-3"), at most 255 characters. */
int cli_parse_doubles(const char *s, double *out, size_t n);

/*
 * A decimal number of at most 4 fraction digits ("40", "0.25"), as Q16.16
 * (value x 65536, rounded), in (0, hi]; hi at most 32767.
 */
int cli_parse_q16(const char *s, int32_t hi, int32_t *out);

#endif /* OWMR_HOST_CLI_H */
