"""The exception hierarchy of nonholo.

Every error raised by the library is a :class:`NonholoError`; each concrete class also subclasses
the builtin exception a Python user would expect, so ``except ValueError`` keeps working:

========================  ==================  ==========================================
class                     builtin base        raised for
========================  ==================  ==========================================
:class:`ShapeError`       ``ValueError``      wrong array shape or dtype (the message
                                              names the expected and the received shape)
:class:`ParameterError`   ``ValueError``      a parameter out of range, NaN or infinity
                                              (the message names the field)
:class:`UnsupportedError` ``TypeError``       an unsupported combination or object type
:class:`SolverError`      ``RuntimeError``    a singular map, a failed solve, an internal
                                              error
========================  ==================  ==========================================

The native extension raises exactly these classes (it imports them from this module).
"""

from __future__ import annotations

__all__ = ["NonholoError", "ParameterError", "ShapeError", "SolverError", "UnsupportedError"]


class NonholoError(Exception):
    """Base class of every nonholo error."""


class ShapeError(NonholoError, ValueError):
    """An array argument has the wrong shape or dtype."""


class ParameterError(NonholoError, ValueError):
    """A parameter is out of its valid range, NaN or infinite."""


class UnsupportedError(NonholoError, TypeError):
    """The requested combination (or object type) is not supported."""


class SolverError(NonholoError, RuntimeError):
    """A numerical method failed (singular map, failed solve) or an internal error occurred."""
