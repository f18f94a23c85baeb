"""The wheelset kernel against its recorded outputs (tests/data/wheelset_kernel_reference.npz).

The file holds the inputs (parameter array, packed contact table, t, state) and the outputs
(dydt and every aux record) of ``wheelset_rhs`` as it was before its evaluation cost was cut
(main at 532ea1e, written by tools/wheelset_kernel_reference.py): the wheelset's conformance
states and 201 states of the S1002/UIC60 flange-contact hunting limit cycle (60 m/s, soft
suspension) with Polach, and every 5th of those with falling friction, FASTSIM, the elastic
normal contact and the spin degree of freedom. A rewrite that keeps the model must give the
same numbers: to 1e-12 of each entry (the rewrite only reorders or shares computations, so
the differences are a few ulps; 1e-12 leaves room for a cube root by cbrt instead of
pow(x, 1/3), which differ by an ulp, amplified by the cancellations of the force sums).
A change of the model itself must regenerate the file (and say so).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from railwear.models import wheelset_kernel as K

DATA = Path(__file__).resolve().parents[2] / "data" / "wheelset_kernel_reference.npz"
RTOL = 1e-12


def _cases():
    with np.load(DATA) as data:
        stored = {key: data[key] for key in data.files}
    return stored, [str(label) for label in stored["labels"]]


STORED, LABELS = _cases()


def _relative_difference(new: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """|new - ref| / |ref| per entry; an entry that is exactly 0 must stay exactly 0."""
    scale = np.abs(ref)
    diff = np.abs(new - ref)
    return np.where(scale > 0.0, diff / np.where(scale > 0.0, scale, 1.0), np.where(diff > 0.0, np.inf, 0.0))


@pytest.mark.parametrize("label", LABELS)
def test_kernel_equals_the_recorded_kernel(label):
    params = STORED[f"{label}/params"]
    table = STORED["table/" + str(STORED[f"{label}/table"])]
    times, states = STORED[f"{label}/t"], STORED[f"{label}/y"]
    ref_dydt, ref_aux = STORED[f"{label}/dydt"], STORED[f"{label}/aux"]
    worst = 0.0
    for i in range(len(times)):
        dydt = np.zeros(ref_dydt.shape[1])
        aux = np.zeros(ref_aux.shape[1])
        K.wheelset_rhs(float(times[i]), np.ascontiguousarray(states[i]), params, 3, table, dydt, aux)
        rel = np.concatenate([_relative_difference(dydt, ref_dydt[i]), _relative_difference(aux, ref_aux[i])])
        worst = max(worst, float(rel.max()))
        assert rel.max() <= RTOL, (f"{label}, state {i}: entry {int(rel.argmax())} (dydt first, then aux) "
                                   f"differs by {rel.max():.3g} of itself")
    print(f"{label}: largest relative difference {worst:.3g}")
