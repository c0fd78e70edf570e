#!/usr/bin/env python3
"""Keeps the shared cargo target directory (ci/env.sh) from growing without bound: every build
of a changed crate leaves its previous test binaries and libraries behind under a new hash, and
the incremental caches only grow. Removes the incremental caches and, per artifact name, all
but the newest copies (one executable, three libraries: feature sets differ between the
workspace's crates). Cargo rebuilds whatever it still needs. Prints what it freed."""
import collections
import os
import re
import shutil
import sys

target = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("CARGO_TARGET_DIR", "/root/.cache/whiteout/target")
freed = 0
for profile in ("debug", "release"):
    inc = os.path.join(target, profile, "incremental")
    if os.path.isdir(inc):
        for root, _, files in os.walk(inc):
            freed += sum(os.path.getsize(os.path.join(root, f)) for f in files)
        shutil.rmtree(inc)
    deps = os.path.join(target, profile, "deps")
    if not os.path.isdir(deps):
        continue
    groups = collections.defaultdict(list)
    for f in os.listdir(deps):
        m = re.match(r"^(.+)-([0-9a-f]{16})(\..*)?$", f)
        path = os.path.join(deps, f)
        if m and os.path.isfile(path):
            groups[(m.group(1), m.group(3) or "")].append((os.path.getmtime(path), path))
    for (name, ext), copies in groups.items():
        keep = 1 if ext == "" else 3
        for _, path in sorted(copies)[:-keep]:
            freed += os.path.getsize(path)
            os.remove(path)
print(f"prune-target: freed {freed / 1e9:.1f} GB in {target}")
