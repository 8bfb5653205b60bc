"""Cases from Python: load, from_toml, the builder, check, and located errors."""

import pytest

import smallgain
from conftest import EXAMPLES, room_tables


def test_load_from_toml_and_builder_agree():
    loaded = smallgain.load(EXAMPLES / "room.toml")
    text = (EXAMPLES / "room.toml").read_text()
    parsed = smallgain.Case.from_toml(text, name="room.toml")
    tables = room_tables(1000)
    name = tables.pop("name")
    built = smallgain.Case(name, **tables)
    for c in (loaded, parsed, built):
        assert c.count == 1000 and c.states == ["T"]
        assert c.summary["task"] == {"kind": "safety", "initial": "p0",
                                     "unsafe": ["p1", "p2"], "horizon": 10}
    assert built.summary == loaded.summary
    info = built.check()
    assert info["notes"] == [] and info["count"] == 1000


def test_a_bad_case_raises_case_error_with_the_location():
    text = (EXAMPLES / "room.toml").read_text().replace('topology = "ring"',
                                                        'topology = "rung"')
    with pytest.raises(smallgain.CaseError) as e:
        smallgain.Case.from_toml(text, name="bad-room.toml")
    line = next(i for i, l in enumerate(text.splitlines(), 1) if "rung" in l)
    assert f"bad-room.toml:{line}:" in str(e.value)
    assert isinstance(e.value, smallgain.Error)


def test_the_builder_locates_errors_in_its_generated_text():
    tables = room_tables(10)
    name = tables.pop("name")
    tables["subsystem"]["dynamics"] = {"T": "0.9*T + * u"}
    with pytest.raises(smallgain.CaseError) as e:
        smallgain.Case(name, **tables)
    msg = str(e.value)
    assert msg.startswith("<smallgain.Case>:") and "\n  | " in msg and "0.9*T + * u" in msg


def test_missing_file_and_syntax_errors():
    with pytest.raises(smallgain.CaseError, match="no-such.toml"):
        smallgain.load("no-such.toml")
    with pytest.raises(smallgain.CaseError, match=r"x.toml:1:\d+"):
        smallgain.Case.from_toml("name = ", name="x.toml")
    with pytest.raises(TypeError):
        smallgain.Case("c", network={"count": object()})
