"""The package's structure as DESIGN.md states it: layers, purity, declared internal APIs, one error taxonomy.

These tests read the source with :mod:`ast` (no import side effects) and fail with the offending
file and line, so a change that breaks the architecture is caught where it is made.
"""

from __future__ import annotations

import ast
import inspect
import re
from dataclasses import dataclass
from pathlib import Path

import pytest

import safecobot.errors as errors

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src"

#: DESIGN.md's layers, top to bottom: a module may import its own layer and those below it.
LAYERS = (
    "apps",
    "campaign",
    "cell",
    "sim",
    "interfaces",
    "safety",
    "control",
    "planning",
    "perception",
    "geometry",
    "dynamics",
    "kinematics",
    "robots",
)
#: Pure computation: arrays in, arrays out; no sockets, threads, processes or MuJoCo.
PURE = ("robots", "kinematics", "dynamics", "geometry", "perception", "control", "planning", "safety")
IMPURE_MODULES = ("socket", "socketserver", "threading", "multiprocessing", "subprocess", "asyncio", "select", "mujoco")


@dataclass(frozen=True)
class Import:
    module: str  # importing module, e.g. safecobot.control.avoidance
    target: str  # imported module, e.g. safecobot.geometry._segment_kernels
    names: tuple[str, ...]  # names taken from it ("" entries for `import x`)
    path: Path
    line: int


def _modules() -> dict[str, tuple[Path, bool]]:
    mods = {}
    for path in sorted((SRC / "safecobot").rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        if is_pkg:
            parts = parts[:-1]
        mods[".".join(parts)] = (path, is_pkg)
    return mods


MODULES = _modules()


def _in_type_checking(node: ast.AST, parents: dict[ast.AST, ast.AST]) -> bool:
    while node in parents:
        node = parents[node]
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            return True
    return False


def _imports() -> list[Import]:
    found = []
    for mod, (path, is_pkg) in MODULES.items():
        tree = ast.parse(path.read_text(), str(path))
        parents = {child: parent for parent in ast.walk(tree) for child in ast.iter_child_nodes(parent)}
        for node in ast.walk(tree):
            if _in_type_checking(node, parents):
                continue
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = mod.split(".") if is_pkg else mod.split(".")[:-1]
                    base = base[: len(base) - (node.level - 1)]
                    target = ".".join(base + ([node.module] if node.module else []))
                else:
                    target = node.module or ""
                names = tuple(a.name for a in node.names)
                # `from . import handguide` imports a module, not a name
                for name in names:
                    sub = f"{target}.{name}"
                    if sub in MODULES:
                        found.append(Import(mod, sub, ("",), path, node.lineno))
                rest = tuple(n for n in names if f"{target}.{n}" not in MODULES)
                if rest:
                    found.append(Import(mod, target, rest, path, node.lineno))
            elif isinstance(node, ast.Import):
                found.extend(Import(mod, a.name, ("",), path, node.lineno) for a in node.names)
    return found


IMPORTS = _imports()


def _layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[0] == "safecobot" and parts[1] in LAYERS else None


def _where(imp: Import) -> str:
    return f"{imp.path.relative_to(ROOT)}:{imp.line}"


def test_every_subpackage_has_a_layer():
    subpackages = {m.split(".")[1] for m, (_, is_pkg) in MODULES.items() if is_pkg and m.count(".") == 1}
    assert subpackages <= set(LAYERS), subpackages - set(LAYERS)


def test_layers_point_downwards_only():
    rank = {name: i for i, name in enumerate(LAYERS)}
    upward = [
        f"{_where(i)}: {i.module} imports {i.target}"
        for i in IMPORTS
        if (a := _layer(i.module)) and (b := _layer(i.target)) and rank[b] < rank[a]
    ]
    assert not upward, "imports against the layer order of DESIGN.md:\n" + "\n".join(upward)


def test_pure_layers_use_no_sockets_threads_or_mujoco():
    bad = [
        f"{_where(i)}: {i.module} imports {i.target}"
        for i in IMPORTS
        if _layer(i.module) in PURE and i.target.split(".")[0] in IMPURE_MODULES
    ]
    assert not bad, "\n".join(bad)


def test_no_import_cycles_between_modules():
    """Module-to-module imports (function-level ones included, package __init__ files excluded) form no cycle."""
    graph: dict[str, set[str]] = {m: set() for m, (_, is_pkg) in MODULES.items() if not is_pkg}
    for i in IMPORTS:
        if i.module in graph and i.target in graph and i.target != i.module:
            graph[i.module].add(i.target)
    state: dict[str, int] = {}
    cycles = []

    def visit(node: str, trail: list[str]) -> None:
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                cycles.append(" -> ".join([*trail[trail.index(nxt) :], nxt]))
            elif nxt not in state:
                visit(nxt, [*trail, nxt])
        state[node] = 2

    for start in sorted(graph):
        if start not in state:
            visit(start, [start])
    assert not cycles, "import cycles:\n" + "\n".join(cycles)


def _package(module: str) -> str:
    """The package a module belongs to (``safecobot.control.newton`` for ``...newton.solver``)."""
    _, is_pkg = MODULES[module]
    return module if is_pkg else module.rsplit(".", 1)[0]


def _declared(module: str) -> set[str] | None:
    tree = ast.parse(MODULES[module][0].read_text())
    for node in tree.body:
        targets = [node.target] if isinstance(node, ast.AnnAssign) else getattr(node, "targets", [])
        if any(isinstance(t, ast.Name) and t.id == "__all__" for t in targets) and node.value is not None:
            return set(ast.literal_eval(node.value))
    return None


def test_private_modules_used_across_packages_declare_what_they_export():
    """Importing from another package's private module (``_kernels``, ``_checks``, ...) takes only names
    that module declares in ``__all__``: its internal API for other packages."""
    bad = []
    for i in IMPORTS:
        if i.target not in MODULES or not i.target.rsplit(".", 1)[-1].startswith("_") or i.names == ("",):
            continue
        if _package(i.target) == _package(i.module) or _package(i.module).startswith(_package(i.target) + "."):
            continue  # inside its own package (subpackages included)
        declared = _declared(i.target)
        missing = [n for n in i.names if declared is None or n not in declared]
        if missing:
            bad.append(f"{_where(i)}: {i.module} takes {missing} from {i.target}, which does not declare them")
    assert not bad, "\n".join(bad)


def test_every_error_is_a_safecobot_error_and_a_builtin():
    bases_only = {errors.SafecobotError, errors.InputError, errors.KstError}
    for name in errors.__all__:
        cls = getattr(errors, name)
        assert issubclass(cls, errors.SafecobotError), name
        if cls in bases_only:
            continue
        builtins = [
            b for b in cls.__mro__ if b.__module__ == "builtins" and b not in (object, BaseException, Exception)
        ]
        assert builtins, f"{name} derives from no built-in exception besides Exception"
    public = {n for n, obj in inspect.getmembers(errors, inspect.isclass) if issubclass(obj, BaseException)}
    assert public <= set(errors.__all__) | {"Exception"}, public - set(errors.__all__)


def test_exception_classes_live_in_errors_only():
    bad = []
    for mod, (path, _) in MODULES.items():
        if mod == "safecobot.errors":
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ClassDef):
                names = [ast.unparse(b) for b in node.bases]
                if any(re.search(r"(Error|Exception|Warning)$", n) for n in names):
                    bad.append(f"{path.relative_to(ROOT)}:{node.lineno}: class {node.name}({', '.join(names)})")
    assert not bad, "define exceptions in safecobot/errors.py:\n" + "\n".join(bad)


TEXT_DIRS = ("src", "docs", "tests", "examples")


@pytest.mark.parametrize("folder", TEXT_DIRS)
def test_text_says_what_is_not_which_issue_it_came_from(folder):
    pattern = re.compile(r"\bissues? #?\d+\b", re.IGNORECASE)
    hits = []
    for path in sorted((ROOT / folder).rglob("*")):
        if path.suffix not in (".py", ".md", ".toml", ".txt", ".html") or "__pycache__" in path.parts:
            continue
        if path == Path(__file__).resolve():
            continue
        for k, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            if pattern.search(line):
                hits.append(f"{path.relative_to(ROOT)}:{k}: {line.strip()}")
    assert not hits, "\n".join(hits)
