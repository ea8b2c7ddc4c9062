"""JSON for pose files: numbers written as rotcli writes them, and line numbers found again.

Conventions
-----------
- :func:`dumps` writes like ``json.dumps(obj, indent=...)``, but a
  :class:`Raw` value is written as its text (the pose numbers, formatted by
  :func:`rotcli.io.poses.base.numbers`: lossless or ``--precision``, no
  negative zero).  Every other value passes through as ``json`` writes it.
- :func:`load` reads a JSON file, a syntax error becoming ``file:line``.
- :func:`key_lines` finds the line of each ``"key":`` in the text, in order,
  so that an error about the k-th frame or shot can name its line.
"""

from __future__ import annotations

import json
import re

from rotcli.errors import DataError

__all__ = ["Raw", "dumps", "load", "key_lines"]


class Raw(str):
    """Text written into the JSON as is (a number already formatted)."""


def dumps(obj, indent: int = 4, level: int = 0) -> str:
    """JSON text of ``obj`` with :class:`Raw` values written verbatim.

    Examples
    --------
    >>> print(dumps({"a": [Raw("1.0"), 2], "b": "x"}, indent=1))
    {
     "a": [
      1.0,
      2
     ],
     "b": "x"
    }
    """
    pad, inner = " " * (indent * level), " " * (indent * (level + 1))
    if isinstance(obj, Raw):
        return str(obj)
    if isinstance(obj, dict):
        if not obj:
            return "{}"
        items = [f"{inner}{json.dumps(str(k), ensure_ascii=False)}: {dumps(v, indent, level + 1)}"
                 for k, v in obj.items()]
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(obj, (list, tuple)):
        if not obj:
            return "[]"
        if all(isinstance(v, Raw) or not isinstance(v, (dict, list, tuple)) for v in obj) \
                and level >= 2:
            return "[" + ", ".join(dumps(v, indent, level + 1) for v in obj) + "]"
        return "[\n" + ",\n".join(inner + dumps(v, indent, level + 1) for v in obj) + "\n" + pad + "]"
    return json.dumps(obj, ensure_ascii=False)


def load(data: bytes, source: str):
    """Parse a JSON file; a syntax error names its line."""
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise DataError("not UTF-8 text", source=source,
                        line=data[:err.start].count(b"\n") + 1) from None
    try:
        return json.loads(text), text
    except json.JSONDecodeError as err:
        raise DataError(f"not valid JSON: {err.msg}", source=source, line=err.lineno) from None


def key_lines(text: str, key: str) -> list[int]:
    """1-based line of every ``"key":`` in ``text``, in order.

    Examples
    --------
    >>> key_lines('{"a": 1,\\n "b": {"a": 2}}', "a")
    [1, 2]
    """
    out, line, last = [], 1, 0
    for m in re.finditer(r'"' + re.escape(json.dumps(key)[1:-1]) + r'"\s*:', text):
        line += text.count("\n", last, m.start())
        last = m.start()
        out.append(line)
    return out
