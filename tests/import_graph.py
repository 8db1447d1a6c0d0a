"""The project's import graph, read from the source: every ``import`` statement counts,
at module level, inside functions and under ``if TYPE_CHECKING:`` alike.

An edge ``a -> b`` means module ``a`` names module ``b`` in an import (``from pkg import
name`` names ``pkg.name`` where that is a module, else ``pkg``). The implicit import of a
module's parent packages is not an edge. Only the project's own modules are nodes; the
external top-level packages each module names are kept beside (``external``).
"""

from __future__ import annotations

import ast
from dataclasses import dataclass, field
from pathlib import Path

#: The packages of the distribution, top floor first.
PACKAGES = ("uav_coop_cli", "training", "baselines", "uav_coop_env")


@dataclass
class ImportGraph:
    """Modules (dotted names) and what each imports."""

    internal: dict[str, set[str]] = field(default_factory=dict)
    """module -> the project modules it imports."""
    external: dict[str, set[str]] = field(default_factory=dict)
    """module -> the top-level names of the other packages it imports (numpy, torch, ...)."""
    lines: dict[tuple[str, str], int] = field(default_factory=dict)
    """(module, imported) -> the line of the first import of it, for messages."""

    def cycle(self) -> list[str] | None:
        """One import cycle as ``[a, b, ..., a]``, or None when there is none."""
        state: dict[str, int] = {}  # 1: on the current path, 2: done
        path: list[str] = []

        def visit(module: str) -> list[str] | None:
            state[module] = 1
            path.append(module)
            for dep in sorted(self.internal[module]):
                if state.get(dep) == 1:
                    return path[path.index(dep):] + [dep]
                if dep not in state and (found := visit(dep)):
                    return found
            path.pop()
            state[module] = 2
            return None

        for module in sorted(self.internal):
            if module not in state and (found := visit(module)):
                return found
        return None

    def longest_chain(self) -> list[str]:
        """The longest chain of imports ``a -> b -> ...`` (the graph must have no cycle)."""
        memo: dict[str, list[str]] = {}

        def chain(module: str) -> list[str]:
            if module not in memo:
                below = [chain(dep) for dep in sorted(self.internal[module])]
                memo[module] = [module, *max(below, key=len, default=[])]
            return memo[module]

        return max((chain(m) for m in sorted(self.internal)), key=len, default=[])


def _module_files(root: Path) -> dict[str, Path]:
    files: dict[str, Path] = {}
    for package in PACKAGES:
        for path in sorted((root / package).rglob("*.py")):
            name = ".".join(path.relative_to(root).with_suffix("").parts)
            files[name.removesuffix(".__init__")] = path
    return files


def _named(node: ast.Import | ast.ImportFrom, module: str, is_package: bool) -> list[str]:
    """The dotted names an import statement names, relative imports made absolute."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    base = node.module or ""
    if node.level:
        parts = module.split(".") if is_package else module.split(".")[:-1]
        parts = parts[: len(parts) - (node.level - 1)]
        base = ".".join([*parts, base] if base else parts)
    return [base, *(f"{base}.{alias.name}" for alias in node.names)]


def import_graph(root: Path) -> ImportGraph:
    """The import graph of the packages under ``root`` (a checkout of the repository)."""
    files = _module_files(root)
    graph = ImportGraph()
    for module, path in files.items():
        graph.internal[module], graph.external[module] = set(), set()
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if not isinstance(node, ast.Import | ast.ImportFrom):
                continue
            names = _named(node, module, path.name == "__init__.py")
            if isinstance(node, ast.ImportFrom):
                # ``from pkg import sub`` names the module pkg.sub where there is one; names
                # that are not modules leave ``pkg`` itself.
                subs = [n for n in names[1:] if n in files]
                names = subs if len(subs) == len(names) - 1 else [names[0], *subs]
            for name in names:
                target = name
                while target and target not in files:
                    target = target.rpartition(".")[0]
                if target:
                    if target != module:
                        graph.internal[module].add(target)
                        graph.lines.setdefault((module, target), node.lineno)
                elif name:
                    graph.external[module].add(name.split(".")[0])
    return graph
