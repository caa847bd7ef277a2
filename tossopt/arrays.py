"""Small array helpers shared by the value types."""

from __future__ import annotations

from typing import Any

import numpy as np


def readonly(values: Any) -> np.ndarray:
    """A float copy of ``values`` that cannot be written to (for frozen results)."""
    array = np.array(values, dtype=float)
    array.setflags(write=False)
    return array
