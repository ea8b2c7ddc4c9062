"""The CRS records of a LAS/LAZ header: read, replaced, dropped (laspy headers, pyproj CRSs).

Conventions
-----------
- A CRS record is a (E)VLR of user id ``LASF_Projection`` with record id 2111
  (OGC math-transform WKT), 2112 (OGC CRS WKT), 34735, 34736 or 34737
  (GeoTIFF keys, doubles, ASCII parameters) -- ASPRS LAS 1.4 R15, §2.5.
- Replacing the CRS removes every such record, in the VLRs and in the EVLRs,
  then writes one CRS with laspy's :meth:`laspy.LasHeader.add_crs`: OGC WKT
  for point formats 6-10 and for LAS 1.4 files whose CRS was WKT already,
  and for a CRS without an EPSG code in LAS 1.4, GeoTIFF keys otherwise
  (LAS 1.0-1.3 know only those; a CRS without an EPSG code is then an error).
- The header object is duck-typed (``vlrs``, ``evlrs``, ``add_crs``,
  ``parse_crs``, ``global_encoding``): this module does not import laspy.
"""

from __future__ import annotations

from rotcli.errors import DataError

__all__ = ["CRS_RECORD_IDS", "las_crs", "drop_las_crs", "set_las_crs"]

#: LASF_Projection record ids of the CRS records.
CRS_RECORD_IDS = (2111, 2112, 34735, 34736, 34737)


def _is_crs_record(vlr) -> bool:
    return (getattr(vlr, "user_id", "") == "LASF_Projection"
            and getattr(vlr, "record_id", None) in CRS_RECORD_IDS)


def las_crs(header):
    """The CRS of a laspy header (WKT preferred over GeoTIFF keys), or None.

    Examples
    --------
    >>> import laspy
    >>> h = laspy.LasHeader(point_format=6, version="1.4")
    >>> las_crs(h) is None
    True
    >>> set_las_crs(h, "EPSG:32633"); las_crs(h).to_epsg()
    32633
    """
    from pyproj.exceptions import ProjError

    try:
        return header.parse_crs()
    except (ProjError, ValueError, KeyError) as err:
        raise DataError(f"the CRS record cannot be read: {' '.join(str(err).split())}") from None


def drop_las_crs(header) -> None:
    """Remove every CRS record from the VLRs and EVLRs of ``header``.

    Examples
    --------
    >>> import laspy
    >>> h = laspy.LasHeader(point_format=3, version="1.2")
    >>> set_las_crs(h, "EPSG:32633"); len(h.vlrs)
    2
    >>> drop_las_crs(h); len(h.vlrs)
    0
    """
    for records in (header.vlrs, header.evlrs):
        if records is None:
            continue
        for vlr in [v for v in records if _is_crs_record(v)]:
            records.remove(vlr)


def set_las_crs(header, crs) -> None:
    """Replace the CRS records of ``header`` by ``crs`` (anything :func:`parse_crs` accepts).

    Raises DataError when the CRS cannot be written in this LAS version and
    point format (GeoTIFF keys need a CRS with an EPSG code).

    Examples
    --------
    >>> import laspy
    >>> h = laspy.LasHeader(point_format=3, version="1.2")
    >>> set_las_crs(h, "EPSG:25832"); las_crs(h).to_epsg()
    25832
    >>> try:
    ...     set_las_crs(h, "+proj=tmerc +lon_0=15 +datum=WGS84")
    ... except DataError as err:
    ...     print(str(err)[:40])
    the CRS 'unknown' has no EPSG code, so i
    """
    from rotcli.geodesy.crs import parse_crs

    crs = parse_crs(crs)
    had_wkt = any(_is_crs_record(v) and v.record_id == 2112
                  for v in list(header.vlrs) + list(header.evlrs or []))
    wkt = header.point_format.id >= 6 or (header.version.minor >= 4
                                           and (had_wkt or crs.to_epsg() is None))
    if not wkt and crs.to_epsg() is None:
        # laspy would write GeoTIFF keys saying "unknown": refuse rather than mislabel
        raise DataError(f"the CRS {crs.name!r} has no EPSG code, so it cannot be written as the "
                        f"GeoTIFF keys of a LAS {header.version} file of point format "
                        f"{header.point_format.id} (only LAS 1.4 holds a WKT CRS)")
    drop_las_crs(header)
    header.add_crs(crs, keep_compatibility=not wkt)
