"""Named exceptions of rover_wbc and cheap input checks for the hot path.

Every error the library raises on bad input derives from :class:`RoverWbcError`,
so a caller can catch all of them at once; the ones about bad values also
derive from :class:`ValueError`. Each carries the diagnostics a caller needs
(the offending name, the expected and actual shape, the indices of the
non-finite entries) as attributes as well as in its message.

The helpers :func:`check_vector`, :func:`check_matrix`, :func:`check_finite`
and :func:`check_scalar` are meant for per-cycle use: on a valid float64
array they cost one copy and a finiteness test (the sum of a small array is
finite exactly when every entry is, unless it overflows, in which case the
entries are tested one by one).
"""

from __future__ import annotations

import math

import numpy as np

_F64 = np.dtype(np.float64)
_SUM_TEST_MAX = 64
"""Largest size whose finiteness is tested by summing a Python list."""


class RoverWbcError(Exception):
    """Base class of every error raised by rover_wbc."""


class ShapeError(RoverWbcError, ValueError):
    """An array does not have the expected shape.

    Attributes:
        name: Name of the offending argument.
        expected: Expected shape (a tuple of ints).
        actual: Actual shape (a tuple of ints).
    """

    def __init__(self, name: str, expected: tuple, actual: tuple) -> None:
        """Build the error from the argument name and the two shapes."""
        self.name = name
        self.expected = tuple(expected)
        self.actual = tuple(actual)
        super().__init__(f'{name}: expected shape {self.expected}, got {self.actual}')


class NonFiniteError(RoverWbcError, ValueError):
    """An array or scalar holds NaN or infinite entries.

    Attributes:
        name: Name of the offending argument.
        indices: Tuple of index tuples of the non-finite entries (at most 10
            are listed in the message; all are kept here).
    """

    def __init__(self, name: str, indices: tuple) -> None:
        """Build the error from the argument name and the bad indices."""
        self.name = name
        self.indices = tuple(tuple(int(k) for k in i) for i in indices)
        shown = ', '.join(str(i) for i in self.indices[:10])
        more = '' if len(self.indices) <= 10 else f' and {len(self.indices) - 10} more'
        super().__init__(f'{name}: non-finite entries at index {shown}{more}')


class ConfigError(RoverWbcError, ValueError):
    """A configuration value (file, dict or constructor argument) is invalid."""


class TrajectoryError(RoverWbcError, ValueError):
    """A trajectory is malformed or queried outside its domain."""


class InfeasibleError(RoverWbcError):
    """A requested motion or command cannot be realised (e.g. singular system)."""


class BusFaultError(RoverWbcError):
    """A field bus device (EtherCAT, CAN) reported a fault or stopped answering.

    Attributes:
        device: Name of the faulty device.
    """

    def __init__(self, device: str, message: str = '') -> None:
        """Build the error from the device name and an optional detail."""
        self.device = device
        detail = f': {message}' if message else ''
        super().__init__(f'bus fault on device {device!r}{detail}')


def _raise_non_finite(name: str, a: np.ndarray) -> None:
    bad = np.argwhere(~np.isfinite(a))
    raise NonFiniteError(name, tuple(tuple(i) for i in bad) if a.ndim else ((),))


def _as_float_array(name: str, x) -> np.ndarray:
    if type(x) is np.ndarray and x.dtype == _F64:
        return x
    try:
        return np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ShapeError(name, ('numeric',), (type(x).__name__,)) from exc


def _check_all_finite(name: str, a: np.ndarray) -> None:
    """Raise NonFiniteError if ``a`` holds NaN or infinite entries."""
    if a.size <= _SUM_TEST_MAX:
        # A sum of finite numbers is finite unless it overflows; NaN and ±inf propagate.
        if math.isfinite(sum(a.ravel().tolist())):
            return
    if not np.isfinite(a).all():
        _raise_non_finite(name, a)


def check_vector(name: str, x, size: int) -> np.ndarray:
    """Return ``x`` as a read-only float64 copy of shape ``(size,)``.

    Args:
        name: Argument name used in error messages.
        x: Array-like input.
        size: Required length.

    Returns:
        A new read-only float64 array of shape ``(size,)``.

    Raises:
        ShapeError: If ``x`` is not numeric or its shape is not ``(size,)``.
        NonFiniteError: If ``x`` holds NaN or infinite entries.
    """
    a = _as_float_array(name, x)
    if a.shape != (size,):
        raise ShapeError(name, (size,), a.shape)
    _check_all_finite(name, a)
    out = a.copy()
    out.flags.writeable = False
    return out


def check_matrix(name: str, x, shape: tuple) -> np.ndarray:
    """Return ``x`` as a read-only float64 copy of the given 2-D (or n-D) shape.

    Args:
        name: Argument name used in error messages.
        x: Array-like input.
        shape: Required shape, e.g. ``(4, 4)``.

    Returns:
        A new read-only float64 array of shape ``shape``.

    Raises:
        ShapeError: If the shape differs.
        NonFiniteError: If ``x`` holds NaN or infinite entries.
    """
    a = _as_float_array(name, x)
    if a.shape != tuple(shape):
        raise ShapeError(name, tuple(shape), a.shape)
    _check_all_finite(name, a)
    out = a.copy()
    out.flags.writeable = False
    return out


def check_finite(name: str, x) -> np.ndarray:
    """Return ``x`` as a read-only float64 copy of any shape, rejecting non-finite entries.

    Raises:
        ShapeError: If ``x`` is not numeric.
        NonFiniteError: If ``x`` holds NaN or infinite entries.
    """
    a = _as_float_array(name, x)
    _check_all_finite(name, a)
    out = a.copy()
    out.flags.writeable = False
    return out


def check_scalar(name: str, x) -> float:
    """Return ``x`` as a finite Python float.

    Raises:
        ShapeError: If ``x`` is not a number or a 0-d array.
        NonFiniteError: If ``x`` is NaN or infinite.
    """
    if type(x) is float:
        v = x
    elif isinstance(x, float | int) and not isinstance(x, bool):
        v = float(x)
    else:
        a = _as_float_array(name, x)
        if a.shape != ():
            raise ShapeError(name, (), a.shape)
        v = float(a)
    if not math.isfinite(v):
        raise NonFiniteError(name, ((),))
    return v


def read_only(a: np.ndarray) -> np.ndarray:
    """Mark ``a`` read-only in place and return it (for arrays the caller built)."""
    a.flags.writeable = False
    return a


class ProtocolError(RoverWbcError, ValueError):
    """A field bus value violates its protocol (e.g. a statusword that is no CiA 402 state)."""


class MessageError(RoverWbcError, ValueError):
    """A message received from outside (a ROS topic) is malformed: names, sizes, frame or age."""
