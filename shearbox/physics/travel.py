"""The box's travel in steps: how many steps carry the moving half a distance at V dt a
step, its start-up ramp included. The decks' shear plan and every cost count the same
steps from here."""

from __future__ import annotations


def ramp_steps(ramp_m: float | None, step_m: float) -> int:
    """The steps of a start-up ramp over ``ramp_m`` of travel (0 for none): the box's
    speed rises linearly over R steps, so it travels (R + 1) / 2 steady steps' worth, and
    R = 2 ramp_m / (V dt) makes that ramp_m to within one step."""
    return round(2.0 * ramp_m / step_m) if ramp_m else 0


def steps_to_travel(distance_m: float, step_m: float, ramp_steps: int = 0) -> float:
    """The steps that carry the box ``distance_m`` at ``step_m`` a step (V dt). A ramp over
    R steps moves it V dt k / R in its step k: (R + 1) / 2 steps' travel where the steady
    box would move R, so the box gets there (R - 1) / 2 steps later."""
    late = (ramp_steps - 1) / 2 if ramp_steps else 0.0
    return distance_m / step_m + late
