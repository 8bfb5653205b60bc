"""A small TOML writer for the case builder: top-level dicts become ``[sections]``, deeper
dicts inline tables, lists arrays. Values are str, bool, int, float, list, dict."""

import json
import math
import re

_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(k):
    k = str(k)
    return k if _BARE.match(k) else json.dumps(k)


def _value(v, where):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, dict):
        inner = ", ".join(f"{_key(k)} = {_value(x, f'{where}.{k}')}" for k, x in v.items())
        return "{ " + inner + " }" if inner else "{}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x, f"{where}[{i}]") for i, x in enumerate(v)) + "]"
    if hasattr(v, "tolist"):  # numpy scalars and arrays
        return _value(v.tolist(), where)
    raise TypeError(f"{where}: cannot write a {type(v).__name__} to a case file")


def dumps(doc):
    """TOML text of ``doc`` (a dict of top-level keys)."""
    head, sections = [], []
    for k, v in doc.items():
        if v is None:
            continue
        if isinstance(v, dict):
            sections.append(f"\n[{_key(k)}]")
            sections.extend(
                f"{_key(kk)} = {_value(vv, f'{k}.{kk}')}" for kk, vv in v.items() if vv is not None
            )
        else:
            head.append(f"{_key(k)} = {_value(v, k)}")
    return "\n".join(head + sections) + "\n"
