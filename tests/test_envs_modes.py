"""``gymnasium.make_vec``'s mode as issue 22 spells it, ``"vector_entrypoint"``, next to
gymnasium's ``"vector_entry_point"`` (pmsm_fcs.envs.modes)."""

import importlib

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")
pe = pytest.importorskip("pmsm_fcs.envs")
from gymnasium.envs.registration import VectorizeMode  # noqa: E402

from pmsm_fcs.envs import modes  # noqa: E402

ID = "pmsm_fcs/CurrentControl-v0"


def run(mode: str) -> list[np.ndarray]:
    venv = gym.make_vec(ID, num_envs=4, vectorization_mode=mode, max_steps=20)
    assert isinstance(venv, pe.CurrentControlVectorEnv) and venv.num_envs == 4
    obs, _ = venv.reset(seed=5)
    out = [obs["i_dq"]]
    for a in np.random.default_rng(2).integers(0, 8, (25, 4)):
        obs, r, *_ = venv.step(a)
        out += [obs["i_dq"], r]
    return out


def test_both_spellings_give_the_same_native_vector_env():
    issue, gymnasium_own = run("vector_entrypoint"), run("vector_entry_point")
    for a, b in zip(issue, gymnasium_own, strict=True):
        assert np.array_equal(a, b)
    assert VectorizeMode("vector_entrypoint") is VectorizeMode.VECTOR_ENTRY_POINT


def test_only_the_one_alias_is_added():
    for wrong in ("vector_entry", "vectorentrypoint", "VECTOR_ENTRYPOINT", "", 3, None):
        with pytest.raises(ValueError):
            VectorizeMode(wrong)
    with pytest.raises(ValueError, match="Invalid vectorization mode"):
        gym.make_vec(ID, num_envs=2, vectorization_mode="vector_entry")
    assert VectorizeMode("sync") is VectorizeMode.SYNC
    sync = gym.make_vec(ID, num_envs=2, vectorization_mode="sync")
    assert isinstance(sync, gym.vector.SyncVectorEnv)  # other modes unchanged
    sync.close()


def test_installing_the_alias_again_is_a_no_op():
    hook = VectorizeMode.__dict__["_missing_"]
    modes.accept_entrypoint_alias()
    importlib.reload(modes)  # a fresh copy of the module finds its marked hook
    modes.accept_entrypoint_alias()
    importlib.reload(pe)
    assert VectorizeMode.__dict__["_missing_"] is hook
    assert VectorizeMode("vector_entrypoint") is VectorizeMode.VECTOR_ENTRY_POINT
