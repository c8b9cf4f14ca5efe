"""The kernels' disk cache is dropped when a kernel source changes (kernels/_stale.py)."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

from taskstack.hlp.kernels._stale import drop_if_changed


def _kernel(cache_dir: Path, name: str) -> SimpleNamespace:
    """A stand-in for a numba dispatcher with a disk cache: its index file exists."""
    index = cache_dir / f"{name}.nbi"
    index.write_text("index")
    cache = SimpleNamespace(_cache_path=str(cache_dir), _cache_file=SimpleNamespace(
        _index_path=str(index)))  # fmt: skip
    return SimpleNamespace(py_func=lambda: None, _cache=cache)


def test_a_changed_source_drops_every_index_and_an_unchanged_one_keeps_them(
    tmp_path: Path,
) -> None:
    """The first load stamps the sources; editing one of them (not the kernel's own file)
    removes every kernel's index on the next load, and an unchanged tree removes none."""
    cache, src = tmp_path / "cache", tmp_path / "src"
    cache.mkdir()
    src.mkdir()
    (src / "a.py").write_text("def f(): ...\n")
    (src / "b.py").write_text("def g(): ...\n")
    module = SimpleNamespace(f=_kernel(cache, "f"), g=_kernel(cache, "g"), x=1)
    assert drop_if_changed([module], src.glob("*.py"), "t")  # no stamp yet: dropped
    for name in ("f", "g"):
        (cache / f"{name}.nbi").write_text("index")
    assert not drop_if_changed([module], src.glob("*.py"), "t")
    assert (cache / "f.nbi").exists() and (cache / "g.nbi").exists()
    (src / "b.py").write_text("def g(): return 1\n")
    assert drop_if_changed([module], src.glob("*.py"), "t")
    assert not (cache / "f.nbi").exists() and not (cache / "g.nbi").exists()
