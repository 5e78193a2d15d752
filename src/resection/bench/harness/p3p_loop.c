/* The C export's timing loop for the benchmark (resection.bench.native.solve_c).

   Usage: p3p_loop IN OUT REPS [batch]. IN holds a long n, then n records of 16 doubles (image
   3x2, object 3x3, camera constant). resection_p3p is called on every record (with "batch":
   resection_p3p_batch once on all of them, split into its arrays before the clock starts),
   REPS passes; OUT
   receives the best pass in seconds (double), the solution counts (n ints), the rotations
   (n x 4 x 3 x 3 doubles) and the centres (n x 4 x 3 doubles). Exit status 1 on unreadable
   input or no memory. Compiled with the flags of resection.bench.native.BUILD_FLAGS. */
#define _POSIX_C_SOURCE 199309L /* clock_gettime in ISO C mode */
#include "resection_p3p.h"
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* The records as the batch's arrays; 0 without memory. */
static int split(long n, const double *buf, double **im, double **ob, double **z)
{
    long i;
    int k;
    *im = malloc(sizeof(double) * 6 * n);
    *ob = malloc(sizeof(double) * 9 * n);
    *z = malloc(sizeof(double) * n);
    if (!*im || !*ob || !*z) return 0;
    for (i = 0; i < n; ++i) {
        for (k = 0; k < 6; ++k) (*im)[6 * i + k] = buf[16 * i + k];
        for (k = 0; k < 9; ++k) (*ob)[9 * i + k] = buf[16 * i + 6 + k];
        (*z)[i] = buf[16 * i + 15];
    }
    return 1;
}

int main(int argc, char **argv)
{
    FILE *f;
    long n, i, r, reps;
    double *buf, *rot, *cen, *im = NULL, *ob = NULL, *z = NULL, best = 1e300;
    int *cnt, batch = argc == 5 && strcmp(argv[4], "batch") == 0;
    if (argc != 4 && !batch) return 1;
    f = fopen(argv[1], "rb");
    reps = atol(argv[3]);
    if (!f || fread(&n, sizeof n, 1, f) != 1) return 1;
    buf = malloc(sizeof(double) * 16 * n);
    rot = malloc(sizeof(double) * 36 * n);
    cen = malloc(sizeof(double) * 12 * n);
    cnt = malloc(sizeof(int) * n);
    if (!buf || !rot || !cen || !cnt) return 1;
    if (fread(buf, sizeof(double), 16 * n, f) != (size_t)(16 * n)) return 1;
    fclose(f);
    if (batch && !split(n, buf, &im, &ob, &z)) return 1;
    for (r = 0; r < reps; ++r) {
        struct timespec t0, t1;
        double dt;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        if (batch)
            resection_p3p_batch(n, (const double(*)[3][2])im, (const double(*)[3][3])ob, z,
                                (double(*)[4][3][3])rot, (double(*)[4][3])cen, cnt);
        for (i = 0; i < n && !batch; ++i) {
            const double *p = buf + 16 * i;
            cnt[i] = resection_p3p((const double(*)[2])p, (const double(*)[3])(p + 6), p[15],
                                   (double(*)[3][3])(rot + 36 * i), (double(*)[3])(cen + 12 * i));
        }
        clock_gettime(CLOCK_MONOTONIC, &t1);
        dt = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
        if (dt < best) best = dt;
    }
    f = fopen(argv[2], "wb");
    if (!f) return 1;
    fwrite(&best, sizeof best, 1, f);
    fwrite(cnt, sizeof(int), n, f);
    fwrite(rot, sizeof(double), 36 * n, f);
    fwrite(cen, sizeof(double), 12 * n, f);
    fclose(f);
    return 0;
}
