"""Checks of the tables the figures draw, before anything is drawn.

Model metrics (``variance_explained``, ``component_variance``, ``relative_variance``) are
fractions 0..1 in the input and are drawn as percent; :func:`check_fraction` refuses a column
that looks like percent already.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from .style import ordered_models

__all__ = ["FRACTION_TOLERANCE", "check_fraction", "check_frame", "metrics_table"]

#: Tolerance above 1 accepted for a fraction before it is taken for a percent value.
FRACTION_TOLERANCE = 1e-6


def check_frame(frame, name: str, columns: Sequence[str], function: str) -> None:
    """Refuse ``frame`` unless it is a DataFrame with rows and every one of ``columns``."""
    if not isinstance(frame, pd.DataFrame):
        raise TypeError(f"{function}: {name} must be a pandas DataFrame, got {type(frame).__name__}")
    missing = [column for column in columns if column not in frame.columns]
    if missing:
        raise ValueError(
            f"{function}: {name} is missing column(s) {', '.join(repr(c) for c in missing)} "
            f"(columns are: {', '.join(map(str, frame.columns))})"
        )
    if frame.empty:
        raise ValueError(f"{function}: {name} has no rows")


def check_fraction(values: np.ndarray, column: str, function: str) -> None:
    """Refuse ``values`` of ``column`` if any finite one exceeds 1: fractions are expected, not percent."""
    finite = values[np.isfinite(values)]
    if finite.size and finite.max() > 1 + FRACTION_TOLERANCE:
        raise ValueError(
            f"{function}: column '{column}' must hold fractions 0..1 (drawn as percent), "
            f"but its maximum is {finite.max():.4g}; is it in percent already?"
        )


def metrics_table(metrics, columns: Sequence[str], function: str) -> pd.DataFrame:
    """Check a metrics table and return it sorted by model order, then component."""
    check_frame(metrics, "metrics", ["model", "components", *columns], function)
    table = metrics.loc[:, ["model", "components", *columns]].copy()
    table["model"] = table["model"].astype(str)
    components = pd.to_numeric(table["components"], errors="coerce").to_numpy(dtype=float)
    if not np.all(np.isfinite(components)) or np.any(components != np.round(components)) or np.any(components < 1):
        raise ValueError(
            f"{function}: column 'components' must hold whole numbers >= 1, "
            f"got {pd.unique(table['components'])[:10].tolist()}"
        )
    table["components"] = components.astype(int)
    duplicated = table.duplicated(["model", "components"])
    if duplicated.any():
        first = table.loc[duplicated].iloc[0]
        raise ValueError(
            f"{function}: metrics has more than one row for model '{first['model']}', "
            f"components {first['components']}"
        )
    for column in columns:
        values = pd.to_numeric(table[column], errors="coerce")
        if (values.isna() & table[column].notna()).any():
            raise ValueError(f"{function}: column '{column}' must be numeric")
        table[column] = values.astype(float)
    rank = {model: position for position, model in enumerate(ordered_models(table["model"]))}
    table["_rank"] = table["model"].map(rank)
    return table.sort_values(["_rank", "components"], kind="stable").drop(columns="_rank")
