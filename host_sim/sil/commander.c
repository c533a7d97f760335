/*
 * The SIL's scripted commander (commander.h).
 */
#include "commander.h"

#include <ctype.h>
#include <errno.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

#define LINE_MAX_LEN 256

static int hexval(char ch)
{
    if (ch >= '0' && ch <= '9') {
        return ch - '0';
    }
    ch = (char)tolower((unsigned char)ch);
    return ch >= 'a' && ch <= 'f' ? ch - 'a' + 10 : -1;
}

/* "STEP ID#DATA" into *fr; returns NULL or what is wrong. */
static const char *parse_frame(const char *s, cmdr_frame_t *fr)
{
    memset(fr, 0, sizeof(*fr));
    char *end = NULL;
    errno = 0;
    const long long step = strtoll(s, &end, 10);
    if (end == s || errno != 0 || step < CMDR_START || !isspace((unsigned char)*end)) {
        return "expected a step (-1, 0, 1, ...) and a frame ID#DATA";
    }
    fr->step = step;
    s = end;
    while (*s == ' ' || *s == '\t') {
        s++;
    }
    unsigned id = 0;
    int digits = 0;
    for (; *s != '#' && *s != '\0'; s++, digits++) {
        const int v = hexval(*s);
        if (v < 0 || digits >= 3) {
            return "the identifier must be 1 to 3 hex digits before '#'";
        }
        id = id * 16u + (unsigned)v;
    }
    if (digits == 0 || *s != '#') {
        return "the identifier must be 1 to 3 hex digits before '#'";
    }
    if (id > 0x7FFu) {
        return "the identifier is above 0x7FF (11 bits)";
    }
    fr->id = (uint16_t)id;
    s++;
    size_t n = 0;
    while (*s != '\0' && !isspace((unsigned char)*s)) {
        const int hi = hexval(s[0]);
        const int lo = hi < 0 ? -1 : hexval(s[1]);
        if (hi < 0 || lo < 0) {
            return "the data must be hex pairs";
        }
        if (n == 8) {
            return "more than 8 data bytes";
        }
        fr->data[n++] = (uint8_t)(hi * 16 + lo);
        s += 2;
    }
    while (*s != '\0' && isspace((unsigned char)*s)) {
        s++;
    }
    if (*s != '\0') {
        return "unexpected text after the frame";
    }
    fr->dlc = (uint8_t)n;
    return NULL;
}

int cmdr_read(cmdr_t *c, FILE *f, const char *name, char *err)
{
    memset(c, 0, sizeof(*c));
    char line[LINE_MAX_LEN];
    size_t cap = 0;
    long lineno = 0;
    bool magic = false;
    while (fgets(line, sizeof(line), f) != NULL) {
        lineno++;
        const size_t len = strlen(line);
        if (len == sizeof(line) - 1 && line[len - 1] != '\n' && !feof(f)) {
            snprintf(err, CMDR_ERR_LEN, "%s:%ld: line too long", name, lineno);
            goto fail;
        }
        line[strcspn(line, "\r\n")] = '\0';
        if (!magic) {
            if (strcmp(line, CMDR_MAGIC) != 0) {
                snprintf(err, CMDR_ERR_LEN,
                         "%s:%ld: not a SIL commander script (the first line "
                         "must be '%s')",
                         name, lineno, CMDR_MAGIC);
                goto fail;
            }
            magic = true;
            continue;
        }
        const char *s = line;
        while (*s == ' ' || *s == '\t') {
            s++;
        }
        if (*s == '\0' || *s == '#') {
            continue;
        }
        cmdr_frame_t fr;
        const char *why = parse_frame(s, &fr);
        if (why == NULL && c->n > 0 && fr.step < c->f[c->n - 1].step) {
            why = "the steps must not decrease";
        }
        if (why != NULL) {
            snprintf(err, CMDR_ERR_LEN, "%s:%ld: %s: '%s'", name, lineno, why, s);
            goto fail;
        }
        if (c->n == cap) {
            const size_t ncap = cap == 0 ? 1024 : cap * 2;
            cmdr_frame_t *p = realloc(c->f, ncap * sizeof(*p));
            if (p == NULL) {
                snprintf(err, CMDR_ERR_LEN, "%s:%ld: out of memory", name, lineno);
                goto fail;
            }
            c->f = p;
            cap = ncap;
        }
        c->f[c->n++] = fr;
    }
    if (ferror(f)) {
        snprintf(err, CMDR_ERR_LEN, "%s: read error", name);
        goto fail;
    }
    if (!magic) {
        snprintf(err, CMDR_ERR_LEN, "%s:1: empty, not a SIL commander script", name);
        goto fail;
    }
    return 0;
fail:
    cmdr_free(c);
    return -1;
}

int cmdr_load(cmdr_t *c, const char *path, char *err)
{
    memset(c, 0, sizeof(*c));
    FILE *f = fopen(path, "r");
    if (f == NULL) {
        snprintf(err, CMDR_ERR_LEN, "%s: cannot open: %s", path, strerror(errno));
        return -1;
    }
    const int rc = cmdr_read(c, f, path, err);
    fclose(f);
    return rc;
}

size_t cmdr_frames(cmdr_t *c, int64_t step, const cmdr_frame_t **out)
{
    while (c->next < c->n && c->f[c->next].step < step) {
        c->next++;
    }
    const size_t first = c->next;
    while (c->next < c->n && c->f[c->next].step == step) {
        c->next++;
    }
    *out = first < c->n ? &c->f[first] : NULL;
    return c->next - first;
}

int64_t cmdr_last_step(const cmdr_t *c)
{
    return c->n > 0 ? c->f[c->n - 1].step : CMDR_START;
}

void cmdr_free(cmdr_t *c)
{
    free(c->f);
    memset(c, 0, sizeof(*c));
}
