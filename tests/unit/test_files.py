"""Atomic writes: an existing file's mode kept, leftovers of interrupted writes cleaned, outputs as a set."""

import os
import time

from hvacil.files import LEFTOVER_AGE_S, replaced_folder, write_text_atomic


def test_a_rewrite_keeps_the_files_and_the_folders_permissions(tmp_path):
    private = tmp_path / "private.txt"
    write_text_atomic(private, "one")
    os.chmod(private, 0o600)
    write_text_atomic(private, "two")
    assert private.read_text() == "two" and private.stat().st_mode & 0o777 == 0o600
    folder = tmp_path / "out"
    with replaced_folder(folder) as stage:
        (stage / "a").write_text("1")
    os.chmod(folder, 0o700)
    with replaced_folder(folder) as stage:
        (stage / "a").write_text("2")
    assert (folder / "a").read_text() == "2" and folder.stat().st_mode & 0o777 == 0o700


def test_leftovers_of_a_killed_write_go_with_the_next_write_of_the_same_target(tmp_path):
    old = time.time() - 2 * LEFTOVER_AGE_S
    stale = tmp_path / ".results.json.hvacil-incomplete-abc123.tmp"
    fresh = tmp_path / ".results.json.hvacil-incomplete-def456.tmp"  # another writer's, under way
    other = tmp_path / ".tables.md.hvacil-incomplete-xyz.tmp"          # another target's
    for path in (stale, fresh, other):
        path.write_text("half")
    for path in (stale, other):
        os.utime(path, (old, old))
    stale_folder = tmp_path / ".out.hvacil-incomplete-q1w2"
    stale_folder.mkdir()
    os.utime(stale_folder, (old, old))
    write_text_atomic(tmp_path / "results.json", "{}")
    assert not stale.exists() and fresh.exists() and other.exists()
    with replaced_folder(tmp_path / "out") as stage:
        (stage / "x").write_text("1")
    assert not stale_folder.exists() and (tmp_path / "out" / "x").read_text() == "1"
