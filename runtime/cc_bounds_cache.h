/*
 * cc_bounds_cache.h - a caller-owned warm start for the s'' bounds: the facet
 * structure of the cone of the last call, per direction, so that the next call
 * at a nearby s can check it (cheaply) instead of testing every pair of
 * generators against every other.  Plain data, no reals: the same type serves the float and the
 * double library, and a scene's header can name it without cc_cone.h.
 *
 * A zeroed struct (cc_bounds_cache c = { 0 }, or memset) is an empty cache.
 * It is mutable state the caller owns and passes non-const: one per thread
 * of calls, and one per parameter set and scene (a cache filled by another
 * scene is checked like any other, so it is never wrong, only cold).  The
 * results of a cached call are bitwise those of the uncached call: the
 * cached facets are used only when the signs of the generators' triple
 * products are those they were found with, each clear of zero by a margin
 * that makes every decision of the full enumeration follow from the signs
 * (runtime/cc_cone.c, "warm start"); otherwise the call enumerates and
 * refills the entry.  Cones of 3 to CC_BOUNDS_CACHE_GEN generators are
 * cached; larger ones always enumerate.
 */
#ifndef CC_BOUNDS_CACHE_H
#define CC_BOUNDS_CACHE_H

#ifndef CC_CONE_MAX_GEN
#define CC_CONE_MAX_GEN 8   /* generators: 2 per contact (raise with -D for more contacts: stack grows) */
#endif

/* The facets of one direction's cone: pairs (fi[f], fj[f]) of positions in
 * the selection of generators (sel: bit g for generator g, in their order),
 * flip[f] = 1 when the row is negated, fp[f] the pair's rank among the
 * cross products the signs are computed from (-1: not one of them), and the
 * signs of the generators' triple products they are the facets of (bits);
 * n = 0: nothing cached. */
/* generators up to which a cone's facets are cached (its C(n, 3) signs fit in 20 bits) */
#define CC_BOUNDS_CACHE_GEN 6

typedef struct {
    long signs;
    unsigned long sel;
    signed char n, nf;
    signed char fi[CC_CONE_MAX_GEN], fj[CC_CONE_MAX_GEN], flip[CC_CONE_MAX_GEN], fp[CC_CONE_MAX_GEN];
} cc_bounds_cache_dir;

typedef struct {
    cc_bounds_cache_dir dir[3];  /* direction -1, 0, +1 (cc_cone_select) */
    unsigned long hits;          /* cone intervals answered from the cache */
    unsigned long misses;        /* cone intervals that enumerated (and refilled it) */
} cc_bounds_cache;

#endif /* CC_BOUNDS_CACHE_H */
