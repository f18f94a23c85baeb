"""EN 15302 Annex E: equivalent conicity of the reference dr(y) functions E1..E9 at 3 mm."""

import csv
from pathlib import Path

import numpy as np
import pytest

from railwear.analysis.conicity import equivalent_conicity, harmonic_conicity

DATA = Path(__file__).parents[1] / "data"


def _load():
    lines = [ln for ln in (DATA / "en15302_annexE_deltar.csv").read_text().splitlines() if not ln.startswith("#")]
    cases = {}
    for r in csv.DictReader(lines):
        cases.setdefault(r["case"], ([], []))
        cases[r["case"]][0].append(float(r["y_mm"]) * 1e-3)
        cases[r["case"]][1].append(float(r["delta_r_mm"]) * 1e-3)
    lines = [ln for ln in (DATA / "en15302_annexE_reference_3mm.csv").read_text().splitlines() if not ln.startswith("#")]
    ref = {r["case"]: r for r in csv.DictReader(lines)}
    return {k: (np.array(v[0]), np.array(v[1])) for k, v in cases.items()}, ref


CASES, REF = _load()


@pytest.mark.parametrize("case", [f"E{i}" for i in range(1, 10)])
def test_annex_e_conicity_at_3mm(case):
    """Reference values are printed to 0.001; the integral method on the same dr data must
    reproduce them to rounding (0.0015), well inside the standard's band min(0.05, tan/2)."""
    y, dr = CASES[case]
    te = equivalent_conicity(y, dr, 3e-3)
    ref = float(REF[case]["tan_ge_reference"])
    assert te == pytest.approx(ref, abs=1.5e-3)
    assert float(REF[case]["lower"]) <= te <= float(REF[case]["upper"])


def test_harmonic_linearisation_differs_where_dr_is_nonlinear():
    """Harmonic linearisation agrees with the integral method for near-linear dr (E1) but
    not where dr bends sharply inside the amplitude (E2 has a flat centre)."""
    y, dr = CASES["E1"]
    assert harmonic_conicity(y, dr, 3e-3) == pytest.approx(equivalent_conicity(y, dr, 3e-3), abs=0.005)
    y, dr = CASES["E2"]
    assert harmonic_conicity(y, dr, 3e-3) > equivalent_conicity(y, dr, 3e-3) + 0.02
