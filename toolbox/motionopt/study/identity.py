"""The identity of a study point: `point_hash` of its resolved data, the name of its result folder.

Its own small module because the hash is a contract with every committed result store: it must
not change when the schema's modules move (canonical JSON: sorted keys, fixed separators, ASCII).
"""

import hashlib
import json


def _plain(value):
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def canonical_json(data) -> str:
    """JSON with sorted keys and fixed separators: equal data gives equal text."""
    return json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


def point_hash(resolved: dict) -> str:
    """Stable identity of a resolved config: sha256 of its canonical JSON, first 12 hex digits."""
    return hashlib.sha256(canonical_json(resolved).encode("utf-8")).hexdigest()[:12]
