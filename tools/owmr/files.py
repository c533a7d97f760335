"""Input files a user names: regular files only, opened without blocking.

A scenario or map path that names a FIFO would block the reader until some
other process writes to it, a folder or a device gives a confusing error
halfway through: every tool that reads a user's scenario or map checks the
path here first and refuses anything but a regular file with a message that
says what the path is.
"""

import os
import stat


def _kind(mode):
    """What a file that is not a regular file is, for an error message."""
    for test, name in ((stat.S_ISDIR, "a folder"), (stat.S_ISFIFO, "a FIFO"), (stat.S_ISSOCK, "a socket"),
                       (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device")):
        if test(mode):
            return name
    return "a special file"


def open_regular(path):
    """path opened for reading as text if it is a regular file, else OSError (ENOENT, ...) or
    ValueError naming what it is. Opened without blocking, so a FIFO is refused, not waited on."""
    fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise ValueError(f"is {_kind(mode)}, not a regular file")
        os.set_blocking(fd, True)
        return os.fdopen(fd)
    except BaseException:
        os.close(fd)
        raise


def check_regular(path):
    """What is wrong with a path that exists but is not a regular file (following links), as a
    string; None for a regular file, and for a path that cannot be looked at: the reader's own
    error says that best."""
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return None
    return None if stat.S_ISREG(mode) else f"is {_kind(mode)}, not a regular file"
