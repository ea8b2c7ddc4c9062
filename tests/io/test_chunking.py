"""chunks(): whole lines, nothing lost or reordered, as many lines as fit, line numbers right."""

from __future__ import annotations

import io

from hypothesis import given, settings
from hypothesis import strategies as st

from rotcli.io.chunking import chunks
from rotcli.io.layout import Reader

LINES = st.lists(st.binary(max_size=50).map(lambda b: b.replace(b"\n", b"x")), max_size=30)


@settings(max_examples=400, deadline=None)
@given(LINES, st.booleans(), st.integers(0, 60), st.integers(1, 64), st.integers(1, 9))
def test_chunks_are_the_greedy_packing_of_whole_lines(lines, final_newline, head, size, first):
    data = b"\n".join(lines) + (b"\n" if final_newline and lines else b"")
    head = min(head, len(data))   # what the prologue left in its buffer
    got = list(chunks(Reader(io.BytesIO(data[head:])), data[:head], size, first_line=first,
                      numbered=True))
    parts = [c for c, _ in got]
    assert b"".join(parts) == data
    assert all(parts)
    line = first
    for i, (chunk, number) in enumerate(got):
        assert number == line   # the number of the chunk's first line
        line += chunk.count(b"\n")
        last = i == len(got) - 1
        # whole lines: only the file's last line may lack its newline, and it is alone
        assert chunk.endswith(b"\n") or (last and b"\n" not in chunk)
        if chunk.endswith(b"\n") and len(chunk) <= size and not last:
            # as many lines as fit: the next whole line would not have
            rest = data[sum(map(len, parts[:i + 1])):]
            nl = rest.find(b"\n")
            if nl >= 0:
                assert len(chunk) + nl + 1 > size
        if len(chunk) > size:   # only a line longer than the chunk makes a longer one
            assert chunk.find(b"\n") + 1 > size or b"\n" not in chunk[:-1]
