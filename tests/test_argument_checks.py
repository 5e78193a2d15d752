"""Options of resect, resect_classical and P3POptions: every bad value is a ValueError naming the
argument, never an OverflowError, a TypeError or a silent acceptance; masked data hidden in
lists is refused like a masked array."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

import resection
from resection import studies

IMAGE, OBJECTS, _, CENTRE = studies.aerial_scene(np.random.default_rng(1), n=8)
HUGE = 10**400

RESECT = [
    ({"max_iterations": 2**31}, r"^max_iterations: at most 1000000"),
    ({"max_iterations": 0}, r"^max_iterations: must be a positive integer"),
    ({"max_iterations": 2.0}, r"^max_iterations: must be a positive integer"),
    ({"max_iterations": True}, r"^max_iterations: must be a positive integer"),
    ({"ransac": True, "confidence": HUGE}, r"^confidence: .*beyond the float64 range"),
    ({"ransac": True, "confidence": Fraction(HUGE, 3)}, r"^confidence: .*beyond the float64"),
    ({"ransac": True, "confidence": "0.99"}, r"^confidence: .*string"),
    ({"ransac": True, "confidence": True}, r"^confidence: .*boolean"),
    ({"ransac": True, "confidence": [0.9]}, r"^confidence: expected a number"),
    ({"ransac": True, "confidence": 1.0}, r"^confidence: must be in \(0, 1\)"),
    ({"ransac": True, "confidence": None}, r"^confidence: "),
    ({"ransac": True, "seed": True}, r"^seed: must be a non-negative integer"),
    ({"ransac": True, "seed": [1, np.True_]}, r"^seed: must be a non-negative integer"),
    ({"ransac": True, "seed": -1}, r"^seed: not a valid random seed"),
    ({"ransac": True, "seed": "a"}, r"^seed: not a valid random seed"),
    ({"ransac": True, "threshold": [1.0, 2.0]}, r"^threshold: expected a number"),
    ({"ransac": True, "threshold": HUGE}, r"^threshold: .*beyond the float64 range"),
]


@pytest.mark.parametrize(("options", "message"), RESECT)
def test_resect_options(options: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        resection.resect(IMAGE, OBJECTS, 153.0, **options)


@pytest.mark.parametrize("value", [2**31, HUGE, 0, -3, 1.5, None, "20", True])
def test_classical_max_iterations(value: object) -> None:
    with pytest.raises(ValueError, match=r"^max_iterations: "):
        resection.resect_classical(IMAGE, OBJECTS, 153.0, CENTRE, np.zeros(3), max_iterations=value)


@pytest.mark.parametrize("value", [HUGE, Fraction(HUGE, 7), float("nan"), -1, True, "1e-3", None])
def test_backward_tolerance(value: object) -> None:
    with pytest.raises(ValueError, match=r"^backward_tolerance: must be a number"):
        resection.P3POptions(backward_tolerance=value)


@pytest.mark.parametrize("value", [0, 1e-3, 7, Fraction(1, 3), float("inf"), np.float32(1e-4)])
def test_backward_tolerance_takes_any_real_at_least_zero(value: object) -> None:
    assert resection.P3POptions(backward_tolerance=value).backward_tolerance == float(value)


def _masked() -> np.ma.MaskedArray:
    return np.ma.array(IMAGE[:3], mask=[[0, 0], [1, 0], [0, 0]])


@pytest.mark.parametrize(
    "hide",
    [list, tuple, lambda m: [list(row) for row in m], lambda m: [m[0], m[1].data, m[2].data]],
)
@pytest.mark.parametrize("call", ["p3p", "resect"])
def test_masked_data_in_lists_is_refused(hide, call: str) -> None:
    image = hide(_masked())
    with pytest.raises(ValueError, match=r"^image_points: not a real array .*mask"):
        if call == "p3p":
            resection.p3p(image, OBJECTS[:3], 153.0)
        else:
            resection.resect([*image, *IMAGE[3:]], OBJECTS, 153.0)


BAD_VALUES = [None, "x", [1.0, 2.0], np.array([1.0, 2.0]), True, HUGE, -1, 0, float("nan"),
              object(), 1.5]  # fmt: skip
CALLS = {
    "p3p": (lambda **k: resection.p3p(IMAGE[:3], OBJECTS[:3], 153.0, **k), ["backend"]),
    "p3p_batch": (
        lambda **k: resection.p3p_batch(IMAGE[None, :3], OBJECTS[None, :3], 153.0, **k),
        ["backend", "threads"],
    ),
    "resect": (
        lambda **k: resection.resect(IMAGE, OBJECTS, 153.0, **k),
        ["backend", "ransac", "refine_pose", "ransac_iterations", "principal_point"],
    ),
    "resect_classical": (
        lambda **k: resection.resect_classical(IMAGE, OBJECTS, 153.0, CENTRE, np.zeros(3), **k),
        ["angle_tolerance", "centre_tolerance", "principal_point"],
    ),
    "Camera": (
        lambda **k: resection.Camera(
            **{"fx": 1e3, "fy": 1e3, "cx": 0.0, "cy": 0.0, "y_axis": "down", **k}
        ),
        ["fx", "k1", "y_axis"],
    ),
    "P3POptions": (lambda **k: resection.P3POptions(**k), ["rotation", "half_turn_remedy"]),
    "matrix_to_opk": (lambda **k: resection.rotations.matrix_to_opk(np.eye(3), **k), ["tol"]),
}


@pytest.mark.parametrize(
    ("call", "option"), [(c, o) for c, (_, opts) in CALLS.items() for o in opts]
)
def test_every_bad_option_value_is_a_value_error_naming_the_option(call: str, option: str) -> None:
    f = CALLS[call][0]
    refused = []
    for value in BAD_VALUES:
        try:
            f(**{option: value})
        except ValueError as exc:
            assert str(exc).startswith((option, "fx, fy")), (value, str(exc))
            refused.append(value)
        # (some values are fine for some options: 1.5 is a tolerance, 0 a coefficient)
    # and no option takes a string of letters or an arbitrary object
    wrong_everywhere = [BAD_VALUES[1], BAD_VALUES[9]]
    assert all(any(v is r for r in refused) for v in wrong_everywhere), refused
