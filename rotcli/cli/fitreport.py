"""What ``rotcli fit`` prints and writes: parameters, their statistics, residuals.

Conventions
-----------
- Outputs: ``key value…`` lines when piped, rich tables on a terminal,
  ``--format json`` (the parameter file), ``--format proj`` (the PROJ step),
  ``-o PARAMS.json``, ``--residuals FILE`` (``id,dx,dy,dz,d,outlier``; 2-D:
  ``id,dx,dy,d,outlier``).
- Units: translations, residuals, RMSE and σ₀ in the target's units (m);
  angles and their standard deviations in ``--units``; the scale as a
  factor and as ppm, its standard deviation in ppm.
- ``--precision N`` is N decimals for lengths.  Angles and the scale get the
  decimals that resolve 10⁻ᴺ (m) over the extent L of the points (largest
  distance of a source point from the centroid, at least 1), plus one guard
  digit: angles ``ceil(N + log10 L − log10(units per radian)) + 1``, the
  factor ``ceil(N + log10 L) + 1`` (ppm: 6 fewer), quaternions as radians;
  standard deviations one decimal more than their parameter.  So a scale of
  1.000208 on a 100 m network at ``--precision 3`` prints ``1.0002080``, never
  ``1.0002``.  Without ``--precision``: the shortest exact text everywhere.
"""

from __future__ import annotations

import math

import click
import numpy as np

from rotcli.cli.output import format_number, format_row, print_table, stdout_is_terminal
from rotcli.math.units import AngleUnit, HALF_TURN, from_radians

__all__ = ["FitReport", "write_fit_outputs"]


def _clamp(d: float) -> int:
    return int(min(max(d, 0), 17))


class FitReport:
    """The numbers of one fit, formatted per quantity (module docstring)."""

    def __init__(self, *, planar, similarity, result, stats, ids, units: AngleUnit, precision,
                 extent: float):
        self.planar = planar
        self.similarity = similarity
        self.result = result
        self.stats = stats
        self.ids = ids
        self.units = units
        self.precision = precision
        log_l = math.log10(max(extent, 1.0))
        if precision is None:
            self.d_len = self.d_ang = self.d_rad = self.d_fac = self.d_ppm = None
        else:
            per_rad = HALF_TURN[units] / math.pi
            self.d_len = precision
            self.d_ang = _clamp(math.ceil(precision + log_l - math.log10(per_rad)) + 1)
            self.d_rad = _clamp(math.ceil(precision + log_l) + 1)
            self.d_fac = self.d_rad
            self.d_ppm = _clamp(self.d_fac - 6)

    def _std_digits(self, d):
        return None if d is None else min(d + 1, 17)

    # ------------------------------------------------------------ values
    def angles(self) -> np.ndarray:
        rot = self.similarity.rotation
        return np.atleast_1d(rot.as_angle(self.units)) if self.planar else rot.as_opk(self.units)

    def std_parts(self):
        """(translation std, angle std in units, scale std in ppm or None)."""
        st = self.stats
        k = 2 if self.planar else 3
        t = st.std[:k]
        ang = from_radians(st.std[k:k + (1 if self.planar else 3)], self.units)
        s = st.std_of("scale") if "scale" in st.names else None
        return t, np.atleast_1d(ang), s

    def extras(self) -> dict:
        """The statistics keys of the parameter file (JSON: NaN written as null)."""
        st, res = self.stats, self.result
        t, ang, s = self.std_parts()
        names = ("tx", "ty") if self.planar else ("tx", "ty", "tz")
        std = dict(zip(names, map(_json, t)))
        std.update(dict(zip(("angle",) if self.planar else ("omega", "phi", "kappa"),
                            map(_json, ang))))
        if s is not None:
            std["scale_ppm"] = _json(s)
        out = {"rmse": res.rmse, "max_residual": res.max_residual, "points": res.points,
               "rmse_horizontal": st.rmse_horizontal}
        if not self.planar:
            out["rmse_vertical"] = st.rmse_vertical
        out.update({"sigma0": _json(st.sigma0), "redundancy": st.redundancy, "std": std,
                    "outlier_k": st.outlier_k,
                    "outliers": [i for i, flag in zip(self.ids, st.outliers) if flag]})
        return out

    # ------------------------------------------------------------ text
    def lines(self) -> list[tuple[str, str]]:
        """``(key, value text)`` pairs, in the order printed."""
        res, st, sim = self.result, self.stats, self.similarity
        t_std, a_std, s_std = self.std_parts()
        ds = self._std_digits
        out = []
        if self.planar:
            out.append(("angle", format_row(self.angles(), self.d_ang)))
        else:
            out.append(("opk", format_row(self.angles(), self.d_ang)))
        out.append(("units", str(self.units)))
        if not self.planar:
            out.append(("quat", format_row(sim.rotation.as_quat(), self.d_rad)))
        k = 2 if self.planar else 3
        out += [("translation", format_row(sim.translation[:k], self.d_len)),
                ("scale", format_number(sim.scale, self.d_fac)),
                ("scale_ppm", format_number((sim.scale - 1.0) * 1e6, self.d_ppm)),
                ("sigma0", _num(st.sigma0, self.d_len)),
                ("redundancy", str(st.redundancy)),
                ("std_translation", format_row(t_std, ds(self.d_len))),
                ("std_angle" if self.planar else "std_opk", format_row(a_std, ds(self.d_ang)))]
        if s_std is not None:
            out.append(("std_scale_ppm", format_number(s_std, ds(self.d_ppm))))
        out += [("rmse", format_number(res.rmse, self.d_len)),
                ("rmse_horizontal", format_number(st.rmse_horizontal, self.d_len))]
        if not self.planar:
            out.append(("rmse_vertical", format_number(st.rmse_vertical, self.d_len)))
        out += [("max_residual", format_number(res.max_residual, self.d_len)),
                ("points", str(res.points)),
                ("outlier_k", format_number(st.outlier_k)),
                ("outliers", str(int(np.count_nonzero(st.outliers))))]
        return out

    def residual_names(self) -> list[str]:
        return ["id", "dx", "dy"] + ([] if self.planar else ["dz"]) + ["d", "outlier"]

    def residual_rows(self):
        r = self.result.residuals   # |d| without overflow at any magnitude (1e160² is inf)
        norms = np.hypot(np.hypot(r[:, 0], r[:, 1]), r[:, 2]) if r.shape[1] == 3 else \
            np.hypot(r[:, 0], r[:, 1])
        for ident, res, n, flag in zip(self.ids, self.result.residuals, norms,
                                       self.stats.outliers):
            yield ident, res, float(n), bool(flag)


def _json(v):
    return None if v is None or not math.isfinite(float(v)) else float(v)


def _num(v, digits):
    return "nan" if v is None else format_number(v, digits)


def write_fit_outputs(report: FitReport, fmt, params_out, residuals_out) -> None:
    """Every output of one fit: ``-o``, ``--residuals`` and stdout in ``fmt``."""
    from rotcli.io import atomic_outputs, write_table
    from rotcli.io.params import Params, params_to_json

    params = Params(report.similarity, report.extras())

    def residual_table(out) -> None:
        rows = [[ident, *res.tolist(), n, int(flag)]
                for ident, res, n, flag in report.residual_rows()]
        write_table(out, report.residual_names(), rows, precision=report.precision)

    # -o and --residuals: both files appear, or neither (one commit for the two)
    files = [] if params_out is None else [params_out]
    if residuals_out not in (None, "-"):
        files.append(residuals_out)
    with atomic_outputs(*files) as handles:
        sinks = dict(zip(files, handles))
        if params_out is not None:
            sinks[params_out].write(params_to_json(params, report.units).encode("utf-8"))
        if residuals_out not in (None, "-"):
            residual_table(sinks[residuals_out])
    if residuals_out == "-":
        residual_table("-")
    if fmt == "json":
        click.echo(params_to_json(params, report.units), nl=False)
        return
    if fmt == "proj":
        from rotcli.io.projstring import to_proj

        click.echo(to_proj(report.similarity))
        return
    d = report.d_len
    if fmt is None and stdout_is_terminal():
        title = "X ≈ T + s·R(α)·x" if report.planar else "X ≈ T + s·R·x"
        print_table(title, ["", "value"], [[k, v] for k, v in report.lines()])
        print_table(f"residuals X − ({title[4:]})", report.residual_names(),
                    [[ident, *(format_number(v, d) for v in res), format_number(n, d),
                      "yes" if flag else ""] for ident, res, n, flag in report.residual_rows()])
        return
    for key, value in report.lines():
        click.echo(f"{key} {value}")
    click.echo(" ".join(report.residual_names()))
    for ident, res, n, flag in report.residual_rows():
        click.echo(f"{ident} {format_row(res, d)} {format_number(n, d)} {int(flag)}")
