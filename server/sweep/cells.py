"""A spec expanded into cells: one run each, named by a digest of what it runs.

A cell's id hashes its axes, its perturbation and the spec's seed, nothing about when or where
it runs: the same spec gives the same ids on every engine, a rerun finds the cells already done,
and the table sorted by id is independent of the order cells finished in. A cell carries what a
worker needs (the target's document, not its path), so remote workers need no shared files.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from taskstack.server.sweep.spec import Range, SpecError, SweepSpec

CELL_ID_CHARS = 16  # hex digits of the sha-1: collisions need ~4·10⁹ cells


@dataclass(frozen=True)
class Cell:
    """One run: ``axes`` become the table's columns, ``job`` is what the worker reads."""

    id: str
    axes: dict[str, Any]
    job: dict[str, Any] = field(repr=False)

    def payload(self) -> dict[str, Any]:
        """What is sent to a worker (plain data: pickles on every engine)."""
        return {"id": self.id, "axes": self.axes, "job": self.job}


def cell_id(kind: str, axes: dict[str, Any], salt: dict[str, Any]) -> str:
    """A stable id of a cell (sha-1 of its canonical JSON)."""
    text = json.dumps({"kind": kind, "axes": axes, **salt}, sort_keys=True, default=str)
    return hashlib.sha1(text.encode()).hexdigest()[:CELL_ID_CHARS]


def _draw(values: list[Any] | Range, rng: np.random.Generator) -> Any:
    if isinstance(values, Range):
        lo, hi = values.bounds
        if values.kind == "uniform":
            return float(rng.uniform(lo, hi))
        return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
    return values[int(rng.integers(len(values)))]


def _combinations(spec: SweepSpec, base: dict[str, list[Any]]) -> list[dict[str, Any]]:
    """The axis values of every cell: the grid, or ``spec.draws`` random picks."""
    axes: dict[str, list[Any] | Range] = {**base, **spec.axes.given()}
    names = list(axes)
    if spec.draws is None:
        lists = [axes[n] for n in names]  # no Range here: the spec refuses it without draws
        return [dict(zip(names, combo, strict=True)) for combo in itertools.product(*lists)]  # type: ignore[arg-type]
    rng = np.random.default_rng(np.random.SeedSequence((spec.seed, 0x5EE9)))
    return [{n: _draw(axes[n], rng) for n in names} for _ in range(spec.draws)]


def _scene_jobs(spec: SweepSpec) -> dict[str, dict[str, Any]]:
    from taskstack.server.sim.headless import TargetError, load_target

    jobs = {}
    for i, target in enumerate(spec.targets):
        path = spec.resolve(target)
        name = str(path) if path.suffix in (".yaml", ".yml", ".json") or path.exists() else target
        try:
            preset = load_target(name)
        except TargetError as err:
            raise SpecError([(f"targets.{i}", str(err))]) from None
        data = preset.model_dump(mode="json")
        digest = hashlib.sha1(json.dumps(data, sort_keys=True).encode()).hexdigest()[:12]
        jobs[target] = {"preset": data, "preset_digest": digest}
    return jobs


def _problem_jobs(spec: SweepSpec) -> dict[str, dict[str, Any]]:
    """The problem documents of ``spec.documents``, by ``file#index``."""
    from taskstack.hlp.document import DocumentError, parse_documents

    jobs = {}
    for i, name in enumerate(spec.documents):
        path = spec.resolve(name)
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            docs, _ = parse_documents(data)
        except OSError as err:
            raise SpecError([(f"documents.{i}", f"cannot read {path}: {err.strerror}")]) from None
        except json.JSONDecodeError as err:
            raise SpecError([(f"documents.{i}", f"{path}: invalid JSON: {err}")]) from None
        except DocumentError as err:
            raise SpecError([(f"documents.{i}", f"{path}: {line}") for line in err.errors]
                            ) from None  # fmt: skip
        for k, doc in enumerate(docs):
            jobs[f"{name}#{k}"] = {"document": doc.model_dump(mode="json")}
    return jobs


def expand(spec: SweepSpec) -> list[Cell]:
    """Every cell of ``spec``, sorted by id, duplicates (random picks) once.

    Raises:
        SpecError: a target or document that cannot be read, or too many cells.
    """
    salt: dict[str, Any] = {"seed": spec.seed}
    cells: dict[str, Cell] = {}
    if spec.kind == "scenes":
        jobs = _scene_jobs(spec)
        salt["perturb"] = spec.perturb.model_dump()
        base = {"target": list(jobs), "seed": list(range(spec.seeds))}
        _check_size(spec, base)
        for axes in _combinations(spec, base):
            job = {**jobs[axes["target"]], "perturb": salt["perturb"], "spec_seed": spec.seed,
                   "timeout_s": spec.timeout_s}  # fmt: skip
            key = {**axes, "preset_digest": job["preset_digest"]}
            cid = cell_id("scenes", key, salt)
            cells[cid] = Cell(cid, {"kind": "scenes", **axes}, {"kind": "scenes", **job})
    else:
        _add_problem_cells(spec, salt, cells)
    return [cells[k] for k in sorted(cells)]


def _add_problem_cells(spec: SweepSpec, salt: dict[str, Any], cells: dict[str, Cell]) -> None:
    family = spec.family
    if family is not None:
        shape = family.model_dump(exclude={"levels", "problems"})
        base = {"levels": list(family.levels), "problem": list(range(family.problems))}
        _check_size(spec, base)
        for axes in _combinations(spec, base):
            axes = {"target": "random_family", **axes}
            cid = cell_id("problems", {**axes, **shape}, salt)
            job = {"kind": "problems", "family": shape, "spec_seed": spec.seed,
                   "timeout_s": spec.timeout_s}  # fmt: skip
            cells[cid] = Cell(cid, {"kind": "problems", **axes}, job)
    if spec.documents:
        jobs = _problem_jobs(spec)
        base = {"target": list(jobs)}
        _check_size(spec, base)
        for axes in _combinations(spec, base):
            job = {"kind": "problems", **jobs[axes["target"]], "timeout_s": spec.timeout_s}
            digest = hashlib.sha1(json.dumps(job["document"], sort_keys=True).encode())
            cid = cell_id("problems", {**axes, "document": digest.hexdigest()[:12]}, salt)
            cells[cid] = Cell(cid, {"kind": "problems", "levels": None, "problem": None,
                                    **axes}, job)  # fmt: skip


def _check_size(spec: SweepSpec, base: dict[str, list[Any]]) -> None:
    from taskstack.server.sweep.spec import MAX_CELLS

    if spec.draws is not None:
        return
    n = math.prod(len(v) for v in base.values())
    for values in spec.axes.given().values():
        n *= len(values)  # type: ignore[arg-type]
    if n > MAX_CELLS:
        raise SpecError([("axes", f"{n} cells, at most {MAX_CELLS} (use draws: N)")])


__all__ = ["Cell", "cell_id", "expand"]
