/* A C host's loops over the lookup kernels, called through the function pointers of lookup.h.
 *
 * The host gets the pointers, the table and its length from Python (README "From C"):
 *     lookup.cabi.addresses()["lookup_forces"], table.kernel_args().ctypes.data,
 *     table.kernel_args().size
 * and needs nothing else: the slot count is in the packed table's header. Build as a shared
 * library (tests/test_cabi.py does, and calls it through ctypes):
 *     cc -O2 -shared -fPIC -I. examples/c_host/loop.c -o libloop.so
 * Each run_* returns the number of queries flagged outside the table, or the first negative
 * error code of the kernel (LOOKUP_ERR_LAYOUT: not a sound table of `words` doubles), or -2 if
 * a work array cannot be allocated.
 */
#include <stdlib.h>

#include "lookup/lookup.h"

/* n creep queries: out [n][3] = (fx, fy, mz), outside [n]. */
long run_creep(lookup_creep_fn f, const double *pk, long long words, long n, const double *ab, const double *ux,
               const double *uy, const double *uphi, double *out, unsigned char *outside)
{
    long flagged = 0;
    for (long k = 0; k < n; k++) {
        int rc = f(pk, words, ab[k], ux[k], uy[k], uphi[k], out + 3 * k);
        if (rc < 0)
            return rc;
        outside[k] = (unsigned char)rc;
        flagged += rc;
    }
    return flagged;
}

/* n poses of one wheel: out [n][nslot][LOOKUP_NFIELD], valid [n][nslot], outside [n]. */
long run_geometry(lookup_geometry_fn f, const double *pk, long long words, long n, const double *ty,
                  const double *roll, const double *yaw, int right, int nan_outside,
                  double *out, unsigned char *valid, unsigned char *outside)
{
    long nslot = lookup_slot_count(pk, words);
    long flagged = 0;
    if (nslot < 0)
        return LOOKUP_ERR_LAYOUT;
    for (long k = 0; k < n; k++) {
        int rc = f(pk, words, ty[k], roll[k], yaw[k], right, nan_outside,
                   out + k * nslot * LOOKUP_NFIELD, valid + k * nslot);
        if (rc < 0)
            return rc;
        outside[k] = (unsigned char)rc;
        flagged += rc;
    }
    return flagged;
}

/* n poses of one wheel with per-contact creepages and friction xi, eta, phi, mu [n][nslot] and
 * a load [n] (N, or the approach in m if load_is_approach): out [n][nslot][LOOKUP_NFORCE],
 * res [n][LOOKUP_NRESULTANT], valid and creep_outside [n][nslot], outside [n]. */
long run_forces(lookup_forces_fn f, const double *pk, long long words, long n, const double *ty,
                const double *roll, const double *yaw, const double *xi, const double *eta,
                const double *phi, const double *mu, const double *load, int load_is_approach,
                int right, int nan_outside, double *out, double *res, unsigned char *valid,
                unsigned char *creep_outside, unsigned char *outside)
{
    long nslot = lookup_slot_count(pk, words);
    if (nslot < 0)
        return LOOKUP_ERR_LAYOUT;
    double *geo = malloc(sizeof(double) * (size_t)(nslot > 0 ? nslot : 1) * LOOKUP_NFIELD);
    long flagged = 0;
    if (geo == NULL)
        return -2;
    for (long k = 0; k < n; k++) {
        long c = k * nslot;
        int rc = f(pk, words, ty[k], roll[k], yaw[k], xi + c, eta + c, phi + c, mu + c, load[k],
                   load_is_approach, right, nan_outside, geo, valid + c,
                   out + c * LOOKUP_NFORCE, res + k * LOOKUP_NRESULTANT, creep_outside + c);
        if (rc < 0) {
            flagged = rc;
            break;
        }
        outside[k] = (unsigned char)rc;
        flagged += rc;
    }
    free(geo);
    return flagged;
}
