"""Reproducible thesis studies: one module per table or figure, each with ``run(...) -> dict``.

Every ``run`` returns ``{"id", "title", "rows": [...], "provenance": {...}}``; a row is
``{"label", "thesis", "measured", "rel_diff", "note"}`` (see :func:`analysis._common.row`).
``toolbox reproduce ID`` prints them.
"""
