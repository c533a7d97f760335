/* The loaders' harnesses read files: each fuzzing process writes its inputs
 * into a folder of its own (in /dev/shm where it can, else under TMPDIR or
 * /tmp), removed at exit. */
#ifndef OWMR_FUZZ_FILES_H
#define OWMR_FUZZ_FILES_H

#include <stddef.h>
#include <stdint.h>

/* The process's folder, created on the first call; aborts if it cannot be. */
const char *fuzz_dir(void);

/* Writes len bytes into the file `name` of fuzz_dir() and returns its path
 * (valid until the next call with the same name); aborts on a write error. */
const char *fuzz_write(const char *name, const uint8_t *data, size_t len);

#endif /* OWMR_FUZZ_FILES_H */
