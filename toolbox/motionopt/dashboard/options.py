"""The dashboard stage's value rules: how an entry of `dashboard.compare_with` is read (a
`key=value` selector of the sweep's points, else a folder to add) and how a selector's text
matches a swept value. Light: the runner and the stage share them."""

from __future__ import annotations

from pathlib import Path


def compare_targets(compare_with) -> tuple[list, list]:
    """(selectors [(swept key, text)], extra folders [(overrides, folder)]) of `compare_with`."""
    selectors, others = [], []
    for item in compare_with:
        if "=" in item and not Path(item).exists():
            key, value = item.split("=", 1)
            selectors.append((key.strip(), value.strip()))
        else:
            others.append(({"run": Path(item).name}, Path(item)))
    return selectors, others


def matches(value, text: str) -> bool:
    """Whether the swept `value` is what a selector's `text` says (true/false, numbers, names)."""
    if isinstance(value, bool):
        return text.lower() == str(value).lower()
    try:
        return float(text) == float(value)
    except (TypeError, ValueError):
        return str(value) == text
