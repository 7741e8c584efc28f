"""Case dicts of the executor tests (the quick case, cut down)."""

from __future__ import annotations

import tomllib
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def small_case_dict(laws=("spring",), stresses=("100 kPa",)) -> dict:
    raw = tomllib.loads((REPO / "cases" / "quick.toml").read_text())
    # one specimen: the executors' tests count stages
    raw["study"].update(name="quick_small", laws=list(laws), normal_stresses_pa=list(stresses),
                        seeds=[1])
    raw["shear"]["stop"] = "distance"    # always to shear.distance_m (no stop rule)
    return raw


def tiny_case_dict(stresses=("100 kPa", "200 kPa")) -> dict:
    """The quick case cut down to run in seconds: 120 discs in a 4 x 5 cm box (10 largest
    diameters), the spring law, 0.4 mm of shear in two segments."""
    raw = small_case_dict(stresses=stresses)
    raw["study"].update(name="quick_tiny", sizes=[120])
    raw["box"].update(width_m=0.04, height_m=0.05)
    raw["shear"].update(distance_m=0.0004, segment_m=0.0002)
    raw["output"].pop("visual_tests", None)   # the quick case's name its 200-disc tests
    return raw
