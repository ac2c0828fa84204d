"""``python -m drill_env.data [NAME]``: list the shipped datasets, or print the path of one."""

from __future__ import annotations

import sys

from drill_env.data import DATASETS, names, path


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if not args:
        for n in names():
            print(f"{n}\t{path(n)}")
        return 0
    if args[0] not in DATASETS:
        print(f"unknown dataset {args[0]!r}; shipped: {', '.join(names())}", file=sys.stderr)
        return 2
    print(path(args[0]))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
