"""rotcli.geodesy.operations: operations judged with pyproj's TransformerGroup, areas of use.

The machine-dependent half (is the EGM96 grid installed?) is in
tests/cli/test_crs_operations.py, which builds its own PROJ data directories.
"""

from __future__ import annotations

import pickle

import numpy as np
import pyproj
import pytest

from rotcli.errors import DataError
from rotcli.geodesy import (
    Operation,
    OperationNotBestError,
    area_bounds,
    bounds_text,
    geographic,
    operation_for,
    outside_area,
    reproject,
    require_best,
)

NOT_BEST = Operation("ballpark thing", None, False, "WGS 84", "WGS 84 / UTM zone 32N + EGM96 height",
                     best_name="WGS 84 to EGM96 height (1) + UTM zone 32N", best_accuracy=1.0,
                     missing_grids=("us_nga_egm96_15.tif",))


def test_a_pair_without_grids_is_best_and_matches_pyprojs_own_choice():
    op = operation_for("EPSG:4326", "EPSG:32633", [[15.0, 45.0]])
    t = pyproj.Transformer.from_crs("EPSG:4326", "EPSG:32633", always_xy=True)
    assert op.best and op.name == t.description and op.accuracy == 0.0
    assert op.source == "WGS 84" and op.target == "WGS 84 / UTM zone 33N"
    # a datum change with an accuracy PROJ knows, judged for a point in Bern
    ch = operation_for("EPSG:4326", "EPSG:2056", [[7.44, 46.95]])
    assert ch.accuracy is not None and 0 < ch.accuracy <= 1.0 and "CH1903+" in ch.name


def test_the_verdict_is_pyprojs_transformergroup():
    # whatever is installed here: rotcli's verdict is TransformerGroup's best_available
    import warnings

    from pyproj.transformer import TransformerGroup

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")   # "Best transformation is not available ..."
        group = TransformerGroup("EPSG:4979", "EPSG:32632+5773", always_xy=True)
    op = operation_for("EPSG:4979", "EPSG:32632+5773")
    assert op.best == group.best_available
    assert op.name == group.transformers[0].description
    if not op.best:
        assert op.missing_grids == ("us_nga_egm96_15.tif",)
        assert op.best_name == group.unavailable_operations[0].name


def test_require_best_names_the_grid_and_how_to_get_it():
    require_best(operation_for("EPSG:4326", "EPSG:32633"))   # best: no error
    require_best(None)                                        # no operation: reported elsewhere
    with pytest.raises(OperationNotBestError) as info:
        require_best(NOT_BEST)
    msg = str(info.value)
    assert isinstance(info.value, DataError)
    assert "us_nga_egm96_15.tif" in msg and "not installed" in msg
    assert "pyproj sync --file us_nga_egm96_15.tif" in msg and "projsync" in msg
    assert "PROJ_NETWORK=ON" in msg and "'ballpark thing' (accuracy unknown)" in msg
    assert "(accuracy 1 m)" in msg and "--allow-ballpark" not in msg   # neutral: no flag names
    # it survives a worker process (pickling), operation included
    again = pickle.loads(pickle.dumps(info.value))
    assert str(again) == msg and again.operation == NOT_BEST


def test_reproject_checks_the_operation_and_reports_it():
    seen = []
    out, bad = reproject([[15.0, 45.0]], "EPSG:4326", "EPSG:32633", on_operation=seen.append)
    assert len(seen) == 1 and seen[0].best and not bad.any()
    # no points: nothing to judge, nothing reported
    seen.clear()
    reproject(np.zeros((0, 2)), "EPSG:4326", "EPSG:32633", on_operation=seen.append)
    assert seen == []


def test_geographic_is_the_inverse_projection_in_the_crs_datum():
    pts = np.array([[500000.0, 4982950.4], [612345.6, 5123456.7], [np.nan, 1.0]])
    ll = geographic(pts, "EPSG:32633")
    lon, lat = pyproj.Proj("EPSG:32633")(pts[:2, 0], pts[:2, 1], inverse=True)
    np.testing.assert_allclose(ll[:2], np.column_stack([lon, lat]), rtol=0, atol=1e-9)
    assert np.isnan(ll[2]).all()
    # geographic CRS: the values themselves (x = lon); ECEF: 3 columns needed
    np.testing.assert_array_equal(geographic([[9.0, 45.0, 3.0]], "EPSG:4979"), [[9.0, 45.0]])
    x, y, z = pyproj.Transformer.from_crs("EPSG:4979", "EPSG:4978", always_xy=True).transform(9, 45, 0)
    np.testing.assert_allclose(geographic([[x, y, z]], "EPSG:4978"), [[9.0, 45.0]], atol=1e-9)
    assert geographic([[x, y]], "EPSG:4978") is None
    # a compound CRS: its horizontal part
    np.testing.assert_allclose(geographic([[500000.0, 4982950.4, 10.0]], "EPSG:32633+5773"),
                               geographic([[500000.0, 4982950.4]], "EPSG:32633"), atol=0)


def test_area_bounds_and_text():
    assert area_bounds("EPSG:32632") == (6.0, 0.0, 12.0, 84.0)
    assert area_bounds("EPSG:32632+5773") == (6.0, 0.0, 12.0, 84.0)   # compound: horizontal part
    assert area_bounds("EPSG:4326") == (-180.0, -90.0, 180.0, 90.0)
    assert area_bounds("+proj=tmerc +lon_0=9 +ellps=GRS80") is None
    assert bounds_text((6.0, 0.0, 12.0, 84.0)) == "6°E..12°E, 0°N..84°N"


def test_outside_area_edges_antimeridian_and_wrapped_longitudes():
    b = (6.0, 0.0, 12.0, 84.0)
    ll = [[6.0, 0.0], [12.0, 84.0], [5.999, 10.0], [9.0, -0.001], [9.0, 84.01], [369.0, 45.0],
          [np.nan, 45.0], [45.0, 9.0]]
    np.testing.assert_array_equal(outside_area(ll, b),
                                  [False, False, True, True, True, False, False, True])
    fiji = (172.0, -22.0, -178.0, -12.0)   # crosses 180°
    np.testing.assert_array_equal(outside_area([[178.0, -17.0], [-179.0, -17.0], [0.0, -17.0]], fiji),
                                  [False, False, True])
    assert not outside_area([[1e9, 1e9]], None).any()
