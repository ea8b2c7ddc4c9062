"""RowResult.notices: reported once per file and reason, with the count and the first line."""

import io

import numpy as np
import pytest

from rotcli.io import RowResult, process_points


@pytest.mark.parametrize("path", ["auto", "slow"])
@pytest.mark.parametrize("workers", [0, 2])
def test_a_notice_is_reported_once_with_its_count_and_first_line(path, workers):
    rows = [f"P{i},{i}.5,{2 * i},3" for i in range(200)]
    data = ("id,x,y,z\n# a comment\n" + "\n".join(rows) + "\n").encode()
    flagged = {i for i in range(200) if i % 7 == 3 or i > 190}
    skipped_rows = {150}

    def move(values):
        i = (values[:, 0] - 0.5).astype(int)
        odd = np.isin(i, sorted(flagged))
        return RowResult(values + 1.0, invalid=np.isin(i, sorted(skipped_rows)),
                         invalid_reason="bad", notices=[(odd, "odd point"), (i < 0, "never")])

    reports = []
    out = io.BytesIO()
    from rotcli.io import PointFileOptions
    process_points(io.BytesIO(data), out, move, options=PointFileOptions(skip_invalid=True),
                   report=reports.append, _path=path, _chunk_size=256, _workers=workers)
    notes = [r for r in reports if r.startswith("warning:")]
    kept = flagged - skipped_rows
    # line of row i: 1 header + 1 comment + (i + 1)
    assert notes == [f"warning: <stdin>:{min(kept) + 3}: odd point ({len(kept)} rows, this the first)"]
    assert out.getvalue().count(b"\n") == 201   # header, comment, 199 rows: notices write nothing


def test_no_notice_without_flagged_rows():
    reports = []
    process_points(io.BytesIO(b"1,2,3\n"), io.BytesIO(),
                   lambda v: RowResult(v, notices=[(np.zeros(len(v), bool), "x")]),
                   report=reports.append)
    assert reports == []
