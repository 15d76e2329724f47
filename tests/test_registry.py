"""Generated from the registry: every (plant, controller) pair it allows is built from TOML text
and from the Python classes, and both runs give the same trajectory bit for bit; pickled
systems and controllers run the same again. A kind added to the registry without a Python
class, or a pair that builds one way only, fails here."""

from __future__ import annotations

import math
import pickle
from typing import Any

import numpy as np
import pytest

import nonholo

REGISTRY = nonholo.registry()

#: The Python class of each controller kind (the registry is the list; this maps it to classes).
CLASSES: dict[str, Any] = {
    "feedback_linearization": nonholo.FeedbackLinearization,
    "pid_heading": nonholo.PidHeading,
    "fl_apf": nonholo.FlApf,
    "linear_mpc": nonholo.LinearMpc,
    "mpc_apf": nonholo.MpcApf,
    "nmpc": nonholo.Nmpc,
    "safety_filter": nonholo.SafetyFilter,
    "spherical_nmpc": nonholo.SphericalNmpc,
    "taylor_predictive": nonholo.TaylorPredictive,
    "spherical_fl": nonholo.SphericalFl,
    "torque_cascade": nonholo.TorqueCascade,
}

#: Plants per drive class, as TOML tables (non-default values, so the parameters travel).
PLANTS: dict[str, list[dict[str, Any]]] = {
    "planar": [
        {"model": "unicycle", "v_min": -0.5, "v_max": 1.5, "omega_max": 2.5},
        {"model": "diffdrive", "wheel_radius": 0.03, "half_width": 0.07, "wheel_speed_max": 40.0},
    ],
    "spherical_velocity": [{"model": "spherical", "variant": "level", "inputs": "velocity"}],
    "spherical_torque": [
        {"model": "spherical", "variant": "level", "inputs": "torque", "tau_max": 20.0},
        {"model": "spherical", "variant": "lean", "inputs": "torque", "radius": 0.2},
    ],
}

PLANAR_REFERENCE = {"kind": "circle", "radius": 2.0, "omega": 0.5}
SPHERICAL_REFERENCE = {"kind": "spiral", "r0": 1.0, "c": 0.15, "omega": 0.2094}
OBSTACLE = {"shape": {"kind": "circle", "radius": 0.3}, "motion": {"kind": "static", "position": [0.0, 2.4]}}


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(type(v))


def _toml(doc: dict[str, Any]) -> str:
    """A small TOML writer (scalars and inline tables at the top, then [tables] and [[arrays]]),
    independent of the library's own serialisation."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in doc.items() if not isinstance(v, (dict, list))]
    for k, v in doc.items():
        if isinstance(v, dict):
            lines += ["", f"[{k}]"] + [f"{kk} = {_toml_value(vv)}" for kk, vv in v.items()]
        elif isinstance(v, list):
            for item in v:
                lines += ["", f"[[{k}]]"] + [f"{kk} = {_toml_value(vv)}" for kk, vv in item.items()]
    return "\n".join(lines) + "\n"


def _pairs() -> list[tuple[str, dict[str, Any], dict[str, Any]]]:
    out = []
    for c in REGISTRY["controllers"]:
        for plant in PLANTS[c["drives"]]:
            out.append((c["kind"], plant, c["defaults"]))
    return out


PAIRS = _pairs()


def _model_object(plant: dict[str, Any]) -> Any:
    kw = {k: v for k, v in plant.items() if k != "model"}
    return {
        "unicycle": nonholo.Unicycle,
        "diffdrive": nonholo.DiffDrive,
        "spherical": nonholo.SphericalRobot,
    }[plant["model"]](**kw)


def _controller_object(spec: dict[str, Any], model: Any) -> Any:
    """The controller of ``spec`` through its Python class constructor (not ``from_dict``)."""
    settings = {k: v for k, v in spec.items() if k != "kind"}
    cls = CLASSES[spec["kind"]]
    if spec["kind"] == "linear_mpc":
        return cls(**settings)
    if spec["kind"] == "torque_cascade":
        law = settings.pop("law")
        kinematic = nonholo.SphericalRobot(model.variant, "velocity", radius=model.radius)
        return cls(_controller_object(law, kinematic), **settings)
    if spec["kind"] == "safety_filter":
        inner = settings.pop("inner")
        return cls(_controller_object(inner, model), **settings)
    return cls(model, **settings)


def _start(plant: dict[str, Any], spherical_reference: bool) -> np.ndarray:
    if plant["model"] != "spherical":
        return np.array([[2.5, 0.0, 1.0], [1.5, -0.5, 2.0]])
    nx = 7 if plant["inputs"] == "torque" else 5
    x0 = np.zeros((2, nx))
    x0[0, :3] = (1.2, -0.3, 1.3)
    x0[1, :3] = (0.8, 0.2, 1.6)
    return x0


def _system_doc(kind: str, plant: dict[str, Any], defaults: dict[str, Any]) -> dict[str, Any]:
    spherical = plant["model"] == "spherical"
    controller = dict(defaults)
    return {
        "dt": 0.005 if spherical else 0.02,
        "integrator": "rk4",
        "robot_radius": 0.1,
        "plant": plant,
        "reference": SPHERICAL_REFERENCE if spherical else PLANAR_REFERENCE,
        "agents": [{"controller": controller}],
        "obstacles": [OBSTACLE],
    }


def _same(a: Any, b: Any, what: str) -> None:
    for name in ("t", "x", "u", "status", "mode", "err", "reference"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=f"{what}: {name}")
    assert a.halts == b.halts, what
    np.testing.assert_array_equal(a.contacts["clearance"], b.contacts["clearance"], err_msg=what)


def test_every_registry_kind_has_a_python_class() -> None:
    kinds = {c["kind"] for c in REGISTRY["controllers"]}
    assert kinds == set(CLASSES), "a controller kind without a Python class (or a stale entry)"
    assert {p["model"] for p in REGISTRY["plants"]} == {"unicycle", "diffdrive", "spherical"}
    for c in REGISTRY["controllers"]:
        assert c["drives"] in PLANTS, c["kind"]
        assert c["modes"] and all(isinstance(m, str) for m in c["modes"]), c["kind"]
        # The class builds its registry defaults and gives them back.
        assert CLASSES[c["kind"]].from_dict(c["defaults"]).to_dict()["kind"] == c["kind"]


@pytest.mark.parametrize(
    ("kind", "plant", "defaults"), PAIRS, ids=[f"{k}-{p['model']}-{i}" for i, (k, p, _) in enumerate(PAIRS)]
)
def test_toml_and_python_build_the_same_system(
    kind: str, plant: dict[str, Any], defaults: dict[str, Any]
) -> None:
    doc = _system_doc(kind, plant, defaults)
    from_toml = nonholo.System.from_toml(_toml(doc))
    model = _model_object(plant)
    ctrl = _controller_object(defaults, model)
    reference = (
        nonholo.Spiral(1.0, 0.15, 0.2094) if plant["model"] == "spherical" else nonholo.Circle(2.0, 0.5)
    )
    obstacles = nonholo.ObstacleField([nonholo.Obstacle.circle(0.3, (0.0, 2.4))])
    from_python = nonholo.System(model, ctrl, reference, obstacles=obstacles, robot_radius=0.1, dt=doc["dt"])
    x0 = _start(plant, plant["model"] == "spherical")
    steps = 150
    a = from_toml.simulate(x0, steps=steps)
    b = from_python.simulate(x0, steps=steps)
    _same(a, b, f"{kind} on {plant}")
    assert np.isfinite(a.x).all() and np.isfinite(a.u).all()
    # The function form is the same run.
    c = nonholo.simulate(
        model, ctrl, reference, x0, steps=steps, dt=doc["dt"], obstacles=obstacles, robot_radius=0.1
    )
    _same(a, c, f"{kind} on {plant} (simulate)")
    # Pickled system and controller: the same trajectory again.
    _same(a, pickle.loads(pickle.dumps(from_toml)).simulate(x0, steps=steps), f"{kind}: pickled system")
    again = pickle.loads(pickle.dumps(ctrl))
    assert again == ctrl
    d = nonholo.simulate(
        model, again, reference, x0, steps=steps, dt=doc["dt"], obstacles=obstacles, robot_radius=0.1
    )
    _same(a, d, f"{kind}: pickled controller")
    # TOML → spec → TOML: the library's own TOML reads back as the same system.
    assert nonholo.System.from_toml(from_toml.to_toml()) == from_toml
    assert nonholo.System.from_dict(from_python.to_dict()) == from_python
