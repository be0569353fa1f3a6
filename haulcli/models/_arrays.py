"""Small helpers that keep a model's output the same kind as its input.

pandas is never imported here: a Series can only arrive from a caller that has it.
"""

from __future__ import annotations

import numpy as np


def _is_series(value) -> bool:
    kind = type(value)
    return kind.__name__ == "Series" and kind.__module__.startswith("pandas")


def nan_where(values, condition):
    """``values`` with NaN wherever ``condition`` is true, of the same kind as ``values``.

    A float stays a float, an ndarray an ndarray, a Series a Series with its index.
    """
    if _is_series(values):
        return values.mask(np.asarray(condition, dtype=bool))
    out = np.where(condition, np.nan, values)
    return out if out.ndim else float(out)


def like(result, template):
    """Give ``result`` (an ndarray or scalar) the kind of ``template``."""
    if _is_series(template):
        return type(template)(np.asarray(result), index=template.index, name=template.name)
    result = np.asarray(result)
    return result if result.ndim else result[()]
