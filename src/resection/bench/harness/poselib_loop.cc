// PoseLib's compiled solver in a C++ loop for the benchmark (resection.bench.native).
//
// poselib::p3p is looked up by its mangled name (the macro SYMBOL, defined on the compiler's
// command line) in the poselib extension module that `import poselib` has already loaded, so
// it runs with the wheel's own build flags. No Eigen or PoseLib headers are needed: the stand-in
// types below carry PoseLib's mangled names and layouts (Eigen::Matrix<double, 3, 1, 0, 3, 1> is
// three packed doubles, Vector4d four, 16-byte aligned with SSE; poselib::CameraPose is
// `struct alignas(32) { Vector4d q; Vector3d t; }`, q = (w, x, y, z), t at byte 32, 64 bytes).
// The layout is checked at run time from the bytes the solver writes into the output vector,
// and tests/test_bench_poselib_cpp.py compares the solutions with the Python binding's.
#ifndef SYMBOL
#error "compile with -DSYMBOL=\"<mangled name of poselib::p3p>\""
#endif
#include <dlfcn.h>
#include <time.h>
#include <cstring>
#include <new>
#include <vector>

namespace Eigen {
template <typename Scalar, int Rows, int Cols, int Options, int MaxRows, int MaxCols>
struct Matrix;
template <> struct Matrix<double, 3, 1, 0, 3, 1> { double v[3]; };
template <> struct alignas(16) Matrix<double, 4, 1, 0, 4, 1> { double v[4]; };
}  // namespace Eigen

namespace poselib {
struct alignas(32) CameraPose {
    Eigen::Matrix<double, 4, 1, 0, 4, 1> q;
    Eigen::Matrix<double, 3, 1, 0, 3, 1> t;
};
}  // namespace poselib

typedef Eigen::Matrix<double, 3, 1, 0, 3, 1> Vec3;
typedef std::vector<poselib::CameraPose> Poses;
typedef int (*P3P)(const std::vector<Vec3> &, const std::vector<Vec3> &, Poses *);

/* Bytes between the vector's begin and end pointers (libstdc++: three pointers). */
static long used_bytes(const Poses &v)
{
    char *p[3];
    static_assert(sizeof v == sizeof p, "std::vector is not three pointers");
    std::memcpy(p, &v, sizeof p);
    return (long)(p[1] - p[0]);
}

/* Look poselib::p3p up in the already loaded module `library`; time `reps` passes of a loop
   over n problems as PoseLib's benchmark does (one reused output vector); keep the best pass;
   then one untimed pass copies the solutions out (q: n x 4 x 4, t: n x 4 x 3).
   Returns 0, or -1 module not loaded, -2 symbol missing, -3 layout mismatch,
   -4 out of memory, -5 more than four solutions. */
extern "C" int poselib_p3p_loop(const char *library, long n, const double *x, const double *X,
                                int reps, int *count, double *q, double *t, double *seconds)
{
    void *handle = dlopen(library, RTLD_NOW | RTLD_NOLOAD);
    if (!handle) return -1;
    P3P p3p = reinterpret_cast<P3P>(dlsym(handle, SYMBOL));
    if (!p3p) {
        dlclose(handle);
        return -2;
    }
    int status = 0;
    try {
        std::vector<std::vector<Vec3> > xs(n, std::vector<Vec3>(3)), Xs(n, std::vector<Vec3>(3));
        for (long i = 0; i < n; ++i)
            for (int k = 0; k < 3; ++k) {
                std::memcpy(xs[i][k].v, x + 9 * i + 3 * k, sizeof(Vec3));
                std::memcpy(Xs[i][k].v, X + 9 * i + 3 * k, sizeof(Vec3));
            }
        Poses out;
        double best = 1e300;
        for (int r = 0; r < reps; ++r) {
            timespec t0, t1;
            clock_gettime(CLOCK_MONOTONIC, &t0);
            for (long i = 0; i < n; ++i) {
                out.clear();
                p3p(xs[i], Xs[i], &out);
            }
            clock_gettime(CLOCK_MONOTONIC, &t1);
            double dt = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
            if (dt < best) best = dt;
        }
        *seconds = best;
        for (long i = 0; i < n && status == 0; ++i) {
            out.clear();
            int m = p3p(xs[i], Xs[i], &out);
            if (m < 0 || used_bytes(out) != m * (long)sizeof(poselib::CameraPose)) status = -3;
            else if (m > 4) status = -5;
            else {
                count[i] = m;
                for (int j = 0; j < m; ++j) {
                    std::memcpy(q + 16 * i + 4 * j, out[j].q.v, 4 * sizeof(double));
                    std::memcpy(t + 12 * i + 3 * j, out[j].t.v, 3 * sizeof(double));
                }
            }
        }
    } catch (const std::bad_alloc &) {
        status = -4;
    }
    dlclose(handle);
    return status;
}
