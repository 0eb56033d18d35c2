#!/usr/bin/env python3
"""Which source files import which, by layer: import circles and imports that point up.

The library's layers, lowest first: the core (units, linalg, robot, kinematics, metrics,
dynamics, sampling), output/ (the column table and the writers), input/ (study, robot and
trajectory files), then the jobs (run/) and the pictures (plot/); main.rs and its cli.rs
sit on top. An import is a `crate::` or `super::` path outside a `mod tests` block (and
outside comments); it points at the deepest source file that the path names.

Usage: scripts/layers.py [--verbose]   (exit 1 when a circle or an upward import exists
beyond the ones ALLOWED lists with the reason)
"""
import os
import re
import sys

SRC = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "src")
LAYER = {"units": 0, "suggest": 0, "linalg": 0, "robot": 0, "kinematics": 0, "metrics": 0,
         "dynamics": 0, "sampling": 0, "optimise": 0, "lib": 0,
         "output": 1, "input": 2, "run": 3, "plot": 3, "main": 4, "cli": 4, "progress": 4}
LAYER_NAME = {0: "core", 1: "output", 2: "input", 3: "run/plot", 4: "binary"}
# Upward imports and circles we keep, each with its reason (as "from -> to").
ALLOWED = {}


def module_of(path):
    rel = os.path.relpath(path, SRC)[:-3].split(os.sep)
    if rel[-1] == "mod":
        rel = rel[:-1]
    return tuple(rel)


def source_files():
    for root, _, files in os.walk(SRC):
        for name in files:
            if name.endswith(".rs"):
                yield os.path.join(root, name)


def strip(text):
    """The text without comments and without `#[cfg(test)] mod tests { ... }` blocks."""
    text = re.sub(r"//[^\n]*", "", text)
    match = re.search(r"#\[cfg\(test\)\]\s*mod tests", text)
    return text[: match.start()] if match else text


def paths_in(text):
    """Every crate path, with `use a::{b, c::d}` groups expanded."""
    out = []
    for use in re.finditer(r"\buse\s+((?:crate|super)::[^;]*);", text, re.S):
        out.extend(expand(use.group(1).replace("\n", " ")))
    body = re.sub(r"\buse\s+[^;]*;", "", text)
    out.extend(m.group(0) for m in re.finditer(r"\b(?:crate|super)(?:::[a-z_0-9]+)+", body))
    return out


def expand(tree):
    tree = tree.strip()
    m = re.match(r"^(.*?)::\{(.*)\}$", tree, re.S)
    if not m:
        return [tree.split(" as ")[0].strip()]
    prefix, inner = m.groups()
    parts, depth, cur = [], 0, ""
    for ch in inner:
        if ch == "{":
            depth += 1
        elif ch == "}":
            depth -= 1
        if ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
        else:
            cur += ch
    parts.append(cur)
    out = []
    for part in parts:
        part = part.strip()
        if not part:
            continue
        if part == "self":
            out.append(prefix)
        else:
            out.extend(expand(prefix + "::" + part))
    return out


def resolve(path, here, modules):
    segs = path.split("::")
    if segs[0] == "crate":
        base, segs = (), segs[1:]
    else:
        base = here
        while segs and segs[0] == "super":
            base, segs = base[:-1], segs[1:]
    best = None
    for i in range(len(segs) + 1):
        cand = base + tuple(segs[:i])
        if cand in modules:
            best = cand
    return best


modules = {module_of(p): p for p in source_files()}
edges = {}
for mod, path in modules.items():
    targets = set()
    for p in paths_in(strip(open(path).read())):
        # `super::` in a file foo.rs means its parent module; in foo/mod.rs, also the parent.
        t = resolve(p, mod, modules)
        if t and t != mod and t != ():
            targets.add(t)
    edges[mod] = targets


def layer(mod):
    return LAYER[mod[0] if mod else "lib"]


def name(mod):
    return "::".join(mod) or "lib"


# Tarjan's strongly connected components: a component of two or more files is a circle.
index, low, stack, on, comps = {}, {}, [], set(), []
sys.setrecursionlimit(10000)


def visit(v):
    index[v] = low[v] = len(index)
    stack.append(v)
    on.add(v)
    for w in edges[v]:
        if w not in index:
            visit(w)
            low[v] = min(low[v], low[w])
        elif w in on:
            low[v] = min(low[v], index[w])
    if low[v] == index[v]:
        comp = []
        while True:
            w = stack.pop()
            on.discard(w)
            comp.append(w)
            if w == v:
                break
        comps.append(comp)


for v in sorted(edges):
    if v not in index:
        visit(v)

circles = [sorted(c) for c in comps if len(c) > 1]
total = sum(len(t) for t in edges.values())
up = [(a, b) for a, t in edges.items() for b in t if layer(b) > layer(a)]
bad = 0
print(f"{len(modules)} files, {total} imports between them")
for c in circles:
    key = " <-> ".join(name(m) for m in c)
    allowed = ALLOWED.get(key)
    print(f"circle: {key}" + (f" (allowed: {allowed})" if allowed else ""))
    bad += not allowed
for a, b in sorted(up):
    key = f"{name(a)} -> {name(b)}"
    allowed = ALLOWED.get(key)
    print(f"up: {key} ({LAYER_NAME[layer(a)]} imports {LAYER_NAME[layer(b)]})"
          + (f" (allowed: {allowed})" if allowed else ""))
    bad += not allowed
if "--verbose" in sys.argv:
    for a in sorted(edges):
        print(name(a), "->", ", ".join(sorted(name(b) for b in edges[a])))
print(f"{len(circles)} circles, {len(up)} upward imports")
sys.exit(1 if bad else 0)
