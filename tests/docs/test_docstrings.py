"""Every public function and class has a docstring with a one-line summary, and its numpydoc
sections parse.

Public means: named in ``toolbox.__all__`` or in the ``__all__`` of a subpackage, or, for a
subpackage without one, of its modules (the API reference of the docs site is built from the
same lists).  A numpydoc section is a known header
(``Parameters``, ``Returns``, ...) underlined with dashes of the same length; the entries of the
parameter-like sections are ``name : type`` lines (or a bare ``name``) at the section's indent,
with their descriptions indented below.  The Sphinx build itself is ``test_sphinx_build.py``.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re

import pytest

import toolbox

SECTIONS = ("Parameters", "Returns", "Yields", "Receives", "Raises", "Warns", "Other Parameters", "Attributes",
            "Methods", "See Also", "Notes", "References", "Examples", "Warnings")
#: sections of ``name : type`` entries; in Returns, Yields, Raises ... an entry may be a bare type
NAMED_SECTIONS = {"Parameters", "Other Parameters", "Attributes", "Methods"}
ENTRY_SECTIONS = NAMED_SECTIONS | {"Returns", "Yields", "Receives", "Raises", "Warns"}


def _packages():
    names = ["toolbox"]
    for info in pkgutil.iter_modules(toolbox.__path__):
        if info.ispkg:
            names.append(f"toolbox.{info.name}")
    return names


def _callable(obj) -> bool:
    return inspect.isclass(obj) or inspect.isfunction(obj) or inspect.isbuiltin(obj) or hasattr(obj, "py_func")


def _public():
    """(dotted name, object) of every public function and class.

    A subpackage's ``__all__`` is its public API; a subpackage without one (``toolbox.sim``,
    ``toolbox.attitude``, ...) publishes the ``__all__`` of each of its modules.
    """
    out = []
    for pkg in _packages():
        mod = importlib.import_module(pkg)
        if hasattr(mod, "__all__"):
            sources = [(pkg, mod)]
        else:
            sources = [(m.name, importlib.import_module(m.name))
                       for m in pkgutil.iter_modules(mod.__path__, pkg + ".")]
        for where, m in sources:
            for name in getattr(m, "__all__", ()):
                obj = getattr(m, name)
                if _callable(obj):
                    out.append((f"{where}.{name}", obj))
    return out


PUBLIC = _public()


def parse_sections(doc: str) -> dict:
    """The numpydoc sections of a docstring: header -> list of body lines; raises ValueError if malformed."""
    lines = inspect.cleandoc(doc).splitlines()
    sections, current = {}, None
    i = 0
    while i < len(lines):
        line = lines[i]
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if line.strip() in SECTIONS and re.fullmatch(r"\s*-{3,}\s*", nxt):
            if len(nxt.strip()) != len(line.strip()):
                raise ValueError(f"underline of {line.strip()!r} is {len(nxt.strip())} dashes")
            if line.strip() in sections:
                raise ValueError(f"section {line.strip()!r} twice")
            current = line.strip()
            sections[current] = []
            i += 2
            continue
        if re.fullmatch(r"\s*-{3,}\s*", nxt) and line.strip() and not line.startswith(" "):
            raise ValueError(f"unknown section header {line.strip()!r}")
        if current is not None:
            sections[current].append(line)
        i += 1
    for name, body in sections.items():
        body = [b for b in body]
        while body and not body[-1].strip():
            body.pop()
        if not any(b.strip() for b in body):
            raise ValueError(f"section {name!r} is empty")
        if name in ENTRY_SECTIONS:
            base = min(len(b) - len(b.lstrip()) for b in body if b.strip())
            first = next(b for b in body if b.strip())
            if len(first) - len(first.lstrip()) != base:
                raise ValueError(f"section {name!r} starts with a description, not an entry")
            for b in body if name in NAMED_SECTIONS else ():
                if b.strip() and len(b) - len(b.lstrip()) == base:
                    entry = b.strip()
                    if not re.match(r"^(\*{0,2}[\w.\[\]()]+(, *\*{0,2}[\w.\[\]()]+)*|[\w.]+)( : .+)?$|^[\w.,() *]+ : ", entry):
                        raise ValueError(f"section {name!r}: entry {entry!r} is not 'name : type'")
    return sections


def summary_line(doc: str) -> str:
    return inspect.cleandoc(doc).splitlines()[0].strip() if doc and doc.strip() else ""


def test_public_names_are_found():
    # the toolbox's own entry points, the interop blocks and the symbolic models are listed
    names = {n for n, _ in PUBLIC}
    for required in ("toolbox.simulate", "toolbox.ClosedLoop", "toolbox.interop.linearize",
                     "toolbox.symbolic.linearize", "toolbox.plots.plot_response", "toolbox.sim.simulate.simulate",
                     "toolbox.attitude.dynamics.RigidBody"):
        assert required in names
    assert len(PUBLIC) > 350  # 391 when written


@pytest.mark.parametrize("name, obj", PUBLIC, ids=[n for n, _ in PUBLIC])
def test_docstring_has_summary_and_parsing_sections(name, obj):
    doc = inspect.getdoc(obj) if not hasattr(obj, "py_func") else obj.py_func.__doc__
    if inspect.isclass(obj) and obj.__doc__ is None:
        doc = None
    assert doc and doc.strip(), f"{name} has no docstring"
    first = summary_line(doc)
    assert len(first) >= 10, f"{name}: summary line {first!r} is too short"
    parse_sections(doc)


def test_parser_rejects_malformed_sections():
    ok = "Summary.\n\nParameters\n----------\nx : float\n    A value.\n\nReturns\n-------\nfloat\n"
    assert set(parse_sections(ok)) == {"Parameters", "Returns"}
    for bad in ("Summary.\n\nParameters\n------\nx : float\n",              # underline length
                "Summary.\n\nParameters\n----------\n",                     # empty section
                "Summary.\n\nParameters\n----------\n    x is a float\n",    # description without entry
                "Summary.\n\nParameter\n---------\nx : float\n"):           # unknown header
        with pytest.raises(ValueError):
            parse_sections(bad)
