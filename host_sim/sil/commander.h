/*
 * The SIL's commander: it sends what `owmr run`'s commander sends, frame for
 * frame, read from the script that `owmr run --transport sil` writes with
 * the very code of the bus run's commander (tools/owmr/run_sil.py). So the
 * commander's behaviour, and the reference of every step, have one
 * implementation, in Python; this module only replays it.
 *
 * The script is text, one frame a line in can-utils' ID#DATA form after the
 * step it belongs to:
 *
 *     owmr-sil-script 1
 *     # a comment
 *     -1 000#0101...      before the first SYNC (NMT, mode, setpoint, ...)
 *     0 711#0500..        on the 1st SYNC received
 *     0 1B1#0100..        ...
 *     1 1B1#02..          on the 2nd SYNC received, and so on
 *
 * Steps never decrease; ID is 1..3 hex digits (at most 0x7FF), DATA 0 to 8
 * bytes as hex pairs. Blank lines and lines starting with '#' are skipped.
 */
#ifndef OWMR_SIL_COMMANDER_H
#define OWMR_SIL_COMMANDER_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#define CMDR_START (-1) /* the step of the frames sent before the first SYNC */
#define CMDR_MAGIC "owmr-sil-script 1"
#define CMDR_ERR_LEN 512

typedef struct {
    int64_t step;    /**< CMDR_START, or the SYNC (0, 1, ...) it answers */
    uint16_t id;     /**< 11-bit identifier */
    uint8_t dlc;     /**< 0..8 */
    uint8_t data[8]; /**< payload; bytes past dlc are 0 */
} cmdr_frame_t;

typedef struct {
    cmdr_frame_t *f; /**< the frames, in script order */
    size_t n;
    size_t next; /**< the first frame not handed out yet */
} cmdr_t;

/**
 * Reads a script from f; name is the file's name for messages. Returns 0, or
 * -1 with "NAME:LINE: what" in err (CMDR_ERR_LEN).
 */
int cmdr_read(cmdr_t *c, FILE *f, const char *name, char *err);

/** cmdr_read() of the file at path ("PATH: cannot open ..." when it cannot be opened). */
int cmdr_load(cmdr_t *c, const char *path, char *err);

/**
 * The frames of `step` (CMDR_START, then 0, 1, ... in order): *out points at
 * the first, the count is returned (0: none). Frames of steps skipped over
 * are not handed out.
 */
size_t cmdr_frames(cmdr_t *c, int64_t step, const cmdr_frame_t **out);

/** The last step the script has frames for (CMDR_START for none). */
int64_t cmdr_last_step(const cmdr_t *c);

void cmdr_free(cmdr_t *c);

#endif
