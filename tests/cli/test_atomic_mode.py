"""Files the toolbox writes get the mode a plain open() gives (0666 less the umask), not mkstemp's 0600."""

import os

from toolbox.io import atomic_write


def test_atomic_write_gives_the_umask_mode(tmp_path):
    old = os.umask(0o022)
    try:
        p = atomic_write(tmp_path / "x.txt", lambda tmp: tmp.write_text("ok"))
    finally:
        os.umask(old)
    assert p.read_text() == "ok"
    assert (p.stat().st_mode & 0o777) == 0o644
