/*
 * The stop request of the owmr host programs: SIGINT and SIGTERM clear
 * sig_running, which the main loop tests. The handlers are installed without
 * SA_RESTART, so a blocking poll/epoll_wait returns EINTR and the loop sees
 * the flag at once. SIGPIPE is ignored: a closed pipe on stderr or a log
 * gives EPIPE instead of ending the process without its summary.
 */
#ifndef OWMR_HOST_SIGNALS_H
#define OWMR_HOST_SIGNALS_H

#include <signal.h>

/* 1 until SIGINT or SIGTERM arrives (or the program clears it itself). */
extern volatile sig_atomic_t sig_running;

/* Installs the handlers and ignores SIGPIPE. Returns 0 or -errno. */
int sig_install(void);

#endif /* OWMR_HOST_SIGNALS_H */
