/* The replaceable allocator: every allocation of the library goes here. */
/* madvise and MADV_HUGEPAGE are outside POSIX: glibc shows them with its
 * default feature set, which must be asked for before the first include. */
#if defined(__linux__)
#define _DEFAULT_SOURCE
#endif
#include "internal.h"

#include <stdint.h>
#include <stdlib.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

static void *default_alloc(void *user, size_t size) {
    (void)user;
    return malloc(size);
}
static void default_free(void *user, void *ptr, size_t size) {
    (void)user;
    (void)size;
    free(ptr);
}

static void *default_realloc(void *user, void *ptr, size_t old_size, size_t new_size) {
    (void)user;
    (void)old_size;
    return realloc(ptr, new_size);
}

svdag_allocator svdag_allocator_or_default(const svdag_allocator *a) {
    if (a && a->alloc && a->free) return *a;
    svdag_allocator d = {default_alloc, default_free, NULL, default_realloc};
    return d;
}

void *svdag_alloc(const svdag_allocator *a, size_t size) {
    return a->alloc(a->user, size ? size : 1);
}

void *svdag_calloc(const svdag_allocator *a, size_t count, size_t size) {
    if (size && count > SIZE_MAX / size) return NULL;
    void *p = svdag_alloc(a, count * size);
    if (p) memset(p, 0, count * size);
    return p;
}

void svdag_free(const svdag_allocator *a, void *ptr, size_t size) {
    if (ptr) a->free(a->user, ptr, size ? size : 1);
}

bool svdag_grow(const svdag_allocator *a, void **ptr, size_t *capacity, size_t need,
                size_t element_size) {
    if (need <= *capacity) return true;
    /* Doubling keeps appends amortized O(1); a jump straight to `need`
     * keeps an explicit reservation exact instead of up to twice too big. */
    if (need > SIZE_MAX / element_size) return false;
    size_t cap = *capacity <= SIZE_MAX / 2 / element_size ? *capacity * 2 : need;
    if (cap < need) cap = need;
    if (cap < 64) cap = 64;
    if (cap > SIZE_MAX / element_size) cap = need;
    if (a->realloc && *ptr) {
        void *q = a->realloc(a->user, *ptr, *capacity * element_size, cap * element_size);
        if (!q) return false;
        *ptr = q;
        *capacity = cap;
        return true;
    }
    void *p = svdag_alloc(a, cap * element_size);
    if (!p) return false;
    if (*ptr) {
        memcpy(p, *ptr, *capacity * element_size);
        svdag_free(a, *ptr, *capacity * element_size);
    }
    *ptr = p;
    *capacity = cap;
    return true;
}

void svdag_buffer_free(const svdag_allocator *allocator, void *data, size_t size) {
    svdag_allocator a = svdag_allocator_or_default(allocator);
    svdag_free(&a, data, size);
}

void svdag_advise_huge_pages(const svdag_allocator *a, void *ptr, size_t size) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    /* Only memory of the library's own malloc: a caller's allocator may
     * hand out memory whose mapping it manages itself. */
    const size_t huge = (size_t)2 << 20;
    if (!ptr || a->alloc != default_alloc || size < 16 * huge) return;
    uintptr_t begin = ((uintptr_t)ptr + huge - 1) & ~(uintptr_t)(huge - 1);
    uintptr_t end = ((uintptr_t)ptr + size) & ~(uintptr_t)(huge - 1);
    /* A hint: where the kernel refuses it, small pages remain. */
    if (end > begin) (void)madvise((void *)begin, end - begin, MADV_HUGEPAGE);
#else
    (void)a;
    (void)ptr;
    (void)size;
#endif
}
