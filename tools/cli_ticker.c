#include "cli_ticker.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "cli_common.h"

struct cli_ticker {
    pthread_t thread;
    pthread_mutex_t lock;
    pthread_cond_t wake;
    int stop;
    int drawn;
    const char *label;
    double start;
};

static void *tick(void *user) {
    cli_ticker *t = user;
    pthread_mutex_lock(&t->lock);
    while (!t->stop) {
        struct timespec until;
        clock_gettime(CLOCK_REALTIME, &until);
        until.tv_nsec += 500000000L;
        if (until.tv_nsec >= 1000000000L) {
            until.tv_sec += 1;
            until.tv_nsec -= 1000000000L;
        }
        pthread_cond_timedwait(&t->wake, &t->lock, &until);
        if (t->stop) break;
        double elapsed = cli_now_seconds() - t->start;
        /* Nothing for the first second: quick calls stay silent. */
        if (elapsed >= 1.0) {
            fprintf(stderr, "\r%s %.0f s", t->label, elapsed);
            fflush(stderr);
            t->drawn = 1;
        }
    }
    pthread_mutex_unlock(&t->lock);
    return NULL;
}

cli_ticker *cli_ticker_start(const char *label, int quiet) {
    cli_progress probe;
    cli_progress_begin(&probe, label, 0, quiet);
    if (!probe.enabled) return NULL;
    cli_ticker *t = calloc(1, sizeof *t);
    if (!t) return NULL;
    t->label = label;
    t->start = cli_now_seconds();
    pthread_mutex_init(&t->lock, NULL);
    pthread_cond_init(&t->wake, NULL);
    if (pthread_create(&t->thread, NULL, tick, t) != 0) {
        pthread_mutex_destroy(&t->lock);
        pthread_cond_destroy(&t->wake);
        free(t);
        return NULL;
    }
    return t;
}

void cli_ticker_stop(cli_ticker *t) {
    if (!t) return;
    pthread_mutex_lock(&t->lock);
    t->stop = 1;
    pthread_cond_signal(&t->wake);
    pthread_mutex_unlock(&t->lock);
    pthread_join(t->thread, NULL);
    if (t->drawn) {
        fprintf(stderr, "\r\033[K");
        fflush(stderr);
    }
    pthread_mutex_destroy(&t->lock);
    pthread_cond_destroy(&t->wake);
    free(t);
}
