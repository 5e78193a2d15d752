"""The C export's batch entry point ``resection_p3p_batch``: the solutions of ``resection_p3p``
called per problem (count, order and values bit for bit), on 10⁵ problems of each benchmark
protocol and on hostile inputs, compiled warning-free in ISO C99 (and, where the runtime
exists, under AddressSanitizer and UndefinedBehaviorSanitizer).

Both entry points run in one C program (below) compiled with the system compiler: it reads
the problems, solves them both ways and writes both results, which are compared here.
"""

from __future__ import annotations

import ctypes
import subprocess
from pathlib import Path

import numpy as np
import pytest
from helpers import absent

from resection import c_export
from resection.bench import aerial_protocol, poselib_protocol

pytestmark = pytest.mark.needs("compiler")

#: Reads n and n records of 16 doubles (image, object, camera constant); writes, for
#: resection_p3p_batch_scales, resection_p3p_batch and resection_p3p_scales per problem: the
#: status, counts, rotations, centres and scale factors (none from resection_p3p_batch).
#: Unwritten slots start as NaN in all, so only the solutions themselves are compared.
PROGRAM = r"""
#include "resection_p3p.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

static int solve(long n, const double *buf, FILE *out, int mode)
{
    double (*im)[3][2] = malloc(sizeof *im * (size_t)(n + 1));
    double (*ob)[3][3] = malloc(sizeof *ob * (size_t)(n + 1));
    double *z = malloc(sizeof *z * (size_t)(n + 1));
    double (*rot)[4][3][3] = malloc(sizeof *rot * (size_t)(n + 1));
    double (*cen)[4][3] = malloc(sizeof *cen * (size_t)(n + 1));
    double (*lam)[4][3] = malloc(sizeof *lam * (size_t)(n + 1));
    int *cnt = malloc(sizeof *cnt * (size_t)(n + 1)), status = 0;
    long i;
    int k;
    if (!im || !ob || !z || !rot || !cen || !lam || !cnt) return 1;
    for (i = 0; i < n; ++i) {
        for (k = 0; k < 6; ++k) im[i][k / 2][k % 2] = buf[16 * i + k];
        for (k = 0; k < 9; ++k) ob[i][k / 3][k % 3] = buf[16 * i + 6 + k];
        z[i] = buf[16 * i + 15];
        for (k = 0; k < 36; ++k) rot[i][k / 9][k / 3 % 3][k % 3] = NAN;
        for (k = 0; k < 12; ++k) cen[i][k / 3][k % 3] = lam[i][k / 3][k % 3] = NAN;
        cnt[i] = -7;
    }
    if (mode == 2)
        status = resection_p3p_batch_scales(n, (const double(*)[3][2])im,
                                            (const double(*)[3][3])ob, z, rot, cen, lam, cnt);
    else if (mode == 1)
        status = resection_p3p_batch(n, (const double(*)[3][2])im, (const double(*)[3][3])ob, z,
                                     rot, cen, cnt);
    else
        for (i = 0; i < n; ++i)
            cnt[i] = resection_p3p_scales((const double(*)[2])im[i], (const double(*)[3])ob[i],
                                          z[i], rot[i], cen[i], lam[i]);
    fwrite(&status, sizeof status, 1, out);
    fwrite(cnt, sizeof *cnt, (size_t)n, out);
    fwrite(rot, sizeof *rot, (size_t)n, out);
    fwrite(cen, sizeof *cen, (size_t)n, out);
    fwrite(lam, sizeof *lam, (size_t)n, out);
    free(im), free(ob), free(z), free(rot), free(cen), free(lam), free(cnt);
    return 0;
}

int main(int argc, char **argv)
{
    FILE *f = argc == 3 ? fopen(argv[1], "rb") : NULL;
    long n;
    double *buf;
    int bad = 0, none[1] = {5};
    if (!f || fread(&n, sizeof n, 1, f) != 1) return 1;
    buf = malloc(sizeof *buf * (size_t)(16 * n + 1));
    if (!buf || fread(buf, sizeof *buf, (size_t)(16 * n), f) != (size_t)(16 * n)) return 1;
    fclose(f);
    f = fopen(argv[2], "wb");
    if (!f || solve(n, buf, f, 2) || solve(n, buf, f, 1) || solve(n, buf, f, 0)) return 1;
    /* n = 0 writes nothing and succeeds; n < 0 fails and writes nothing */
    bad |= resection_p3p_batch(0, NULL, NULL, NULL, NULL, NULL, none) != 0 || none[0] != 5;
    bad |= !(resection_p3p_batch(-1, NULL, NULL, NULL, NULL, NULL, none) < 0) || none[0] != 5;
    bad |= !(resection_p3p_batch_scales(-1, NULL, NULL, NULL, NULL, NULL, NULL, none) < 0) ||
           none[0] != 5;
    fwrite(&bad, sizeof bad, 1, f);
    fclose(f);
    free(buf);
    return 0;
}
"""


def _build(directory: Path, extra: tuple[str, ...] = ()) -> Path:
    (directory / "check.c").write_text(PROGRAM, encoding="utf-8")
    exe = directory / "check"
    cmd = [c_export.compiler(), *c_export.CFLAGS, "-Werror", *extra]
    cmd += [f"-I{c_export.SOURCE_DIR}", str(directory / "check.c"), str(c_export.SOURCE)]
    res = subprocess.run([*cmd, "-o", str(exe), "-lm"], capture_output=True, text=True)
    if res.returncode != 0 or res.stderr.strip():
        raise RuntimeError(f"{' '.join(cmd)} failed or warned:\n{res.stderr}")
    return exe


def _run(exe: Path, image, objects, camera_constant) -> tuple[dict, dict]:
    """(batch, per problem) results of the program on the problems: count, rotation, centre."""
    n = len(image)
    parts = (
        np.reshape(image, (n, 6)),
        np.reshape(objects, (n, 9)),
        np.reshape(camera_constant, (n, 1)),
    )
    data = np.ascontiguousarray(np.concatenate(parts, axis=1), dtype=np.float64)
    src, dst = exe.parent / "in.bin", exe.parent / "out.bin"
    src.write_bytes(bytes(ctypes.c_long(n)) + data.tobytes())
    subprocess.run([str(exe), str(src), str(dst)], check=True)
    raw, at, out = dst.read_bytes(), 0, []
    for _ in range(3):
        status = int(np.frombuffer(raw, np.intc, 1, at)[0])
        count = np.frombuffer(raw, np.intc, n, at + 4).copy()
        at += 4 + 4 * n
        rot = np.frombuffer(raw, np.float64, 36 * n, at).reshape(n, 4, 3, 3)
        cen = np.frombuffer(raw, np.float64, 12 * n, at + 288 * n).reshape(n, 4, 3)
        lam = np.frombuffer(raw, np.float64, 12 * n, at + 384 * n).reshape(n, 4, 3)
        at += 480 * n
        out.append(
            {"status": status, "count": count, "rotation": rot, "centre": cen, "scales": lam}
        )
    assert np.frombuffer(raw, np.intc, 1, at)[0] == 0, "n = 0 or n < 0 mishandled"
    with_scales, plain, single = out
    _assert_same(plain, {**with_scales, "scales": None})  # scales asked for change nothing
    assert np.isnan(plain["scales"]).all()  # and none written when not
    return with_scales, single


def _assert_same(batch: dict, single: dict) -> None:
    assert batch["status"] == 0
    assert np.array_equal(batch["count"], single["count"])
    slots = np.arange(4) < single["count"][:, None]
    for key in ("rotation", "centre", "scales"):
        if single[key] is None:
            continue
        # bit for bit (as bytes: NaN never appears in a solution, and -0.0 must match too)
        a, b = batch[key][slots], single[key][slots]
        assert a.tobytes() == b.tobytes(), key
        assert np.isfinite(a).all()


def _hostile(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Good problems mixed with NaN, inf, zeros, coincident and collinear points, huge and
    tiny coordinates, z <= 0 (each in several positions of a block)."""
    good = poselib_protocol(400, rng)
    image, objects, z = good.image.copy(), good.objects.copy(), good.camera_constant.copy()
    k = np.arange(len(z))
    image[k % 13 == 1, 1, 0] = np.nan
    objects[k % 13 == 2, 2, 1] = np.inf
    objects[k % 13 == 3] = 0.0
    image[k % 13 == 4] = 0.0
    objects[k % 13 == 5, 1] = objects[k % 13 == 5, 0]  # coincident points
    objects[k % 13 == 6] *= 1e300
    objects[k % 13 == 7] *= 1e-300
    z[k % 13 == 8] = 0.0
    z[k % 13 == 9] = -np.inf
    objects[k % 13 == 10, 2] = 2 * objects[k % 13 == 10, 1] - objects[k % 13 == 10, 0]
    image[k % 13 == 11] = 1e300
    z[k % 13 == 12] = np.nan
    return image, objects, z


def _look_at(centre: np.ndarray, target: np.ndarray) -> np.ndarray:
    """R (image -> object) of a camera at ``centre`` whose axis (-z) points at ``target``."""
    f = (target - centre) / np.linalg.norm(target - centre)
    x = np.cross(f, [0.3, 1.0, 0.2])
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(-f, x), -f])


def _near_double(rng: np.random.Generator, n: int) -> tuple[np.ndarray, ...]:
    """Problems with (nearly) double roots of the eliminant: object points on a circle, the
    centre at distance delta (+-1e-12 .. 1e-2 of the radius, and 0) from the danger cylinder
    through it; and the centre equidistant from two points (equal depths, where the
    back-substitution is 0/0). Random circle, angles, height, scale and offset."""
    image, objects, z = np.empty((n, 3, 2)), np.empty((n, 3, 3)), np.ones(n)
    deltas = np.concatenate([[0.0], np.logspace(-12, -2, 21), -np.logspace(-12, -2, 21)])
    for i in range(n):
        t = rng.uniform(0, 2 * np.pi, 3)
        circle = np.column_stack([np.cos(t), np.sin(t), np.zeros(3)])
        a = rng.uniform(0, 2 * np.pi)
        if i % 2:
            centre = np.array([(1 + deltas[i % len(deltas)]) * np.cos(a), np.sin(a), 0.0])
            centre[1] *= 1 + deltas[i % len(deltas)]
        else:  # on the plane bisecting points 0 and 1
            mid, u = (circle[0] + circle[1]) / 2, circle[1] - circle[0]
            w = np.cross(u, [0.0, 0.0, 1.0])
            centre = mid + rng.uniform(-2, 2) * w / np.linalg.norm(w)
        centre[2] = rng.uniform(0.5, 4.0)
        scale, offset = 10 ** rng.uniform(-2, 4), rng.uniform(-1e4, 1e4, 3)
        r = _look_at(centre, circle.mean(axis=0))
        u = (circle - centre) @ r
        image[i] = -u[:, :2] / u[:, 2:]
        objects[i] = circle * scale + offset
    return image, objects, z


@pytest.fixture(scope="module")
def strict(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return _build(tmp_path_factory.mktemp("batch"))


@pytest.mark.parametrize(("protocol", "seed"), [(poselib_protocol, 41), (aerial_protocol, 42)])
@pytest.mark.slow
def test_batch_gives_the_solutions_of_the_single_solver(strict: Path, protocol, seed) -> None:
    prob = protocol(100_000, np.random.default_rng(seed))
    batch, single = _run(strict, prob.image, prob.objects, prob.camera_constant)
    _assert_same(batch, single)
    assert single["count"].mean() > 1.0


def test_batch_on_hostile_inputs(strict: Path) -> None:
    batch, single = _run(strict, *_hostile(np.random.default_rng(43)))
    _assert_same(batch, single)
    assert (single["count"] == 0).sum() > 200 and (single["count"] > 0).sum() > 30


@pytest.mark.slow
def test_batch_near_double_roots(strict: Path) -> None:
    """Near-double roots (the quartic's near-real pairs, twin roots, the fallback factor of
    equal depths) go through the lanes' preparation and, where a lane cannot finish, the
    single solver: still the same bytes."""
    batch, single = _run(strict, *_near_double(np.random.default_rng(47), 4_000))
    _assert_same(batch, single)
    assert (single["count"] >= 2).sum() > 1_000


def test_batch_of_one_and_of_odd_sizes(strict: Path) -> None:
    prob = poselib_protocol(37, np.random.default_rng(44))
    for n in (1, 2, 3, 5, 17, 37):
        _assert_same(*_run(strict, prob.image[:n], prob.objects[:n], prob.camera_constant[:n]))


def _sanitizers_available(directory: Path, flags: tuple[str, ...]) -> bool:
    """Whether the compiler builds and runs a trivial program with ``flags``."""
    (directory / "probe.c").write_text("int main(void) { return 0; }\n", encoding="utf-8")
    exe = directory / "probe"
    cmd = [c_export.compiler(), *flags, str(directory / "probe.c"), "-o", str(exe)]
    if subprocess.run(cmd, capture_output=True, check=False).returncode != 0:
        return False
    return subprocess.run([str(exe)], capture_output=True, check=False).returncode == 0


@pytest.mark.slow
def test_batch_under_sanitizers(tmp_path: Path) -> None:
    flags = ("-O1", "-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all")
    if not _sanitizers_available(tmp_path, flags):
        absent("the sanitizer runtime of this compiler (libasan, libubsan)")
    exe = _build(tmp_path, flags)  # a warning of the export under these flags fails here
    prob = aerial_protocol(3_000, np.random.default_rng(45))
    _assert_same(*_run(exe, prob.image, prob.objects, prob.camera_constant))
    _assert_same(*_run(exe, *_hostile(np.random.default_rng(46))))
