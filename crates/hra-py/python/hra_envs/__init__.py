"""hra's environments and HRA's advantage math for Python.

- :func:`make_vec`: N envs of one id (MiniGrid, Crafter, Procgen) as a
  ``gymnasium.vector.VectorEnv``, stepped in Rust by hra-envs' ``VecEnv`` with the GIL released.
- :func:`make`: one env as a ``gymnasium.Env`` (``reset(seed=S)`` plays Rust's level ``S``);
  every id is registered with Gymnasium as ``hra/<id>``.
- :class:`ProcgenGame`: procgen's game with procgen's own options and level sequence, with the
  ``state()`` the recorded traces hold.
- :func:`advantages`: multi-horizon GAE and the HRA combiners of ``hra advantages``
  (hra-core's case schema), returning NumPy arrays.

Bad arguments raise ``ValueError`` whose message starts with the argument's name.
"""

from ._advantages import advantages
from ._native import registered_ids as _registered_ids
from ._single import HraEnv, ProcgenGame, _register_all, make
from ._vector import HraVectorEnv, make_vec

#: Every env id ``make_vec`` accepts, in hra's registry order.
registered_ids = tuple(_registered_ids)

__all__ = ["advantages", "make", "make_vec", "import_assets", "HraEnv", "HraVectorEnv",
           "ProcgenGame", "registered_ids"]

_register_all()


def import_assets(wheel=None):
    """Imports procgen 0.10.7's pictures for ``art="procgen"``, once per machine.

    Does what ``hra env assets procgen`` does: checks the pinned wheel's SHA-256 (``wheel``, a
    path to ``procgen-0.10.7-cp310-cp310-manylinux_2_17_x86_64.manylinux2014_x86_64.whl``; None
    fetches it with pip), extracts its PNGs into hra's cache (``$HRA_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/hra``, else ``~/.cache/hra``) and loads them back. Returns a dict with the
    number of ``files``, the assets ``directory`` and the ``manifest_sha256``.
    """
    from . import _native

    files, directory, manifest = _native.import_assets(None if wheel is None else str(wheel))
    return {"files": files, "directory": str(directory), "manifest_sha256": manifest}
