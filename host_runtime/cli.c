/* Command lines of the owmr host programs. */
#ifndef _DEFAULT_SOURCE
#define _DEFAULT_SOURCE
#endif
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

static void print_help_text(FILE *out, const char *help)
{
    for (const char *p = help; *p != '\0'; p++) {
        fputc(*p, out);
        if (*p == '\n' && p[1] != '\0') {
            fprintf(out, "%*s", CLI_HELP_COLUMN, "");
        }
    }
    fputc('\n', out);
}

static void print_option(FILE *out, const cli_opt_t *o)
{
    int n = 0;
    if (o->short_name != 0) {
        n = fprintf(out, "  -%c%s", o->short_name, o->long_name[0] != '\0' ? ", " : "");
    } else {
        n = fprintf(out, "      ");
    }
    if (o->long_name[0] != '\0') {
        n += fprintf(out, "--%s", o->long_name);
    }
    if (o->arg != NULL) {
        n += fprintf(out, " %s", o->arg);
    }
    fprintf(out, "%*s", n < CLI_HELP_COLUMN ? CLI_HELP_COLUMN - n : 2, "");
    print_help_text(out, o->help);
}

void cli_print_usage(FILE *out, const cli_usage_t *u)
{
    fprintf(out, "Usage: %s %s\n%s\n", u->prog, u->synopsis, u->summary);
    for (size_t i = 0; i < u->n_opts; i++) {
        const cli_opt_t *o = &u->opts[i];
        if (o->long_name == NULL) {
            fprintf(out, "\n%s\n", o->help);
            continue;
        }
        if (i == 0) {
            fprintf(out, "\nOptions:\n");
        }
        print_option(out, o);
    }
    if (u->notes != NULL) {
        fprintf(out, "\n%s\n", u->notes);
    }
    if (u->n_examples > 0) {
        fprintf(out, "\nExamples:\n");
        for (size_t i = 0; i < u->n_examples; i++) {
            fprintf(out, "  %s %s\n", u->prog, u->examples[i]);
        }
    }
}

int cli_usage_error(const cli_usage_t *u, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "%s: error: ", u->prog);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
    cli_print_usage(stderr, u);
    return CLI_EXIT_USAGE;
}

const char *cli_default_channel(char *buf, size_t len)
{
    const char *env = getenv("OWMR_CAN_CHANNEL");
    const char *name = "vcan0";
    size_t n = strlen(name);
    if (env != NULL && env[0] != '\0' && strcspn(env, ", ") > 0) {
        name = env;
        n = strcspn(env, ", ");
    }
    if (len == 0) {
        return buf;
    }
    if (n >= len) {
        n = len - 1;
    }
    memcpy(buf, name, n);
    buf[n] = '\0';
    return buf;
}

int cli_parse_i64(const char *s, int64_t lo, int64_t hi, int64_t *out)
{
    char *end = NULL;
    errno = 0;
    const long long v = strtoll(s, &end, 10);
    if (end == s || *end != '\0') {
        return -EINVAL;
    }
    if (errno != 0 || v < lo || v > hi) {
        return -ERANGE;
    }
    *out = v;
    return 0;
}

int cli_parse_double(const char *s, double lo, double hi, double *out)
{
    char *end = NULL;
    errno = 0;
    const double v = strtod(s, &end);
    if (end == s || *end != '\0' || !isfinite(v)) {
        return -EINVAL;
    }
    if (errno != 0 || !(v >= lo && v <= hi)) {
        return -ERANGE;
    }
    *out = v;
    return 0;
}

int cli_parse_positive(const char *s, double hi, double *out)
{
    double v = 0.0;
    const int rc = cli_parse_double(s, -HUGE_VAL, hi, &v);
    if (rc != 0) {
        return rc;
    }
    if (!(v > 0.0)) {
        return -ERANGE;
    }
    *out = v;
    return 0;
}

int cli_parse_doubles(const char *s, double *out, size_t n)
{
    char buf[256];
    if (strlen(s) >= sizeof buf) {
        return -EINVAL;
    }
    snprintf(buf, sizeof buf, "%s", s);
    double v[16];
    if (n > sizeof v / sizeof v[0]) {
        return -EINVAL;
    }
    /* strtok_r would merge empty fields ("1,,2"): split by hand. */
    char *field = buf;
    for (size_t i = 0; i < n; i++) {
        char *comma = strchr(field, ',');
        if ((comma == NULL) != (i + 1 == n)) {
            return -EINVAL; /* too few or too many fields */
        }
        if (comma != NULL) {
            *comma = '\0';
        }
        const int rc = cli_parse_double(field, -HUGE_VAL, HUGE_VAL, &v[i]);
        if (rc != 0) {
            return rc;
        }
        field = comma != NULL ? comma + 1 : field;
    }
    memcpy(out, v, n * sizeof v[0]);
    return 0;
}

int cli_parse_q16(const char *s, int32_t hi, int32_t *out)
{
    int64_t ip = 0, frac = 0, scale = 1;
    const char *p = s;
    if (*p < '0' || *p > '9' || hi <= 0 || hi > 32767) {
        return -EINVAL;
    }
    while (*p >= '0' && *p <= '9') {
        ip = ip * 10 + (*p++ - '0');
        if (ip > hi) {
            return -ERANGE;
        }
    }
    if (*p == '.') {
        p++;
        while (*p >= '0' && *p <= '9' && scale < 10000) {
            frac = frac * 10 + (*p++ - '0');
            scale *= 10;
        }
    }
    if (*p != '\0') {
        return -EINVAL;
    }
    const int64_t raw = ip * 65536 + (frac * 65536 + scale / 2) / scale;
    if (raw <= 0 || raw > (int64_t)hi * 65536) {
        return -ERANGE;
    }
    *out = (int32_t)raw;
    return 0;
}
