/*
 * cc_trig.c - compact single-precision sine and cosine (cc_trig.h).
 *
 * x = n pi/2 + r + e with n the nearest integer to x 2/pi, |r| <= pi/4 (to
 * rounding) and e the tail of r; pi/2 = P1 + P2 + P3 + P4 where P1, P2 and P3
 * hold 12 bits of pi/2 each and P4 is the float nearest the rest (pi/2 - P1 -
 * P2 - P3 - P4 is 8e-20).  The quadrant n mod 4 picks +-sin or +-cos of r + e
 * (cos x = sin(x + pi/2): the quadrant after n + 1).
 */
#include "cc_trig.h"

#include <math.h>
#include <stdint.h>

#define INV_PIO2 0.636619772f             /* 2/pi */
#define PIO2_1 1.5703125f                 /* 0x1.92p0 */
#define PIO2_2 4.837512969970703125e-4f   /* 0x1.fb4p-12 */
#define PIO2_3 7.5495336204767227173e-8f  /* 0x1.444p-24 */
#define PIO2_4 2.563344068257089603e-12f  /* 0x1.68c234p-39, the float nearest the rest */

/* sin(r + e) and cos(r + e) for |r| <= pi/4 + eps and |e| <= ulp(r): Taylor
 * polynomials, whose truncation errors there (|r|^11/11! and |r|^12/12!) are
 * 1.8e-9 and 1.1e-10, below half an ulp of the results, and the first-order
 * term of the tail e */
static float sin_poly(float r, float e)
{
    const float z = r * r;
    const float p = r * z * (-1.66666667e-1f + z * (8.33333333e-3f + z * (-1.98412698e-4f + z * 2.75573192e-6f)));
    return r + (p + e * (1.0f - 0.5f * z));
}

static float cos_poly(float r, float e)
{
    const float z = r * r;
    const float hz = 0.5f * z;
    const float w = 1.0f - hz;
    const float tail = z * z * (4.16666667e-2f + z * (-1.38888889e-3f + z * (2.48015873e-5f + z * -2.75573192e-7f)));
    return w + (((1.0f - w) - hz) + (tail - e * r));
}

/* a - b = s + *err exactly (Knuth's two-sum) */
static float two_diff(float a, float b, float *err)
{
    const float s = a - b;
    const float bb = a - s;
    *err = (a - (s + bb)) + (bb - b);
    return s;
}

/* the quadrant (n mod 4) of x and x - n pi/2 = *r + *e (|*e| about ulp(*r)),
 * or -1 where x is outside [-CC_TRIG_MAX, CC_TRIG_MAX] or NaN.  n P1, n P2 and
 * n P3 are exact (|n| < 2^12 and 12 bits each) and so is x - n P1 (Sterbenz);
 * the two differences after it are exact with their errors */
static int reduce(float x, float *r, float *e)
{
    if (!(fabsf(x) <= CC_TRIG_MAX)) {
        return -1;
    }
    const float k = x * INV_PIO2;
    const int32_t n = (int32_t)(k + (k >= 0.0f ? 0.5f : -0.5f));
    const float fn = (float)n;
    float e1 = 0.0f, e2 = 0.0f;
    const float s1 = two_diff(x - fn * PIO2_1, fn * PIO2_2, &e1);
    const float s2 = two_diff(s1, fn * PIO2_3, &e2);
    const float lo = (e1 + e2) - fn * PIO2_4;
    *r = s2 + lo;
    *e = (s2 - *r) + lo;
    return (int)((uint32_t)n & 3u);
}

/* sin(x + shift pi/2): the quadrant n + shift picks +-sin or +-cos of r + e */
static float quadrant(float x, unsigned shift)
{
    float r = 0.0f, e = 0.0f;
    const int q = reduce(x, &r, &e);
    if (q < 0) {
        return NAN;
    }
    const unsigned k = ((unsigned)q + shift) & 3u;
    const float v = (k & 1u) ? cos_poly(r, e) : sin_poly(r, e);
    return (k & 2u) ? -v : v;
}

float cc_sinf(float x)
{
    if (fabsf(x) < 2.44140625e-4f) { /* 2^-12: x - sin x < x^3 / 6, a quarter ulp */
        return x;
    }
    return quadrant(x, 0u);
}

float cc_cosf(float x)
{
    return quadrant(x, 1u);
}
