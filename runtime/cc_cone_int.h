/*
 * cc_cone_int.h - declarations shared by the cone library's files (private:
 * not for callers; the API is cc_cone.h).
 *
 *   cc_cone.c          the s'' interval of a cone: the sink of the rows, the
 *                      facets from the signs, the generators a direction
 *                      selects, the modes (consistent mode at rest) and the
 *                      bounds (cc_cone_select, cc_cone_interval, cc_cone_bounds)
 *   cc_cone_facets.c   the facet enumeration (cc_cone_facets)
 *   cc_cone_rows.c     G_c: the Gram matrix, the object-space terms, the check
 *                      of a scene's kinematics, F_A in contact space
 *   cc_cone_margins.c  the checks of a scene's numbers, the friction margins
 *                      and the least normal force of a sliding contact
 *
 * runtime/cc_cone_f32.c builds the four in one float translation unit.
 */
#ifndef CC_CONE_INT_H
#define CC_CONE_INT_H

#include "cc_cone.h"

#include <math.h>

#ifdef CC_CONE_SINGLE
/* The float build's file-scope names differ from the double build's, so that
 * whole-program analysers (cppcheck) tell the two apart. */
#define dot3 dot3_f32
#define cross3 cross3_f32
#define norm3 norm3_f32
#define scale3 scale3_f32
#define bound_row bound_row_f32
#define store store_f32
#define ccc_emit ccc_emit_f32
#define list list_f32
#define sides sides_f32
#define unit_row unit_row_f32
#define low_rank low_rank_f32
#define ccc_facets ccc_facets_f32
#define slid_interval slid_interval_f32
#define interval_end interval_end_f32
#define bounds_with bounds_with_f32
#define cone_interval cone_interval_f32
#define at_rest at_rest_f32
#define in_range in_range_f32
#define in_range_scaled in_range_scaled_f32
#define singular singular_f32
#define null_rows null_rows_f32
#define sink sink_f32
#define rowbuf rowbuf_f32
#define chirotope chirotope_f32
#define gens_lengths gens_lengths_f32
#define select_out select_out_f32
#define pair_row pair_row_f32
#define signed_facets signed_facets_f32
#define signed_pair signed_pair_f32
#define pair_bits pair_bits_f32
#define gens gens_f32
#define sink_init sink_init_f32
#define L(x) (x##f)
#define SQRT sqrtf
#define SIN CC_SINF
#define COS CC_COSF
#define FABS fabsf
#define ISFINITE(x) (isfinite(x) != 0)
/* Tolerances, relative to the scale of the quantities compared. */
#define TOL_CLASSIFY 1e-6f   /* a generator on a facet plane */
#define TOL_PARALLEL 1e-5f   /* two generators parallel */
#define TOL_ZERO 1e-6f       /* the coefficient of s_ddot is zero */
#define TOL_FEAS 1e-5f       /* constraint slack */
#define TOL_SING CC_CONE_TOL_SING /* det(G_c G_c^T) / prod(diag) (1e-6f) */
#define TOL_PATH CC_CONE_TOL_PATH /* Theorem 2 residual, and rho (1e-3f) */
#define TOL_PATH_ABS 1e-12f  /* Theorem 2 residual^2 that counts as zero */
#define TOL_NULL 1e-10f      /* squared norm of a null-space column that counts as zero */
#define TOL_SIGNS 1e-4f      /* a triple product's margin for the signs (100 TOL_CLASSIFY, 10 TOL_PARALLEL) */
#define SIGNS_LEN_MIN 1e-5f  /* generator lengths for the signs: TOL_SIGNS l^2 >> sqrt(FLT_MIN / FLT_EPSILON) */
#define SIGNS_LEN_MAX 1e9f   /* ... and l^4 < FLT_MAX (no |g_i x g_j|^2 underflows or overflows) */
#else
#define L(x) (x)
#define SQRT sqrt
#define SIN sin
#define COS cos
#define FABS fabs
#define ISFINITE(x) (isfinite(x) != 0)
#define TOL_CLASSIFY 1e-12
#define TOL_PARALLEL 1e-10
#define TOL_ZERO 1e-13
#define TOL_FEAS 1e-10
#define TOL_SING CC_CONE_TOL_SING /* 1e-12 */
#define TOL_PATH CC_CONE_TOL_PATH /* 1e-7 */
#define TOL_PATH_ABS 1e-24
#define TOL_NULL 1e-20
#define TOL_SIGNS 1e-9       /* a triple product's margin for the signs (1000 TOL_CLASSIFY, 10 TOL_PARALLEL) */
#define SIGNS_LEN_MIN 1e-60  /* as the float's: TOL_SIGNS l^2 >> sqrt(DBL_MIN / DBL_EPSILON) = 1e-146 */
#define SIGNS_LEN_MAX 1e70   /* l^4 < DBL_MAX */
#endif

/* inlined where called (each caller of the bounds gets its own copy, with direct calls) */
#if defined(__GNUC__)
#define CC_CONE_INLINE inline __attribute__((always_inline))
#define CC_CONE_NOINLINE __attribute__((noinline))
#else
#define CC_CONE_INLINE inline
#define CC_CONE_NOINLINE
#endif

/* ---- small vector helpers ------------------------------------------------ */

static inline cc_real dot3(const cc_real *a, const cc_real *b)
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static inline void cross3(const cc_real *a, const cc_real *b, cc_real *c)
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

static inline cc_real norm3(const cc_real *a)
{
    return SQRT(dot3(a, a));
}

static inline void scale3(cc_real *a, cc_real f)
{
    a[0] *= f;
    a[1] *= f;
    a[2] *= f;
}


/* ---- where the face normals go: an s'' interval, or a list of rows ------- */

typedef struct sink sink;
struct sink {
    /* rows nv . (v1 s_ddot + w) <= 0, w = v2 s_dot^2 + v3, update an s''
     * interval, unless other is set: then each row goes to other (a list, or
     * F_A in contact space, in *aux; a pointer, so that a program that only
     * asks for bounds links neither) */
    void (*other)(sink *c, const cc_real nv[3], int eq);
    void *aux;
    cc_real v1[3], w[3];
    cc_real lo, hi;
    cc_real s1;                    /* |v1|: the scale of a */
    const cc_real (*v)[3];         /* v1, v2, v3: the scale of b, s23 (below), only where a is zero */
    cc_real sd2, theta;
    int empty;
};

/* where other puts the rows: a list of object-space rows, or contact-space rows nv P of one pass */
typedef struct {
    cc_real (*rows)[3];
    int *eq;
    cc_real *F;
    const cc_real (*Pm)[CC_CONE_MAX_NC];
    int nc, eq_pass, neq;
    int n, cap, overflow;
} rowbuf;

/* ---- cc_cone.c ------------------------------------------------------------ */
/* a face normal to the sink (to its other, or to the s'' interval) */
void ccc_emit(sink *c, const cc_real nv[3], int eq);

/* ---- cc_cone_facets.c ----------------------------------------------------- */
/* the face normals of cone(b[idx[0..n-1]]), enumerated, streamed to out */
void ccc_facets(const cc_real (*b)[3], const int *idx, int n, sink *out);

#endif /* CC_CONE_INT_H */
