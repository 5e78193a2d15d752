"""P3POptions: validated per field, passed as ``options=``, and honoured by every entry point."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import resection
from resection import P3POptions, compiled
from resection.bench import poselib_protocol

IMAGE6 = np.array([[0.1, 0.2], [-0.3, 0.1], [0.2, -0.25], [-0.1, -0.3], [0.3, 0.3], [0.0, 0.1]])


def _six_points() -> tuple[np.ndarray, np.ndarray]:
    """Six object points seen at IMAGE6 from the origin (R = I), at depths 5 to 7.5."""
    depth = np.linspace(5.0, 7.5, 6)
    return IMAGE6, np.column_stack([IMAGE6, -np.ones(6)]) * depth[:, None]


def test_is_default_tells_every_field() -> None:
    """``is_default`` decides whether the compiled solver may be used: any field off its
    default makes it false."""
    assert P3POptions().is_default
    for change in (
        {"rotation": "cayley"},
        {"half_turn_remedy": False},
        {"backward_tolerance": 1e-9},
    ):
        assert not P3POptions(**change).is_default, change


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("rotation", "cayly"),
        ("rotation", None),
        ("half_turn_remedy", 1),
        ("half_turn_remedy", "yes"),
        ("backward_tolerance", -1e-12),
        ("backward_tolerance", float("nan")),
        ("backward_tolerance", "1e-12"),
        ("backward_tolerance", True),
    ],
)
def test_bad_field_is_a_value_error_naming_it(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=rf"^{field}: "):
        P3POptions(**{field: value})


def test_options_are_frozen() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        P3POptions().rotation = "cayley"  # type: ignore[misc]


@pytest.mark.parametrize("entry", ["p3p", "p3p_batch", "resect"])
def test_options_must_be_p3poptions(entry: str) -> None:
    image, objects = _six_points()
    args = {
        "p3p": (image[:3], objects[:3], 1.0),
        "p3p_batch": (image[None, :3], objects[None, :3], 1.0),
        "resect": (image, objects, 1.0),
    }[entry]
    with pytest.raises(ValueError, match=r"^options: expected a P3POptions"):
        getattr(resection, entry)(*args, options={"rotation": "cayley"})


def test_compiled_backend_refuses_other_options() -> None:
    """The C solver implements the defaults only: asked for explicitly with other options it
    refuses (in every entry point, so resect passes its options on), and "auto" picks numpy."""
    image, objects = _six_points()
    cayley = P3POptions(rotation="cayley")
    assert resection.resolve_backend("auto", options=cayley) == "numpy"
    for call in (
        lambda: resection.p3p(image[:3], objects[:3], 1.0, backend="compiled", options=cayley),
        lambda: resection.p3p_batch(
            image[None, :3], objects[None, :3], 1.0, backend="compiled", options=cayley
        ),
        lambda: resection.resect(image, objects, 1.0, backend="compiled", options=cayley),
    ):
        with pytest.raises(ValueError, match=r"^options: the compiled solver implements"):
            call()
    if compiled.available():  # the defaults, stated explicitly, still use the C solver
        assert resection.resolve_backend("auto", options=P3POptions()) == "compiled"


def test_options_reach_the_numpy_driver() -> None:
    """The Cayley route's rotations differ from the alignment's in the last bits (a different
    computation), and "auto" with the Cayley options is exactly the numpy backend's Cayley
    route: so the options arrive, and the backend choice follows them."""
    prob = poselib_protocol(200, np.random.default_rng(3))
    args = (prob.image, prob.objects, 1.0)
    cayley = P3POptions(rotation="cayley")
    aligned = resection.p3p_batch(*args, backend="numpy")
    paper = resection.p3p_batch(*args, backend="numpy", options=cayley)
    auto = resection.p3p_batch(*args, options=cayley)
    assert np.array_equal(aligned.valid, paper.valid)
    assert not np.array_equal(aligned.rotation, paper.rotation)
    for field in ("rotation", "centre", "scales", "valid"):
        assert np.array_equal(getattr(auto, field), getattr(paper, field)), field
