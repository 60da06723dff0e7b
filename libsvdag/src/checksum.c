/* XXH64 (seed 0) from the xxHash library, inlined so that libsvdag has no
 * run-time dependency on it. */
#include "internal.h"

#define XXH_INLINE_ALL
#include <xxhash.h>

uint64_t svdag_xxh64(const void *data, size_t size) { return (uint64_t)XXH64(data, size, 0); }
