// SYMFM6D_VECTOR_CLONES before a function compiles it for AVX-512 and AVX2 as well as the
// build's baseline, the version chosen when the program loads (GCC's target_clones, on x86-64
// Linux; elsewhere the macro is empty). SYMFM6D_WIDE_VECTORS is defined where it has clones.
#pragma once

#if defined(__GNUC__) && defined(__x86_64__) && defined(__linux__)
#define SYMFM6D_WIDE_VECTORS 1
#define SYMFM6D_VECTOR_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define SYMFM6D_VECTOR_CLONES
#endif
