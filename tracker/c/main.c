/* Runs a recorded closed-loop case through rti_step and prints the step times.
 *
 *     ./run_case case.csv [-v]
 *
 * case.csv: a header line, then one row per control step: the phase index (0 forward,
 * 1 straighten, 2 reverse), the RTI_NP parameters of the step (rti_step.h), and the input
 * (v, steer rate) the Python tracker applied at that step. Prints each step with -v, then
 * the median, p99 and maximum step time and the largest difference from the recorded inputs.
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "rti_step.h"

static int compare(const void* a, const void* b) {
    double x = *(const double*)a, y = *(const double*)b;
    return (x > y) - (x < y);
}

static int read_row(FILE* f, int* phase, double* p, double* u_ref) {
    double value;
    if (fscanf(f, " %d", phase) != 1) return 0;
    for (int i = 0; i < RTI_NP + 2; ++i) {
        if (fscanf(f, " ,%lf", &value) != 1) return -1;
        if (i < RTI_NP) p[i] = value; else u_ref[i - RTI_NP] = value;
    }
    return 1;
}

int main(int argc, char** argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: %s CASE.csv [-v]\n", argv[0]);
        return 2;
    }
    int verbose = argc > 2 && strcmp(argv[2], "-v") == 0;
    FILE* f = fopen(argv[1], "r");
    if (!f) { perror(argv[1]); return 2; }
    int c;
    while ((c = fgetc(f)) != '\n' && c != EOF) {}  /* the header */
    static rti_memory mem;
    rti_reset(&mem);
    double p[RTI_NP], u_ref[2], u[2];
    size_t cap = 1024, n = 0;
    double* times = malloc(cap * sizeof *times);
    double max_du = 0.0, max_rel = 0.0;
    int phase, failed = 0, status;
    while ((status = read_row(f, &phase, p, u_ref)) == 1) {
        if (phase < 0 || phase > 2) { fprintf(stderr, "row %zu: bad phase %d\n", n + 1, phase); return 2; }
        int iterations;
        struct timespec t0, t1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        int flag = rti_step(&mem, p, phase, u, &iterations);
        clock_gettime(CLOCK_MONOTONIC, &t1);
        double us = (t1.tv_sec - t0.tv_sec) * 1e6 + (t1.tv_nsec - t0.tv_nsec) * 1e-3;
        if (n == cap) times = realloc(times, (cap *= 2) * sizeof *times);
        times[n++] = us;
        failed += flag != 0;
        for (int i = 0; i < 2; ++i) {
            double du = fabs(u[i] - u_ref[i]);
            max_du = fmax(max_du, du);
            if (fabs(u_ref[i]) > 1e-9) max_rel = fmax(max_rel, du / fabs(u_ref[i]));
        }
        if (verbose)
            printf("step %zu phase %d flag %d iterations %d time_us %.2f v %.17g steer_rate %.17g\n",
                   n, phase, flag, iterations, us, u[0], u[1]);
    }
    fclose(f);
    if (status < 0) { fprintf(stderr, "%s: row %zu: expected %d values\n", argv[1], n + 1, RTI_NP + 3); return 2; }
    if (n == 0) { fprintf(stderr, "%s: no rows\n", argv[1]); return 2; }
    qsort(times, n, sizeof *times, compare);
    size_t i99 = (size_t)ceil(0.99 * (double)n) - 1;
    printf("steps %zu failed %d median_us %.2f p99_us %.2f max_us %.2f max_abs_du %.3g max_rel_du %.3g\n",
           n, failed, times[n / 2], times[i99], times[n - 1], max_du, max_rel);
    free(times);
    return 0;
}
