"""Volume balance: the units add up to the shell minus what was deliberately removed."""

from __future__ import annotations

from brickwork.verify.solids import LoadedUnit

BUDGET_TOL_PCT = 0.5
SHELL_TOL_PCT = 0.1


def check_budget(
    units: dict[str, LoadedUnit],
    totals: dict,
    mm_per_unit: float,
    nominal_shell_mm3: float | None,
):
    """Compare the sum of file volumes with the manifest's budget.

    expected = shell_volume - removed_void - removed_label - notch_clearance
    (manifest ``totals``, in manifest units^3, converted to mm^3); the sum of
    file volumes must be within 0.5 % of it. ``nominal_shell_mm3`` - the sum of
    the nominal cell volumes recomputed from the design, or None when the cells
    could not be rebuilt - must be within 0.1 % of ``shell_volume``.

    Returns ``(figures, failures)``; figures (mm^3): volume_sum,
    expected_volume, budget_error_pct, shell_volume, shell_volume_recomputed,
    shell_error_pct.
    """
    failures: list[str] = []
    cube = mm_per_unit ** 3
    shell = float(totals["shell_volume"]) * cube
    removed = sum(float(totals[k]) for k in ("removed_void", "removed_label", "notch_clearance")) * cube
    expected = shell - removed
    volume_sum = sum(u.volume for u in units.values() if u.read_error is None)
    err = 100.0 * (volume_sum - expected) / expected if expected > 0 else float("inf")
    if not abs(err) <= BUDGET_TOL_PCT:
        failures.append(
            f"budget: units add up to {volume_sum:.6g} mm^3, expected {expected:.6g} mm^3 "
            f"(shell - void - label - notch clearance); off by {err:+.3f} % (limit {BUDGET_TOL_PCT} %)"
        )
    shell_err = None
    if nominal_shell_mm3 is not None:
        shell_err = 100.0 * (nominal_shell_mm3 - shell) / shell if shell > 0 else float("inf")
        if not abs(shell_err) <= SHELL_TOL_PCT:
            failures.append(
                f"budget: nominal cells recomputed from the design add up to {nominal_shell_mm3:.6g} mm^3, "
                f"the manifest's shell_volume is {shell:.6g} mm^3; off by {shell_err:+.3f} % "
                f"(limit {SHELL_TOL_PCT} %)"
            )
    figures = {
        "volume_sum": volume_sum,
        "expected_volume": expected,
        "budget_error_pct": err,
        "shell_volume": shell,
        "shell_volume_recomputed": nominal_shell_mm3,
        "shell_error_pct": shell_err,
    }
    return figures, failures
