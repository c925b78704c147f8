r"""Vehicle models, each defined once symbolically (CasADi) and compiled for simulation.

Both models expose the same interface: ``nx``, ``nu``, ``state_names``, ``input_names``, the
continuous-time dynamics ``x' = f(x, u)`` as a CasADi ``Function`` (:attr:`Model.f`, built
from ``SX`` symbols, callable on ``SX``, ``MX`` or numbers), a fast numeric right-hand side for
simulators (:meth:`Model.numeric_rhs`, the same compiled function evaluated through CasADi's
buffer interface), RK4 steps, limits as bounds and constraint expressions, and the power
model.  CasADi is imported on first use, not when this module is imported.

Conventions (shared by both models and tested in ``tests/test_vehicles.py``)
---------------------------------------------------------------------------
- World frame: ``x, y`` horizontal, ``z`` up (altitude); gravity is ``-g ẑ``.
- Body frame: ``z_b`` along the rotor axes (thrust direction), ``x_b`` forward, ``y_b`` left.
- Quaternion ``q = (w, x, y, z)`` (Hamilton, scalar first) rotates body vectors into the world
  frame: ``v_world = R(q) v_body``; ``q' = ½ q ⊗ (0, omega)`` with ``omega`` in the body frame.
- Rotors (X frame, arm ``l`` on the diagonals, moment arm ``d = l / sqrt(2)``): 0 front-left
  ``(+d, +d)``, 1 front-right ``(+d, -d)``, 2 rear-right ``(-d, -d)``, 3 rear-left ``(-d, +d)``.
  Rotors 0 and 2 spin clockwise seen from above, 1 and 3 counter-clockwise, so their reaction
  torques on the body are ``+c_tau T`` and ``-c_tau T`` about ``z_b``.
- Torque (X frame as in Foehn et al., Science Robotics 2021, with the moment arm ``d``):
  ``tau = [d (T0 - T1 - T2 + T3), d (-T0 - T1 + T2 + T3), c_tau (T0 - T1 + T2 - T3)]``.
  So raising the left rotors (0, 3) rolls the vehicle right-hand about ``x_b`` (it banks and
  accelerates towards ``-y``); raising the front rotors pitches it nose-up (towards ``-x``);
  raising 0 and 2 yaws it counter-clockwise seen from above (``omega_z > 0``).
  rpg_time_optimal's code applies the arm length itself as the lever arm; riskopt uses the X
  frame's geometric ``arm_length / sqrt(2)``.
- Linear drag ``-c_d v`` (world frame, isotropic) on the translational dynamics of both models.

Examples
--------
>>> m = Quadrotor("rpg-quad")
>>> m.nx, m.nu, m.state_names[6:10]
(13, 4, ('qw', 'qx', 'qy', 'qz'))
>>> bool(abs(m.xdot(m.hover_state(), m.hover_input())).max() < 1e-12)
True
>>> PointMass("crazyflie").input_names
('fx', 'fy', 'fz')
"""


from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from ..errors import RiskoptTypeError, UnknownNameError, ValidationError
from .model import Constraint, Model, ModelKind
from .pointmass import PointMass
from .quadrotor import Quadrotor
from .vehicles import Vehicle

__all__ = ["Model", "Quadrotor", "PointMass", "ModelKind", "Constraint", "model_from_dict",
           "make_model"]


_KINDS: dict[ModelKind, type[Model]] = {ModelKind.QUADROTOR: Quadrotor,
                                         ModelKind.POINT_MASS: PointMass}


def _vehicle_method(name: str, cls: type[Model]) -> Callable[[Vehicle], Model]:
    """``Vehicle.quadrotor`` / ``Vehicle.point_mass``: the vehicle's model of class ``cls``.

    Attached here, where the model classes are defined: the vehicles module sits below them.
    """

    def method(self: Vehicle) -> Model:
        return cls(self)

    method.__name__, method.__qualname__ = name, f"Vehicle.{name}"
    method.__doc__ = f"The {cls.__name__} model of this vehicle, ``{cls.__name__}(self)``."
    return method


Vehicle.quadrotor = _vehicle_method("quadrotor", Quadrotor)  # type: ignore[attr-defined]
Vehicle.point_mass = _vehicle_method("point_mass", PointMass)  # type: ignore[attr-defined]


def make_model(kind: ModelKind | str, vehicle: Any = "rpg-quad") -> Model:
    """A model by kind name (``"quadrotor"`` or ``"point-mass"``) for a vehicle.

    Examples
    --------
    >>> make_model("point_mass", "crazyflie")
    PointMass('crazyflie')
    """
    return _KINDS[ModelKind.coerce(kind, "model")](vehicle)


def model_from_dict(data: Mapping) -> Model:
    """Inverse of :meth:`Model.to_dict`.

    Examples
    --------
    >>> model_from_dict({"kind": "quadrotor", "vehicle": "rpg-quad"})
    Quadrotor('rpg-quad')
    """
    if not isinstance(data, Mapping):
        raise RiskoptTypeError(f"model must be a mapping with 'kind' and 'vehicle', got "
                               f"{type(data).__name__}")
    for key in data:
        if key not in ("kind", "vehicle"):
            raise UnknownNameError("model key", key, ["kind", "vehicle"])
    if "kind" not in data:
        raise ValidationError("model.kind", "is required ('quadrotor' or 'point-mass')")
    return make_model(data["kind"], data.get("vehicle", "rpg-quad"))
