"""rotcli.io.las: LAS/LAZ streamed through a transform, checked point by point with laspy."""

import os
import sys

import numpy as np
import pytest

laspy = pytest.importorskip("laspy")
pytest.importorskip("lazrs")

from scipy.spatial.transform import Rotation as SciRot  # noqa: E402

from rotcli.errors import DataError  # noqa: E402
from rotcli.io import RowResult  # noqa: E402
from rotcli.io.las import LasOptions, process_las, require_laspy  # noqa: E402
from tests.lasutil import make_las, xyz  # noqa: E402

KEPT = ("intensity", "return_number", "number_of_returns", "classification", "refl")


def rotate(angles_deg, t=(0.0, 0.0, 0.0)):
    m = SciRot.from_euler("XYZ", angles_deg, degrees=True).as_matrix()   # independent oracle
    return lambda v: v @ m.T + np.asarray(t)


@pytest.mark.parametrize("ext,version,pf", [(".las", "1.2", 3), (".laz", "1.2", 1),
                                             (".laz", "1.4", 6), (".las", "1.4", 7)])
def test_points_dimensions_and_records_kept(tmp_path, ext, version, pf):
    src = make_las(tmp_path / f"in{ext}", version=version, point_format=pf)
    dst = tmp_path / f"out{ext}"
    f = rotate([1.2, -0.7, 35.5], (10.0, -20.0, 5.0))
    summary = process_las(src, dst, f, options=LasOptions(chunk_points=128))
    a, b = laspy.read(src), laspy.read(dst)
    want = f(xyz(a))
    got = xyz(b)
    assert summary.points == len(a.points) == len(b.points) == 500
    scales = np.asarray(b.header.scales)
    assert np.all(np.abs(got - want) <= scales / 2 + 1e-9)
    assert summary.max_error == pytest.approx(np.abs(got - want).max(), abs=1e-9)
    for name in KEPT:
        assert np.array_equal(np.asarray(a[name]), np.asarray(b[name])), name
    if "gps_time" in a.point_format.dimension_names:
        assert np.array_equal(a.gps_time, b.gps_time)
    assert b.header.version == a.header.version and b.header.point_format.id == pf
    assert b.header.are_points_compressed == (ext == ".laz")
    def records(las):
        return [(v.user_id, v.record_id, v.record_data_bytes()) for v in las.header.vlrs
                if type(v).__name__ != "LasZipVlr"]
    assert records(b) == records(a)
    assert b.header.parse_crs() == a.header.parse_crs()
    assert np.allclose(b.header.mins, got.min(axis=0)) and np.allclose(b.header.maxs, got.max(axis=0))
    assert list(b.header.number_of_points_by_return[:2]) == \
        list(a.header.number_of_points_by_return[:2])


@pytest.mark.parametrize("ext", [".las", ".laz"])
def test_chunk_size_does_not_change_the_points(tmp_path, ext):
    src = make_las(tmp_path / f"in{ext}", n=1000)
    f = rotate([0, 0, 30])
    process_las(src, tmp_path / f"a{ext}", f, options=LasOptions(chunk_points=97))
    process_las(src, tmp_path / f"b{ext}", f, options=LasOptions(chunk_points=1 << 20))
    a, b = laspy.read(tmp_path / f"a{ext}"), laspy.read(tmp_path / f"b{ext}")
    assert np.array_equal(a.points.array, b.points.array)
    if ext == ".las":   # (LAZ: the compressed bytes depend on how points were handed over)
        assert (tmp_path / "a.las").read_bytes() == (tmp_path / "b.las").read_bytes()


def test_header_offset_kept_when_every_point_fits(tmp_path):
    src = make_las(tmp_path / "in.las")
    s = process_las(src, tmp_path / "out.las", lambda v: v + [1.0, 2.0, 3.0])
    assert not s.offset_changed
    assert tuple(laspy.read(tmp_path / "out.las").header.offsets) == (500000.0, 4200000.0, 0.0)


def test_offset_rechosen_when_the_header_one_does_not_fit(tmp_path):
    src = make_las(tmp_path / "in.las")
    f = rotate([0, 0, 90])       # (x, y) -> (-y, x): -4.2e6 is 8.4e9 mm from +4.2e6
    s = process_las(src, tmp_path / "out.las", f)
    out = laspy.read(tmp_path / "out.las")
    assert s.offset_changed and np.allclose(out.header.offsets, [-4200000.0, 500000.0, 0.0])
    assert np.all(np.abs(xyz(out) - f(xyz(laspy.read(src)))) <= 0.0005 + 1e-9)


def test_stale_header_bounds_fall_back_to_a_measuring_pass(tmp_path):
    src = make_las(tmp_path / "in.las")
    las = laspy.read(src)
    las.header.mins = [0.0, 0.0, 0.0]
    las.header.maxs = [1.0, 1.0, 1.0]     # lies: the corners say the header offset is fine
    data = las.points.array.copy()
    with open(src, "rb+") as fh:          # rewrite only the header's bounds
        las.header.offsets = np.array([500000.0, 4200000.0, 0.0])
    stale = tmp_path / "stale.las"
    with laspy.open(stale, mode="w", header=las.header) as w:
        w.write_points(las.points)
    raw = bytearray(stale.read_bytes())
    import struct
    raw[179:179 + 48] = struct.pack("<6d", 1, 0, 1, 0, 1, 0)   # max x, min x, max y, ... (LAS 1.2)
    stale.write_bytes(bytes(raw))
    assert laspy.read(stale).header.maxs[0] == 1.0 and len(data) == 500
    f = lambda v: v + [3e6, 0, 0]   # noqa: E731  -- 3e6 m more than the header offset holds
    s = process_las(stale, tmp_path / "out.las", f)
    out = laspy.read(tmp_path / "out.las")
    assert s.offset_changed
    assert np.all(np.abs(xyz(out) - f(xyz(laspy.read(src)))) <= 0.0005 + 1e-9)


def test_given_scale_and_offset(tmp_path):
    src = make_las(tmp_path / "in.las")
    s = process_las(src, tmp_path / "out.las", lambda v: v,
                    options=LasOptions(scale=(0.01, 0.01, 0.01), offset=(500000, 4200000, 0)))
    out = laspy.read(tmp_path / "out.las")
    assert tuple(out.header.scales) == (0.01,) * 3
    assert s.max_error <= 0.005 + 1e-9 and s.max_error > 0.001


def test_point_outside_int32_with_the_given_offset_names_it(tmp_path):
    src = make_las(tmp_path / "in.las", n=10)
    def f(v):
        v = v.copy()
        if len(v) == 10:
            v[6, 0] = 3e6   # point 7: 2.5e6 m from the offset, at 1 mm, is beyond 2^31
        return v
    with pytest.raises(DataError, match=r"in.las: point 7: x = 3000000.0 does not fit the "
                       r"32-bit integers of LAS with scale 0.001 and offset 500000.0"):
        process_las(src, tmp_path / "out.las", f,
                    options=LasOptions(offset=(500000, 4200000, 0)))
    assert os.listdir(tmp_path) == ["in.las"]


def test_no_offset_fits_is_an_error_naming_the_point(tmp_path):
    src = make_las(tmp_path / "in.las", n=10)
    def f(v):
        v = v.copy()
        if len(v) == 10:
            v[3, 1] = 1e9   # point 4: the y span is ~1e9 m, 1e12 mm > 2^32
        return v
    with pytest.raises(DataError, match=r"point 4: y = 1000000000.0: the points span"):
        process_las(src, tmp_path / "out.las", f)
    assert os.listdir(tmp_path) == ["in.las"]


def test_invalid_points_error_or_skipped(tmp_path):
    src = make_las(tmp_path / "in.laz", n=20)
    def f(v):
        bad = np.zeros(len(v), bool)
        if len(v) == 20:
            bad[[4, 9]] = True
        return RowResult(v, invalid=bad, invalid_reason="PROJ cannot transform this point")
    with pytest.raises(DataError, match="in.laz: point 5: PROJ cannot transform this point"):
        process_las(src, tmp_path / "out.laz", f)
    reports = []
    s = process_las(src, tmp_path / "out.laz", f, options=LasOptions(skip_invalid=True),
                    report=reports.append)
    assert s.points == 18 and s.skipped == 2 and len(reports) == 2 and "point 10" in reports[1]
    a, b = laspy.read(src), laspy.read(tmp_path / "out.laz")
    keep = np.ones(20, bool)
    keep[[4, 9]] = False
    assert np.array_equal(a.intensity[keep], b.intensity) and b.header.point_count == 18
    with pytest.raises(DataError, match="point 1: invalid point"):
        process_las(src, tmp_path / "nan.laz", lambda v: v * np.nan)


def _cut(path, n):
    data = path.read_bytes()
    path.write_bytes(data[:n])
    return path


@pytest.mark.parametrize("damage", ["truncated", "garbage", "empty_file", "header_only",
                                    "points_cut", "no_points"])
def test_bad_files_one_line_and_nothing_written(tmp_path, damage):
    src = make_las(tmp_path / ("in.laz" if damage != "points_cut" else "in.las"), n=2000)
    if damage == "truncated":
        _cut(src, src.stat().st_size // 2)
    elif damage == "garbage":
        src.write_bytes(b"not a las file at all" * 20)
    elif damage == "empty_file":
        src.write_bytes(b"")
    elif damage == "header_only":
        _cut(src, 100)
    elif damage == "points_cut":   # whole points missing at the end: laspy reads fewer silently
        size = laspy.read(src).header.point_format.size
        _cut(src, src.stat().st_size - 700 * size)
    else:
        header = laspy.read(src).header
        with laspy.open(src, mode="w", header=header):
            pass
    out = tmp_path / "out.laz"
    out.write_bytes(b"old")
    with pytest.raises(DataError) as info:
        process_las(src, out, lambda v: v)
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(str(src))
    if damage == "points_cut":
        assert "truncated: the header announces 2000 points, the file holds 1300" in msg
    if damage == "no_points":
        assert "no points" in msg
    assert out.read_bytes() == b"old"
    assert sorted(os.listdir(tmp_path)) == sorted([src.name, "out.laz"])


def test_writing_over_the_input_is_refused(tmp_path):
    src = make_las(tmp_path / "in.las", n=5)
    with pytest.raises(DataError, match="refusing to write over the input"):
        process_las(src, src, lambda v: v)


def test_evlrs_kept(tmp_path):
    src = make_las(tmp_path / "in.las", version="1.4", point_format=6)
    las = laspy.read(src)
    from laspy.vlrs.vlrlist import VLRList

    las.evlrs = VLRList([laspy.VLR(user_id="rotcli_test", record_id=7, description="evlr",
                                   record_data=b"\x01\x02\x03")])
    las.write(src)
    process_las(src, tmp_path / "out.laz", lambda v: v + 1.0)
    out = laspy.read(tmp_path / "out.laz")
    assert [(e.user_id, e.record_id, e.record_data) for e in out.evlrs] == \
        [("rotcli_test", 7, b"\x01\x02\x03")]


def test_without_laspy_one_line_saying_what_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "laspy", None)
    with pytest.raises(DataError, match=r"pip install 'rotcli\[las\]'"):
        require_laspy()


def test_notices_once_per_file_and_skips_once_despite_a_measuring_pass(tmp_path):
    src = make_las(tmp_path / "in.las", n=30)

    def f(v):
        out = v.copy()
        bad = np.zeros(len(v), bool)
        far = np.zeros(len(v), bool)
        if len(v) == 30:
            bad[[2]] = True
            far[[5, 6, 7]] = True
            out[:, 0] += 3e6   # beyond the header's offset, unseen by the corners: a retry
        notes = [(far, "outside the area of use of --to-crs")]
        return RowResult(out, invalid=bad, invalid_reason="PROJ cannot", notices=notes)
    reports = []
    s = process_las(src, tmp_path / "out.las", f, options=LasOptions(skip_invalid=True),
                    report=reports.append)
    assert s.offset_changed and s.points == 29
    assert reports == [f"skipped: {src}: point 3: PROJ cannot",
                       f"warning: {src}: point 6: outside the area of use of --to-crs "
                       "(3 points, this the first)"]
