/*
 * resection._p3p_c, part two: the generated solver (_generated/c/resection_p3p.c) once more,
 * for x86-64 cores with AVX2 and FMA, its entry points renamed resection_p3p*_avx2.
 *
 * Hand-written. With GCC the same C99 source is compiled here for 256-bit vectors, so that
 * the batch's loops over lanes run four problems or roots per instruction; _p3p_ext.c calls
 * these entry points where the CPU (and the OS) supports both extensions, the portable ones
 * elsewhere. The results are the same bit for bit: the extension is ISO C (-std=c99), which
 * contracts no a*b + c into an FMA, and the lanes change only how many values one
 * instruction serves (tested against the portable C export). Other compilers build only the
 * portable solver.
 */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__)
#include <float.h> /* (the system headers before the target pragma: only the solver is wider) */
#include <math.h>
#include <stddef.h>

#pragma GCC target("avx2,fma")
#define resection_p3p resection_p3p_avx2
#define resection_p3p_scales resection_p3p_scales_avx2
#define resection_p3p_batch resection_p3p_batch_avx2
#define resection_p3p_batch_scales resection_p3p_batch_scales_avx2
#include "resection_p3p.c"
#else
typedef int rp3p_portable_only; /* (ISO C: a translation unit declares something) */
#endif
