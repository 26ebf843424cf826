/* The C interface from C, as a flow solver calls it: a scene given on the command line (one
   cube body), a 8 x 8 x 8 hex mesh of [0, 0.04]^3, the overlap list, the loads of a uniform
   force density, sub-steps, and an error message. Prints "ok solid_volume=... checksum=..."
   and exits 0, or prints what failed and exits 1. */
#include "talus_cfd.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#define N 8
#define FAIL(...) do { char e[512]; talus_cfd_last_error(e, sizeof e); fprintf(stderr, __VA_ARGS__); fprintf(stderr, ": %s\n", e); return 1; } while (0)

static int id(int i, int j, int k) { return i + (N + 1) * (j + (N + 1) * k); }
static int cell(int i, int j, int k) { return i + N * (j + N * k); }

int main(int argc, char **argv) {
    if (argc != 2) { fprintf(stderr, "usage: smoke SCENE.toml\n"); return 1; }
    if (talus_cfd_abi_version() != TALUS_CFD_ABI_VERSION) { fprintf(stderr, "ABI mismatch\n"); return 1; }
    TalusCfd *h = talus_cfd_create(argv[1]);
    if (!h) FAIL("create");
    static double points[3 * (N + 1) * (N + 1) * (N + 1)];
    double step = 0.04 / N;
    for (int k = 0; k <= N; k++)
        for (int j = 0; j <= N; j++)
            for (int i = 0; i <= N; i++) {
                int p = id(i, j, k);
                points[3 * p] = i * step; points[3 * p + 1] = j * step; points[3 * p + 2] = k * step;
            }
    /* internal faces first (owner < neighbour, normal out of the owner), then the boundary */
    static int fp[4 * 3 * (N + 1) * N * N], off[3 * (N + 1) * N * N + 1], own[3 * (N + 1) * N * N], nb[3 * (N - 1) * N * N];
    int nf = 0, ni = 0;
    for (int pass = 0; pass < 2; pass++)
        for (int axis = 0; axis < 3; axis++)
            for (int a = 0; a < N; a++)
                for (int b = 0; b < N; b++)
                    for (int l = 0; l <= N; l++) {
                        int inner = l > 0 && l < N;
                        if (inner != (pass == 0)) continue;
                        int q[4];
                        if (axis == 0) { q[0] = id(l, a, b); q[1] = id(l, a + 1, b); q[2] = id(l, a + 1, b + 1); q[3] = id(l, a, b + 1); }
                        else if (axis == 1) { q[0] = id(a, l, b); q[1] = id(a, l, b + 1); q[2] = id(a + 1, l, b + 1); q[3] = id(a + 1, l, b); }
                        else { q[0] = id(a, b, l); q[1] = id(a + 1, b, l); q[2] = id(a + 1, b + 1, l); q[3] = id(a, b + 1, l); }
                        int lo = l == 0 ? 0 : l - 1;
                        int c_lo = axis == 0 ? cell(lo, a, b) : axis == 1 ? cell(a, lo, b) : cell(a, b, lo);
                        int c_hi = axis == 0 ? cell(l < N ? l : N - 1, a, b) : axis == 1 ? cell(a, l < N ? l : N - 1, b) : cell(a, b, l < N ? l : N - 1);
                        off[nf] = 4 * nf;
                        for (int m = 0; m < 4; m++) fp[4 * nf + m] = l == 0 ? q[3 - m] : q[m];
                        own[nf] = l == 0 ? c_hi : c_lo;
                        if (inner) nb[ni++] = c_hi;
                        nf++;
                    }
    off[nf] = 4 * nf;
    if (talus_cfd_set_mesh(h, (N + 1) * (N + 1) * (N + 1), points, nf, off, fp, own, ni, nb) != TALUS_CFD_OK) FAIL("set_mesh");
    if (talus_cfd_begin_step(h) != TALUS_CFD_OK) FAIL("begin_step");
    int64_t n = talus_cfd_overlap_count(h);
    int32_t *cells = malloc(n * sizeof *cells), *bodies = malloc(n * sizeof *bodies);
    double *lambda = malloc(n * sizeof *lambda), *volume = malloc(n * sizeof *volume), *cen = malloc(3 * n * sizeof *cen);
    if (talus_cfd_overlap_view(h, n, cells, bodies, lambda, volume, cen) != TALUS_CFD_OK) FAIL("overlap_view");
    double solid = 0.0, v_body = 0.0, m_body = 0.0;
    for (int64_t k = 0; k < n; k++) solid += volume[k];
    if (talus_cfd_body_volumes(h, 1, &v_body, &m_body) != TALUS_CFD_OK) FAIL("body_volumes");
    if (fabs(solid / v_body - 1.0) > 1e-12) { fprintf(stderr, "solid %g of %g\n", solid, v_body); return 1; }
    static double f[3 * N * N * N];
    for (int c = 0; c < N * N * N; c++) { f[3 * c] = 0.0; f[3 * c + 1] = 1000.0 * 9.81; f[3 * c + 2] = 0.0; }
    double loads[6];
    if (talus_cfd_partial_loads(h, N * N * N, f, 1, loads) != TALUS_CFD_OK) FAIL("partial_loads");
    if (fabs(loads[1] / (1000.0 * 9.81 * v_body) - 1.0) > 1e-12) { fprintf(stderr, "buoyancy %g\n", loads[1]); return 1; }
    if (talus_cfd_set_loads(h, 1, loads) != TALUS_CFD_OK) FAIL("set_loads");
    if (talus_cfd_advance(h, 1e-3) != TALUS_CFD_OK) FAIL("advance");
    /* an error comes back as a status and a message */
    if (talus_cfd_advance(h, 1.5e-5) != TALUS_CFD_ERROR) { fprintf(stderr, "a bad dt was taken\n"); return 1; }
    char msg[256];
    if (talus_cfd_last_error(msg, sizeof msg) == 0) { fprintf(stderr, "no message\n"); return 1; }
    printf("ok solid_volume=%.15g overlaps=%lld checksum=%llu\n", solid, (long long)n, (unsigned long long)talus_cfd_checksum(h));
    free(cells); free(bodies); free(lambda); free(volume); free(cen);
    talus_cfd_destroy(h);
    return 0;
}
