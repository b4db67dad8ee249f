"""The coordination number (granwall.analysis.observe.coordination) on packings with a known answer:
a simple-cubic block of touching grains on a frozen base in a cylinder, built here, with rattlers added."""

import itertools

import numpy as np
import pandas as pd

from granwall.analysis import observe
from granwall.analysis.collect import Collector
from granwall.analysis.observables import Setup
from granwall.analysis.observe.coordination import Coordination, find_rattlers

R, LAYERS, BASE_TOP = 5.5, 8, 1.0
SETUP = Setup(R, slab=1.0, base_top=BASE_TOP)


def cubic_block(extra: list[tuple[float, float, float]] = ()) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """Grains on a simple-cubic lattice of spacing 0.999 d (each touches its 6 neighbours) at r <= R - 0.5 d,
    LAYERS layers on one layer of frozen base grains (type 2, z = 0.5 d), plus ``extra`` mobile grains;
    the pairs (every two lattice neighbours, listed once) and {id: lattice site}."""
    a, sites = 0.999, {}
    span = range(-int(R), int(R) + 1)
    for i, j, k in itertools.product(span, span, range(LAYERS + 1)):
        if np.hypot(i * a, j * a) <= R - 0.5:
            sites[len(sites) + 1] = (i, j, k)
    ids = list(sites)
    pos = np.array([[i * a, j * a, 0.5 + k * a] for i, j, k in sites.values()])
    types = np.array([2 if k == 0 else 1 for _, _, k in sites.values()])
    where = {s: n for n, s in sites.items()}
    pairs = [(n, where[(i + di, j + dj, k + dk)]) for n, (i, j, k) in sites.items()
             for di, dj, dk in ((1, 0, 0), (0, 1, 0), (0, 0, 1)) if (i + di, j + dj, k + dk) in where]
    for x, y, z in extra:
        ids.append(len(ids) + 1)
        pos = np.vstack([pos, [x, y, z]])
        types = np.append(types, 1)
    r = np.hypot(pos[:, 0], pos[:, 1])
    atoms = pd.DataFrame({"id": ids, "type": types, "x": pos[:, 0], "y": pos[:, 1], "z": pos[:, 2],
                          "wall_flag": (r + 0.5 >= R - 1e-9).astype(float)})
    pair_frame = pd.DataFrame(pairs, columns=["id1", "id2"]).assign(fn=1.0, ftx=0.0, fty=0.0, ftz=0.0, ft=0.0)
    return atoms, pair_frame, sites


def tables(atoms, pairs) -> dict[str, pd.DataFrame]:
    c = Collector()
    state = observe.State("cubic", "settle", SETUP, z0=BASE_TOP + LAYERS * 0.999, atoms=atoms, pairs=pairs,
                          profile=pd.DataFrame())
    Coordination().per_state(state, c)
    return c.frames()


def test_simple_cubic_bulk_has_six_contacts_and_five_on_top():
    prof = tables(*cubic_block()[:2])["coordination"].query("region == 'bulk' and grains > 0").set_index("slab")
    top = prof.index.max()
    assert top == LAYERS + 1  # mobile layers in slabs 2 .. LAYERS + 1, the base in slab 1 (not counted)
    assert (prof.loc[2:top - 1, "coordination"] == 6.0).all()  # 4 in the plane, one above, one below (base too)
    assert prof.loc[top, "coordination"] == 5.0
    assert (prof["rattlers"] == 0).all()


def test_wall_layer_counts_the_wall_contact():
    atoms, pairs, sites = cubic_block()
    prof = tables(atoms, pairs)["coordination"].query("region == 'wall' and slab == 4").iloc[0]
    # independently: each wall-layer grain's lattice neighbours present, plus the wall where it touches it
    wall = atoms[(np.hypot(atoms["x"], atoms["y"]) >= R - 1.0) & (atoms["type"] == 1) & (atoms["z"] // 1 == 3)]
    present = set(sites.values())
    expected = sum(sum((i + di, j + dj, k + dk) in present for di, dj, dk in
                       ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)))
                   for i, j, k in (sites[n] for n in wall["id"])) + int(wall["wall_flag"].sum())
    assert prof["grains"] == len(wall) > 0 and prof["contacts"] == expected
    assert prof["coordination"] == expected / len(wall)


def test_rattlers_are_removed_until_none_is_left():
    # a loose grain (no contact) and a chain hanging from the top: B touches A and the top grain C, A only B
    atoms, pairs, sites = cubic_block([(0.0, 0.0, 20.0), (0.0, 0.0, BASE_TOP + LAYERS * 0.999 + 0.5),
                                       (0.0, 0.0, BASE_TOP + LAYERS * 0.999 + 1.5)])
    loose, b, a = atoms["id"].iloc[-3:]
    top = next(n for n, s in sites.items() if s == (0, 0, LAYERS))
    pairs = pd.concat([pairs, pd.DataFrame({"id1": [top, b], "id2": [b, a]})]).fillna(0.0)
    rattlers, counts = find_rattlers(atoms, pairs)
    assert set(atoms["id"][rattlers]) == {loose, a, b}  # A has 1 contact; without A, B has 1 too
    assert counts[atoms["id"] == top].item() == 5  # C counts no contact with a rattler
    summary = tables(atoms, pairs)["coordination"].query("region == 'bulk'")
    assert summary["rattlers"].sum() == 3
    assert summary.query("slab == @LAYERS + 1")["coordination"].item() == 5.0
