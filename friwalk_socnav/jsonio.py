"""
Strict JSON for every file and message the package writes: NaN and infinity become null.

Python's json writes bare `NaN`, which is not JSON (jq, browsers, Foxglove refuse it). A
measure that does not exist (no human ever seen: no minimum distance) is null instead.
"""
import json
import math


def jsonable(value):
    """Return `value` with non-finite floats as None and numpy scalars as Python, recursively."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if hasattr(value, 'item') and not isinstance(value, (int, float, str)):
        value = value.item()       # numpy scalar
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def dumps(value, **options):
    """Serialise `value` as strict JSON (json.dumps options, allow_nan refused)."""
    return json.dumps(jsonable(value), allow_nan=False, **options)
