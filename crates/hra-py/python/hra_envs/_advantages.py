"""``hra_envs.advantages``: one case of ``hra advantages``' schema, computed by hra-core.

The case travels to Rust as the JSON text ``hra advantages`` reads and is parsed by
``hra_core::cases`` (its one owner), so the math, the defaults and the error messages are the
command's. NumPy arrays become lists first; non-finite numbers are written as Python's ``json``
writes them (``NaN``, ``Infinity``), which the parser reports by field.
"""

import json

import numpy as np

from . import _native

#: The output keys, as ``hra advantages`` prints them, and their dtypes: the buffers are f32
#: (as hra computes them), the weights and head discounts f64.
_OUTPUT_DTYPES = {
    "advantages": np.float32,
    "returns": np.float32,
    "combined": np.float32,
    "weights": np.float64,
    "head_gammas": np.float64,
}


def _plain(value):
    """``value`` with every NumPy array and scalar turned into Python lists and numbers."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {key: _plain(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(item) for item in value]
    return value


def _as_arrays(output):
    return {key: np.asarray(output[key], dtype=dtype) for key, dtype in _OUTPUT_DTYPES.items()}


def advantages(case=None, *, lam=None, **fields):
    """Per-head GAE advantages and λ-returns and the combined HRA advantage of one case.

    Either ``advantages(case)`` with a dict in the schema of ``hra advantages`` (``gammas``,
    ``lambda``, ``combine``, ``k``, ``gammas_are``, ``riemann``, ``normalize_weights``,
    ``bootstrap_truncated``, ``rewards [T][N]``, ``terminated``/``truncated [T][N]``,
    ``values [T+1][N][H]``, ``final_values [T][N][H]``; NumPy arrays or lists), or the same
    fields as keywords, with ``lam=`` for ``lambda``::

        out = hra_envs.advantages(rewards=r, values=v, terminated=te, truncated=tr,
                                  gammas=[0.9, 0.99], lam=0.95, combine="mean")

    Returns a dict of NumPy arrays with the keys ``hra advantages`` prints: ``advantages``
    and ``returns`` ``[T, N, H]`` (float32), ``combined`` ``[T, N]`` (float32), ``weights``
    and ``head_gammas`` ``[H]`` (float64). A batch ``{"cases": [...]}`` returns a list of them.

    Raises ``ValueError`` with the command's one-line message, which names the field.
    """
    if case is None:
        case = dict(fields)
        if lam is not None:
            if "lambda" in case:
                raise ValueError("lam: give λ once, as lam= or as lambda in the case, not both")
            case["lambda"] = lam
    elif fields or lam is not None:
        raise ValueError(
            "case: pass either one case dict or the fields as keywords, not both "
            f"(got the keywords {sorted([*fields, *(['lam'] if lam is not None else [])])})"
        )
    if not isinstance(case, dict):
        raise ValueError(f"case: expected a dict in the schema of `hra advantages`, got {type(case).__name__}")
    try:
        text = json.dumps(_plain(case))
    except TypeError as error:
        raise ValueError(f"case: cannot be written as JSON: {error}") from None
    output = json.loads(_native.compute_advantages(text))
    if "results" in output:
        return [_as_arrays(result) for result in output["results"]]
    return _as_arrays(output)
