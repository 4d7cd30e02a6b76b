#!/usr/bin/env python3
"""List the Rust functions in src/ longer than a limit (default 80 lines),
longest first: `scripts/fn-lengths.py [LIMIT]`."""
import os
import re
import sys

limit = int(sys.argv[1]) if len(sys.argv) > 1 else 80
root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src")
fn_re = re.compile(r"^\s*(pub(\([^)]*\))?\s+)?(const\s+)?(async\s+)?(unsafe\s+)?fn\s+(\w+)")
rows = []
for d, _, files in os.walk(root):
    for f in files:
        if not f.endswith(".rs"):
            continue
        path = os.path.join(d, f)
        lines = open(path, encoding="utf-8").read().split("\n")
        i = 0
        while i < len(lines):
            m = fn_re.match(lines[i])
            if not m:
                i += 1
                continue
            depth, started, j = 0, False, i
            while j < len(lines):
                code = lines[j].split("//")[0]
                code = re.sub(r'"([^"\\]|\\.)*"', '""', code)
                code = re.sub(r"'([^'\\]|\\.)'", "''", code)
                for c in code:
                    if c == "{":
                        depth += 1
                        started = True
                    elif c == "}":
                        depth -= 1
                if started and depth == 0:
                    break
                if not started and code.rstrip().endswith(";"):
                    break
                j += 1
            n = j - i + 1
            if started and n > limit:
                rows.append((n, os.path.relpath(path, os.path.join(root, "..")), m.group(6), i + 1))
            i += 1
for n, p, name, line in sorted(rows, reverse=True):
    print(f"{n:5d}  {p}:{line}  {name}")
