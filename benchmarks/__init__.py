"""Benchmarks.  Each module exposes ``run() -> list[dict]`` with rows
``{"name", "value", "unit", "target", "baseline"}``; ``python -m benchmarks``
runs them all and prints one table."""


def format_table(rows) -> str:
    head = ("benchmark", "value", "unit", "target", "baseline")
    body = [
        (r["name"], _fmt(r["value"]), r.get("unit", ""), _fmt(r.get("target")), _fmt(r.get("baseline")))
        for r in rows
    ]
    w = [max(len(str(x[i])) for x in [head, *body]) for i in range(5)]
    line = lambda x: "  ".join(str(v).ljust(w[i]) for i, v in enumerate(x))  # noqa: E731
    return "\n".join([line(head), line(["-" * n for n in w]), *map(line, body)])


def _fmt(v):
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)
