"""Generated point files for the differential tests of the engine's paths
(compiled, affine, numpy, reference): delimiters, CRLF, spaces around numbers,
comments, blank lines, and hostile number texts."""

from hypothesis import strategies as st

NUM = st.one_of(
    st.floats(-1e7, 1e7).map(lambda v: "%.3f" % v),
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
    st.integers(-10 ** 20, 10 ** 20).map(str),
    st.floats(-1e3, 1e3).map(lambda v: "%.6e" % v),
    st.sampled_from(["-0", "0.0", "-0.000", ".5", "1.", "+2", "inf", "-inf", "nan", "1e-310"]),
)
TEXT = st.text(alphabet="ab x#", max_size=6)


@st.composite
def point_files(draw):
    delim = draw(st.sampled_from([",", ";", "\t", " "]))
    crlf = draw(st.booleans())
    spaced = draw(st.booleans()) and delim != " "
    lines = []
    for _ in range(draw(st.integers(1, 30))):
        kind = draw(st.integers(0, 9))
        if kind == 0:
            lines.append("# " + draw(TEXT))
        elif kind == 1:
            lines.append(draw(st.sampled_from(["", "  ", "\t"])))
        else:
            nums = [draw(NUM) for _ in range(3)]
            if spaced:
                nums = [f" {t} " for t in nums]
            label = draw(TEXT).replace(" ", "_").replace("#", "h") or "p"
            extra = [label] if delim == " " else [draw(TEXT).replace("#", "")]
            lines.append(delim.join(["P" + label] + nums + extra))
    end = "\r\n" if crlf else "\n"
    d = {",": ",", ";": ";", "\t": "\t", " ": " "}[delim]
    return (end.join(lines) + end).encode(), d
