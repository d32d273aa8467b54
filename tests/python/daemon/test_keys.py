"""Robot key files and the base station's boot id."""
import pytest
from tensegrity_base.errors import InputError
from tensegrity_base.link.keys import load_key, next_boot_id, write_key


def test_key_round_trip_and_private_mode(tmp_path):
    k = write_key(tmp_path / "robot.key")
    assert load_key(tmp_path / "robot.key") == k and len(k) == 32
    assert (tmp_path / "robot.key").stat().st_mode & 0o077 == 0


@pytest.mark.parametrize("text, words", [("abcd", "64 hex"), ("zz" * 32, "non-hex")])
def test_bad_key_files_are_refused_naming_the_file(tmp_path, text, words):
    p = tmp_path / "bad.key"
    p.write_text(text)
    with pytest.raises(InputError, match=words) as e:
        load_key(p)
    assert "bad.key" in str(e.value)
    with pytest.raises(InputError, match="not found"):
        load_key(tmp_path / "missing.key")


def test_boot_id_strictly_increases_even_within_one_second(tmp_path):
    ids = [next_boot_id(tmp_path) for _ in range(5)]
    assert ids == sorted(set(ids))


def test_a_key_is_private_from_its_creation_whatever_the_umask(tmp_path, monkeypatch):
    import os

    modes = []
    real_open = os.open

    def spy(path, flags, mode=0o777, *a, **kw):
        modes.append((str(path), flags & os.O_CREAT, mode))
        return real_open(path, flags, mode, *a, **kw)

    old = os.umask(0)  # a umask that would leave a plain write world-readable
    try:
        loose = tmp_path / "robot.key"
        loose.write_text("00" * 32 + "\n")
        os.chmod(loose, 0o644)
        monkeypatch.setattr(os, "open", spy)
        k = write_key(loose)
    finally:
        os.umask(old)
    assert load_key(loose) == k
    assert loose.stat().st_mode & 0o777 == 0o600
    created = [m for p, c, m in modes if c]
    assert created == [0o600], modes  # created with the mode, not chmod-ed afterwards
    assert [p.name for p in tmp_path.iterdir()] == ["robot.key"]  # no temporary left behind
