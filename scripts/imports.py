#!/usr/bin/env python3
"""The import picture of the workspace's crates: which source file names
which (`use crate::..`, `crate::..` paths, `super::..`, and in the host
binary `scarab_host::..`), the circles (files that reach each other through
imports, as strongly connected components), the imports that run from the
library back up to the binary, the imports against the host library's
folder order (`LAYERS`), and the largest files.

    scripts/imports.py [--largest N]

Exits 1 when there is a circle, an import back up or one against the order. Doc comments and
string literals are not imports; `#[cfg(test)]` modules are left out (a
test may name what it tests from anywhere).
"""
import argparse
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CRATES = {  # crate -> (src dir, name other crates use for it)
    "scarab-core": ("crates/core/src", "scarab_core"),
    "scarab-proto": ("crates/proto/src", "scarab_proto"),
    "scarab-service": ("crates/service/src", "scarab_service"),
    "scarab-host": ("host-tools/src", "scarab_host"),
}
# scarab-host's folders, top first: each may import only those after it (the
# order lib.rs and the README draw).
LAYERS = {"scarab-host": ["<bin>", "companion", "view", "sortie", "mission", "cover",
                          "plan", "scenario", "record", "io", "error"]}


def modules(src):
    """Module path (tuple) -> file, for every .rs file under `src`."""
    out = {}
    for d, _, fs in os.walk(src):
        for f in fs:
            if not f.endswith(".rs"):
                continue
            p = os.path.join(d, f)
            rel = os.path.relpath(p, src)[:-3].split(os.sep)
            if rel[0] == "bin":  # src/bin/scarab/... is the binary crate
                rel = ["<bin>"] + rel[2:]
            if rel[-1] in ("mod", "lib", "main"):
                rel = rel[:-1]
            out[tuple(rel)] = p
    return out


def code_of(path):
    text = open(path).read()
    # Drop test modules (from `#[cfg(test)]` to the end: they sit last).
    m = re.search(r"^\s*#\[cfg\(test\)\]\s*\n\s*mod tests", text, re.M)
    if m:
        text = text[:m.start()]
    lines = [l for l in text.splitlines() if not l.lstrip().startswith("//")]
    text = "\n".join(lines)
    return re.sub(r'"(?:[^"\\]|\\.)*"', '""', text)


def resolve(mods, path):
    """The file of the longest module prefix of `path`."""
    for n in range(len(path), -1, -1):
        if tuple(path[:n]) in mods:
            return tuple(path[:n])
    return None


def graph(src, lib_name):
    mods = modules(src)
    edges = {m: set() for m in mods}
    for m, f in mods.items():
        code = code_of(f)
        refs = []
        for a in re.finditer(r"\bcrate((?:::\w+)+)", code):
            base = ("<bin>",) if m and m[0] == "<bin>" else ()
            refs.append(base + tuple(a.group(1).split("::")[1:]))
        for a in re.finditer(r"\bsuper((?:::\w+)+)", code):
            here = list(m) if f.endswith(("mod.rs", "lib.rs", "main.rs")) else list(m[:-1])
            refs.append(tuple(here[:-1] if f.endswith("mod.rs") else here) + tuple(a.group(1).split("::")[1:]))
        for a in re.finditer(r"\buse super::\{([^}]*)\}", code):
            here = list(m[:-1])
            for name in re.findall(r"\w+", a.group(1)):
                refs.append(tuple(here) + (name,))
        if m and m[0] == "<bin>":
            for a in re.finditer(r"\b%s((?:::\w+)+)" % lib_name, code):
                refs.append(tuple(a.group(1).split("::")[1:]))
        for r in refs:
            t = resolve(mods, list(r))
            if t is not None and t != m and t != ():
                edges[m].add(t)
    return mods, edges


def sccs(edges):
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            c = []
            while True:
                w = stack.pop()
                on.discard(w)
                c.append(w)
                if w == v:
                    break
            out.append(c)

    sys.setrecursionlimit(10000)
    for v in edges:
        if v not in index:
            visit(v)
    return [c for c in out if len(c) > 1]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--largest", type=int, default=5)
    a = ap.parse_args()
    bad = 0
    sizes = []
    for crate, (src, name) in CRATES.items():
        mods, edges = graph(os.path.join(ROOT, src), name)
        circles = sccs(edges)
        up = [(m, t) for m, ts in edges.items() for t in ts
              if m and m[0] != "<bin>" and t and t[0] == "<bin>"]
        layers = LAYERS.get(crate, [])
        rank = {name: i for i, name in enumerate(layers)}
        # Imports from a folder to one drawn above it (or not drawn at all).
        against = [(m, t) for m, ts in edges.items() for t in ts
                   if m and t and m[0] != t[0] and layers
                   and rank.get(t[0], -1) < rank.get(m[0], len(layers))]
        n = sum(len(t) for t in edges.values())
        print(f"{crate}: {len(mods)} files, {n} imports between them, "
              f"{len(circles)} circles, {len(up)} imports from the library up to the binary"
              + (f", {len(against)} imports against the folders' order" if layers else ""))
        for m, t in against:
            print(f"  against the order: {'::'.join(m)} -> {'::'.join(t)}")
        bad += len(against)
        for c in circles:
            print("  circle: " + " <-> ".join("::".join(x) or "lib" for x in sorted(c)))
        for m, t in up:
            print(f"  up: {'::'.join(m)} -> {'::'.join(t)}")
        bad += len(circles) + len(up)
        for f in mods.values():
            sizes.append((sum(1 for _ in open(f)), os.path.relpath(f, ROOT)))
    print("largest files (lines):")
    for n, f in sorted(sizes, reverse=True)[:a.largest]:
        print(f"  {n:6d} {f}")
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
