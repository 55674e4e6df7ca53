#pragma once
// CENTRIDEM_VECTOR_CLONES marks a hot loop's function to be compiled twice, for AVX2 and for
// baseline x86-64, with the loader picking the one the CPU runs: vector code where it can
// be while the binary stays portable. Neither clone fuses multiply-adds, so both round every
// operation the same way and give the same bits. Nothing to do when the whole build already
// targets AVX2 (CENTRIDEM_NATIVE) or on other architectures.
#if defined(__x86_64__) && !defined(__AVX2__) && defined(__has_attribute)
#if __has_attribute(target_clones)
#define CENTRIDEM_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#endif
#endif
#ifndef CENTRIDEM_VECTOR_CLONES
#define CENTRIDEM_VECTOR_CLONES
#endif
