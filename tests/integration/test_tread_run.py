"""A 2-D (tread) run end to end: lateral impulses spread the wear along the wheel axis."""

import subprocess
import sys

import numpy as np
import xarray as xr


def test_tread_run_with_impulses_writes_a_lateral_dataset_and_figure(tmp_path):
    config = tmp_path / "tread.toml"
    config.write_text("""
[model]
lateral = true
lateral_damping = 514.0
impulse_std = 3000.0
impulse_seed = 2
[surface]
representation = "tread"
nodes = 256
lateral_nodes = 13
lateral_min = -0.03
[collection]
warmup = 0.2
min_window = 2.0
[outer]
scheme = "heun"
step = 0.1
final_time = 0.3
""")
    out = tmp_path / "run"
    done = subprocess.run([sys.executable, "-m", "railwear.cli", "run", str(config), "--out", str(out), "--quiet"],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    ds = xr.open_dataset(out / "results.nc")
    assert ds["radius"].dims == ("step", "lateral", "angle")
    np.testing.assert_allclose(ds["lateral"].values, -0.03 + 0.005 * np.arange(13), atol=1e-15)
    depth = -(ds["radius"].values[-1] - ds["radius"].values[0]).mean(axis=1)
    # Damped lateral motion driven by random pulses: the wear is spread over the middle of
    # the tread (|y| <= 15 mm), the most at the centre, none at the edges (30 mm out).
    assert depth.argmax() in (5, 6, 7)
    assert np.count_nonzero(depth > 0.1 * depth.max()) >= 3
    assert depth[0] < 0.01 * depth.max() and depth[-1] < 0.01 * depth.max()
    plotted = subprocess.run([sys.executable, "-m", "railwear.cli", "plot", str(out)], capture_output=True, text=True)
    assert plotted.returncode == 0, plotted.stderr
    assert (out / "figures" / "lateral_wear.png").exists()
