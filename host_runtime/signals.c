/* The stop request of the owmr host programs. */
#ifndef _DEFAULT_SOURCE
#define _DEFAULT_SOURCE
#endif
#include "signals.h"

#include <errno.h>
#include <string.h>

volatile sig_atomic_t sig_running = 1;

static void on_signal(int sig)
{
    (void)sig;
    sig_running = 0;
}

int sig_install(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal; /* no SA_RESTART: poll/epoll_wait return EINTR */
    sigemptyset(&sa.sa_mask);
    struct sigaction ign;
    memset(&ign, 0, sizeof ign);
    ign.sa_handler = SIG_IGN;
    sigemptyset(&ign.sa_mask);
    if (sigaction(SIGINT, &sa, NULL) < 0 || sigaction(SIGTERM, &sa, NULL) < 0 ||
        sigaction(SIGPIPE, &ign, NULL) < 0) {
        return -errno;
    }
    return 0;
}
