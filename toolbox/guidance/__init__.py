"""Guidance: attitude reference generation (Chapter 7) and the NSB tasks (Chapter 8)."""
