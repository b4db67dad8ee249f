"""The package layout shows the pipeline: no import cycles, no layer importing one above it."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "granwall"
#: Layers in the order data flows; a module may import its own layer and the ones before it.
LAYERS = ["model", "runfolder", "deck", "execute", "analysis", "report", "study"]


def imports() -> dict[str, set[str]]:
    """granwall module -> granwall modules it imports (absolute names)."""
    paths = {".".join(p.relative_to(ROOT.parent).with_suffix("").parts).removesuffix(".__init__"): p
             for p in ROOT.rglob("*.py")}
    edges = {}
    for module, path in paths.items():
        found = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("granwall"):
                # "from package import submodule" imports the submodule, not the package's names
                found |= {f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in paths else node.module
                          for a in node.names}
            elif isinstance(node, ast.Import):
                found |= {a.name for a in node.names if a.name.startswith("granwall")}
        edges[module] = {t for t in found if t in paths and t != module}
    return edges


def layer(module: str) -> int | None:
    parts = module.split(".")
    return LAYERS.index(parts[1]) if len(parts) > 1 and parts[1] in LAYERS else None


def test_no_layer_imports_a_layer_above_it():
    upward = [f"{m} -> {t}" for m, targets in imports().items() for t in targets
              if layer(m) is not None and layer(t) is not None and layer(t) > layer(m)]
    assert not upward, upward


def test_no_import_cycles():
    edges, state, cycles = imports(), {}, []

    def visit(node, stack):
        state[node] = "open"
        for nxt in edges[node]:
            if state.get(nxt) == "open":
                cycles.append(" -> ".join(stack[stack.index(nxt):] + [nxt]))
            elif nxt not in state:
                visit(nxt, stack + [nxt])
        state[node] = "done"

    for module in sorted(edges):
        if module not in state:
            visit(module, [module])
    assert not cycles, cycles
