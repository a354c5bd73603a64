"""hra_envs.advantages against hra-core's oracle cases, and its errors (the command's)."""

import json
from pathlib import Path

import numpy as np
import pytest

import hra_envs

#: The oracle cases the Rust tests read (crates/hra-core/tests/data/README.md).
ORACLE = Path(__file__).resolve().parents[2] / "hra-core" / "tests" / "data" / "advantage-cases.json"
KEYS = ("advantages", "returns", "combined", "weights", "head_gammas")

GOOD = {
    "gammas": [0.9, 0.99], "lambda": 0.95, "combine": "mean",
    "rewards": [[1.0, 0.0]], "terminated": [[0, 0]], "truncated": [[0, 1]],
    "values": [[[0.5, 2.0], [0.1, 0.2]], [[9.0, 9.0], [1.0, 1.0]]],
}


def oracle_cases():
    return json.loads(ORACLE.read_text())["cases"]


@pytest.mark.parametrize("case", oracle_cases(), ids=lambda case: case["name"])
def test_oracle_case_as_lists(case):
    out = hra_envs.advantages(case)
    assert set(out) == set(KEYS)
    for key in KEYS:
        expected = np.asarray(case["expected"][key], dtype=np.float64)
        assert out[key].shape == expected.shape, key
        # The Rust tests' tolerance: f32 buffers against the f64 oracle.
        np.testing.assert_allclose(out[key], expected, atol=1e-6, rtol=1e-5, err_msg=key)


@pytest.mark.parametrize("case", oracle_cases()[:6], ids=lambda case: case["name"])
def test_oracle_case_as_numpy_arrays_equals_lists(case):
    arrays = {key: (np.asarray(value, dtype=np.float32 if key in ("rewards", "values", "final_values") else None)
                    if isinstance(value, list) and key != "gammas" else value)
              for key, value in case.items() if key != "expected"}
    from_lists = hra_envs.advantages({k: v for k, v in case.items() if k != "expected"})
    from_arrays = hra_envs.advantages(arrays)
    for key in KEYS:
        np.testing.assert_allclose(from_arrays[key], case["expected"][key], atol=1e-6, rtol=1e-5)
        assert from_arrays[key].dtype == from_lists[key].dtype


def test_dtypes_and_exact_values():
    out = hra_envs.advantages(GOOD)
    # hra-core's tests/cases.rs: the command's output for this case, byte for byte.
    np.testing.assert_array_equal(out["advantages"], np.float32([[[8.6, 7.91], [-0.1, -0.2]]]))
    np.testing.assert_array_equal(out["returns"], np.float32([[[9.1, 9.91], [0.0, 0.0]]]))
    np.testing.assert_array_equal(out["combined"], np.float32([[8.255, -0.15]]))
    np.testing.assert_array_equal(out["weights"], [0.5, 0.5])
    np.testing.assert_array_equal(out["head_gammas"], [0.9, 0.99])
    assert out["advantages"].dtype == np.float32 and out["weights"].dtype == np.float64


def test_keyword_form_with_lam_equals_the_case_form():
    fields = {k: np.asarray(v) for k, v in GOOD.items() if k not in ("lambda", "combine", "gammas")}
    out = hra_envs.advantages(**fields, gammas=[0.9, 0.99], lam=0.95, combine="mean")
    for key, value in hra_envs.advantages(GOOD).items():
        np.testing.assert_array_equal(out[key], value)


def test_batch_returns_one_result_per_case():
    results = hra_envs.advantages({"cases": [GOOD, dict(GOOD, combine="largest")]})
    assert len(results) == 2
    np.testing.assert_array_equal(results[1]["weights"], [0.0, 1.0])


def with_(**changes):
    return {**GOOD, **changes}


@pytest.mark.parametrize("case, message", [
    (with_(lamda=0.95), "lamda: unknown field `lamda`"),
    ({k: v for k, v in GOOD.items() if k != "combine"}, "input: missing field `combine`"),
    (with_(combine="median"), "combine: unknown variant `median`"),
    (with_(values=[[[0.5], [0.1, 0.2]], [[9.0, 9.0], [1.0, 1.0]]]), "values[0][0]: has 1 entries, expected 2"),
    (with_(rewards=[[float("nan"), 0.0]]), "rewards[0][0]"),
    (with_(terminated=[[2, 0]]), "terminated[0][0]"),
])
def test_bad_case_raises_value_error_naming_the_field(case, message):
    with pytest.raises(ValueError) as error:
        hra_envs.advantages(case)
    assert str(error.value).startswith(message), str(error.value)
    assert "\n" not in str(error.value)


def test_lambda_out_of_range_names_lambda():
    with pytest.raises(ValueError, match="lambda"):
        hra_envs.advantages(with_(**{"lambda": 2.0}))


def test_case_and_keywords_together_is_an_error():
    with pytest.raises(ValueError, match="^case: "):
        hra_envs.advantages(GOOD, lam=0.9)
    with pytest.raises(ValueError, match="^lam: "):
        hra_envs.advantages(**{k: v for k, v in GOOD.items()}, lam=0.9)
