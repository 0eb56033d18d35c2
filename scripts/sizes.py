#!/usr/bin/env python3
"""Source files over 800 lines and functions over 120 lines (tests blocks included).

A function's length runs from its `fn` line to the line of the brace that closes it,
found by counting braces outside strings, chars and comments. Usage: scripts/sizes.py
[--files N] [--functions N]; exits 1 when something is over the limits.
"""
import os
import re
import sys

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
FILE_LIMIT, FN_LIMIT = 800, 120
args = sys.argv[1:]
if "--files" in args:
    FILE_LIMIT = int(args[args.index("--files") + 1])
if "--functions" in args:
    FN_LIMIT = int(args[args.index("--functions") + 1])

TOKEN = re.compile(r'//[^\n]*|/\*.*?\*/|r#*"|"(?:\\.|[^"\\])*"|\'(?:\\.|[^\'\\])\'|[{}]|\n', re.S)
FN = re.compile(r"^\s*(?:pub(?:\([^)]*\))?\s+)?(?:const\s+)?(?:async\s+)?(?:unsafe\s+)?fn\s+(\w+)")


def braces(text):
    """(line, +1/-1) for every brace that is code."""
    line, i, out = 1, 0, []
    while True:
        m = TOKEN.search(text, i)
        if not m:
            return out
        tok = m.group(0)
        line += text.count("\n", i, m.start())
        if tok.startswith("r") and tok.endswith('"'):
            hashes = tok.count("#")
            end = text.index('"' + "#" * hashes, m.end()) + 1 + hashes
            line += text.count("\n", m.start(), end)
            i = end
            continue
        if tok in "{}":
            out.append((line, 1 if tok == "{" else -1))
        else:
            line += tok.count("\n")
        i = m.end()


over = 0
for base in ("src", "tests", "benches"):
    for root, _, files in os.walk(os.path.join(ROOT, base)):
        for name in sorted(files):
            if not name.endswith(".rs"):
                continue
            path = os.path.join(root, name)
            rel = os.path.relpath(path, ROOT)
            text = open(path).read()
            lines = text.count("\n")
            if lines > FILE_LIMIT and base == "src":
                print(f"file {rel}: {lines} lines")
                over += 1
            events = braces(text)
            src_lines = text.split("\n")
            for no, content in enumerate(src_lines, 1):
                m = FN.match(content)
                if not m or content.rstrip().endswith(";"):
                    continue
                depth, start = 0, None
                for ln, d in events:
                    if ln < no:
                        continue
                    depth += d
                    if d == 1 and start is None:
                        start = ln
                    if start is not None and depth == 0:
                        length = ln - no + 1
                        if length > FN_LIMIT:
                            print(f"fn {rel}:{no} {m.group(1)}: {length} lines")
                            over += base == "src"
                        break
sys.exit(1 if over else 0)
