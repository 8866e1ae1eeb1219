"""A user's own experiment: a planar double integrator with a bounded actuator bias near a wall.
=============================================================================================

Nothing in the package is edited. The model, the true plant (a constant bias drawn
in its bound, its own noise, positions measured every third step) and two
controllers are defined here; the controllers are registered by name, and the
closed loop and a 4-run campaign run through :mod:`solvers.experiments`.
``cautious`` keeps the whole predicted mean set off the wall, ``optimistic``
only its centre. About 55 lines of user code, imports aside; the campaign's
worker processes import this file to find the scenario and the controllers.

Run ``python examples/custom_scenario.py [--out DIR] [--quick]``.
"""

import argparse
from dataclasses import dataclass, field
from functools import partial
from itertools import product

import casadi as ca
import numpy as np

import setnmpc as sn
import solvers.experiments as ex
from formulations import HalfPlane, PlanningProblem, WallFollowingReward

DT, START = 0.1, [0.0, 0.5, 0.5, 0.0]                        # along the wall at 0.5 m/s
BIAS = sn.Ellipsoid([0.0, 0.0], np.diag([0.3, 0.3]) ** 2)     # |d_i| <= 0.3 m/s²
Q, R = 0.02**2 * np.eye(2), 0.01**2 * np.eye(2)


def double_integrator() -> sn.Model:
    x, u, w, d = ca.SX.sym("x", 4), ca.SX.sym("u", 2), ca.SX.sym("w", 2), ca.SX.sym("d", 2)
    dynamics = ca.vertcat(x[:2] + DT * x[2:] + 0.5 * DT**2 * (u + d), x[2:] + DT * (u + d) + w)
    return sn.Model(x, u, w, d, dynamics, {"position": x[:2]}, name="double integrator")


@dataclass
class BiasedPlant:
    model: sn.Model

    def reset(self, seed: int, steps: int) -> np.ndarray:
        self.rng = np.random.default_rng(seed)
        self.d = BIAS.sample(1, self.rng)[0]
        self.x = np.array(START) + self.rng.normal(0.0, 0.01, 4)
        return self.x.copy()

    def step(self, step: int, u: np.ndarray) -> np.ndarray:
        self.x = self.model.step(self.x, u, self.rng.multivariate_normal([0, 0], Q), self.d)
        return self.x.copy()

    def measurements(self, step: int) -> dict[str, np.ndarray]:
        return {} if (step + 1) % 3 else {"position": self.x[:2] + self.rng.normal(0, 0.01, 2)}

    def bias(self, step: int) -> np.ndarray:  # the true systematic error, for the log
        return self.d.copy()


@dataclass
class WallScenario:
    name: str = "double integrator at a wall"
    model: sn.Model = field(default_factory=double_integrator)
    wall: HalfPlane = field(default_factory=lambda: HalfPlane([0.0, 1.0], 0.0))   # y <= 0
    safety_distance: float = 0.2
    position_indices: tuple[int, int] = (0, 1)
    heading_index: int | None = None
    controllers: tuple[str, ...] = ("cautious", "optimistic")

    def plant(self, settings: object) -> BiasedPlant:
        return BiasedPlant(self.model)


def wall_keeper(name: str, scenario: WallScenario, settings: ex.ClosedLoopSettings,
                use: str = "set") -> ex.MaxMinController:
    model, prior = scenario.model, sn.GaussianSet(sn.Ellipsoid.point(START), 1e-4 * np.eye(4))
    reward = WallFollowingReward(scenario.wall, scenario.safety_distance, heading_index=None,
                                 use=use)  # type: ignore[arg-type]
    grid = np.array(list(product([-1.0, 0.0, 1.0], repeat=2)))
    problem = PlanningProblem(model, Q, BIAS, horizon=3, stage_reward=reward, inputs=grid)
    return ex.MaxMinController(name, lambda: sn.SetOfDensitiesFilter(model, prior, Q, BIAS, R),
                               problem)


ex.register_controller("cautious", partial(wall_keeper, "cautious", use="set"))
ex.register_controller("optimistic", partial(wall_keeper, "optimistic", use="mean"))


def main(argv: list[str] | None = None) -> dict:
    """One closed loop per controller and a 4-run campaign; returns the campaign summary."""
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--out", default="out/custom_scenario", help="campaign folder")
    parser.add_argument("--quick", action="store_true", help="30 steps instead of 100")
    args = parser.parse_args(argv)
    settings = ex.ClosedLoopSettings(steps=30 if args.quick else 100)
    print(*(ex.simulate(WallScenario(), c, 0, settings) for c in ("cautious", "optimistic")),
          sep="\n")
    campaign = ex.CampaignScenario("wall", {}, settings, WallScenario)
    result = ex.run_campaign(campaign, runs=4, out_dir=args.out, workers=2, progress=False)
    print(result.table())
    return result.summary


if __name__ == "__main__":
    main()
