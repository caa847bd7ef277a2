"""The seed paper's published figures (its Fig. 5), read from ``seed_paper.json`` with their source.

The figures are data, not code: the JSON file names where they come from, and the evaluation's
report puts them beside the rebuilt seed's and tossopt's rows.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

PAPER_FILE = Path(__file__).with_name("seed_paper.json")


@dataclass(frozen=True)
class PaperRow:
    """One threshold of the paper's Fig. 5: RMS errors over all targets and over those within 3 m.

    Attributes:
        threshold_deg: the release angle threshold [deg].
        rms_xy, near_rms_xy: [m]. rms_angle_deg, near_rms_angle_deg, rms_phi_deg, near_rms_phi_deg: [deg].
    """

    threshold_deg: float
    rms_xy: float
    rms_angle_deg: float
    rms_phi_deg: float
    near_rms_xy: float
    near_rms_angle_deg: float
    near_rms_phi_deg: float


def paper_source() -> str:
    """Where the figures come from (the paper and its figure)."""
    return str(json.loads(PAPER_FILE.read_text())["source"])


def paper_rows() -> list[PaperRow]:
    """The paper's Fig. 5, one row per threshold (−3°, 0°, +3°, +6°)."""
    rows = json.loads(PAPER_FILE.read_text())["rows"]
    out = []
    for threshold in sorted({r["threshold_deg"] for r in rows}):
        every = next(r for r in rows if r["threshold_deg"] == threshold and r["max_distance_m"] is None)
        near = next(r for r in rows if r["threshold_deg"] == threshold and r["max_distance_m"] is not None)
        out.append(PaperRow(float(threshold), every["xy_m"], every["angle_deg"], every["phi_deg"],
                            near["xy_m"], near["angle_deg"], near["phi_deg"]))
    return out
