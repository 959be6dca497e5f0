"""`python -m motionopt.post RUN/post.json ...`: the text summary of post reports (verdicts,
failures with joint / contact, ratio and time, advisory derived limits)."""

import json
import sys

from .summary_text import format_post_summary


def main(argv=None) -> int:
    paths = sys.argv[1:] if argv is None else list(argv)
    if not paths:
        print("usage: python -m motionopt.post POST_JSON [POST_JSON ...]", file=sys.stderr)
        return 2
    for path in paths:
        try:
            with open(path, encoding="utf-8") as fh:
                report = json.load(fh)
        except (OSError, ValueError) as exc:
            print(f"{path}: cannot read a post report: {exc}", file=sys.stderr)
            return 2
        if len(paths) > 1:
            print(f"== {path}")
        print(format_post_summary(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
