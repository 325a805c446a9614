"""Reading numeric CSV tables with a header, with errors that name the file and line."""

from __future__ import annotations

import csv
import math
import os

import numpy as np

from ..core.errors import BadInput


def read_table(
    path: str | os.PathLike,
    *,
    required: list[str] | tuple[str, ...],
    text_columns: tuple[str, ...] = (),
) -> dict[str, np.ndarray]:
    """Columns of a CSV file by header name.

    Numeric columns become float arrays (an empty cell is NaN); ``text_columns``
    stay strings. Raises ``BadInput`` naming the file and line for a missing file,
    a missing column, a ragged row or a cell that is not a number.
    """
    try:
        with open(path, newline="", encoding="utf-8") as fh:
            rows = list(csv.reader(fh))
    except FileNotFoundError:
        raise BadInput(f"{path}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise BadInput(f"{path}: cannot read ({exc})") from None
    if not rows:
        raise BadInput(f"{path}: empty file")
    header = [h.strip() for h in rows[0]]
    missing = [c for c in required if c not in header]
    if missing:
        raise BadInput(f"{path}:1: missing column(s) {', '.join(missing)}")
    body = [r for r in rows[1:] if any(cell.strip() for cell in r)]
    if not body:
        raise BadInput(f"{path}: no data rows")
    columns: dict[str, list] = {h: [] for h in header}
    for lineno, row in enumerate(body, start=2):
        if len(row) != len(header):
            raise BadInput(f"{path}:{lineno}: {len(row)} cells for {len(header)} columns")
        for name, cell in zip(header, row, strict=True):
            cell = cell.strip()
            if name in text_columns:
                columns[name].append(cell)
                continue
            try:
                columns[name].append(float(cell) if cell else np.nan)
            except ValueError:
                raise BadInput(
                    f"{path}:{lineno}: column {name}: {cell!r} is not a number"
                ) from None
    return {
        k: (np.asarray(v, dtype=str) if k in text_columns else np.asarray(v, dtype=float))
        for k, v in columns.items()
    }


def format_rows(header: list[str], columns: list, fmt: list[str]) -> str:
    """CSV text from equal-length columns; NaN becomes an empty cell."""
    cells = [_column_cells(col, f) for col, f in zip(columns, fmt, strict=True)]
    lines = [",".join(header), *(",".join(row) for row in zip(*cells, strict=True))]
    return "\n".join(lines) + "\n"


def _column_cells(column, f: str) -> list[str]:
    """One column's cells: text as is, numbers formatted with ``f``, NaN/inf empty."""
    values = np.asarray(column)
    if values.dtype.kind in "USO":
        return [
            str(v) if isinstance(v, str) else (format(v, f) if math.isfinite(v) else "")
            for v in values.tolist()
        ]
    return [format(v, f) if math.isfinite(v) else "" for v in values.astype(float).tolist()]
