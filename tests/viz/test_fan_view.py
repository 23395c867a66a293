"""The drawn fan's scene nodes on a real viser server: a new draw reuses the tubes it can."""

from __future__ import annotations

import numpy as np
import viser

from ambit_lab.viz.fan import CURVE_TOL_M, FanView, tube_mesh, violation_mesh
from ambit_lab.viz.lines import simplify_polyline


def _curves(k: int, seed: int) -> np.ndarray:
    """K smooth random curves (K, 60, 3) [m]."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 1.0, 60)[None, :, None]
    a, b = rng.normal(size=(k, 1, 3)), rng.normal(size=(k, 1, 3))
    return 0.1 * (a * t + b * np.sin(3.0 * t))


def test_a_new_draw_keeps_the_tubes_and_sends_the_new_geometry(server: viser.ViserServer) -> None:
    """Drawing 4 curves over 4 keeps the 4 nodes with the new curves' geometry; 2 over 4 removes
    the surplus; 3 over 2 adds one."""
    view = FanView(server, prefix="/samples", radius_m=0.002, sides=4)
    view.show_curves(_curves(4, 0))
    first = list(view.tubes)
    v_first = first[2].vertices.copy()
    p = _curves(4, 1)
    view.show_curves(p)
    assert view.tubes == first  # the same scene nodes
    v, f = tube_mesh(p[2][simplify_polyline(p[2], CURVE_TOL_M)], 0.002, 4)
    assert np.allclose(view.tubes[2].vertices, v) and np.array_equal(view.tubes[2].faces, f)
    assert not np.allclose(view.tubes[2].vertices.mean(axis=0), v_first.mean(axis=0))
    view.show_curves(_curves(2, 2))
    assert view.tubes == first[:2]
    assert set(server.scene._handle_from_node_name) >= {"/samples/curves/00", "/samples/curves/01"}
    assert "/samples/curves/03" not in server.scene._handle_from_node_name
    view.show_curves(_curves(3, 3))
    assert view.tubes[:2] == first[:2] and len(view.tubes) == 3
    assert "/samples/curves/02" in server.scene._handle_from_node_name


def test_violation_mesh_rings_the_violating_stretches_exactly() -> None:
    p = _curves(3, seed=2)  # (3, 60, 3)
    viol = np.zeros(p.shape[:2], dtype=bool)
    viol[0, 10:14] = True  # one stretch: segments 9..13 (the sample before, the one after)
    viol[2, [30, 50]] = True  # two isolated samples: two segments each
    sides, r = 5, 0.004
    mesh = violation_mesh(p, viol, r, sides)
    assert mesh is not None
    v, f = mesh
    seg = viol[:, 1:] | viol[:, :-1]
    assert seg.sum() == 5 + 2 + 2
    assert len(f) == 2 * sides * seg.sum()
    centres = v.reshape(-1, sides, 3).mean(axis=1)  # one ring per touched sample, in order
    touched = np.concatenate([p[0, 9:15], p[2, 29:32], p[2, 49:52]])
    np.testing.assert_allclose(centres, touched, atol=1e-6)
    radii = np.linalg.norm(v.reshape(-1, sides, 3) - centres[:, None], axis=2)
    np.testing.assert_allclose(radii, r, rtol=1e-4)
    assert f.min() == 0 and f.max() == len(v) - 1
    assert violation_mesh(p, np.zeros_like(viol), r, sides) is None
    still = np.repeat(p[:1, :1], 60, axis=1)  # a curve that does not move: no NaN
    mesh = violation_mesh(still, viol[:1], r, sides)
    assert mesh is not None
    v, _ = mesh
    assert np.isfinite(v).all()
