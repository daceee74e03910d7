r"""``toolbox init``: commented template scenarios, one per scenario kind and one per attitude law.

A template is one of the commented files in ``examples/``, with a header naming where it came
from, and, for an attitude law, the law's full ``[controller]`` key list with every default read
from its gains dataclass in :data:`toolbox.control.schema.LAWS` (so the defaults are never
written twice).  The example for a kind is found by reading the files (``kind``, and for
``attitude`` the ``[controller] law``), not from a hand-kept list: a new example file is a new
template.

``write_template`` refuses to overwrite an existing file.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path
from typing import Optional

from .errors import ToolboxInputError

__all__ = ["examples_dir", "template_sources", "template_text", "write_template"]


def examples_dir() -> Path:
    """The directory of the example scenarios (``examples/`` beside the package).

    Returns
    -------
    pathlib.Path
    """
    path = Path(__file__).resolve().parents[1] / "examples"
    if not path.is_dir():
        raise ToolboxInputError("examples", f"the example scenarios are not installed (looked in {path})")
    return path


def template_sources() -> dict:
    """Every template and the example it is built from.

    Returns
    -------
    dict
        ``(kind, law)`` -> path: ``("attitude", law)`` for each attitude law that has an example,
        ``(kind, None)`` for every kind (its alphabetically first example; for ``attitude`` the
        ``pd+`` one).
    """
    out: dict = {}
    for path in sorted(examples_dir().glob("*.toml")):
        raw = tomllib.loads(path.read_text())
        kind = raw.get("kind", "attitude")
        if kind == "attitude":
            out.setdefault((kind, raw.get("controller", {}).get("law", "pd+")), path)
        else:
            out.setdefault((kind, None), path)
    if ("attitude", "pd+") in out:
        out[("attitude", None)] = out[("attitude", "pd+")]
    return out


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return "inf" if v == math.inf else repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, (tuple, list)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if dataclasses.is_dataclass(v):
        return "{ " + ", ".join(f"{f.name} = {_toml_value(getattr(v, f.name))}" for f in dataclasses.fields(v)) + " }"
    if v is None:
        return '"(none)"'
    raise TypeError(f"no TOML form for {v!r}")


def _default(f: dataclasses.Field):
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return None


def _controller_keys(law: str) -> list:
    """Comment lines: every [controller] key of ``law`` with its default, from the schema."""
    from .control.schema import COMMON_KEYS, LAWS

    s = LAWS[law]
    lines = [f"# every [controller] key of {law!r} {s.equation}, with the defaults of {s.gains.__name__}:"]
    for f in dataclasses.fields(s.gains):
        lines.append(f"#   {f.name} = {_toml_value(_default(f))}")
    extra = sorted(s.extra | (COMMON_KEYS - {"law"}))
    lines.append(f"#   and {', '.join(extra)} (see the README's law table)")
    theorem = ("Corollary " + s.theorem[1:] if s.theorem.startswith("C") else "Theorem " + s.theorem) if s.theorem \
        else "no theorem"
    lines.append(f"# toolbox check applies {theorem}; "
                 f"toolbox campaign {'runs it batched' if s.batched else 'has no batched kernel for it'}.")
    return lines


def _insert_after_section(text: str, section: str, lines: list) -> str:
    """``lines`` at the end of ``[section]`` (before the next table header)."""
    rows = text.splitlines()
    start = next((i for i, r in enumerate(rows) if r.strip().startswith(f"[{section}]")), None)
    if start is None:
        return text.rstrip("\n") + "\n\n" + "\n".join(lines) + "\n"
    end = next((i for i in range(start + 1, len(rows)) if rows[i].lstrip().startswith("[")), len(rows))
    while end > start + 1 and not rows[end - 1].strip():
        end -= 1
    return "\n".join(rows[:end] + lines + rows[end:]) + "\n"


def template_text(kind: str, law: Optional[str] = None) -> str:
    """The commented template scenario of ``kind`` (and, for ``attitude``, ``law``).

    Parameters
    ----------
    kind : str
        One of :data:`toolbox.scenario.KINDS`.
    law : str, optional
        An attitude law of :data:`toolbox.control.schema.LAWS` (``kind = "attitude"`` only;
        default ``pd+``).

    Returns
    -------
    str
        TOML text.
    """
    from .control.schema import LAWS
    from .scenario import KINDS

    if kind not in KINDS:
        raise ToolboxInputError("KIND", f"unknown scenario kind {kind!r}; expected one of {sorted(KINDS)}")
    if law is not None and kind != "attitude":
        raise ToolboxInputError("--law", f"kind {kind!r} names its laws in its own sections; --law is for "
                                         "kind 'attitude'")
    if law is not None and law not in LAWS:
        raise ToolboxInputError("--law", f"unknown law {law!r}; expected one of {list(LAWS)}")
    sources = template_sources()
    path = sources.get((kind, law))
    if path is None:
        raise ToolboxInputError("--law" if law else "KIND", f"no example scenario for {kind} {law or ''}".strip())
    others = [p.name for p in sorted(examples_dir().glob("*.toml"))
              if p != path and tomllib.loads(p.read_text()).get("kind", "attitude") == kind]
    head = [f"# Template written by `toolbox init {kind}{' --law ' + law if law else ''}` from examples/{path.name}."]
    if kind != "attitude" and others:
        head.append(f"# Other examples of this kind: {', '.join(others)}.")
    head.append("# Edit the values; every key is checked, and an unknown key is an error naming it.")
    text = "\n".join(head) + "\n" + path.read_text()
    if kind == "attitude":
        text = _insert_after_section(text, "controller", _controller_keys(law or "pd+"))
    tomllib.loads(text)  # a template always parses
    return text


def write_template(kind: str, law: Optional[str], out) -> Path:
    """Write :func:`template_text` to ``out``; an existing file is never overwritten.

    Parameters
    ----------
    kind, law : as :func:`template_text`
    out : str or Path, optional
        Target file (default ``<example name>.toml`` in the working directory).

    Returns
    -------
    pathlib.Path
    """
    text = template_text(kind, law)
    if out is None:
        out = template_sources()[(kind, law)].name
    out = Path(out)
    if out.exists():
        raise ToolboxInputError("--out", f"{out} exists; toolbox init does not overwrite files")
    out.parent.mkdir(parents=True, exist_ok=True)
    try:
        with open(out, "x") as fh:  # exclusive create: no race with another writer
            fh.write(text)
    except FileExistsError:
        raise ToolboxInputError("--out", f"{out} exists; toolbox init does not overwrite files") from None
    return out
