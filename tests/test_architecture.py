"""The package's import graph: no circles, no import from a higher layer, the engines independent."""
from __future__ import annotations

import ast
from pathlib import Path

import exudyn_drive

PACKAGE = Path(exudyn_drive.__file__).parent
# lower numbers are lower layers; a module may import its own layer or lower ones
LAYERS = {
    "errors": 0, "files": 0, "parameters": 0, "fe": 0, "cache": 0,
    "drive": 1,
    "analysis": 2,
    "plots": 3, "results": 3,
    "reference": 4, "multibody": 4,
    "crosscheck": 5, "api": 5, "paper": 5, "figures": 5, "series": 5, "bench": 5, "studies": 5,
    "workbench": 5,
    "cli": 6, "cli_workbench": 6, "__init__": 6,
    "cli_campbell": 6,
}


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(("exudyn_drive",) + parts)


def _imports(path: Path, name: str) -> set[str]:
    """Every exudyn_drive module ``name`` imports, wherever the import statement stands (functions too;
    not under ``if TYPE_CHECKING``)."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out: set[str] = set()
    tree = ast.parse(path.read_text())
    typing_only = {id(n) for b in ast.walk(tree) if isinstance(b, ast.If) and ast.unparse(b.test).endswith("TYPE_CHECKING")
                   for s in b.body for n in ast.walk(s)}  # annotations only, never imported at run time
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("exudyn_drive")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if not mod.startswith("exudyn_drive"):
                continue
            for a in node.names:  # "from . import x" imports the module x
                sub = f"{mod}.{a.name}"
                out.add(sub if (PACKAGE / Path(*sub.split(".")[1:])).with_suffix(".py").exists()
                        or (PACKAGE / Path(*sub.split(".")[1:]) / "__init__.py").exists() else mod)
    return {m for m in out if m != name}


def _graph() -> dict[str, set[str]]:
    return {_module_name(p): _imports(p, _module_name(p)) for p in PACKAGE.rglob("*.py")}


def _layer(module: str) -> int:
    parts = module.split(".")
    top = parts[1] if len(parts) > 1 else "__init__"
    return LAYERS[top]


def test_every_module_has_a_layer():
    missing = sorted({m.split(".")[1] for m in _graph() if len(m.split(".")) > 1} - set(LAYERS))
    assert not missing, f"modules without a layer in this test: {missing}"


def test_no_import_goes_to_a_higher_layer():
    bad = [f"{m} (layer {_layer(m)}) imports {d} (layer {_layer(d)})"
           for m, deps in _graph().items() for d in deps if d != "exudyn_drive" and _layer(d) > _layer(m)]
    assert not bad, "\n".join(bad)


def test_the_engines_do_not_import_each_other_and_the_reference_never_imports_exudyn():
    g = _graph()
    bad = [f"{m} imports {d}" for m, deps in g.items() for d in deps
           if (m.startswith("exudyn_drive.reference") and d.startswith("exudyn_drive.multibody"))
           or (m.startswith("exudyn_drive.multibody") and d.startswith("exudyn_drive.reference"))]
    assert not bad, "\n".join(bad)
    for p in (PACKAGE / "reference").rglob("*.py"):
        tree = ast.parse(p.read_text())
        names = {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        names |= {n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        assert not any(x == "exudyn" or x.startswith("exudyn.") for x in names), p


def test_no_import_circles():
    """Tarjan's strongly connected components of the module graph: every one must be a single module."""
    g = _graph()
    index, low, stack, on, cycles = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in g.get(v, ()):
            if w not in g:
                continue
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
            if len(comp) > 1:
                cycles.append(sorted(comp))

    for v in g:
        if v not in index:
            visit(v)
    assert not cycles, f"import circles: {cycles}"


def test_the_graph_walker_sees_function_level_and_relative_imports():
    """The walker itself: results imports plots inside a function, analysis.energy imports drive.gear."""
    g = _graph()
    assert "exudyn_drive.plots" in g["exudyn_drive.results"]
    assert "exudyn_drive.drive.gear" in g["exudyn_drive.analysis.energy"]
    assert "exudyn_drive.multibody.builder" in g["exudyn_drive.multibody.system"]
