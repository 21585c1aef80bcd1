/*
 * cc_bounds_cache.h - what the NAME_bounds_cached calls count.  Every bounds
 * call reads the facets off the signs of its generators' triple products
 * (runtime/cc_cone.c, "facets from the signs"), so nothing is kept between
 * calls: the struct counts the cone intervals of each kind (hits: decided by
 * the signs; misses: enumerated), and NAME_bounds_cached is
 * NAME_bounds_prepared with the count (the same results, bitwise).
 *
 * Plain data, no reals: the same type serves the float and the double
 * library, and a scene's header can name it without cc_cone.h.  A zeroed
 * struct (cc_bounds_cache c = { 0 }, or memset) starts the count; it is
 * mutable state the caller owns and passes non-const (one per thread of calls).
 * Not counted: the intervals of a scene with a least normal force at a
 * sliding contact (margin_fmin) and the force cap's LP (margin_fmax).
 */
#ifndef CC_BOUNDS_CACHE_H
#define CC_BOUNDS_CACHE_H

#ifndef CC_CONE_MAX_GEN
#define CC_CONE_MAX_GEN 8   /* generators: 2 per contact (raise with -D for more contacts: stack grows) */
#endif

typedef struct {
    unsigned long hits;    /* cone intervals whose facets the signs decided (3 to 6 generators, margins met) */
    unsigned long misses;  /* cone intervals enumerated (a margin not met, or more generators) */
} cc_bounds_cache;

#endif /* CC_BOUNDS_CACHE_H */
