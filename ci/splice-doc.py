#!/usr/bin/env python3
"""Replaces the text between `<!-- NAME:begin -->` and `<!-- NAME:end -->` in a doc.

Usage: python3 ci/splice-doc.py DOC NAME [FILE]   (the new text from FILE, or stdin)

The measurement scripts (ci/scene-cost.sh, ci/tonemap-batch.sh, ci/frames-in-flight.sh,
ci/bench-docs.sh) write their tables into docs/ through this, so a measured table is never typed
by hand. Each marker must appear exactly once, begin before end; anything else is an error and
the doc is left as it was.
"""
import sys


def splice(text: str, name: str, new: str) -> str:
    begin, end = f"<!-- {name}:begin -->", f"<!-- {name}:end -->"
    if text.count(begin) != 1 or text.count(end) != 1:
        raise SystemExit(f"splice-doc: need exactly one {begin} and one {end}")
    head, rest = text.split(begin)
    _, tail = rest.split(end)
    if end in head:
        raise SystemExit(f"splice-doc: {end} comes before {begin}")
    return f"{head}{begin}\n{new.strip()}\n{end}{tail}"


def main() -> None:
    if len(sys.argv) not in (3, 4):
        raise SystemExit(__doc__.strip().splitlines()[2])
    doc, name = sys.argv[1], sys.argv[2]
    new = open(sys.argv[3], encoding="utf-8").read() if len(sys.argv) == 4 else sys.stdin.read()
    with open(doc, encoding="utf-8") as f:
        text = f.read()
    out = splice(text, name, new)
    with open(doc, "w", encoding="utf-8") as f:
        f.write(out)
    print(f"{doc}: wrote {name} ({len(new.strip().splitlines())} lines)", file=sys.stderr)


if __name__ == "__main__":
    main()
