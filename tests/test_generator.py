"""Generator: determinism, feasibility for every family, the bundled example."""

import itertools

import numpy as np
import pytest

from mdcopt import io
from mdcopt.demo import BUNDLED, DEMO_CONFIG, DEMO_SEED
from mdcopt.errors import InputError
from mdcopt.evaluator import evaluate
from mdcopt.generator import (
    DISTRIBUTIONS,
    HOVERS,
    TAKEOFFS,
    ScenarioConfig,
    covering_radius_m,
    generate,
    takeoff_points,
    witness_plan,
)


def test_same_seed_same_bytes():
    a = io.dumps(io.instance_to_dict(generate(11)))
    b = io.dumps(io.instance_to_dict(generate(11)))
    c = io.dumps(io.instance_to_dict(generate(12)))
    assert a == b
    assert a != c


def test_paper_defaults():
    inst = generate(0)
    assert (inst.n, inst.m) == (50, 4)
    assert {(u.x, u.y) for u in inst.uavs} == {(0, 0), (1500, 1500), (1500, 0), (0, 1500)}
    assert all(u.altitude_m == 20 and u.speed_mps == 25 for u in inst.uavs)
    assert all(0 <= t.transmission_s <= 5 and t.tx_power_w == 0.1 for t in inst.tasks)
    assert (inst.energy.fly_power_at_w(25), inst.hover_power_w) == (87.0, 60.0)
    assert inst.task_xy.min() >= 0 and inst.task_xy.max() <= 1500


FAMILIES = list(itertools.product(TAKEOFFS, DISTRIBUTIONS, HOVERS, (2, 3, 4)))


@pytest.mark.parametrize(("takeoff", "distribution", "hover", "m"), FAMILIES)
def test_every_family_is_feasible(takeoff, distribution, hover, m):
    for seed in range(2):
        inst = generate(seed, ScenarioConfig(takeoff=takeoff, distribution=distribution,
                                             hover=hover, uavs=m, tasks=30))
        ii, jj = np.arange(m)[:, None], np.arange(inst.n)[None, :]
        assert inst.covers(ii, jj).any(axis=0).all()  # each task covered by some UAV
        # each deadline reachable flying straight there
        direct = inst.depot_distance_m(ii, jj) / inst.speed_mps[:, None] + inst.transmission_s
        assert (direct.min(axis=0) <= inst.deadline_s).all()
        # each battery enough for its round trips
        trip = 2 * inst.depot_distance_m(ii, jj) * inst.fly_energy_per_m_j[:, None]
        assert (np.where(inst.covers(ii, jj), trip, 0).max(axis=1) <= inst.battery_j).all()
        # and a whole plan that breaks nothing exists
        assert evaluate(inst, witness_plan(inst)).status == "feasible"


def test_hover_families():
    assert all(t.transmission_s == 0 for t in generate(0, ScenarioConfig(hover="none")).tasks)
    long = generate(0, ScenarioConfig(hover="10-30")).tasks
    assert all(10 <= t.transmission_s <= 30 for t in long)


def test_takeoff_points():
    assert takeoff_points("center", 3, 1500).tolist() == [[750, 750]] * 3
    assert takeoff_points("corners", 2, 1500).tolist() == [[0, 0], [1500, 1500]]
    assert takeoff_points("edge", 2, 1000).tolist() == [[250, 0], [750, 0]]


def test_covering_radius_covers_the_area():
    # Four corners: the farthest point is the centre, 1060.7 m away -> the 1200 m minimum.
    assert covering_radius_m(takeoff_points("corners", 4, 1500), 1500) == 1200.0
    # One UAV at a corner must reach the opposite corner, 2121.3 m away.
    assert covering_radius_m(np.array([[0.0, 0.0]]), 1500) == 2130.0


def test_explicit_limits_that_cannot_work_are_refused():
    with pytest.raises(InputError) as err:
        generate(0, ScenarioConfig(coverage_radius_m=100.0))
    assert err.value.field == "coverage_radius_m"
    with pytest.raises(InputError) as err:
        generate(0, ScenarioConfig(battery_j=10.0))
    assert err.value.field == "battery_j"
    with pytest.raises(InputError) as err:
        generate(0, ScenarioConfig(comm_radius_m=30.0))
    assert err.value.field == "comm_radius_m"


def test_bundled_example_is_the_generator_output():
    regenerated = io.dumps(io.instance_to_dict(generate(DEMO_SEED, DEMO_CONFIG, "demo")))
    assert BUNDLED.read_text() == regenerated
