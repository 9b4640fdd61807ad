/* The machine's scheduling floor for a 1 kHz loop (run by bench/ros_bench.py, not a test).
 *
 * Sleeps to absolute deadlines on CLOCK_MONOTONIC (clock_nanosleep with TIMER_ABSTIME),
 * deadline_(k+1) = deadline_k + period, and does nothing else: what it measures is what the
 * kernel and the other load on the machine do to a thread that only wants to wake every
 * period. It follows the same rule as the realtime plant (src/fara_sim/fara_sim/nodes/
 * pacing.py): when the next deadline is more than one period in the past, every passed
 * deadline is given up and it sleeps to the next one of the grid (counted as "stretches").
 * With PRIORITY > 0 it runs in the SCHED_FIFO class at that priority, like the plant's loop
 * thread at its realtime_priority (exit 2 if that is not permitted).
 *
 *     floor DURATION_S [PERIOD_NS] [TRACE_FILE] [PRIORITY]
 *
 * runs for DURATION_S or until SIGINT / SIGTERM, then prints one JSON object: the wake-to-wake period p50 / p99 / max (ms), the wake-up latency
 * after each deadline p50 / p99 / max (ms), ticks and stretches. With TRACE_FILE it also
 * writes every wake-up time (int64 ns, native byte order) there.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <sched.h>
#include <signal.h>
#include <string.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static volatile sig_atomic_t stop_requested = 0;

static void on_signal(int sig) {
    (void)sig;
    stop_requested = 1;
}

static int64_t now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (int64_t)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

static int cmp_i64(const void *a, const void *b) {
    int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
    return (x > y) - (x < y);
}

/* Nearest-rank percentile of a sorted array, in ms. */
static double pct_ms(const int64_t *sorted, long n, double p) {
    long i = (long)(p / 100.0 * (double)(n - 1) + 0.5);
    return (double)sorted[i] / 1e6;
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: floor DURATION_S [PERIOD_NS] [TRACE_FILE] [PRIORITY]\n");
        return 2;
    }
    double duration_s = atof(argv[1]);
    int64_t period = argc > 2 ? atoll(argv[2]) : 1000000LL;
    if (!(duration_s > 0) || period <= 0) {
        fprintf(stderr, "floor: need DURATION_S > 0 and PERIOD_NS > 0\n");
        return 2;
    }
    long n = (long)(duration_s * 1e9 / (double)period);
    int64_t *wake = malloc(sizeof(int64_t) * (size_t)(n + 1));
    int64_t *late = malloc(sizeof(int64_t) * (size_t)(n + 1));
    if (!wake || !late || n < 3) {
        fprintf(stderr, "floor: cannot allocate %ld samples\n", n);
        return 2;
    }
    int priority = argc > 4 ? atoi(argv[4]) : 0;
    if (priority > 0) {
        struct sched_param sp = {.sched_priority = priority};
        if (sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
            fprintf(stderr, "floor: SCHED_FIFO %d: %s\n", priority, strerror(errno));
            return 2;
        }
    }
    struct sigaction sa = {0};
    sa.sa_handler = on_signal;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    long stretches = 0;
    int64_t deadline = now_ns() + period;
    long k = 0;
    for (; k < n && !stop_requested; k++) {
        int64_t now = now_ns();
        if (now - deadline > period) { /* deadlines missed: give them up */
            stretches++;
            deadline += ((now - deadline) / period + 1) * period;
        }
        struct timespec ts = {deadline / 1000000000LL, deadline % 1000000000LL};
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) == EINTR) {
            if (stop_requested) {
                break;
            }
        }
        if (stop_requested) {
            break; /* woken by the signal, not by the deadline: not a sample */
        }
        int64_t t = now_ns();
        wake[k] = t;
        late[k] = t - deadline;
        deadline += period;
    }
    n = k;
    if (n < 3) {
        fprintf(stderr, "floor: stopped before 3 wake-ups\n");
        return 2;
    }
    if (argc > 3) {
        FILE *f = fopen(argv[3], "wb");
        if (!f || fwrite(wake, sizeof(int64_t), (size_t)n, f) != (size_t)n) {
            fprintf(stderr, "floor: cannot write %s\n", argv[3]);
            return 2;
        }
        fclose(f);
    }
    int64_t *per = malloc(sizeof(int64_t) * (size_t)n);
    if (!per) {
        return 2;
    }
    for (long k = 1; k < n; k++) {
        per[k - 1] = wake[k] - wake[k - 1];
    }
    qsort(per, (size_t)(n - 1), sizeof(int64_t), cmp_i64);
    qsort(late, (size_t)n, sizeof(int64_t), cmp_i64);
    printf("{\"ticks\": %ld, \"stretches\": %ld, \"period_ms\": {\"p50\": %.4f, \"p99\": %.4f, "
           "\"max\": %.4f}, \"latency_ms\": {\"p50\": %.4f, \"p99\": %.4f, \"max\": %.4f}}\n",
           n, stretches, pct_ms(per, n - 1, 50), pct_ms(per, n - 1, 99),
           (double)per[n - 2] / 1e6, pct_ms(late, n, 50), pct_ms(late, n, 99),
           (double)late[n - 1] / 1e6);
    free(per);
    free(wake);
    free(late);
    return 0;
}
