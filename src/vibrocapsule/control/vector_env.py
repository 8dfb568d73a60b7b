"""N capsules stepped in one compiled call: a ``gymnasium.vector.VectorEnv``.

:class:`CapsuleVectorEnv` holds ``num_envs`` :class:`~.env.CapsuleEnv`
sub-environments (each its own plant, mission supervisor, sensor noise and
seed) and runs the ``k``-period segments of all of them in one compiled call per
step (:func:`~vibrocapsule.batch.run_packed`, the kernel call of
:func:`~vibrocapsule.batch.simulate_many`): each environment's action becomes its
own ``(P_d, f, D)`` row, started from its own exact state.
Everything else (actuator limits, sensors, rewards, termination, the
``info`` dictionaries) is the single environment's own code, so with the same
seeds and actions it reproduces ``num_envs`` separate :class:`~.env.CapsuleEnv`
rollouts, and :class:`gymnasium.vector.SyncVectorEnv` over them, bit for bit
(``tests/test_control_vector_env.py``).

* **Autoreset**: the modes of :class:`gymnasium.vector.AutoresetMode`
  (default ``NEXT_STEP``, as gymnasium's own vector environments), with the same
  semantics as ``SyncVectorEnv``; ``reset(options={"reset_mask": ...})`` resets
  some sub-environments only.
* **Spaces**: ``single_observation_space`` and ``single_action_space`` are the
  sub-environment's; ``observation_space`` and ``action_space`` their batches.
* **Infos**: gymnasium's vector form (a dict of arrays with ``_key`` masks).
* **Triggered actions** (``triggers=True`` and the component >= 0.5) need the
  event log of every period to place the falling edge at the impact, which the
  batch kernel does not keep: those environments fall back to their own
  :meth:`ClosedLoop.step <.loop.ClosedLoop.step>` (the same results, one
  compiled call each); the others of that step still share one call.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space, iterate

from ..batch import run_packed
from ..errors import ParameterError
from .env import CapsuleEnv

__all__ = ["CapsuleVectorEnv"]


class CapsuleVectorEnv(VectorEnv):
    """``num_envs`` capsule environments whose segments run in one compiled call.

    Parameters
    ----------
    num_envs : int
        Number of sub-environments.
    params : CapsuleParameters, optional
        The plant of every sub-environment (default Case 1 of Table 1).
    autoreset_mode : AutoresetMode or str, default ``"NextStep"``
        As :class:`gymnasium.vector.SyncVectorEnv`.
    n_threads : int or None, default 1
        Threads of the compiled batch call (None: all cores); the
        results do not depend on it. One by default: a step's kernel work is small
        (one to ``k`` periods per environment, about a tenth of a step's time at
        N = 256, the rest being each environment's own Python), and a parallel
        region per step costs more than it saves on a shared machine (measured in
        ``benchmarks/bench_control.py``).
    **env_kwargs
        Passed to every :class:`~.env.CapsuleEnv` (``mission``, ``limits``, ``k``,
        ``discrete``, ``triggers``, ``sensors``, ``mismatch``, ``w_energy``,
        ``success_bonus``, ``render_mode``).

    Examples
    --------
    >>> import numpy as np
    >>> from vibrocapsule.control.vector_env import CapsuleVectorEnv
    >>> envs = CapsuleVectorEnv(4)
    >>> obs, info = envs.reset(seed=0)
    >>> obs.shape, envs.single_observation_space.shape
    ((4, 5), (5,))
    >>> a = np.tile(envs.single_action_space.high, (4, 1))
    >>> obs, reward, terminated, truncated, info = envs.step(a)
    >>> reward.shape, info["periods"].tolist()
    ((4,), [1, 1, 1, 1])
    """

    def __init__(self, num_envs: int, params=None, *,
                 autoreset_mode: str | AutoresetMode = AutoresetMode.NEXT_STEP,
                 n_threads: int | None = 1, **env_kwargs: Any) -> None:
        super().__init__()
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) \
                or num_envs < 1:
            raise ParameterError(f"`num_envs` must be an integer >= 1; got {num_envs!r}")
        self.envs = [CapsuleEnv(params, **env_kwargs) for _ in range(int(num_envs))]
        self.num_envs = len(self.envs)
        self.n_threads = n_threads
        self.autoreset_mode = (autoreset_mode if isinstance(autoreset_mode, AutoresetMode)
                               else AutoresetMode(autoreset_mode))
        first = self.envs[0]
        self.metadata = dict(first.metadata)
        self.metadata["autoreset_mode"] = self.autoreset_mode
        self.render_mode = first.render_mode
        self.single_observation_space = first.observation_space
        self.single_action_space = first.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._obs = np.zeros((self.num_envs,) + self.single_observation_space.shape,
                             dtype=self.single_observation_space.dtype)
        self._rewards = np.zeros(self.num_envs)
        self._terminations = np.zeros(self.num_envs, dtype=np.bool_)
        self._truncations = np.zeros(self.num_envs, dtype=np.bool_)
        self._autoreset = np.zeros(self.num_envs, dtype=np.bool_)
        self._rows: dict[int, tuple] = {}

    # ------------------------------------------------------------------ reset
    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict | None = None):
        """Reset the sub-environments (seeds ``seed + i`` for an int, as gymnasium).

        ``options["reset_mask"]`` (bool array of ``num_envs``) resets only those.
        """
        if seed is None:
            seeds = [None] * self.num_envs
        elif isinstance(seed, (int, np.integer)):
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
        if len(seeds) != self.num_envs:
            raise ValueError(f"If seeds are passed as a list the length must match "
                             f"num_envs={self.num_envs} but got length={len(seeds)}.")
        options = None if options is None else dict(options)
        mask = np.ones(self.num_envs, dtype=np.bool_)
        if options is not None and "reset_mask" in options:
            mask = np.asarray(options.pop("reset_mask"))
            if mask.shape != (self.num_envs,) or mask.dtype != np.bool_ or not mask.any():
                raise ValueError(f"`options['reset_mask']` must be a bool array of shape "
                                 f"({self.num_envs},) with a True value; got {mask!r}")
        infos: dict = {}
        for i in np.flatnonzero(mask):
            self._obs[i], info = self.envs[i].reset(seed=seeds[i], options=options)
            infos = self._add_info(infos, info, int(i))
        self._terminations[mask] = False
        self._truncations[mask] = False
        self._autoreset[mask] = False
        return self._obs.copy(), infos

    # ------------------------------------------------------------------ step
    def step(self, actions):
        """Step every sub-environment; the segments of all run in one compiled call."""
        acts = list(iterate(self.action_space, actions))
        if len(acts) != self.num_envs:
            raise ValueError(f"expected {self.num_envs} actions; got {len(acts)}")
        steps = []  # (i, before, e0)
        batch = []  # (i, applied action)
        resets: set[int] = set()
        for i, env in enumerate(self.envs):
            if self.autoreset_mode == AutoresetMode.NEXT_STEP and self._autoreset[i]:
                resets.add(i)
                continue
            if self.autoreset_mode == AutoresetMode.DISABLED and self._autoreset[i]:
                raise RuntimeError(f"sub-environment {i} has ended; reset it first "
                                   "(autoreset_mode DISABLED)")
            before, e0 = env.begin_step()
            steps.append((i, before, e0))
            command = env.decode(acts[i])
            if command.trigger is not None:
                env.loop.step(command)  # event-level trigger: this env's own calls
                continue
            a = env.loop.begin_step(command)
            if a is not None:
                batch.append((i, a))
        if batch:
            self._run_segments(batch)
        results = {}
        for i, before, e0 in steps:
            results[i] = self.envs[i].end_step(before, e0)
        env_infos = []
        finals = []  # (i, final obs, final info) of SAME_STEP resets
        for i in range(self.num_envs):
            if i in resets:
                self._obs[i], info = self.envs[i].reset()
                self._rewards[i] = 0.0
                self._terminations[i] = False
                self._truncations[i] = False
            else:
                obs, reward, term, trunc, info = results[i]
                self._obs[i], self._rewards[i] = obs, reward
                self._terminations[i], self._truncations[i] = term, trunc
                if self.autoreset_mode == AutoresetMode.SAME_STEP and (term or trunc):
                    finals.append((i, obs, info))
                    self._obs[i], info = self.envs[i].reset()
            env_infos.append(info)
        infos = self._merge_infos(env_infos, finals)
        self._autoreset = np.logical_or(self._terminations, self._truncations)
        return (self._obs.copy(), self._rewards.copy(), self._terminations.copy(),
                self._truncations.copy(), infos)

    def _run_segments(self, batch) -> None:
        """The ``k``-period segments of ``batch`` ((env index, action) pairs) in one call."""
        loops = [self.envs[i].loop for i, _ in batch]
        k = loops[0].k
        p = np.array([self._params_row(i, loop) for (i, _), loop in zip(batch, loops,
                                                                         strict=True)])
        e = np.array([(a.P_d, a.f, a.D) for _, a in batch])
        s0 = np.array([loop.state for loop in loops])
        # valid by construction (validated plants, actions clipped to the limits, finite
        # states: a non-finite one ends its loop), so the kernel call without the checks
        status, summary, final, _, strobe = run_packed(
            np.ascontiguousarray(p, dtype=float), np.ascontiguousarray(e, dtype=float),
            np.ascontiguousarray(s0, dtype=float), 0, k, 0, k + 1, n_threads=self.n_threads)
        for j, (loop, (_, a)) in enumerate(zip(loops, batch, strict=True)):
            loop.record_segment(a, k, int(status[j]), summary[j], final[j], strobe[j])
            loop.end_step(a)

    def _merge_infos(self, env_infos: list, finals: list) -> dict:
        """The vector ``info``: gymnasium's ``_add_info`` of every sub-environment's.

        When there is no final observation and every info has the same keys with
        scalar values (the usual step), the arrays are built one per key, with the
        dtype ``_add_info`` gives them (the first environment's value type); else
        ``_add_info`` runs env by env, as in ``SyncVectorEnv``.
        """
        first = env_infos[0]
        keys = list(first)
        if not finals and all(list(info) == keys for info in env_infos) and all(
                not isinstance(first[key], (dict, np.ndarray)) for key in keys):
            infos: dict = {}
            mask = np.ones(self.num_envs, dtype=np.bool_)
            for key in keys:
                value = first[key]
                numeric = type(value) in (int, float, bool) or issubclass(type(value),
                                                                         np.number)
                if numeric:
                    array = np.zeros(self.num_envs, dtype=type(value))
                    array[:] = [info[key] for info in env_infos]
                else:
                    array = np.full(self.num_envs, fill_value=None, dtype=object)
                    for i, info in enumerate(env_infos):
                        array[i] = info[key]
                infos[key], infos[f"_{key}"] = array, mask.copy()
            return infos
        infos = {}
        final_by_env = {i: (obs, info) for i, obs, info in finals}
        for i, info in enumerate(env_infos):
            if i in final_by_env:
                obs, final_info = final_by_env[i]
                infos = self._add_info(infos, {"final_obs": obs, "final_info": final_info}, i)
            infos = self._add_info(infos, info, i)
        return infos

    def _params_row(self, i: int, loop) -> np.ndarray:
        """The packed plant of sub-environment ``i`` (cached until its next reset)."""
        cached = self._rows.get(i)
        if cached is None or cached[0] is not loop:
            cached = (loop, loop.params.as_array())
            self._rows[i] = cached
        return cached[1]

    # ------------------------------------------------------------------ misc
    def render(self):
        """The sub-environments' frames (``render_mode="ansi"``: strings)."""
        return tuple(env.render() for env in self.envs)

    def close_extras(self, **kwargs: Any) -> None:
        for env in self.envs:
            env.close()
