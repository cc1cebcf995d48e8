"""Numba's cache is dropped when a kernel's source changes, including a helper in another file."""

import hashlib
import os

from plugins.kernel_cache import refresh


def _tree(tmp_path):
    root = tmp_path / "plugins"
    (root / "controllers" / "__pycache__").mkdir(parents=True)
    (root / "controllers" / "networks.py").write_text("from numba import njit\n")
    (root / "controllers" / "mlp.py").write_text("from numba import njit\nfrom .networks import x\n")
    (root / "README.py").write_text("no kernels here\n")
    return root


def _cached(root):
    files = [
        root / "controllers" / "__pycache__" / f"mlp.mlp_forward-85.py311{suffix}" for suffix in (".nbi", ".1.nbc")
    ]
    for path in files:
        path.write_bytes(b"old machine code")
    return files


def test_an_edit_of_an_inlined_helpers_file_drops_the_cache_and_other_edits_do_not(tmp_path, monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    root, stamp = _tree(tmp_path), tmp_path / "stamp"
    assert refresh(root, stamp)  # no stamp yet: whatever is cached may be from other sources
    files = _cached(root)
    assert not refresh(root, stamp) and all(path.exists() for path in files)
    (root / "README.py").write_text("still no kernels, edited\n")
    assert not refresh(root, stamp) and all(path.exists() for path in files)
    helper = root / "controllers" / "networks.py"
    helper.write_text("from numba import njit  # the sigmoid changed\n")
    os.utime(helper, ns=(helper.stat().st_atime_ns, helper.stat().st_mtime_ns + 1))
    assert refresh(root, stamp)
    assert not any(path.exists() for path in files)


def test_under_numba_cache_dir_only_this_trees_folders_are_dropped(tmp_path, monkeypatch):
    root, stamp, cache = _tree(tmp_path), tmp_path / "stamp", tmp_path / "numba-cache"
    folder = os.path.abspath(root / "controllers")
    ours = cache / f"controllers_{hashlib.sha1(folder.encode()).hexdigest()}" / "mlp.mlp_forward-85.py311.nbi"
    theirs = cache / "controllers_0123456789abcdef" / "other.f-1.py311.nbi"
    for path in (ours, theirs):
        path.parent.mkdir(parents=True)
        path.write_bytes(b"cached")
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(cache))
    assert refresh(root, stamp)
    assert not ours.exists() and theirs.exists()


def test_where_the_stamp_cannot_be_written_no_cache_is_removed(tmp_path, monkeypatch):
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    root = _tree(tmp_path)
    files = _cached(root)
    unwritable = tmp_path / "a-file" / "stamp"  # its parent is a file: mkdir and write fail
    (tmp_path / "a-file").write_text("")
    assert not refresh(root, unwritable)
    assert all(path.exists() for path in files)
