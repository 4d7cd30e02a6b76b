"""Bad scenes raise the documented exceptions, with the key and the value,
and the same message as the command line."""

from __future__ import annotations

from pathlib import Path

import pytest

import gkdem
from conftest import REPO, cli

BAD = sorted((REPO / "tests" / "bad_scenes").glob("*.toml"))


def expected_key(f: Path) -> str:
    first = f.read_text().splitlines()[0]
    assert first.startswith("# expect-key: ")
    return first[len("# expect-key: "):].strip()


@pytest.mark.parametrize("f", BAD, ids=[f.stem for f in BAD])
def test_every_bad_scene_raises_what_gkdem_check_says(f: Path, gkdem_bin: str) -> None:
    key = expected_key(f)
    rel = str(f.relative_to(REPO))
    with pytest.raises(gkdem.GkdemError) as info:
        gkdem.load(rel).check(backend="cpu")
    e = info.value
    assert e.exit_code == 2, f"{f.name}: {type(e).__name__} exit {e.exit_code}: {e}"
    assert key in str(e) and f.name in str(e)
    if isinstance(e, gkdem.SceneError):
        assert key in e.key or key in e.reason
        assert isinstance(e, ValueError)
    p = cli(gkdem_bin, "check", rel, check=False)
    assert p.returncode == 2
    assert f"error: {e}\n" in p.stderr, p.stderr


def test_an_override_error_carries_the_key_and_the_value() -> None:
    with pytest.raises(gkdem.SceneError) as info:
        gkdem.load("scenarios/paper/two_particle/gk_bilinear.toml",
                   {"contacts.mastic_mastic.tensile_strength": "-5 MPa"})
    e = info.value
    assert e.key == "contacts.mastic_mastic.tensile_strength" and e.value == "-5 MPa"
    assert e.file == "scenarios/paper/two_particle/gk_bilinear.toml" and e.exit_code == 2
    with pytest.raises(gkdem.SceneError) as info:
        gkdem.load("scenarios/paper/two_particle/gk_bilinear.toml", {"loading.velocity": "fast"})
    assert info.value.value == "fast"
    with pytest.raises(gkdem.SceneError, match="did you mean `name`"):
        gkdem.load("scenarios/paper/two_particle/gk_bilinear.toml", {"scene.nme": "x"})


def test_bad_arguments_are_usage_errors() -> None:
    sc = gkdem.load("scenarios/paper/two_particle/gk_bilinear.toml")
    with pytest.raises(gkdem.UsageError, match="backend `fastest`"):
        sc.run(backend="fastest")
    with pytest.raises(gkdem.UsageError, match="checkpoint_every `0`"):
        sc.run(checkpoint_every=0)
    with pytest.raises(gkdem.UsageError, match="key.path=VALUE"):
        gkdem.load("scenarios/paper/two_particle/gk_bilinear.toml", "no equals sign")
    with pytest.raises(TypeError):
        gkdem.load("scenarios/paper/two_particle/gk_bilinear.toml", {"loading.velocity": object()})
    with pytest.raises(gkdem.GkdemError) as info:
        gkdem.load("no/such/scene.toml")
    assert info.value.exit_code == 2 and "no/such/scene.toml" in str(info.value)
