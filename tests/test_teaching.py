"""Notebook plumbing: figures written only when switched on, byte-stable; checks assert only at defaults."""

import pytest

from pdr_lib import paths, teaching
from pdr_lib.plots import style as plotting


def _figure():
    fig, ax = plotting.figure()
    ax.plot([0, 1, 2], [0, 1, 0])
    return fig


@pytest.fixture
def figures_dir(tmp_path, monkeypatch):
    monkeypatch.setattr(paths, "FIGURES", tmp_path)
    monkeypatch.setattr(plotting, "FIGURES", tmp_path)
    monkeypatch.setattr(plotting, "figure_path", lambda n: tmp_path / f"fig-{n}.png")
    monkeypatch.setattr(plotting, "table_path", lambda n: tmp_path / f"table-{n}.csv")
    monkeypatch.delenv(plotting.WRITE_ENV, raising=False)
    yield tmp_path
    plotting.write_figures(None)


def test_save_figure_writes_nothing_unless_switched_on(figures_dir):
    import pandas as pd

    plotting.save_figure(_figure(), "t", source="simulated: test")
    plotting.save_table(pd.DataFrame({"a": [1.0]}), "t")
    assert list(figures_dir.iterdir()) == []


def test_environment_switch_writes_byte_stable_png(figures_dir, monkeypatch):
    monkeypatch.setenv(plotting.WRITE_ENV, "1")
    plotting.save_figure(_figure(), "t", source="simulated: test")
    first = (figures_dir / "fig-t.png").read_bytes()
    plotting.save_figure(_figure(), "t", source="simulated: test")
    assert (figures_dir / "fig-t.png").read_bytes() == first
    assert first.startswith(b"\x89PNG")


def test_explicit_switch_overrides_environment(figures_dir, monkeypatch):
    monkeypatch.setenv(plotting.WRITE_ENV, "1")
    plotting.write_figures(False)
    plotting.save_figure(_figure(), "t", source="simulated: test")
    assert not (figures_dir / "fig-t.png").exists()
    plotting.write_figures(True)
    monkeypatch.setenv(plotting.WRITE_ENV, "0")
    plotting.save_figure(_figure(), "t", source="simulated: test")
    assert (figures_dir / "fig-t.png").exists()


def test_checks_assert_at_defaults(capsys):
    seed, rate = 1, 20.0
    check = teaching.Checks({"seed": seed, "rate": rate}, seed=1, rate=20.0)
    assert check.at_defaults
    assert check.close("distance", 10.02, 10.0, tol=0.05)
    with pytest.raises(AssertionError, match="distance"):
        check.close("distance", 10.2, 10.0, tol=0.05)
    with pytest.raises(AssertionError):
        check.equal("steps", 137, 138)
    with pytest.raises(AssertionError):
        check.between("F1", 1.2, 0.0, 1.0)
    with pytest.raises(AssertionError):
        check.close("nan", float("nan"), 0.0, tol=1.0)
    assert check.allclose("errors", [1.0, 2.05], [1.0, 2.0], atol=0.1)
    with pytest.raises(AssertionError, match="errors"):
        check.allclose("errors", [1.0, 2.5], [1.0, 2.0], atol=0.1)
    with pytest.raises(AssertionError):
        check.allclose("errors", [1.0], [1.0, 2.0], atol=0.1)
    out = capsys.readouterr().out
    assert "defaults" in out  # the status line of the parameters cell
    assert "ok" not in out.split("\n", 1)[1]  # a passing check prints no receipt: the reader sees results


def test_checks_report_and_skip_when_a_parameter_changed(capsys):
    check = teaching.Checks({"seed": 2}, seed=1)
    assert not check.at_defaults and check.changed == {"seed": 2}
    assert check.close("distance", 10.2, 10.0, tol=0.05) is False  # reported, not raised
    assert check.equal("steps", 138, 138) is True
    assert check.skipped == 2
    out = capsys.readouterr().out
    assert "seed=2 (default 1)" in out and "DIFF distance" in out and "not asserted" in out


def test_checks_name_a_parameter_that_is_not_defined():
    with pytest.raises(NameError, match="seed"):
        teaching.Checks({}, seed=1)


def test_remeasure_mode_lists_a_failed_check_instead_of_raising(capsys, monkeypatch):
    monkeypatch.setenv(teaching.REMEASURE_ENV, "1")
    check = teaching.Checks({"seed": 1}, seed=1)
    assert check.close("distance", 10.2, 10.0, tol=0.05) is False  # listed, not raised
    assert "FAIL distance = 10.2" in capsys.readouterr().out
    monkeypatch.delenv(teaching.REMEASURE_ENV)
    with pytest.raises(AssertionError):
        check.close("distance", 10.2, 10.0, tol=0.05)
