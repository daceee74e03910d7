"""Boresight footprints (Figure 7.5) and the target position (7.9)."""

import math

import numpy as np
import pytest

from toolbox.errors import ToolboxInputError
from toolbox.guidance.footprint import Earth, boresight_intersection, footprint, footprints, target_ecef
from toolbox.orbit.constants import OMEGA_EARTH, R_EARTH


@pytest.mark.parametrize("earth", [Earth.sphere(), Earth.wgs84()], ids=["sphere", "wgs84"])
def test_nadir_footprint_is_the_subpoint(earth):
    rng = np.random.default_rng(0)
    for _ in range(20):
        lat, lon = rng.uniform(-89, 89), rng.uniform(-179, 179)
        r_E = target_ecef(lon, lat, earth)
        r = r_E * (1.0 + 700e3 / np.linalg.norm(r_E))
        f = footprint(r, -r, 0.0, earth)
        assert f is not None
        assert abs(f.lat_deg - lat) < 1e-9 and abs(f.lon_deg - lon) < 1e-9
        assert np.linalg.norm(f.point_E - r_E) < 1e-6  # metres
        x = f.point_E
        assert abs(x[0] ** 2 / earth.a**2 + x[1] ** 2 / earth.a**2 + x[2] ** 2 / earth.b**2 - 1.0) < 1e-12


def test_earth_rotation_moves_the_footprint_west():
    r = np.array([R_EARTH + 600e3, 0.0, 0.0])
    f = footprint(r, -r, 3600.0)
    assert abs(f.lon_deg + math.degrees(OMEGA_EARTH * 3600.0)) < 1e-9


def test_no_intersection():
    r = np.array([R_EARTH + 600e3, 0.0, 0.0])
    assert footprint(r, r, 0.0) is None  # zenith
    assert footprint(r, [0.0, 0.0, 1.0], 0.0) is None  # horizontal, past the limb
    limb = math.asin(R_EARTH / (R_EARTH + 600e3))  # nadir angle of the limb
    assert footprint(r, [-math.cos(limb - 1e-4), math.sin(limb - 1e-4), 0.0], 0.0) is not None
    assert footprint(r, [-math.cos(limb + 1e-4), math.sin(limb + 1e-4), 0.0], 0.0) is None
    assert boresight_intersection(np.array([1e6, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])) is None  # inside
    lat, lon, pts, hit = footprints([0.0, 0.0], [r, r], [-r, r])
    assert hit.tolist() == [True, False] and np.isnan(lat[1]) and np.isnan(pts[1]).all() and lat[0] == 0.0


@pytest.mark.parametrize("lat,lon,field", [(90.5, 0.0, "reference.lat"), (-91.0, 0.0, "reference.lat"),
                                           (0.0, 360.0, "reference.lon"), (0.0, -180.5, "reference.lon")])
def test_target_rejects_bad_coordinates(lat, lon, field):
    with pytest.raises(ToolboxInputError) as exc:
        target_ecef(lon, lat)
    assert exc.value.field == field


def test_target_ecef_7_9():
    assert np.allclose(target_ecef(0.0, 0.0), [R_EARTH, 0.0, 0.0])
    assert np.allclose(target_ecef(-180.0, 0.0), [-R_EARTH, 0.0, 0.0], atol=1e-6)
    assert np.allclose(target_ecef(359.0, 90.0), [0.0, 0.0, R_EARTH], atol=1e-6)
    assert np.isclose(np.linalg.norm(target_ecef(0.0, 90.0, Earth.wgs84())), Earth.wgs84().b)
