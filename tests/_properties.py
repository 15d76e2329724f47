"""Strategies and the one property of the ``test_properties_*`` suites (issue 13, reliability).

The property, for every public entry point and any input: the call either raises a typed nonholo
error (a subclass of :class:`nonholo.NonholoError`) or returns a correct, finite result (NaN or
infinity only where documented as a sentinel), it never panics (``pyo3_runtime.PanicException``
derives from ``BaseException``, so it is never caught here and fails the test), and it never
mutates its array arguments. Sizes beyond what can be allocated must be refused before anything
is allocated, so those calls only ever raise.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

import numpy as np
from hypothesis import strategies as st

from nonholo import NonholoError, ShapeError

REFUSED = object()
"""What :func:`check_call` returns when the call raised a typed nonholo error."""

EDGE_FLOATS = (
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    1e-300,
    -1e-300,
    5e-324,
    1e300,
    -1e300,
    1.7976931348623157e308,
    1e9,
    -1e9,
    1e154,
    float("nan"),
    float("inf"),
    float("-inf"),
)
"""The values every float argument is tried with: zero, tiny, huge, the world bound, non-finite."""

EDGE_SIZES = (0, -1, 1, 2, 3, 2**31, 2**32, 2**53, 2**62, 2**63, 2**64, 10**12)
"""Sizes (steps, horizons, counts, rows, seeds): zero, negative, small, beyond any allocation and
beyond the integer types of the bindings."""

BAD_DTYPES = (np.bool_, np.complex128, np.str_, np.object_)
"""Array dtypes every entry point refuses with a ``ShapeError``."""


def edge_floats(lo: float = -10.0, hi: float = 10.0) -> st.SearchStrategy[float]:
    """Any float, weighted towards :data:`EDGE_FLOATS` and ordinary values in ``[lo, hi]``."""
    return st.one_of(
        st.sampled_from(EDGE_FLOATS),
        st.floats(lo, hi),
        st.floats(allow_nan=True, allow_infinity=True),
    )


def finite_floats(lo: float = -10.0, hi: float = 10.0) -> st.SearchStrategy[float]:
    """Ordinary finite values in ``[lo, hi]`` (tiny magnitudes included)."""
    return st.one_of(st.floats(lo, hi), st.sampled_from((0.0, 1e-300, -1e-300, lo, hi)))


def edge_sizes(lo: int = -3, hi: int = 20) -> st.SearchStrategy[int]:
    """A size: :data:`EDGE_SIZES` or a small integer in ``[lo, hi]``."""
    return st.one_of(st.sampled_from(EDGE_SIZES), st.integers(lo, hi))


@st.composite
def float_arrays(
    draw: st.DrawFn,
    shape: tuple[int, ...],
    elements: st.SearchStrategy[float] | None = None,
    *,
    bad_shapes: bool = True,
) -> np.ndarray:
    """A float64 array of ``shape``, or (with ``bad_shapes``) of a wrong shape: another ``ndim``, an
    empty batch, a wrong last axis, a batch of the right rows."""
    elements = elements if elements is not None else edge_floats()
    candidates = [shape, (2, *shape), (1, *shape), (0, *shape)]
    if bad_shapes:
        candidates += [(), (*shape, 1), (*shape[:-1], shape[-1] + 1) if shape else (1,), (2, 2, *shape), (0,)]
    return _filled(draw, draw(st.sampled_from(candidates)), elements)


def _filled(draw: st.DrawFn, shape: tuple[int, ...], elements: st.SearchStrategy[float]) -> np.ndarray:
    n = int(np.prod(shape)) if shape else 1
    values = draw(st.lists(elements, min_size=n, max_size=n))
    return np.array(values, dtype=np.float64).reshape(shape)


@st.composite
def batched_pairs(
    draw: st.DrawFn,
    first: tuple[int, ...],
    second: tuple[int, ...],
    elements: st.SearchStrategy[float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Two float64 arrays of rows ``first`` and ``second`` sharing one batch shape (none, 2, 1 or
    empty), for calls whose arguments must agree on it (drawn together, not filtered)."""
    elements = elements if elements is not None else edge_floats()
    batch = draw(st.sampled_from([(), (2,), (1,), (0,)]))
    return _filled(draw, (*batch, *first), elements), _filled(draw, (*batch, *second), elements)


@st.composite
def converted_arrays(draw: st.DrawFn, shape: tuple[int, ...]) -> np.ndarray:
    """An array of ``shape`` with finite values in any dtype the bindings accept or refuse: float16 /
    float32 (widened), integers (exact below 2^53, else refused), bool, complex, str, object."""
    kind = draw(st.sampled_from(["f16", "f32", "int", "bigint", "uint8", "bad"]))
    n = int(np.prod(shape)) if shape else 1
    if kind in ("f16", "f32"):
        vals = draw(
            st.lists(st.floats(-100.0, 100.0, width=16 if kind == "f16" else 32), min_size=n, max_size=n)
        )
        return np.array(vals, dtype=np.float16 if kind == "f16" else np.float32).reshape(shape)
    if kind == "int":
        # Inside the world bound (1e9); exact integers between 1e9 and 2^53: the xfail in
        # test_properties_models.py (int64 and float64 checked differently).
        vals = draw(st.lists(st.integers(-(10**9), 10**9), min_size=n, max_size=n))
        return np.array(vals, dtype=np.int64).reshape(shape)
    if kind == "bigint":
        vals = draw(st.lists(st.integers(-(2**63), 2**63 - 1), min_size=n, max_size=n))
        vals[0] = draw(st.sampled_from([2**53 + 1, -(2**60), 2**63 - 1]))
        return np.array(vals, dtype=np.int64).reshape(shape)
    if kind == "uint8":
        vals = draw(st.lists(st.integers(0, 255), min_size=n, max_size=n))
        return np.array(vals, dtype=np.uint8).reshape(shape)
    dtype = draw(st.sampled_from(BAD_DTYPES))
    base = np.ones(shape)
    if dtype is np.str_:
        return base.astype(str)
    return base.astype(dtype)


def is_finite_tree(value: Any, allow: Iterable[str] = (), path: str = "") -> str | None:
    """The path of the first non-finite float in ``value`` (arrays, floats, tuples, lists, dicts,
    walked recursively), ``None`` when every float is finite. Dict keys in ``allow`` are not
    checked (documented sentinels, e.g. ``inf`` clearance without obstacles)."""
    allow = set(allow)
    if isinstance(value, np.ndarray):
        if value.dtype.kind in "fc" and not np.all(np.isfinite(value)):
            return path or "<array>"
        if value.dtype == object:
            for i, v in enumerate(value.ravel()):
                bad = is_finite_tree(v, allow, f"{path}[{i}]")
                if bad:
                    return bad
        return None
    if isinstance(value, (float, np.floating)):
        return None if np.isfinite(value) else (path or "<float>")
    if isinstance(value, dict):
        for k, v in value.items():
            if k in allow:
                continue
            bad = is_finite_tree(v, allow, f"{path}.{k}")
            if bad:
                return bad
        return None
    if isinstance(value, (tuple, list)):
        for i, v in enumerate(value):
            bad = is_finite_tree(v, allow, f"{path}[{i}]")
            if bad:
                return bad
    return None


def _arrays_in(args: Iterable[Any]) -> list[np.ndarray]:
    return [a for a in args if isinstance(a, np.ndarray)]


def check_call(
    fn: Callable[..., Any], *args: Any, allow: Iterable[str] = (), check_finite: bool = True, **kwargs: Any
) -> Any:
    """Calls ``fn(*args, **kwargs)`` and checks the property: a typed nonholo error (returns
    :data:`REFUSED`) or a finite result (returned); the array arguments unchanged either way.
    Any other exception propagates and fails the test."""
    arrays = _arrays_in([*args, *kwargs.values()])
    copies = [a.copy() for a in arrays]
    try:
        out = fn(*args, **kwargs)
    except NonholoError:
        out = REFUSED
    except (KeyboardInterrupt, SystemExit, GeneratorExit):
        raise
    except BaseException as e:
        # pyo3_runtime.PanicException derives from BaseException, which hypothesis neither
        # shrinks nor reports: turn every untyped outcome into a failure it can shrink.
        raise AssertionError(f"untyped {type(e).__module__}.{type(e).__name__}: {e}") from e
    for a, c in zip(arrays, copies):
        assert a.dtype == c.dtype and a.shape == c.shape, "an input array changed shape or dtype"
        assert np.array_equal(a, c, equal_nan=a.dtype.kind in "fc"), (
            f"an input array was mutated: {c!r} -> {a!r}"
        )
    if out is not REFUSED and check_finite:
        bad = is_finite_tree(out, allow)
        assert bad is None, f"non-finite output at {bad}: {out!r}"[:2000]
    return out


def check_dtype_rule(fn: Callable[[np.ndarray], Any], arr: np.ndarray) -> None:
    """The conversion rule of every array argument (``ARCHITECTURE.md``): float16 / float32 widen,
    integers below 2^53 convert exactly, larger integers are a typed error, bool / complex / str /
    object are a ``ShapeError``. ``fn`` takes the array under test."""
    if arr.dtype.type in BAD_DTYPES:
        try:
            fn(arr)
        except ShapeError:
            return
        raise AssertionError(f"dtype {arr.dtype} was not refused with a ShapeError")
    copy = arr.copy()
    got = check_call(fn, arr)
    assert np.array_equal(arr, copy)
    if arr.dtype.kind in "iu" and np.abs(arr.astype(np.float64)).max(initial=0) >= 2.0**53:
        assert got is REFUSED, "an integer beyond 2^53 was rounded silently"
        return
    want = check_call(fn, arr.astype(np.float64))
    if want is REFUSED or got is REFUSED:
        assert (want is REFUSED) == (got is REFUSED), f"{arr.dtype} and float64 disagree on refusing"
        return
    assert_same(got, want)


def assert_same(a: Any, b: Any) -> None:
    """``a`` and ``b`` hold the same values (recursively; NaN equal to NaN)."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        a, b = np.asarray(a), np.asarray(b)
        assert a.shape == b.shape, (a.shape, b.shape)
        assert np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"), (a, b)
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b)
        for x, y in zip(a, b):
            assert_same(x, y)
    elif isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            assert_same(a[k], b[k])
    elif isinstance(a, float) and np.isnan(a):
        assert isinstance(b, float) and np.isnan(b)
    else:
        assert a == b, (a, b)


def refused(fn: Callable[..., Any], *args: Any, **kwargs: Any) -> bool:
    """True when the call raised a typed nonholo error (any other exception propagates)."""
    return check_call(fn, *args, check_finite=False, **kwargs) is REFUSED
