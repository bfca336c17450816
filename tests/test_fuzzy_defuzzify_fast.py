"""The fast Mamdani path (the aggregated set on the universe samples, corrected at the cut crossings)
against scikit-fuzzy itself and against the general path (the upsampled grid built per point).

The reference is scikit-fuzzy 0.5.0's own arithmetic, called here point by point exactly as its
``ControlSystemSimulation`` does in ``find_memberships``: ``_interp_universe_fast`` for every term's
crossings (zero cuts included), ``np.union1d`` with the universe, ``interp_membership`` of every
term on that grid, ``np.minimum`` by the cut (``product``: the cut times the term, our extension,
on the same grid), ``np.maximum`` over the terms and ``skfuzzy.defuzz``. Cases: random universes
(uniform and not), random sampled terms of several shapes, random cuts with zeros, ones, ties between
terms and cuts equal to sampled values (crossings on samples), non-unimodal terms (the one-by-one
fallback). Agreement: 1e-12 relative to the larger of the value and the universe's width (a
centroid near 0 is a difference of moments as large as the universe).
"""

from __future__ import annotations

import numpy as np
import pytest
import skfuzzy
from skfuzzy.fuzzymath.fuzzy_ops import _interp_universe_fast, interp_membership

from workbench.fuzzy.defuzzify import DEFUZZIFIERS, GENERAL, Crossings
from workbench.fuzzy.membership import sample

METHODS = ["centroid", "bisector", "mom", "som", "lom"]
IMPLICATIONS = ["min", "product"]


def reference(x: np.ndarray, mf: np.ndarray, cut: np.ndarray, method: str, implication: str) -> float:
    """scikit-fuzzy's crisp value of one point (NaN where the set is empty; the library raises)."""
    new: list[float] = []
    for row, c in zip(mf, cut):
        new.extend(_interp_universe_fast(x, row, c).tolist())
    grid = np.union1d(x, new)
    out = np.zeros_like(grid)
    for row, c in zip(mf, cut):
        up = interp_membership(x, row, grid)
        np.maximum(out, c * up if implication == "product" else np.minimum(c, up), out=out)
    if not np.any(out > 0):
        return float("nan")
    return float(skfuzzy.defuzz(grid, out, method))


def random_case(rng: np.random.Generator, uniform: bool, bumpy: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(universe, term samples, cuts (points, terms)) of one random output variable."""
    n = int(rng.integers(5, 80))
    lo, width = float(rng.uniform(-20, 5)), float(rng.uniform(0.5, 30))
    x = np.linspace(lo, lo + width, n) if uniform else np.unique(lo + width * np.sort(rng.random(n)))
    terms = []
    for _ in range(int(rng.integers(1, 7))):
        shape = str(rng.choice(["trimf", "trapmf", "gaussmf", "pimf"]))
        if shape == "trimf":
            p = np.sort(rng.uniform(x[0] - 0.2 * width, x[-1] + 0.2 * width, 3))
        elif shape in ("trapmf", "pimf"):
            p = np.sort(rng.uniform(x[0] - 0.2 * width, x[-1] + 0.2 * width, 4))
            if shape == "pimf" and not (p[0] < p[1] and p[2] < p[3]):
                p = np.array([x[0], x[0] + 0.3 * width, x[0] + 0.5 * width, x[-1]])
        else:
            p = np.array([rng.uniform(x[0], x[-1]), rng.uniform(0.02, 0.4) * width])
        row = sample(shape, [float(v) for v in p], x)
        if bumpy and rng.random() < 0.5:   # two peaks: crossed more than twice by some cuts
            row = np.maximum(row, sample("trimf", [float(v) for v in np.sort(rng.uniform(x[0], x[-1], 3))], x))
        if rng.random() < 0.3:              # a plateau of exact ties below 1
            row = np.minimum(row, float(rng.choice([0.5, 0.75])))
        terms.append(row)
    mf = np.array(terms)
    points = 60
    c = rng.random((points, len(mf)))
    c[rng.random(c.shape) < 0.3] = 0.0
    c[rng.random(c.shape) < 0.1] = 1.0
    on_sample = rng.random(c.shape) < 0.15                       # cuts equal to a sampled value: crossing on a sample
    k = rng.integers(0, n, c.shape)
    c[on_sample] = mf[np.nonzero(on_sample)[1], k[on_sample]]
    c[: points // 4, :] = c[: points // 4, :1]                    # ties: every term cut at the same level
    c[-1] = 0.0                                                   # nothing fired
    return x, mf, c


def close(a: np.ndarray, b: np.ndarray, scale: float) -> np.ndarray:
    return (np.isnan(a) & np.isnan(b)) | (np.abs(a - b) <= 1e-12 * np.maximum(np.abs(b), scale))


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("implication", IMPLICATIONS)
@pytest.mark.parametrize("uniform, bumpy", [(True, False), (False, False), (True, True)])
def test_fast_path_equals_scikit_fuzzy_and_the_general_path(method: str, implication: str, uniform: bool,
                                                            bumpy: bool) -> None:
    rng = np.random.default_rng([METHODS.index(method), IMPLICATIONS.index(implication), uniform, bumpy])
    for _ in range(12):
        x, mf, c = random_case(rng, uniform, bumpy)
        fast = DEFUZZIFIERS[method](x, mf, c, implication)
        general = GENERAL[method](x, mf, c, implication)
        truth = np.array([reference(x, mf, row, method, implication) for row in c])
        scale = float(x[-1] - x[0])
        assert np.all(close(fast, truth, scale)), (method, implication, np.nanmax(np.abs(fast - truth)))
        assert np.all(close(fast, general, scale))
        assert np.isnan(fast[-1])


@pytest.mark.parametrize("implication", IMPLICATIONS)
def test_the_paper_output_at_a_table_of_points(implication: str) -> None:
    """The omega variable of rulebases/paper.toml (201 samples, 7 triangles) at 3000 random cut
    vectors of one or two adjacent fired terms, as its table build sees them."""
    x = np.linspace(-13.0, 13.0, 201)
    feet = [-13.0, -13.0, -8.0, -3.0, 0.0, 3.0, 8.0, 13.0, 13.0]
    mf = np.array([sample("trimf", feet[i:i + 3], x) for i in range(7)])
    rng = np.random.default_rng(5)
    c = np.zeros((3000, 7))
    k = rng.integers(0, 6, 3000)
    c[np.arange(3000), k] = rng.random(3000)
    c[np.arange(3000), k + 1] = 1.0 - c[np.arange(3000), k]
    fast = DEFUZZIFIERS["centroid"](x, mf, c, implication)
    truth = np.array([reference(x, mf, row, "centroid", implication) for row in c])
    assert np.all(close(fast, truth, 26.0))


def test_crossings_by_hand() -> None:
    """One triangle (0, 1, 2) on samples 0, 1, 2 cut at 0.5: crossings 0.5 and 1.5, the set 0.5
    there, the samples' values 0, 0.5, 0; area 0.75 and centroid 1 (symmetric)."""
    x = np.array([0.0, 1.0, 2.0])
    mf = np.array([[0.0, 1.0, 0.0]])
    sets = Crossings(x, mf, np.array([[0.5]]), "min", feet=False)
    assert sets.z.tolist() == [[0.5, 1.5]] and sets.at_z.tolist() == [[0.5, 0.5]] and sets.seg.tolist() == [[0, 1]]
    assert sets.area_x.tolist() == [0.5]             # the samples' trapezoids alone: 0.5·(0 + 0.5) twice
    assert DEFUZZIFIERS["centroid"](x, mf, np.array([[0.5]]), "min").tolist() == [1.0]
    # a cut of 1 crosses on the sample 1 (twice, no width): the triangle itself, area 1, centroid 1
    assert DEFUZZIFIERS["centroid"](x, mf, np.array([[1.0]]), "min").tolist() == [1.0]
    # mom of the plateau [0.5, 1.5] at 0.5: the grid points 0.5, 1, 1.5 → mean 1; som 0.5, lom 1.5
    for name, want in (("mom", 1.0), ("som", 0.5), ("lom", 1.5)):
        assert DEFUZZIFIERS[name](x, mf, np.array([[0.5]]), "min").tolist() == [want]


def test_a_point_with_fewer_crossings_than_its_neighbours_keeps_its_last_piece() -> None:
    """Point 0 crosses once, in the first segment (given twice); point 1 has more crossings, so
    point 0's row is padded: the padding must not hide the piece after its last crossing."""
    x = np.array([0.0, 1.0, 2.0])
    mf = np.array([[0.0, 1.0, 1.0], [0.0, 0.0, 1.0]])
    c = np.array([[0.5, 0.0], [0.5, 0.5]])
    for method in ("centroid", "mom", "som", "lom"):
        for implication in IMPLICATIONS:
            want = [reference(x, mf, row, method, implication) for row in c]
            assert DEFUZZIFIERS[method](x, mf, c, implication) == pytest.approx(want, rel=1e-14), (method, implication)
