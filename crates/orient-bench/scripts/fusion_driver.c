// Drives x-io Fusion's AHRS (the C sources in the `imufusion` sdist from PyPI, compiled by
// peers_cost.sh) over a BROAD-format CSV, so that callgrind and the wall clock measure it
// next to VQF's C++ driver and orient's `update_cost` example. Measurement only; not part of
// any build.
//
// The settings are those of compare_peers.py (ENU, gain 0.1, no gyroscope range, no
// acceleration or magnetic rejection, the log's sample rate). After each update the driver
// reads what Fusion gives: the quaternion, the linear and the earth acceleration and the
// flags (Fusion has no covariance and, without its separate FusionBias, no gyro bias).
// Units: Fusion takes degrees per second and g; the conversion is done before the measured
// region.
#include "Fusion.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef struct {
    FusionVector g, a, m;
} Row;

static Row *rows = NULL;
static size_t n_rows = 0;
static float sink[8];

// The measured region (callgrind --toggle-collect=run_fusion).
__attribute__((noinline)) void run_fusion(float rate_hz) {
    FusionAhrs ahrs;
    FusionAhrsInitialise(&ahrs);
    const FusionAhrsSettings settings = {
        .sampleRate = rate_hz,
        .convention = FusionConventionEnu,
        .gain = 0.1f,
        .gyroscopeRange = 0.0f,
        .accelerationRejection = 0.0f,
        .magneticRejection = 0.0f,
        .rejectionTimeout = 0.0f,
    };
    FusionAhrsSetSettings(&ahrs, &settings);
    for (size_t i = 0; i < n_rows; i++) {
        FusionAhrsUpdate(&ahrs, rows[i].g, rows[i].a, rows[i].m);
        const FusionQuaternion q = FusionAhrsGetQuaternion(&ahrs);
        const FusionVector lin = FusionAhrsGetLinearAcceleration(&ahrs);
        const FusionVector earth = FusionAhrsGetEarthAcceleration(&ahrs);
        const FusionAhrsFlags f = FusionAhrsGetFlags(&ahrs);
        sink[0] += q.element.w + lin.axis.x + earth.axis.z;
        sink[1] += (float)(f.startup + f.overrangeRecovery + f.accelerationRecovery + f.magneticRecovery);
    }
    const FusionQuaternion q = FusionAhrsGetQuaternion(&ahrs);
    printf("final quat %.9f %.9f %.9f %.9f (sink %g)\n", q.element.w, q.element.x, q.element.y,
           q.element.z, sink[0]);
}

int main(int argc, char **argv) {
    if (argc != 2) {
        fprintf(stderr, "usage: %s TRIAL.csv (BROAD columns: t_s, gyr, acc, mag, ...)\n", argv[0]);
        return 2;
    }
    FILE *f = fopen(argv[1], "r");
    if (!f) {
        perror(argv[1]);
        return 1;
    }
    char line[4096];
    if (!fgets(line, sizeof line, f)) {
        fprintf(stderr, "%s: empty file\n", argv[1]);
        return 1;
    }
    size_t cap = 0;
    double last[10] = {0}, t0 = 0.0, t1 = 0.0;
    const double deg = 180.0 / M_PI, g = 9.80665;
    while (fgets(line, sizeof line, f)) {
        double v[10];
        char *p = line;
        for (int k = 0; k < 10; k++) {
            v[k] = strtod(p, &p);
            if (*p == ',') p++;
            // A missing field (NaN) holds the previous row's value, as sample-and-hold
            // magnetometers do.
            if (isnan(v[k])) v[k] = last[k];
        }
        memcpy(last, v, sizeof v);
        if (n_rows == cap) {
            cap = cap ? 2 * cap : 4096;
            rows = realloc(rows, cap * sizeof *rows);
            if (!rows) {
                fprintf(stderr, "out of memory\n");
                return 1;
            }
        }
        Row *r = &rows[n_rows];
        for (int k = 0; k < 3; k++) {
            r->g.array[k] = (float)(v[1 + k] * deg);
            r->a.array[k] = (float)(v[4 + k] / g);
            r->m.array[k] = (float)v[7 + k];
        }
        if (n_rows == 0) t0 = v[0];
        t1 = v[0];
        n_rows++;
    }
    if (n_rows < 2) {
        fprintf(stderr, "%s: fewer than two rows\n", argv[1]);
        return 1;
    }
    const double ts = (t1 - t0) / (double)(n_rows - 1);
    struct timespec a, b;
    clock_gettime(CLOCK_MONOTONIC, &a);
    run_fusion((float)(1.0 / ts));
    clock_gettime(CLOCK_MONOTONIC, &b);
    const double ns = (b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec);
    fprintf(stderr, "%zu rows, Ts %.6f s, %.0f ns/sample\n", n_rows, ts, ns / (double)n_rows);
    return 0;
}
