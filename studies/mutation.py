"""Mutation testing of the rule modules: does the test suite notice when a rule changes?

Each mutant changes one thing in one module's source (a comparison flipped or made strict,
an arithmetic operator swapped, a number nudged, a ``not`` dropped, a boolean operator
swapped, a ``True``/``False`` inverted) and runs that module's tests against it; a mutant
the tests pass is a survivor. The module is restored after every mutant, however the run
ends. Compiled kernels are mutated too (numba compiles the mutant; ``NUMBA_CACHE_DIR`` goes
to a scratch folder so no mutant reaches the real cache).

Run from the repository root, with nothing else writing the tree:

    python studies/mutation.py uav_coop_env/sim/metrics.py tests/test_metrics.py
        tests/test_published_thresholds.py [--limit 200] [--out docs/results/mutation/X.json]

(one command line).

Prints each survivor (line, what changed) and the kill rate.
"""

from __future__ import annotations

import argparse
import ast
import json
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
from baselines.results_io import atomic_write_text  # noqa: E402

_COMPARE_SWAPS = {ast.Lt: ast.LtE, ast.LtE: ast.Lt, ast.Gt: ast.GtE, ast.GtE: ast.Gt,
                  ast.Eq: ast.NotEq, ast.NotEq: ast.Eq}
_BINOP_SWAPS = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult}
_BOOL_SWAPS = {ast.And: ast.Or, ast.Or: ast.And}


@dataclass(frozen=True)
class Mutant:
    """One change: the ``index``-th mutable node of its kind, at ``line``."""

    kind: str
    index: int
    line: int
    what: str


class _Mutator(ast.NodeTransformer):
    """Walks the tree counting the mutable nodes of each kind; changes the ``target`` one."""

    def __init__(self, target: Mutant | None = None) -> None:
        self.target, self.found = target, []
        self._counts: dict[str, int] = {}

    def _visit_point(self, kind: str, node: ast.AST, what: str) -> bool:
        index = self._counts.get(kind, 0)
        self._counts[kind] = index + 1
        mutant = Mutant(kind, index, getattr(node, "lineno", 0), what)
        self.found.append(mutant)
        return self.target is not None and (self.target.kind, self.target.index) == (kind, index)

    def visit_Expr(self, node: ast.Expr) -> ast.AST:
        # Docstrings and bare strings are not rules.
        if isinstance(node.value, ast.Constant) and isinstance(node.value.value, str):
            return node
        return self.generic_visit(node)

    def visit_Compare(self, node: ast.Compare) -> ast.AST:
        self.generic_visit(node)
        for k, op in enumerate(node.ops):
            swap = _COMPARE_SWAPS.get(type(op))
            if swap and self._visit_point("compare", node,
                                          f"{type(op).__name__} -> {swap.__name__}"):
                node.ops[k] = swap()
        return node

    def visit_BinOp(self, node: ast.BinOp) -> ast.AST:
        self.generic_visit(node)
        swap = _BINOP_SWAPS.get(type(node.op))
        if swap and self._visit_point("binop", node,
                                      f"{type(node.op).__name__} -> {swap.__name__}"):
            node.op = swap()
        return node

    def visit_BoolOp(self, node: ast.BoolOp) -> ast.AST:
        self.generic_visit(node)
        swap = _BOOL_SWAPS[type(node.op)]
        if self._visit_point("boolop", node, f"{type(node.op).__name__} -> {swap.__name__}"):
            node.op = swap()
        return node

    def visit_UnaryOp(self, node: ast.UnaryOp) -> ast.AST:
        self.generic_visit(node)
        if isinstance(node.op, ast.Not) and self._visit_point("not", node, "not x -> x"):
            return node.operand
        return node

    def visit_Constant(self, node: ast.Constant) -> ast.AST:
        value = node.value
        if isinstance(value, bool):
            if self._visit_point("bool", node, f"{value} -> {not value}"):
                return ast.copy_location(ast.Constant(not value), node)
        elif isinstance(value, int | float) and not isinstance(value, complex):
            nudged = value + 1 if isinstance(value, int) else (value * 1.1 if value else 0.1)
            if self._visit_point("number", node, f"{value!r} -> {nudged!r}"):
                return ast.copy_location(ast.Constant(nudged), node)
        return node


def mutants_of(source: str) -> list[Mutant]:
    """Every mutant of ``source``, in source order."""
    mutator = _Mutator()
    mutator.visit(ast.parse(source))
    return sorted(mutator.found, key=lambda m: (m.line, m.kind, m.index))


def mutated(source: str, mutant: Mutant) -> str:
    """``source`` with ``mutant`` applied."""
    tree = _Mutator(mutant).visit(ast.parse(source))
    return ast.unparse(ast.fix_missing_locations(tree))


def _tests_pass(tests: list[str], cache: str) -> bool:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache, "PYTHONDONTWRITEBYTECODE": "1"}
    done = subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider",
                           "-p", "no:randomly", *tests], cwd=ROOT, env=env,
                          capture_output=True, text=True, timeout=900)
    return done.returncode == 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("module", help="the source file to mutate")
    parser.add_argument("tests", nargs="+", help="the test files that hold its rules")
    parser.add_argument("--limit", type=int, default=0, help="at most this many mutants")
    parser.add_argument("--out", help="write the survivors and the kill rate as JSON here")
    args = parser.parse_args(argv)
    path = ROOT / args.module
    original = path.read_text()
    mutants = mutants_of(original)
    if args.limit:
        mutants = mutants[: args.limit]
    survivors, killed, start = [], 0, time.monotonic()
    with tempfile.TemporaryDirectory() as cache:
        if not _tests_pass(args.tests, cache):
            raise SystemExit("the tests fail on the unmutated module; fix that first")
        try:
            for k, mutant in enumerate(mutants, 1):
                path.write_text(mutated(original, mutant))
                if _tests_pass(args.tests, cache):
                    survivors.append(mutant)
                    print(f"survived: line {mutant.line}: {mutant.kind} {mutant.what}",
                          flush=True)
                else:
                    killed += 1
                if k % 10 == 0:
                    print(f"{k}/{len(mutants)} mutants, {killed} killed, "
                          f"{time.monotonic() - start:.0f} s", flush=True)
        finally:
            path.write_text(original)
    rate = killed / max(len(mutants), 1)
    print(f"{args.module}: {killed} of {len(mutants)} mutants killed ({100 * rate:.1f} %)")
    if args.out:
        atomic_write_text(args.out, json.dumps({"module": args.module, "tests": args.tests,
                                   "mutants": len(mutants), "killed": killed,
                                   "survivors": [m.__dict__ for m in survivors]},
                                         indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
