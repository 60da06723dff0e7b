/* Runs jobs on threads: job 0 on the calling thread, the others on new
 * threads. A thread that cannot be started is not an error: its job runs
 * on the calling thread afterwards, so results never depend on how many
 * threads the system granted. */
#include "internal.h"

#include <pthread.h>

typedef struct thread_start {
    void (*fn)(void *job);
    void *job;
} thread_start;

static void *thread_main(void *arg) {
    thread_start *s = arg;
    s->fn(s->job);
    return NULL;
}

typedef struct touch_job {
    volatile uint8_t *begin;
    size_t size;
} touch_job;

static void touch_range(void *arg) {
    touch_job *j = arg;
    for (size_t i = 0; i < j->size; i += 4096) j->begin[i] = 0;
}

void svdag_touch_pages(void *memory, size_t size, uint32_t thread_count) {
    uint32_t n = thread_count > SVDAG_MAX_THREADS ? SVDAG_MAX_THREADS : thread_count;
    if (n < 2 || size < ((size_t)64 << 20)) return; /* only worth it when it runs in parallel */
    touch_job jobs[SVDAG_MAX_THREADS];
    for (uint32_t t = 0; t < n; t++) {
        size_t b = size * t / n, e = size * (t + 1) / n;
        jobs[t] = (touch_job){(volatile uint8_t *)memory + b, e - b};
    }
    svdag_parallel_run(n, touch_range, jobs, sizeof *jobs);
}

void svdag_parallel_run(uint32_t count, void (*fn)(void *job), void *jobs, size_t job_size) {
    pthread_t threads[SVDAG_MAX_THREADS];
    thread_start starts[SVDAG_MAX_THREADS];
    bool started[SVDAG_MAX_THREADS] = {false};
    if (count > SVDAG_MAX_THREADS) count = SVDAG_MAX_THREADS;
    for (uint32_t t = 1; t < count; t++) {
        starts[t] = (thread_start){fn, (char *)jobs + t * job_size};
        started[t] = pthread_create(&threads[t], NULL, thread_main, &starts[t]) == 0;
    }
    if (count > 0) fn(jobs);
    for (uint32_t t = 1; t < count; t++) {
        if (started[t])
            pthread_join(threads[t], NULL);
        else
            fn((char *)jobs + t * job_size);
    }
}
