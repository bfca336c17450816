"""MPC settings: documented defaults, located validation of every bad input, and the CLI's exit 2."""

from __future__ import annotations

from pathlib import Path

import pytest

from workbench.errors import InputError
from workbench.mpc.settings import MPCSettings, dumps, load_settings, loads

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "settings" / "mpc.toml"


def test_shipped_file_is_the_documented_defaults() -> None:
    """settings/mpc.toml holds exactly the defaults h = 4, Q = diag(1, 40, 0.1), R = diag(1e-3, 1e-3), A_r = 0.65 I."""
    s, hashes = load_settings(SHIPPED)
    assert s == MPCSettings()
    assert (s.horizon, s.feedforward, s.frozen_a, s.discretisation) == (4, "klancar", False, "euler")
    assert s.q == [[1.0, 0, 0], [0, 40.0, 0], [0, 0, 0.1]] and s.r == [[1e-3, 0], [0, 1e-3]]
    assert s.a_r == [[0.65, 0, 0], [0, 0.65, 0], [0, 0, 0.65]]
    assert set(hashes) == {"settings_sha256"}


def test_round_trip() -> None:
    """dumps → loads gives the same settings, for the shipped file and a variant."""
    s, _ = load_settings(SHIPPED)
    assert loads(dumps(s)) == s
    v = s.model_copy(update={"horizon": 9, "discretisation": "tustin"})
    assert loads(dumps(v)) == v


BAD = [
    ("horizon = 0", "mpc.horizon", "must be >= 1"),
    ("horizon = -3", "mpc.horizon", ">= 1"),
    ("q = [[1.0, 0.0], [0.0, 1.0]]", "mpc.q", "must be 3×3"),
    ("q = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0]]", "mpc.q", "must be 3×3"),
    ("q = [1.0, 2.0]", "mpc.q", "must be 3×3"),
    ("q = [1.0, -40.0, 0.1]", "mpc.q", "positive semi-definite"),
    ("q = [[1.0, 2.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]", "mpc.q", "symmetric"),
    ("r = [1e-3, 0.0]", "mpc.r", "positive definite"),
    ("r = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]", "mpc.r", "must be 2×2"),
    ("r = [[1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]", "mpc.r", "must be 2×2"),
    ("a_r = [0.65, 1.2, 0.65]", "mpc.a_r", "inside the unit disc"),
    ("a_r = [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.5]]", "mpc.a_r", "inside the unit disc"),
    ('discretisation = "bilinear"', "mpc.discretisation", "unknown discretisation method"),
    ('discretisation = "zho"', "mpc.discretisation", "did you mean 'zoh'"),
    ('feedforward = "eq19"', "mpc.feedforward", "unknown feedforward"),
    ("horizn = 4", "mpc.horizn", "did you mean 'horizon'"),
    ("q = [1.0, nan, 0.1]", "mpc.q[1]", ""),
]


@pytest.mark.parametrize("line, where, words", BAD, ids=[b[0] for b in BAD])
def test_bad_setting_is_a_located_problem(tmp_path: Path, line: str, where: str, words: str) -> None:
    """Each bad value is one problem naming the file and the key."""
    path = tmp_path / "mpc.toml"
    path.write_text(f"[mpc]\n{line}\n", encoding="utf-8")
    with pytest.raises(InputError) as exc:
        load_settings(path)
    problems = exc.value.problems
    assert any(p.source == str(path) and p.location.startswith(where) and words in p.message for p in problems), problems


def test_all_problems_reported_together(tmp_path: Path) -> None:
    """Several bad keys give several located lines in one error."""
    path = tmp_path / "mpc.toml"
    path.write_text('[mpc]\nhorizon = 0\nr = [1.0, -1.0]\na_r = [2.0, 0.0, 0.0]\ndiscretisation = "x"\n', encoding="utf-8")
    with pytest.raises(InputError) as exc:
        load_settings(path)
    assert {p.location for p in exc.value.problems} == {"mpc.horizon", "mpc.r", "mpc.a_r", "mpc.discretisation"}


def test_overrides_are_validated_and_located() -> None:
    """--set overrides go through the same checks, located in the option source."""
    with pytest.raises(InputError) as exc:
        load_settings(SHIPPED, {"horizon": 0.5, "qp.max_iter": 0}, "options of controller 'mpc'")
    assert {(p.source, p.location) for p in exc.value.problems} == {
        ("options of controller 'mpc'", "mpc.horizon"), ("options of controller 'mpc'", "mpc.qp.max_iter")}
    s, _ = load_settings(SHIPPED, {"horizon": 8, "qp.margin": 0.0})
    assert s.horizon == 8 and s.qp.margin == 0.0


def test_diagonal_shorthand_equals_full_matrix() -> None:
    """q = [1, 40, 0.1] is the same as the full diagonal matrix."""
    assert MPCSettings(q=[1.0, 40.0, 0.1]) == MPCSettings(q=[[1.0, 0.0, 0.0], [0.0, 40.0, 0.0], [0.0, 0.0, 0.1]])


def test_cli_bad_settings_exit_2_without_traceback(cli, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    """workbench run --mpc BAD and workbench check BAD: one located line per problem, exit 2."""
    bad = tmp_path / "bad.toml"
    bad.write_text('[mpc]\nhorizon = 0\nq = [[1.0, 0.0], [0.0, 1.0]]\ndiscretisation = "spline"\n', encoding="utf-8")
    for args in (("run", "scenarios/figure8.toml", "--controller", "mpc", "--mpc", str(bad), "--out", str(tmp_path / "o")),
                 ("check", str(bad))):
        res = cli(*args)
        assert res.returncode == 2, res.stderr
        assert "Traceback" not in res.stderr
        for key in ("mpc.horizon", "mpc.q", "mpc.discretisation"):
            assert f"{bad}: {key}: " in res.stderr
    assert not (tmp_path / "o").exists()


def test_cli_bad_override_exit_2(cli, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    """--set mpc.horizon=0 is located in the controller's options."""
    res = cli("run", "scenarios/figure8.toml", "--controller", "mpc", "--set", "mpc.horizon=0", "--out", str(tmp_path / "o"))
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert "mpc.horizon: must be >= 1" in res.stderr


def test_cli_check_accepts_the_shipped_file(cli) -> None:  # type: ignore[no-untyped-def]
    """workbench check settings/mpc.toml recognises the [mpc] kind."""
    res = cli("check", "settings/mpc.toml")
    assert res.returncode == 0, res.stderr
    assert "(mpc" in res.stdout
