"""Every MiniGrid and Procgen trace in the repository (recorded from the real packages, see
crates/hra-envs/tests/data/README.md), replayed through the Python API with zero mismatches."""

import gzip
import json
from pathlib import Path

import numpy as np
import pytest

import hra_envs

DATA = Path(__file__).resolve().parents[2] / "hra-envs" / "tests" / "data"
MINIGRID_TRACES = sorted(p.name for p in (DATA / "minigrid").glob("MiniGrid-*.json"))
PROCGEN_TRACES = sorted(str(p.relative_to(DATA / "procgen"))
                        for p in (DATA / "procgen").rglob("*.json.gz"))
#: Entity floats: the traces round them to 5 decimals (hra_envs::procgen::trace::FLOAT_TOL).
FLOAT_TOL = 1e-4


def test_the_traces_are_there():
    assert len(MINIGRID_TRACES) == 5
    assert len(PROCGEN_TRACES) >= 16 * 5, PROCGEN_TRACES


@pytest.mark.parametrize("name", MINIGRID_TRACES)
def test_minigrid_trace_replays_exactly(name):
    trace = json.loads((DATA / "minigrid" / name).read_text())
    env = hra_envs.make(trace["env_id"], obs="symbolic")
    mismatches = []
    for episode in trace["episodes"]:
        k = episode["index"]
        obs, _ = env.reset(seed=episode["reset_seed"])
        if not np.array_equal(obs, np.asarray(episode["reset_obs"]["image"], dtype=np.uint8)):
            mismatches.append(f"episode {k} reset: image")
        for step in episode["steps"]:
            obs, reward, terminated, truncated, _ = env.step(step["action"])
            at = f"episode {k} step {step['t']}"
            if not np.array_equal(obs, np.asarray(step["image"], dtype=np.uint8)):
                mismatches.append(f"{at}: image")
            for field, got in [("reward", reward), ("terminated", terminated),
                               ("truncated", truncated)]:
                if got != step[field]:
                    mismatches.append(f"{at}: {field} {got!r} != {step[field]!r}")
        outcome = episode["outcome"]
        assert len(episode["steps"]) == outcome["length"]
    assert mismatches == [], f"{len(mismatches)} mismatches, first: {mismatches[:5]}"


def _compare_state(at, expected, state, grid, mismatches):
    """Appends to ``mismatches`` where ``state`` (hra_envs' state()) differs from a trace's
    state: the recorded fields exactly, entity floats within FLOAT_TOL, the grid in ``grid``."""
    for field in ("level_seed", "cur_time", "step_rand_int", "background_index", "timeout"):
        if field in expected and expected[field] != state[field]:
            mismatches.append(f"{at}: {field} {state[field]} != {expected[field]}")
    if "bg_pct_x" in expected and abs(expected["bg_pct_x"] - state["bg_pct_x"]) > FLOAT_TOL:
        mismatches.append(f"{at}: bg_pct_x")
    if grid is not None:
        w, h, cells = grid
        if (w, h) != (state["grid_w"], state["grid_h"]) or cells != state["grid"]:
            mismatches.append(f"{at}: grid")
    got = state["entities"]
    if len(got) != len(expected["entities"]):
        mismatches.append(f"{at}: {len(got)} entities != {len(expected['entities'])}")
        return
    if got:
        want = np.asarray(expected["entities"], dtype=np.float64)
        have = np.asarray(got, dtype=np.float64)
        if not np.array_equal(want[:, 0], have[:, 0]):
            mismatches.append(f"{at}: entity types")
        close = np.abs(want[:, 1:] - have[:, 1:]) <= FLOAT_TOL
        close |= np.isnan(want[:, 1:]) & np.isnan(have[:, 1:])
        if not close.all():
            mismatches.append(f"{at}: entity floats")


def _load(name):
    with gzip.open(DATA / "procgen" / name, "rt") as file:
        return json.load(file)


def _grids(trace):
    """The grid after the reset and after each step, rebuilt from the trace's changes."""
    reset = trace["reset"]
    w, h, cells = reset["grid_w"], reset["grid_h"], list(reset["grid"])
    yield w, h, list(cells)
    for step in trace["steps"]:
        if step.get("grid") is not None:
            w, h = step.get("grid_w") or w, step.get("grid_h") or h
            cells = list(step["grid"])
        for index, value in step.get("grid_changes") or []:
            cells[index] = value
        yield w, h, list(cells)


@pytest.mark.parametrize("name", PROCGEN_TRACES)
def test_procgen_trace_replays_exactly_through_procgen_game(name):
    trace = _load(name)
    game = hra_envs.ProcgenGame(trace["game"], trace["distribution_mode"], trace["start_level"],
                                trace["num_levels"], trace["rand_seed"])
    grids = _grids(trace)
    mismatches = []
    _compare_state("reset", trace["reset"], game.state(), next(grids), mismatches)
    for step, grid in zip(trace["steps"], grids):
        reward, first = game.act(step["a"])
        at = f"step {step['t']}"
        if reward != step["reward"] or first != step["first"]:
            mismatches.append(f"{at}: reward/first ({reward}, {first}) != ({step['reward']}, {step['first']})")
        _compare_state(at, step, game.state(), grid, mismatches)
    assert mismatches == [], f"{len(mismatches)} mismatches, first: {mismatches[:5]}"


@pytest.mark.parametrize("name", [n for n in PROCGEN_TRACES if "/" not in n])
def test_procgen_traces_first_episode_replays_through_make(name):
    """The gymnasium env: reset(seed=the trace's level seed) and the trace's actions give the
    recorded states until the first episode ends (later episodes in procgen carry state over
    from the one before, which hra's seeded resets deliberately do not)."""
    trace = _load(name)
    env_id = f"procgen-{trace['game']}{'-hard' if trace['distribution_mode'] == 'hard' else ''}-v0"
    env = hra_envs.make(env_id, art="hra")
    _, info = env.reset(seed=trace["reset"]["level_seed"])
    grids = _grids(trace)
    mismatches = []
    _compare_state("reset", {k: v for k, v in trace["reset"].items() if k != "step_rand_int"},
                   env.state(), next(grids), mismatches)
    for step, grid in zip(trace["steps"], grids):
        _, reward, terminated, truncated, _ = env.step(step["a"])
        at = f"step {step['t']}"
        if reward != step["reward"] or (terminated or truncated) != step["first"]:
            mismatches.append(f"{at}: reward/done")
        if step["first"]:
            break
        _compare_state(at, {k: v for k, v in step.items() if k != "step_rand_int"},
                       env.state(), grid, mismatches)
    assert mismatches == [], f"{len(mismatches)} mismatches, first: {mismatches[:5]}"
