#!/usr/bin/env python3
# Usage: python3 .ci/import_cycles.py src   (exit 1 if the modules of src/ import each other in a circle)
"""Module import graph of a crate's src/ (top-level modules, from `crate::m` paths in code, comments and
doc links excluded) and its cycles."""
import os, re, sys
root = sys.argv[1] if len(sys.argv) > 1 else 'src'
mods = {}
for dirpath, _, files in os.walk(root):
    for f in files:
        if not f.endswith('.rs'): continue
        path = os.path.join(dirpath, f)
        rel = os.path.relpath(path, root)
        top = rel.split(os.sep)[0].removesuffix('.rs')
        if top in ('lib', 'main'): continue
        text = open(path).read()
        code = '\n'.join(re.sub(r'//.*', '', l) for l in text.split('\n'))
        uses = set(re.findall(r'\bcrate::([a-z_][a-z0-9_]*)', code))
        mods.setdefault(top, set()).update(u for u in uses if u != top)
edges = {m: {u for u in us if u in mods} for m, us in mods.items()}
# strongly connected components (Tarjan)
index, low, stack, on, sccs = {}, {}, [], set(), []
def strong(v, counter=[0]):
    index[v] = low[v] = counter[0]; counter[0] += 1; stack.append(v); on.add(v)
    for w in sorted(edges[v]):
        if w not in index: strong(w); low[v] = min(low[v], low[w])
        elif w in on: low[v] = min(low[v], index[w])
    if low[v] == index[v]:
        comp = []
        while True:
            w = stack.pop(); on.discard(w); comp.append(w)
            if w == v: break
        sccs.append(comp)
for v in sorted(edges):
    if v not in index: strong(v)
cycles = [sorted(c) for c in sccs if len(c) > 1]
for c in cycles:
    print('cycle:', ' '.join(c), '|', '; '.join(f"{a}->{','.join(sorted(edges[a] & set(c)))}" for a in c))
print(f"{len(mods)} modules, {len(cycles)} import cycles")
sys.exit(1 if cycles else 0)
