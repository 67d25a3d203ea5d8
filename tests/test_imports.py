"""The package's modules import one another without cycles (module-level imports only:
an import inside a function runs when it is called, after every module has loaded), and every
import, inside functions too, runs down the README's layout table (a layer imports only itself
and the layers listed before it)."""

from __future__ import annotations

import ast
from pathlib import Path

from tests.conftest import REPO, package_files


def _modules() -> dict[str, Path]:
    out = {}
    for p in package_files(".py"):
        parts = p.relative_to(REPO).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = p
    return out


def _module_level_imports(path: Path, modules: dict[str, Path]) -> set[str]:
    """Modules of the project that ``path`` imports when it loads (``from X import Y`` counts as
    importing ``X.Y`` when that is a module, else ``X``; ``if TYPE_CHECKING:`` blocks do not
    run)."""
    out: set[str] = set()
    tree = ast.parse(path.read_text())
    todo: list[ast.stmt] = list(tree.body)
    while todo:
        node = todo.pop()
        if isinstance(node, ast.If):
            if "TYPE_CHECKING" not in ast.unparse(node.test):
                todo += node.body + node.orelse
        elif isinstance(node, ast.Try):
            todo += node.body + node.orelse + node.finalbody + [s for h in node.handlers for s in h.body]
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for a in node.names:
                sub = f"{node.module}.{a.name}"
                out.add(sub if sub in modules else node.module)
    return {m for m in out if m in modules}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_cycle_finder_finds_a_cycle() -> None:
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycles() -> None:
    modules = _modules()
    assert "cosim.run.coordinator" in modules and "cosim.adapters.registry" in modules
    graph = {m: _module_level_imports(p, modules) - {m} for m, p in modules.items()}
    assert _cycles(graph) == []


def _readme_layers() -> dict[str, int]:
    """Package -> rank of its layer, from the README's layout table (layers ranked in the order
    they first appear)."""
    text = (REPO / "README.md").read_text()
    table = text.split("<!-- layout -->")[1].split("<!-- /layout -->")[0]
    ranks: dict[str, int] = {}
    out: dict[str, int] = {}
    for row in table.strip().splitlines()[2:]:
        layer, package = (cell.strip() for cell in row.strip("|").split("|")[:2])
        out[package.strip("`")] = ranks.setdefault(layer, len(ranks))
    return out


def _all_imports(path: Path, modules: dict[str, Path]) -> list[tuple[int, str]]:
    """(line, module) of every import of the project in ``path``, inside functions too."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out += [(node.lineno, f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in modules else node.module)
                    for a in node.names]
    return [(line, m) for line, m in out if m in modules]


def test_imports_run_one_way_through_the_readme_layers() -> None:
    layers = _readme_layers()
    assert len(set(layers.values())) >= 8 and "cosim.run" in layers, layers
    modules = _modules()

    def package(module: str) -> str:  # cosim/__init__.py holds only the version: common
        return "cosim.common" if module == "cosim" else ".".join(module.split(".")[:2])

    assert {package(m) for m in modules} == set(layers), "the README's layout table lists every package, no other"
    upward = [f"{modules[m].relative_to(REPO)}:{line}: {m} imports {t}"
              for m in sorted(modules) for line, t in _all_imports(modules[m], modules)
              if layers[package(t)] > layers[package(m)]]
    assert not upward, "imports against the layers:\n" + "\n".join(upward)


def test_the_layer_check_sees_an_upward_import(tmp_path: Path) -> None:
    f = tmp_path / "m.py"
    f.write_text("def f():\n    from cosim.run.coordinator import Coordinator\n")
    assert _all_imports(f, _modules()) == [(2, "cosim.run.coordinator")]
