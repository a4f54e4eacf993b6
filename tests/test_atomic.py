"""The atomic writer reads the umask once: no thread sees it flipped while another creates a file."""

import os
import threading

from imageform import _atomic


def test_umask_is_not_flipped_per_file(tmp_path, monkeypatch):
    """Many files written from 8 threads: ``os.umask`` is never called (it was set to 0 and back for every
    temporary file, a window in which another thread's new file got mode 0666), and each file has the mode the
    process umask gives."""
    mask = os.umask(0o027)
    os.umask(mask)
    calls = []
    real = os.umask
    monkeypatch.setattr(os, "umask", lambda m: calls.append(m) or real(m))

    def work(k):
        for j in range(20):
            _atomic.write_text_atomic(tmp_path / f"f{k}_{j}.txt", "x")

    threads = [threading.Thread(target=work, args=(k,)) for k in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert calls == []
    modes = {(p.stat().st_mode & 0o777) for p in tmp_path.iterdir()}
    assert modes == {0o666 & ~mask}
    assert _atomic.default_file_mode() == 0o666 & ~mask
