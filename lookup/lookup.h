/* lookup.h: C ABI of the wheel-rail contact table runtime (numba cfuncs).
 * Generated from lookup/cabi.py (C_HEADER; `python -m lookup.cabi` rewrites this
 * file); tests/test_cabi.py checks that the two agree. Do not edit by hand.
 *
 * The functions are not linked: a host embedding Python takes their addresses from
 * lookup.cabi.addresses() and the table from Table.kernel_args().ctypes.data (a
 * read-only float64 block; keep the Python table and lookup.cabi alive while C uses
 * them). SI throughout (m, rad, N, 1/m). Frames, signs and the right-wheel mirror:
 * lookup/points.py and docs/CONVENTIONS.md. The functions are thread-safe, need no GIL
 * and do not validate input (finite pose and creepages, a_over_b > 0, mu >= 0, a total
 * load >= 0). words: the length of the block pk in doubles (Table.kernel_args().size):
 * every function checks the block against it first (counts, offsets, extents) and reads
 * nothing beyond it. Return: 0 in range, 1 outside (clamped), or LOOKUP_ERR_LAYOUT
 * (outputs untouched) when pk is not a sound packed table of this layout (truncated,
 * crafted or foreign). Booleans are unsigned char
 * 0/1; integer flags are 0 = false, nonzero = true. Arrays are C order.
 */
#ifndef LOOKUP_H
#define LOOKUP_H

/* packed table (lookup.layout): header words, read with (long)pk[LOOKUP_H_...] */
#define LOOKUP_PACK_VERSION 14
#define LOOKUP_HEADER 56
#define LOOKUP_H_VERSION 0
#define LOOKUP_H_NSLOT 4
#define LOOKUP_H_NFIELD 5
#define LOOKUP_H_LENGTH 30
#define LOOKUP_ERR_LAYOUT (-1)

/* columns: NFIELD pose fields (lookup.format.POSE_FIELD_NAMES), NFORCE per-contact
 * outputs (lookup.layout.FORCE_FIELDS), NRESULTANT per-pose outputs
 * (lookup.layout.RESULTANT_FIELDS) */
#define LOOKUP_NFIELD 20
#define LOOKUP_NFORCE 12
#define LOOKUP_NRESULTANT 5
#define LOOKUP_FORCES_NFIELD 8  /* pose fields lookup_forces reads */
#define LOOKUP_FIELD_GAP 0
#define LOOKUP_FIELD_GAMMA 1
#define LOOKUP_FIELD_Y_CONTACT 2
#define LOOKUP_FIELD_Z_CONTACT 3
#define LOOKUP_FIELD_X_CONTACT 4
#define LOOKUP_FIELD_A1 5
#define LOOKUP_FIELD_B1 6
#define LOOKUP_FIELD_K_HERTZ 7
#define LOOKUP_FIELD_C11 8
#define LOOKUP_FIELD_C22 9
#define LOOKUP_FIELD_C23 10
#define LOOKUP_FIELD_Y_WHEEL 11
#define LOOKUP_FIELD_Y_RAIL 12
#define LOOKUP_FIELD_R 13
#define LOOKUP_FIELD_A 14
#define LOOKUP_FIELD_B 15
#define LOOKUP_FIELD_R_WHEEL 16
#define LOOKUP_FIELD_R_RAIL 17
#define LOOKUP_FIELD_A_OVER_B 18
#define LOOKUP_FIELD_MARGIN 19
#define LOOKUP_FORCE_FX 0
#define LOOKUP_FORCE_FY 1
#define LOOKUP_FORCE_MZ 2
#define LOOKUP_FORCE_N 3
#define LOOKUP_FORCE_A 4
#define LOOKUP_FORCE_B 5
#define LOOKUP_FORCE_P0 6
#define LOOKUP_FORCE_GAMMA 7
#define LOOKUP_FORCE_PENETRATION 8
#define LOOKUP_FORCE_X_CONTACT 9
#define LOOKUP_FORCE_Y_CONTACT 10
#define LOOKUP_FORCE_Z_CONTACT 11
#define LOOKUP_RES_FX_TRACK 0
#define LOOKUP_RES_FY_TRACK 1
#define LOOKUP_RES_FZ_TRACK 2
#define LOOKUP_RES_N_TOTAL 3
#define LOOKUP_RES_APPROACH 4

/* number of contact slots of a packed table of `words` doubles (the length of the
 * per-slot arrays), or -1 if it is too short or not this layout */
static inline long lookup_slot_count(const double *pk, long long words)
{
    if (words < LOOKUP_HEADER || pk[LOOKUP_H_VERSION] != LOOKUP_PACK_VERSION ||
        !(pk[LOOKUP_H_NSLOT] >= 1 && pk[LOOKUP_H_NSLOT] <= 52))
        return -1;
    return (long)pk[LOOKUP_H_NSLOT];
}

/* Normalised FASTSIM forces from the creep table (lookup.points.creep_point).
 * a_over_b ellipse ratio (-); ux, uy, uphi reduced creepages (-, unbounded,
 * lookup/similarity.py). out3 = (fx, fy, mz): fx = Fx/(mu N), fy = Fy/(mu N),
 * mz = Mz/(mu N sqrt(ab)). Returns 1 when ln(a/b) left the table's range (clamped). */
typedef int (*lookup_creep_fn)(const double *pk, long long words, double a_over_b,
                               double ux, double uy, double uphi, double *out3);

/* Per-slot pose fields at one pose (lookup.points.geometry_point). ty (m), roll, yaw
 * (rad): wheelset pose; right != 0: the right wheel (table read at -ty, -roll, -yaw,
 * y_contact returned in the track frame). out [nslot][LOOKUP_NFIELD] (NaN in invalid
 * slots), valid [nslot]. nan_outside != 0: a pose outside the table gives no valid slot.
 * Returns 1 when the pose left the table (clamped). */
typedef int (*lookup_geometry_fn)(const double *pk, long long words, double ty,
                                  double roll, double yaw, int right, int nan_outside,
                                  double *out, unsigned char *valid);

/* Contact forces of one wheel at one pose (lookup.points.forces_point). xi, eta (-),
 * phi (1/m), mu (-): [nslot] each, per contact in its contact frame. load: total normal
 * load (N, multi-Hertzian sharing) or, with load_is_approach != 0, the common approach
 * (m). geo [nslot][LOOKUP_NFIELD]: work (the first LOOKUP_FORCES_NFIELD columns of the
 * valid slots' rows return the pose's fields, and only those are written; c11, c22,
 * c23 come from the table's kalker/ group at the contact's a/b). Outputs: valid [nslot];
 * out [nslot][LOOKUP_NFORCE] (rail on wheel, contact frame; NaN in invalid slots, zeros
 * in a valid slot not in contact); res [LOOKUP_NRESULTANT] (track-frame resultant,
 * N_total, approach; NaN if no slot is valid); creep_outside [nslot]: a loaded contact's
 * a/b clamped to the creep table (unlike Table.forces(outside='nan'), its Fx, Fy, Mz
 * are not set to NaN). Returns 1 when the pose left the table (clamped). */
typedef int (*lookup_forces_fn)(const double *pk, long long words, double ty,
                                double roll, double yaw,
                                const double *xi, const double *eta, const double *phi,
                                const double *mu, double load, int load_is_approach,
                                int right, int nan_outside, double *geo,
                                unsigned char *valid, double *out, double *res,
                                unsigned char *creep_outside);

#endif /* LOOKUP_H */
