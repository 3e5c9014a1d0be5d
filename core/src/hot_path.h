#pragma once

// Inlining on the lookup hot path (pose_math.h, ring_read.h, graph_walk.h). g++ -O2 declines to
// inline these small functions into the tree walk (the walk is large, and they have many
// callers): that costs a call per link and, more, keeps the CPU from overlapping one link's
// dependent loads with the previous link's composition. Forcing them inline changes no result:
// the same operations run in the same order.
#if defined(__GNUC__) || defined(__clang__)
#define FRAMEGRAPH_HOT_INLINE [[gnu::always_inline]] inline
#else
#define FRAMEGRAPH_HOT_INLINE inline
#endif
