/* The loaders' harnesses' files (fuzz_files.h). */
#define _POSIX_C_SOURCE 200809L
#include "fuzz_files.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define FUZZ_PATH_LEN 512
#define FUZZ_FILES_MAX 4

static char dir[FUZZ_PATH_LEN];
static char written[FUZZ_FILES_MAX][FUZZ_PATH_LEN];

static void remove_files(void)
{
    for (int i = 0; i < FUZZ_FILES_MAX; i++) {
        if (written[i][0] != '\0') {
            (void)unlink(written[i]);
        }
    }
    (void)rmdir(dir);
}

const char *fuzz_dir(void)
{
    if (dir[0] == '\0') {
        /* In memory where there is a tmpfs: a file per input on a disk is slow. */
        const char *tmp = getenv("TMPDIR");
        if (access("/dev/shm", W_OK) == 0) {
            tmp = "/dev/shm";
        } else if (tmp == NULL || tmp[0] == '\0') {
            tmp = "/tmp";
        }
        snprintf(dir, sizeof dir, "%s/owmr-fuzz-XXXXXX", tmp);
        if (mkdtemp(dir) == NULL) {
            perror("mkdtemp");
            abort();
        }
        atexit(remove_files);
    }
    return dir;
}

const char *fuzz_write(const char *name, const uint8_t *data, size_t len)
{
    int slot = -1;
    char path[FUZZ_PATH_LEN];
    snprintf(path, sizeof path, "%s/%s", fuzz_dir(), name);
    for (int i = 0; i < FUZZ_FILES_MAX && slot < 0; i++) {
        if (strcmp(written[i], path) == 0 || written[i][0] == '\0') {
            slot = i;
        }
    }
    if (slot < 0) {
        fprintf(stderr, "fuzz_write: more than %d files\n", FUZZ_FILES_MAX);
        abort();
    }
    snprintf(written[slot], sizeof written[slot], "%s", path);
    FILE *f = fopen(path, "wb");
    if (f == NULL || (len > 0u && fwrite(data, 1, len, f) != len) || fclose(f) != 0) {
        perror(path);
        abort();
    }
    return written[slot];
}
