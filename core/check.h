// Invariant checks. GLOAM_CHECK is always on and aborts with the failed expression and location:
// it guards programming errors, never bad input (bad input throws gloam::InputError, see error.h).
// GLOAM_DCHECK compiles away in release builds (NDEBUG). Kernels may use both; neither allocates.
#pragma once
#include <cstdio>
#include <cstdlib>

#define GLOAM_CHECK(cond)                                                                  \
  do {                                                                                     \
    if (!(cond)) {                                                                         \
      std::fprintf(stderr, "gloam: internal check failed: %s at %s:%d\n", #cond, __FILE__, \
                   __LINE__);                                                              \
      std::abort();                                                                        \
    }                                                                                      \
  } while (0)

#ifdef NDEBUG
#define GLOAM_DCHECK(cond) \
  do {                     \
  } while (0)
#else
#define GLOAM_DCHECK(cond) GLOAM_CHECK(cond)
#endif
