/* The start-up CPU check of src/cpu.rs, in C so that it is compiled for the x86-64 baseline
 * (build.rs passes -march=x86-64) whatever target-cpu the Rust code is built for. A check compiled
 * for the build's own CPU may itself use what the running CPU lacks: LLVM picks BMI1's `andn` for
 * bit masks, which faults under `qemu-x86_64 -cpu Nehalem`. This file's code uses SSE2 at most.
 *
 * build.rs passes FTQL_COMPILED_FEATURES: cargo's CARGO_CFG_TARGET_FEATURE, the comma-separated
 * target features rustc enables for the Rust code (from -C target-cpu). A feature in that list
 * that this CPU (or its OS) lacks is "missing".
 *
 * The binary runs ftql_cpu_gate from .init_array, before Rust's runtime and main (src/main.rs);
 * the Python package calls ftql_cpu_missing_names through ctypes before it imports its extension
 * (python/ftql/__init__.py), so that it can raise ImportError. */
#include <cpuid.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <unistd.h>

#ifndef FTQL_COMPILED_FEATURES
#define FTQL_COMPILED_FEATURES ""
#endif

#define AVX_OS 0x6ull     /* XCR0: SSE and AVX state */
#define AVX512_OS 0xe6ull /* and the opmask and ZMM states */

/* name, CPUID leaf, sub-leaf, register (0 EAX, 1 EBX, 2 ECX, 3 EDX), bit, XCR0 bits the OS must set.
 * Every x86-64 feature rustc's target-cpu=native may enable that a Slurm cluster's nodes can differ
 * in (the x86-64 baseline, SSE2 and below, is every x86-64 CPU's). */
static const struct feature {
    const char *name;
    uint32_t leaf, sub;
    uint8_t reg, bit;
    uint64_t os;
} FEATURES[] = {
    {"sse3", 1, 0, 2, 0, 0},
    {"pclmulqdq", 1, 0, 2, 1, 0},
    {"ssse3", 1, 0, 2, 9, 0},
    {"fma", 1, 0, 2, 12, AVX_OS},
    {"cmpxchg16b", 1, 0, 2, 13, 0},
    {"sse4.1", 1, 0, 2, 19, 0},
    {"sse4.2", 1, 0, 2, 20, 0},
    {"movbe", 1, 0, 2, 22, 0},
    {"popcnt", 1, 0, 2, 23, 0},
    {"aes", 1, 0, 2, 25, 0},
    {"xsave", 1, 0, 2, 26, 0},
    {"avx", 1, 0, 2, 28, AVX_OS},
    {"f16c", 1, 0, 2, 29, AVX_OS},
    {"rdrand", 1, 0, 2, 30, 0},
    {"bmi1", 7, 0, 1, 3, 0},
    {"avx2", 7, 0, 1, 5, AVX_OS},
    {"bmi2", 7, 0, 1, 8, 0},
    {"avx512f", 7, 0, 1, 16, AVX512_OS},
    {"avx512dq", 7, 0, 1, 17, AVX512_OS},
    {"rdseed", 7, 0, 1, 18, 0},
    {"adx", 7, 0, 1, 19, 0},
    {"avx512ifma", 7, 0, 1, 21, AVX512_OS},
    {"avx512cd", 7, 0, 1, 28, AVX512_OS},
    {"sha", 7, 0, 1, 29, 0},
    {"avx512bw", 7, 0, 1, 30, AVX512_OS},
    {"avx512vl", 7, 0, 1, 31, AVX512_OS},
    {"avx512vbmi", 7, 0, 2, 1, AVX512_OS},
    {"avx512vbmi2", 7, 0, 2, 6, AVX512_OS},
    {"gfni", 7, 0, 2, 8, 0},
    {"vaes", 7, 0, 2, 9, AVX_OS},
    {"vpclmulqdq", 7, 0, 2, 10, AVX_OS},
    {"avx512vnni", 7, 0, 2, 11, AVX512_OS},
    {"avx512bitalg", 7, 0, 2, 12, AVX512_OS},
    {"avx512vpopcntdq", 7, 0, 2, 14, AVX512_OS},
    {"avx512fp16", 7, 0, 3, 23, AVX512_OS},
    {"avx512bf16", 7, 1, 0, 5, AVX512_OS},
    {"lahfsahf", 0x80000001u, 0, 2, 0, 0},
    {"lzcnt", 0x80000001u, 0, 2, 5, 0},
    {"sse4a", 0x80000001u, 0, 2, 6, 0},
    {"xsaveopt", 0xd, 1, 0, 0, 0},
    {"xsavec", 0xd, 1, 0, 1, 0},
    {"xsaves", 0xd, 1, 0, 3, 0},
};

#define N_FEATURES (sizeof FEATURES / sizeof FEATURES[0])

/* The advice after the list of missing features: which build to use instead. */
static const char ADVICE[] =
    ": this ftql was compiled for CPUs that have them (its -C target-cpu) and would crash with "
    "SIGILL here. Build it on this machine, or use the build for any CPU with "
    "AVX2 and FMA (RUSTFLAGS=\"-C target-cpu=x86-64-v3\", scripts/build_levels.sh v3), or the "
    "portable one for any x86-64 CPU (RUSTFLAGS=\"-C target-cpu=x86-64\", scripts/build_levels.sh "
    "portable): results are the same bit for bit on every build.";

size_t ftql_cpu_feature_count(void) { return N_FEATURES; }

const char *ftql_cpu_feature_name(size_t i) { return i < N_FEATURES ? FEATURES[i].name : NULL; }

const char *ftql_cpu_advice(void) { return ADVICE; }

/* 1 when the Rust code was compiled for feature i (an exact entry of FTQL_COMPILED_FEATURES). */
int ftql_cpu_feature_compiled(size_t i) {
    if (i >= N_FEATURES) return 0;
    const char *list = FTQL_COMPILED_FEATURES;
    size_t n = strlen(FEATURES[i].name);
    while (*list) {
        const char *end = strchr(list, ',');
        size_t len = end ? (size_t)(end - list) : strlen(list);
        if (len == n && memcmp(list, FEATURES[i].name, n) == 0) return 1;
        if (!end) break;
        list = end + 1;
    }
    return 0;
}

static uint64_t xgetbv0(void) {
    uint32_t lo, hi;
    __asm__ volatile("xgetbv" : "=a"(lo), "=d"(hi) : "c"(0));
    return (uint64_t)hi << 32 | lo;
}

/* Bit i set when FEATURES[i] was compiled for and this CPU (or its OS) lacks it. */
uint64_t ftql_cpu_missing_mask(void) {
    unsigned max = __get_cpuid_max(0, NULL);
    unsigned max_ext = __get_cpuid_max(0x80000000u, NULL);
    unsigned a = 0, b = 0, c = 0, d = 0;
    if (max >= 1) __cpuid(1, a, b, c, d);
    int osxsave = c >> 27 & 1;
    uint64_t xcr0 = osxsave ? xgetbv0() : 0;
    uint64_t mask = 0;
    for (size_t i = 0; i < N_FEATURES; i++) {
        const struct feature *f = &FEATURES[i];
        if (!ftql_cpu_feature_compiled(i)) continue;
        unsigned r[4] = {0, 0, 0, 0};
        if (f->leaf >= 0x80000000u ? f->leaf <= max_ext : f->leaf <= max)
            __cpuid_count(f->leaf, f->sub, r[0], r[1], r[2], r[3]);
        int has = (r[f->reg] >> f->bit & 1) && (xcr0 & f->os) == f->os;
        if (!has) mask |= 1ull << i;
    }
    return mask;
}

/* The missing features' names, ", "-separated, into buf (NUL-terminated, cut to len); returns how
 * many are missing. */
size_t ftql_cpu_missing_names(char *buf, size_t len) {
    uint64_t mask = ftql_cpu_missing_mask();
    size_t used = 0, count = 0;
    if (len) buf[0] = 0;
    for (size_t i = 0; i < N_FEATURES; i++) {
        if (!(mask >> i & 1)) continue;
        const char *parts[2] = {count ? ", " : "", FEATURES[i].name};
        for (int p = 0; p < 2; p++) {
            size_t n = strlen(parts[p]);
            if (used + n + 1 <= len) {
                memcpy(buf + used, parts[p], n);
                used += n;
                buf[used] = 0;
            }
        }
        count++;
    }
    return count;
}

static void put(const char *s) {
    /* A short or failed write only shortens the message. */
    ssize_t unused = write(2, s, strlen(s));
    (void)unused;
}

/* Stop with exit code 2 and a message naming the missing features, or return. */
void ftql_cpu_gate(void) {
    char names[512];
    if (ftql_cpu_missing_names(names, sizeof names) == 0) return;
    put("error: this CPU lacks ");
    put(names);
    put(ADVICE);
    put("\n");
    _exit(2);
}
