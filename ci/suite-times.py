#!/usr/bin/env python3
"""Reads a `cargo test` log (the README's test command's output) and writes a Markdown table of
its slowest test binaries: each `Running ...` line, then its `test result: ... finished in Ns`.

Usage: python3 ci/suite-times.py LOG [N]   (N binaries, default 5; the table goes to stdout)

Stable libtest reports time per binary, not per test (`--report-time` is unstable), so a row is
one test file; its test count says how many tests share the time. Splice the table into
docs/checks.md with `ci/splice-doc.py docs/checks.md suite-times`.
"""
import re
import sys


def binaries(log: str):
    running = re.compile(r"^\s*Running (?:unittests )?(\S+)")
    result = re.compile(r"test result: (\w+)\. (\d+) passed; (\d+) failed; (\d+) ignored;.* finished in ([0-9.]+)s")
    name = None
    for line in log.splitlines():
        if m := running.match(line):
            name = m.group(1)
        elif (m := result.search(line)) and name is not None:
            yield name, int(m.group(2)) + int(m.group(3)), float(m.group(5)), m.group(1)
            name = None


def main() -> None:
    if len(sys.argv) not in (2, 3):
        raise SystemExit(__doc__.strip().splitlines()[3])
    n = int(sys.argv[2]) if len(sys.argv) == 3 else 5
    rows = list(binaries(open(sys.argv[1], encoding="utf-8", errors="replace").read()))
    if not rows:
        raise SystemExit(f"suite-times: no test results in {sys.argv[1]}")
    total = sum(r[2] for r in rows)
    print(f"{len(rows)} test binaries, {total / 60:.1f} min of test time in all (build time not counted).\n")
    print("| test binary | tests | time (s) | share |")
    print("|---|---|---|---|")
    for name, tests, secs, verdict in sorted(rows, key=lambda r: -r[2])[:n]:
        flag = "" if verdict == "ok" else f" ({verdict})"
        print(f"| `{name}`{flag} | {tests} | {secs:.0f} | {100 * secs / total:.0f} % |")


if __name__ == "__main__":
    main()
