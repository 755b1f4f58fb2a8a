/*
 * Shared pieces of the reliability drivers (memcheck, threads, long run): FMI callbacks
 * that count allocations and log messages, and a CHECK macro that records failures
 * instead of aborting, so that one run reports every broken expectation.
 * Header-only, C11 (atomics: the callbacks are called from many threads at once).
 */
#ifndef WORMGEAR_DRIVER_UTIL_H
#define WORMGEAR_DRIVER_UTIL_H

#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static atomic_long du_live_blocks;     /* allocateMemory minus freeMemory calls */
static atomic_long du_total_blocks;    /* allocateMemory calls */
static atomic_long du_log_count[5];    /* messages per fmi2Status */
static atomic_long du_failures;        /* failed CHECKs */
static int du_verbose;               /* print every FMU message (DRIVER_VERBOSE=1) */

static inline void *du_allocate(size_t n, size_t size)
{
    void *p = calloc(n ? n : 1, size ? size : 1);
    if (p) {
        atomic_fetch_add(&du_live_blocks, 1);
        atomic_fetch_add(&du_total_blocks, 1);
    }
    return p;
}

static inline void du_free(void *p)
{
    if (p) atomic_fetch_sub(&du_live_blocks, 1);
    free(p);
}

/* Formats every message (as a real host would: the message is a printf format), so the
 * sanitizers and valgrind see the FMU's format strings and arguments being used. */
static inline void du_logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                      fmi2String category, fmi2String message, ...)
{
    char text[2048];
    va_list args;
    (void)env;
    va_start(args, message);
    vsnprintf(text, sizeof(text), message ? message : "(NULL message)", args);
    va_end(args);
    if ((int)status >= 0 && (int)status < 5) atomic_fetch_add(&du_log_count[status], 1);
    if (du_verbose) {
        fprintf(stderr, "  [%s] %s (%d): %s\n", instance ? instance : "(NULL)",
                category ? category : "(NULL)", (int)status, text);
    }
}

static const fmi2CallbackFunctions DU_CALLBACKS = {du_logger, du_allocate, du_free, NULL, NULL};

static inline void du_init(void)
{
    const char *v = getenv("DRIVER_VERBOSE");
    du_verbose = v && v[0] && v[0] != '0';
}

static inline const char *du_status_name(fmi2Status s)
{
    static const char *const names[] = {"fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error",
                                        "fmi2Fatal", "fmi2Pending"};
    return ((int)s >= 0 && (int)s <= 5) ? names[s] : "(invalid status)";
}

#define CHECK(cond, ...)                                                     \
    do {                                                                     \
        if (!(cond)) {                                                       \
            atomic_fetch_add(&du_failures, 1);                               \
            fprintf(stderr, "CHECK FAILED %s:%d: ", __FILE__, __LINE__);     \
            fprintf(stderr, __VA_ARGS__);                                    \
            fputc('\n', stderr);                                             \
        }                                                                    \
    } while (0)

/* A call that must return exactly `expected`. */
#define EXPECT_STATUS(call, expected)                                                     \
    do {                                                                                  \
        fmi2Status du_s_ = (call);                                                        \
        CHECK(du_s_ == (expected), "%s returned %s, expected %s", #call,                  \
              du_status_name(du_s_), du_status_name(expected));                           \
    } while (0)

#define EXPECT_OK(call) EXPECT_STATUS(call, fmi2OK)
#define EXPECT_ERROR(call) EXPECT_STATUS(call, fmi2Error)

/* Bitwise equality of two double arrays (NaN payloads and signed zeros included). */
static inline int du_same_bits(const double *a, const double *b, size_t n)
{
    return memcmp(a, b, n * sizeof(double)) == 0;
}

/* FNV-1a over bytes, to fold trajectories into one number. */
static inline unsigned long long du_hash(unsigned long long h, const void *data, size_t size)
{
    const unsigned char *p = (const unsigned char *)data;
    size_t i;
    for (i = 0; i < size; i++) {
        h ^= p[i];
        h *= 1099511628211ull;
    }
    return h;
}
#define DU_HASH_SEED 14695981039346656037ull

#endif
