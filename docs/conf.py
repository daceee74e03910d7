"""Sphinx configuration of the toolbox's documentation site (``make docs``).

The API pages are generated here, at build time, from the same public lists the docstring test
(``tests/docs/test_docstrings.py``) checks: ``toolbox.__all__``, each subpackage's ``__all__`` or,
for a subpackage without one, its modules' ``__all__``; every other public module is listed with
its docstring, so that each module is a target of ``:mod:``.  The examples page is generated from
``examples/``.  The notebooks of ``notebooks/`` are copied next to them and rendered by myst-nb
(markdown, code and whatever outputs the file stores).  Generated pages go to
``docs/_generated/`` (not committed).

The notebooks are not executed: the files store no outputs, so their pages show the markdown
and the code.  ``TOOLBOX_DOCS_EXECUTE=1 make docs`` executes each of them in a fresh kernel and
shows the printed results and figures (8.4 minutes for the nine on 2 cores shared with other
work); the results are cached in ``docs/_build/.jupyter_cache``, and a notebook is executed
again only when its code changes.
"""

from __future__ import annotations

import importlib
import inspect
import os
import pkgutil
import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import toolbox  # noqa: E402

project = "spacecraft-formation-toolbox"
author = "the toolbox's authors"
release = toolbox.__version__
extensions = ["sphinx.ext.autodoc", "sphinx.ext.mathjax", "sphinx.ext.viewcode", "numpydoc", "myst_nb"]
exclude_patterns = ["_build"]
numpydoc_show_class_members = False
numpydoc_validation_checks = set()
autodoc_member_order = "bysource"
autodoc_typehints = "none"
myst_heading_anchors = 3
myst_enable_extensions = ["dollarmath"]  # the notebooks write math as $...$, as Jupyter does
nb_execution_mode = "cache" if os.environ.get("TOOLBOX_DOCS_EXECUTE") == "1" else "off"
nb_execution_timeout = 600  # per cell, as in tests/test_notebooks.py
nb_execution_raise_on_error = True
html_theme = "alabaster"

GEN = Path(__file__).resolve().parent / "_generated"


def _modules(pkg: str):
    """The package's modules: not the private ones (``_name``), not the subpackages (they have
    their own pages), and not a module whose name the package gives to a public object
    (``toolbox.conditions.verify`` is the function)."""
    mod = importlib.import_module(pkg)
    out = []
    for info in pkgutil.iter_modules(getattr(mod, "__path__", ()), pkg + "."):
        short = info.name.rsplit(".", 1)[1]
        if info.ispkg or short.startswith("_"):
            continue
        sub = importlib.import_module(info.name)
        if getattr(mod, short, sub) is sub:
            out.append(info.name)
    return out


def _entries(where: str, names) -> list[str]:
    m = importlib.import_module(where)
    lines = [f".. currentmodule:: {where}", ""]
    for name in names:
        obj = getattr(m, name)
        if inspect.isclass(obj):
            lines += [f".. autoclass:: {name}", "   :members:", ""]
        elif callable(obj):
            lines += [f".. autofunction:: {name}", ""]
    return lines


def _api_page(pkg: str) -> str:
    """The package's page: its public names (the package's ``__all__``, or else its modules'
    ``__all__``, each under its module) and every other module's docstring, so that each module
    is a target of ``:mod:`` (a relative ``:mod:`.name``` in a docstring resolves to the module
    of that package, not to a module of the same name elsewhere)."""
    mod = importlib.import_module(pkg)
    lines = [pkg, "=" * len(pkg), "", f".. automodule:: {pkg}", "   :no-members:", ""]
    if hasattr(mod, "__all__"):
        lines += _entries(pkg, mod.__all__)
    for where in _modules(pkg):
        lines += [where, "-" * len(where), "", f".. automodule:: {where}", "   :no-members:", ""]
        names = [] if hasattr(mod, "__all__") else getattr(importlib.import_module(where), "__all__", [])
        lines += _entries(where, names) if names else []
    return "\n".join(lines) + "\n"


def _write(path: Path, data: bytes) -> None:
    """Write only what changed, so that an unchanged page is not read again."""
    if not path.exists() or path.read_bytes() != data:
        path.write_bytes(data)


def _generate() -> None:
    GEN.mkdir(exist_ok=True)
    pkgs = ["toolbox"] + [f"toolbox.{i.name}" for i in pkgutil.iter_modules(toolbox.__path__) if i.ispkg]
    toc = ["API reference", "=============", "", "Every public function and class, from its numpydoc docstring.", "",
           ".. toctree::", "   :maxdepth: 1", ""]
    for pkg in pkgs:
        _write(GEN / f"api_{pkg}.rst", _api_page(pkg).encode())
        toc.append(f"   api_{pkg}")
    _write(GEN / "api.rst", ("\n".join(toc) + "\n").encode())
    ex = ["Example scenarios", "=================", "", "```{include} ../../examples/README.md", ":start-line: 2", "```", ""]
    for path in sorted((ROOT / "examples").glob("*.toml")):
        ex += [f"## `{path.name}`", "", f"```{{literalinclude}} ../../examples/{path.name}", ":language: toml", "```", ""]
    _write(GEN / "examples.md", "\n".join(ex).encode())
    nbs = GEN / "notebooks"
    nbs.mkdir(exist_ok=True)
    sources = {path.name: path for path in (ROOT / "notebooks").glob("*.ipynb")}
    for old in nbs.glob("*.ipynb"):
        if old.name not in sources:
            old.unlink()
    for name, path in sources.items():
        _write(nbs / name, path.read_bytes())


_generate()


_TICKS = re.compile(r"(`+[^`]*`+)")


def _escape_bars(app, what, name, obj, options, lines) -> None:
    """Docstrings write norms as ``|x|``; reST would read ``|x|`` as a substitution.  Escape every
    bar outside literals, roles and ``.. math::`` blocks (the docstring source is unchanged)."""
    in_math, indent = False, 0
    for i, line in enumerate(lines):
        stripped = line.lstrip()
        if in_math:
            if stripped and len(line) - len(stripped) <= indent:
                in_math = False
            else:
                continue
        if stripped.startswith(".. math::"):
            in_math, indent = True, len(line) - len(stripped)
            continue
        parts = _TICKS.split(line)
        lines[i] = "".join(p if j % 2 else p.replace("|", r"\|") for j, p in enumerate(parts))


def setup(app):
    app.connect("autodoc-process-docstring", _escape_bars)
