"""The package's layers, read from its import statements (function-level imports included, imports
under ``if TYPE_CHECKING:`` left out): no import cycle anywhere, and an engine that imports neither
pytest nor the report nor the plugin."""

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "pytest_drt"


def module_name(path):
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _type_checking_only(node):
    if not isinstance(node, ast.If):
        return False
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def imports(path):
    """The modules ``path`` imports at run time, absolute (``pytest_drt.x.y`` or a top-level name)."""
    name = module_name(path)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    tree = ast.parse(path.read_text())
    found = set()

    def visit(node):
        for child in ast.iter_child_nodes(node):
            if _type_checking_only(child):
                continue
            if isinstance(child, ast.Import):
                found.update(alias.name for alias in child.names)
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    base = package.split(".")
                    base = base[: len(base) - child.level + 1]
                    target = ".".join(base + ([child.module] if child.module else []))
                else:
                    target = child.module
                found.add(target)
                for alias in child.names:  # "from . import hookspecs" imports a module
                    candidate = f"{target}.{alias.name}"
                    if (PACKAGE.parent / candidate.replace(".", "/")).with_suffix(".py").exists():
                        found.add(candidate)
            visit(child)

    visit(tree)
    return found


def graph():
    modules = {module_name(path): path for path in PACKAGE.rglob("*.py")}
    edges = {}
    for name, path in modules.items():
        edges[name] = {target for target in imports(path) if target in modules and target != name}
    return edges


def cycles(edges):
    """Every strongly connected component of more than one module (Tarjan)."""
    index, low, stack, on_stack, found, counter = {}, {}, [], set(), [], [0]

    def connect(node):
        index[node] = low[node] = counter[0]
        counter[0] += 1
        stack.append(node)
        on_stack.add(node)
        for target in edges[node]:
            if target not in index:
                connect(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = set()
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.add(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for node in sorted(edges):
        if node not in index:
            connect(node)
    return found


def test_the_reader_sees_the_imports():
    edges = graph()
    assert "pytest_drt.search" in edges["pytest_drt.campaign"]
    assert "pytest_drt.plugin.hookspecs" in edges["pytest_drt.plugin"]  # "from . import hookspecs", in a hook
    assert "pytest_drt.records" not in edges["pytest_drt.strategies"]  # under TYPE_CHECKING only
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_there_is_no_import_cycle():
    assert cycles(graph()) == []


TOOLS = {"pytest_drt.reference"}
"""Not the engine: the docs generator reads the plugin's options, and no campaign imports it."""


def test_the_engine_imports_neither_pytest_nor_the_report_nor_the_plugin():
    engine = {
        name: path
        for name, path in ((module_name(path), path) for path in PACKAGE.rglob("*.py"))
        if not name.startswith(("pytest_drt.report", "pytest_drt.plugin")) and name not in TOOLS
    }
    for name, path in engine.items():
        bad = {target for target in imports(path) if target.startswith(("pytest_drt.report", "pytest_drt.plugin"))}
        bad |= {target for target in imports(path) if target == "pytest" or target.startswith("_pytest")}
        assert not bad, f"{name} imports {sorted(bad)}"
    assert not [name for name, targets in graph().items() if targets & TOOLS], "a tool is imported by the package"
