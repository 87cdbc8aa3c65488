"""Arrays checked before any pointer reaches C: shape, dtype and finiteness."""
import numpy as np

from .limits import short_repr

__all__ = ["as_array"]


def as_array(name, value, shape):
    """Return ``value`` as a C-contiguous float64 array of ``shape`` or raise ValueError.

    The message names the argument, the shape expected and what came.
    """
    shape = tuple(shape)
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == shape:
        arr = value  # the common case, without conversion
    else:
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"{name}: expected real numbers of shape {shape}, got {short_repr(value)}") from None
    if arr.shape != shape:
        column = len(shape) == 1 and arr.ndim == 2 and arr.shape in ((shape[0], 1), (1, shape[0]))
        if column:
            arr = arr.reshape(shape)
        else:
            raise ValueError(f"{name}: expected shape {tuple(shape)}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: expected finite values, got {short_repr(arr.tolist())}")
    return np.ascontiguousarray(arr)
