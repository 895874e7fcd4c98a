/* orient_fuse: the orient EKF from C.
 *
 * Reads a BROAD-format CSV log on standard input (a header with t_s, gyr_x..z in rad/s,
 * acc_x..z in m/s², optionally mag_x..z in µT; other columns are ignored, an empty magnetometer
 * field means no magnetometer sample) and writes one row per sample on standard output:
 *
 *     t_s,qw,qx,qy,qz
 *
 * the sensor-to-earth quaternion (Hamilton, w first) of the default EKF in double precision,
 * as `orient fuse` computes it. Usage: orient_fuse [--frame ned|enu|nwu] < log.csv
 *
 * Built and run by crates/orient-ffi/tests/c_example.rs against include/orient.h and the static
 * library. Exit status 0 on success, 1 on bad input, 2 on bad usage.
 */
#include "orient.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { T_S, GYR_X, GYR_Y, GYR_Z, ACC_X, ACC_Y, ACC_Z, MAG_X, MAG_Y, MAG_Z, N_COLS };
static const char *const COLUMN[N_COLS] = {"t_s",   "gyr_x", "gyr_y", "gyr_z", "acc_x",
                                           "acc_y", "acc_z", "mag_x", "mag_y", "mag_z"};

/* Splits `line` at commas in place (the line end removed); returns the number of fields. */
static size_t split(char *line, char **field, size_t max) {
    size_t n = 0;
    line[strcspn(line, "\r\n")] = '\0';
    for (char *p = line;;) {
        if (n < max) field[n] = p;
        n++;
        char *c = strchr(p, ',');
        if (c == NULL) break;
        *c = '\0';
        p = c + 1;
    }
    return n;
}

/* Parses a whole field as a number; an empty field (or "nan") is NaN, *ok = 0 on junk. */
static double number(const char *s, int *ok) {
    char *end;
    if (*s == '\0') return NAN;
    double v = strtod(s, &end);
    if (end == s || *end != '\0') *ok = 0;
    return v;
}

int main(int argc, char **argv) {
    uint32_t frame = ORIENT_FRAME_NED;
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--frame") == 0 && i + 1 < argc) {
            const char *f = argv[++i];
            if (strcmp(f, "ned") == 0) frame = ORIENT_FRAME_NED;
            else if (strcmp(f, "enu") == 0) frame = ORIENT_FRAME_ENU;
            else if (strcmp(f, "nwu") == 0) frame = ORIENT_FRAME_NWU;
            else {
                fprintf(stderr, "orient_fuse: unknown frame `%s` (ned, enu, nwu)\n", f);
                return 2;
            }
        } else {
            fprintf(stderr, "usage: orient_fuse [--frame ned|enu|nwu] < log.csv\n");
            return 2;
        }
    }

    OrientEkfSettings settings;
    if (orient_ekf_settings_default(frame, &settings) != ORIENT_STATUS_OK) return 2;
    /* Caller-provided memory: the library allocates nothing. */
    size_t size = orient_ekf_f64_size(), align = orient_ekf_f64_align();
    void *ekf = aligned_alloc(align, (size + align - 1) / align * align);
    if (ekf == NULL) {
        fprintf(stderr, "orient_fuse: out of memory\n");
        return 1;
    }
    OrientStatus st = orient_ekf_f64_init(ekf, size, &settings);
    if (st != ORIENT_STATUS_OK) {
        fprintf(stderr, "orient_fuse: orient_ekf_f64_init failed (%d)\n", (int)st);
        return 1;
    }

    char *line = NULL;
    size_t cap = 0;
    char *field[64];
    int col[N_COLS];
    if (getline(&line, &cap, stdin) < 0) {
        fprintf(stderr, "orient_fuse: empty input (no header)\n");
        return 1;
    }
    size_t nh = split(line, field, 64);
    if (nh > 64) nh = 64;
    for (int c = 0; c < N_COLS; c++) {
        col[c] = -1;
        for (size_t k = 0; k < nh; k++)
            if (strcmp(field[k], COLUMN[c]) == 0) col[c] = (int)k;
        if (col[c] < 0 && c < MAG_X) {
            fprintf(stderr, "orient_fuse: the header has no column `%s`\n", COLUMN[c]);
            return 1;
        }
    }

    printf("t_s,qw,qx,qy,qz\n");
    unsigned long lineno = 1;
    while (getline(&line, &cap, stdin) >= 0) {
        lineno++;
        size_t n = split(line, field, 64);
        if (n != nh) {
            fprintf(stderr, "orient_fuse: line %lu: %zu fields, the header has %zu\n", lineno, n, nh);
            return 1;
        }
        double v[N_COLS];
        int ok = 1;
        for (int c = 0; c < N_COLS; c++) v[c] = col[c] < 0 ? NAN : number(field[col[c]], &ok);
        for (int c = 0; c < MAG_X; c++) ok = ok && !isnan(v[c]);
        if (!ok) {
            fprintf(stderr, "orient_fuse: line %lu: a field is not a number\n", lineno);
            return 1;
        }
        OrientSampleF64 s = {
            .t_s = v[T_S],
            .gyr_rad_s = {v[GYR_X], v[GYR_Y], v[GYR_Z]},
            .acc_m_s2 = {v[ACC_X], v[ACC_Y], v[ACC_Z]},
            .mag_ut = {v[MAG_X], v[MAG_Y], v[MAG_Z]},
            .temp_c = NAN,
        };
        OrientEstimateF64 e;
        st = orient_ekf_f64_update(ekf, &s, &e);
        if (st != ORIENT_STATUS_OK) {
            fprintf(stderr, "orient_fuse: line %lu: update failed (%d)\n", lineno, (int)st);
            return 1;
        }
        printf("%.17g,%.17g,%.17g,%.17g,%.17g\n", s.t_s, e.q_wxyz[0], e.q_wxyz[1], e.q_wxyz[2],
               e.q_wxyz[3]);
    }
    free(line);
    free(ekf);
    return fflush(stdout) == 0 ? 0 : 1;
}
