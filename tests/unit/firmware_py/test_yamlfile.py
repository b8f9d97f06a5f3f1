"""firmware_py.yamlfile's cache of large documents: what a file holds now, never a stale or damaged
entry, and nothing lost when the cache cannot be used."""

from __future__ import annotations

import os

import pytest
import yaml

from firmware_py import yamlfile
from firmware_py.coefficients import default_table_path, load_table


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.delenv("CACHE_DIRECTORY", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    return tmp_path / "xdg" / "homing-controller"


def big(value: float = 1.5) -> str:
    rows = "".join(f"- {{lambda: {i / 1000}, theta: [{value}, -0.0, 1.0e+300, .inf, null, true, 'x: {i}']}}\n"
                   for i in range(1, 400))
    return f"name: big\nnested: {{a: [1, 2, {{b: c}}]}}\nrows:\n{rows}"


def entries(folder):
    return sorted(p for p in folder.iterdir() if not p.name.startswith(".")) if folder.exists() else []


def never_parsed(monkeypatch):
    def fail(_text):
        raise AssertionError("parsed, not taken from the cache")
    monkeypatch.setattr(yamlfile, "load_without_aliases", fail)


def test_a_large_document_is_parsed_once_and_then_read_from_the_cache(cache, tmp_path, monkeypatch):
    path = tmp_path / "big.yaml"
    path.write_text(big())
    assert len(path.read_bytes()) >= yamlfile.CACHE_MIN_BYTES
    expected = yaml.safe_load(path.read_text())
    first = yamlfile.read_yaml(path, ValueError)
    assert first == expected and len(entries(cache)) == 1
    assert (entries(cache)[0].stat().st_mode & 0o777) == 0o600 and (cache.stat().st_mode & 0o777) == 0o700
    never_parsed(monkeypatch)
    second = yamlfile.read_yaml(path, ValueError)
    assert second == expected and second is not first
    assert [type(v) for v in second["rows"][0]["theta"]] == [float, float, float, float, type(None), bool, str]
    assert repr(second["rows"][0]["theta"][1]) == "-0.0"


def test_an_edited_file_is_parsed_again(cache, tmp_path):
    path = tmp_path / "big.yaml"
    path.write_text(big(1.5))
    assert yamlfile.read_yaml(path, ValueError)["rows"][0]["theta"][0] == 1.5
    path.write_text(big(2.5))
    assert yamlfile.read_yaml(path, ValueError)["rows"][0]["theta"][0] == 2.5
    assert len(entries(cache)) == 2


@pytest.mark.parametrize("damage", ["flip", "truncate", "empty", "header", "group-writable"])
def test_a_damaged_entry_is_ignored_and_rewritten(cache, tmp_path, damage):
    path = tmp_path / "big.yaml"
    path.write_text(big())
    expected = yamlfile.read_yaml(path, ValueError)
    [entry] = entries(cache)
    data = entry.read_bytes()
    if damage == "flip":  # a digit changed in the body: still JSON, but not what was written
        at = data.index(b"1.5")
        entry.write_bytes(data[:at] + b"7" + data[at + 1:])
    elif damage == "truncate":
        entry.write_bytes(data[:len(data) // 2])
    elif damage == "empty":
        entry.write_bytes(b"")
    elif damage == "header":
        entry.write_bytes(data.replace(b"homing-yaml-cache/1", b"homing-yaml-cache/0", 1))
    else:
        entry.chmod(0o620)
    assert yamlfile.read_yaml(path, ValueError) == expected
    assert entry.read_bytes() == data and (entry.stat().st_mode & 0o777) == 0o600  # rewritten


def test_without_a_usable_cache_the_file_is_parsed(cache, tmp_path, monkeypatch):
    path = tmp_path / "big.yaml"
    path.write_text(big())
    expected = yaml.safe_load(path.read_text())
    cache.parent.mkdir(parents=True)
    cache.write_text("a file where the folder would be")
    assert yamlfile.read_yaml(path, ValueError) == expected
    assert cache.is_file()  # left as it was
    monkeypatch.setenv("CACHE_DIRECTORY", str(tmp_path / "systemd"))
    assert yamlfile.cache_dir() == tmp_path / "systemd"


def test_what_json_cannot_carry_exactly_is_never_cached(cache, tmp_path):
    for name, head in (("keys", "1: integer key\n"), ("date", "when: 2026-12-20\n"), ("set", "s: !!set {a, b}\n"),
                       ("binary", "b: !!binary aGVsbG8=\n")):
        path = tmp_path / f"{name}.yaml"
        path.write_text(head + big())
        assert yamlfile.read_yaml(path, ValueError) == yaml.safe_load(path.read_text())
    assert entries(cache) == []


def test_small_files_and_refused_files_leave_no_entry(cache, tmp_path):
    small = tmp_path / "small.yaml"
    small.write_text("a: 1\n")
    assert yamlfile.read_yaml(small, ValueError) == {"a": 1}
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text("x: &x [1, 2]\ny: *x\n" + big())
    for _ in range(2):
        with pytest.raises(ValueError, match="aliases"):
            yamlfile.read_yaml(bomb, ValueError)
    broken = tmp_path / "broken.yaml"
    broken.write_text(big() + "  - [unclosed\n")
    with pytest.raises(ValueError, match="not valid YAML"):
        yamlfile.read_yaml(broken, ValueError)
    assert entries(cache) == []


def test_the_newest_entries_are_kept(cache, tmp_path, monkeypatch):
    monkeypatch.setattr(yamlfile, "CACHE_ENTRIES", 3)
    for k in range(5):
        path = tmp_path / f"{k}.yaml"
        path.write_text(big(k + 0.5))
        before = set(entries(cache))
        yamlfile.read_yaml(path, ValueError)
        [new] = set(entries(cache)) - before
        os.utime(new, ns=(k + 1, k + 1))  # the order written, whatever the clock's resolution
    assert len(entries(cache)) == 3
    path = tmp_path / "4.yaml"
    never_parsed(monkeypatch)
    assert yamlfile.read_yaml(path, ValueError)["rows"][0]["theta"][0] == 4.5


def test_the_shipped_table_loads_the_same_from_the_cache(cache, monkeypatch):
    parsed = load_table(default_table_path())
    never_parsed(monkeypatch)
    assert load_table(default_table_path()) == parsed
