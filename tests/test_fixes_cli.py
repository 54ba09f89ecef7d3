"""`pdr track --fixes`: the smoothed track by default, the causal filter on request."""

import json

import numpy as np

from pdr_lib.cli.main import main
from pdr_lib.io.checkpoints import from_sidecar
from pdr_lib.io.recording import read_recording
from pdr_lib.paths import DATA

WALK = DATA / "ms-indoor" / "5dd3ac0427889b0006b76db6.csv"


def _track(argv, capsys):
    assert main(argv) == 0
    return np.array(json.loads(capsys.readouterr().out)["track"])


def test_pdr_track_fixes_default_is_the_smoothed_track(tmp_path, capsys):
    fixes = [{"t": c["t"], "x": c["x"], "y": c["y"]} for c in from_sidecar(read_recording(WALK).truth)[::3]]
    path = tmp_path / "fixes.json"
    path.write_text(json.dumps(fixes))
    default = _track(["track", str(WALK), "--fixes", str(path), "--json"], capsys)
    smooth = _track(["track", str(WALK), "--fixes", str(path), "--fix-method", "smooth", "--json"], capsys)
    causal = _track(["track", str(WALK), "--fixes", str(path), "--fix-method", "filter", "--json"], capsys)
    np.testing.assert_array_equal(default, smooth)
    assert default.shape == causal.shape and np.abs(default[:, 1:] - causal[:, 1:]).max() > 0.5
    # The causal filter is causal: the rows up to the second fix do not depend on the fixes after it.
    early = _track(["track", str(WALK), "--fixes", str(_write(tmp_path, fixes[:2])), "--fix-method", "filter",
                    "--json"], capsys)
    upto = causal[:, 0] <= fixes[1]["t"]
    np.testing.assert_allclose(early[: upto.sum(), 1:], causal[upto, 1:], atol=1e-9)


def _write(folder, fixes):
    path = folder / "early.json"
    path.write_text(json.dumps(fixes))
    return path
