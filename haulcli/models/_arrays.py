"""Small helpers that keep a model's output the same kind as its input."""

from __future__ import annotations

import numpy as np
import pandas as pd


def nan_where(values, condition):
    """``values`` with NaN wherever ``condition`` is true, of the same kind as ``values``.

    A float stays a float, an ndarray an ndarray, a Series a Series with its index.
    """
    if isinstance(values, pd.Series):
        return values.mask(np.asarray(condition, dtype=bool))
    out = np.where(condition, np.nan, values)
    return out if out.ndim else float(out)


def like(result, template):
    """Give ``result`` (an ndarray or scalar) the kind of ``template``."""
    if isinstance(template, pd.Series):
        return pd.Series(np.asarray(result), index=template.index, name=template.name)
    result = np.asarray(result)
    return result if result.ndim else result[()]
