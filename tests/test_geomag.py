"""Declination from IGRF (thesis ch. 4.4): the thesis's New York example, Athens on its date, errors."""

import json

import pytest

from pdr_lib.cli.main import main
from pdr_lib.heading.geomag import GeomagError, declination, field_at, parse_date


def test_new_york_october_2008_is_13_degrees_west():
    # The text: 13°7′ W (NOAA, October 2008). IGRF-14 on the 15th: 13.15° W (13°09′), within 0.1°.
    d = declination(40.71, -74.01, "2008-10")
    assert d == pytest.approx(-(13 + 7 / 60), abs=0.1)
    assert d < 0  # west is negative: east positive


def test_athens_on_the_thesis_date_matches_the_simulator():
    # The thesis is dated May 2009, Athens; the simulator's field (sensors.ATHENS_FIELD) is 2009-06-01.
    from pdr_lib.simulate.sensors import ATHENS_FIELD

    f = field_at(37.98, 23.73, "2009-06-01")
    assert f.declination_deg == pytest.approx(ATHENS_FIELD["declination_deg"], abs=0.01)
    assert f.inclination_deg == pytest.approx(ATHENS_FIELD["inclination_deg"], abs=0.01)
    assert f.intensity_uT == pytest.approx(ATHENS_FIELD["intensity_uT"], abs=0.01)
    assert declination(37.98, 23.73, "2009-05") == pytest.approx(3.6, abs=0.1)


def test_declination_changes_over_a_century():
    # London: about 15° W in 1900, near 0 around 2019-2020 (IGRF), east after.
    assert declination(51.5, -0.13, "1900") < -14
    assert abs(declination(51.5, -0.13, "2019-07")) < 1.0


@pytest.mark.parametrize("text", ["2008-13-01", "yesterday", "1899-12-31", "2031", ""])
def test_bad_dates_are_errors(text):
    with pytest.raises(GeomagError, match="date"):
        parse_date(text)


def test_bad_place_is_an_error():
    with pytest.raises(GeomagError, match="latitude"):
        field_at(91, 0, "2009")
    with pytest.raises(GeomagError, match="longitude"):
        field_at(0, float("nan"), "2009")


def test_pdr_declination_json_and_exit_2(capsys):
    assert main(["declination", "40.71", "-74.01", "2008-10-15", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["declination_deg"] == pytest.approx(-13.15, abs=0.01)
    assert main(["declination", "40.71", "-74.01", "2008-10-15"]) == 0
    assert "13°09′ W" in capsys.readouterr().out
    for argv in (["declination", "95", "0", "2009"], ["declination", "north", "0", "2009"],
                 ["declination", "40", "0", "1850-01-01"], ["declination", "40", "0", "2009-02-30"]):
        assert main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("pdr: error:")
