// Drives VQF's C++ (the sources bundled in the `vqf` package from PyPI, compiled by
// vqf_cpp_cost.sh) over a BROAD-format CSV, so that callgrind can count its instructions per
// sample next to orient's `update_cost` example. Measurement only; not part of any build.
//
// OUTPUTS (compile-time) chooses what is read after each update:
//   0  VQF::update alone
//   1  + getQuat9D (the attitude)
//   2  + getBiasEstimate (bias and its σ), getQuat6D, getDelta, getRestDetected,
//        getMagDistDetected: what VQF.updateBatch reads, and about what orient's Estimate holds
//   3  offlineVQF over the whole log (every output), against orient's smoother
#include "offline_vqf.hpp"
#include "vqf.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#ifndef OUTPUTS
#define OUTPUTS 0
#endif

static std::vector<double> rows;  // t, gyr xyz, acc xyz, mag xyz per row
static size_t n_rows = 0;
static vqf_real_t sink[8];

// The measured region (callgrind --toggle-collect=run_vqf).
extern "C" __attribute__((noinline)) void run_vqf(double ts) {
#if OUTPUTS == 3
    std::vector<vqf_real_t> g(3 * n_rows), a(3 * n_rows), m(3 * n_rows), q6(4 * n_rows),
        q9(4 * n_rows), delta(n_rows), bias(3 * n_rows), sigma(n_rows);
    std::vector<char> rest(n_rows), dist(n_rows);
    for (size_t i = 0; i < n_rows; i++) {
        for (int k = 0; k < 3; k++) {
            g[3 * i + k] = rows[i * 10 + 1 + k];
            a[3 * i + k] = rows[i * 10 + 4 + k];
            m[3 * i + k] = rows[i * 10 + 7 + k];
        }
    }
    // bool arrays: std::vector<bool> has no data(); char has the same size as bool here.
    static_assert(sizeof(bool) == sizeof(char), "bool is one byte");
    offlineVQF(g.data(), a.data(), m.data(), n_rows, ts, VQFParams(), q6.data(), q9.data(),
               delta.data(), bias.data(), sigma.data(), reinterpret_cast<bool*>(rest.data()),
               reinterpret_cast<bool*>(dist.data()));
    const vqf_real_t* q = &q9[4 * (n_rows - 1)];
    std::printf("final quat9D %.9f %.9f %.9f %.9f\n", q[0], q[1], q[2], q[3]);
#else
    VQF v(ts);
    for (size_t i = 0; i < n_rows; i++) {
        const double* r = &rows[i * 10];
        vqf_real_t g[3] = {r[1], r[2], r[3]};
        vqf_real_t a[3] = {r[4], r[5], r[6]};
        vqf_real_t m[3] = {r[7], r[8], r[9]};
        v.update(g, a, m);
#if OUTPUTS >= 1
        v.getQuat9D(sink);
#endif
#if OUTPUTS >= 2
        vqf_real_t b[3];
        sink[0] += v.getBiasEstimate(b) + b[0];
        v.getQuat6D(sink + 4);
        sink[1] += v.getDelta() + v.getRestDetected() + v.getMagDistDetected();
#endif
    }
    vqf_real_t q[4];
    v.getQuat9D(q);
    std::printf("final quat9D %.9f %.9f %.9f %.9f (sink %g)\n", q[0], q[1], q[2], q[3], sink[0]);
#endif
}

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: %s TRIAL.csv (BROAD columns: t_s, gyr, acc, mag, ...)\n", argv[0]);
        return 2;
    }
    FILE* f = std::fopen(argv[1], "r");
    if (!f) {
        std::perror(argv[1]);
        return 1;
    }
    char line[4096];
    if (!std::fgets(line, sizeof line, f)) {
        std::fprintf(stderr, "%s: empty file\n", argv[1]);
        return 1;
    }
    double last[10] = {0};
    while (std::fgets(line, sizeof line, f)) {
        double v[10];
        char* p = line;
        for (int k = 0; k < 10; k++) {
            v[k] = std::strtod(p, &p);
            if (*p == ',') p++;
            // A missing field (NaN) holds the previous row's value, as sample-and-hold
            // magnetometers do.
            if (std::isnan(v[k])) v[k] = last[k];
        }
        std::memcpy(last, v, sizeof v);
        rows.insert(rows.end(), v, v + 10);
        n_rows++;
    }
    if (n_rows < 2) {
        std::fprintf(stderr, "%s: fewer than two rows\n", argv[1]);
        return 1;
    }
    const double ts = (rows[(n_rows - 1) * 10] - rows[0]) / double(n_rows - 1);
    // Wall time of the measured region, for a rough comparison (instructions are the stable
    // figure on a shared machine).
    const auto t0 = std::chrono::steady_clock::now();
    run_vqf(ts);
    const double ns = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t0).count();
    std::fprintf(stderr, "%zu rows, Ts %.6f s, %.0f ns/sample\n", n_rows, ts, ns / double(n_rows));
    return 0;
}
