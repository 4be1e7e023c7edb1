# Copyright 2026 Inverse dynamics learner maintainers
#
# Redistribution and use in source and binary forms, with or without
# modification, are permitted provided that the following conditions are met:
#
#    * Redistributions of source code must retain the above copyright
#      notice, this list of conditions and the following disclaimer.
#
#    * Redistributions in binary form must reproduce the above copyright
#      notice, this list of conditions and the following disclaimer in the
#      documentation and/or other materials provided with the distribution.
#
#    * Neither the name of the Inverse dynamics learner maintainers nor the names of its
#      contributors may be used to endorse or promote products derived from
#      this software without specific prior written permission.
#
# THIS SOFTWARE IS PROVIDED BY THE COPYRIGHT HOLDERS AND CONTRIBUTORS "AS IS"
# AND ANY EXPRESS OR IMPLIED WARRANTIES, INCLUDING, BUT NOT LIMITED TO, THE
# IMPLIED WARRANTIES OF MERCHANTABILITY AND FITNESS FOR A PARTICULAR PURPOSE
# ARE DISCLAIMED. IN NO EVENT SHALL THE COPYRIGHT HOLDER OR CONTRIBUTORS BE
# LIABLE FOR ANY DIRECT, INDIRECT, INCIDENTAL, SPECIAL, EXEMPLARY, OR
# CONSEQUENTIAL DAMAGES (INCLUDING, BUT NOT LIMITED TO, PROCUREMENT OF
# SUBSTITUTE GOODS OR SERVICES; LOSS OF USE, DATA, OR PROFITS; OR BUSINESS
# INTERRUPTION) HOWEVER CAUSED AND ON ANY THEORY OF LIABILITY, WHETHER IN
# CONTRACT, STRICT LIABILITY, OR TORT (INCLUDING NEGLIGENCE OR OTHERWISE)
# ARISING IN ANY WAY OUT OF THE USE OF THIS SOFTWARE, EVEN IF ADVISED OF THE
# POSSIBILITY OF SUCH DAMAGE.


"""
The two presets of the simulated world: ``realistic`` (the defaults) and ``ideal``.

A world is a set of parameter overrides in the ``--set`` form (``'node.key': value``) applied on
top of the defaults (or of a params file): ``realistic`` is the defaults themselves; ``ideal`` is
the world before issue 9, so that its results stay reproducible: exact positions and
velocities, effort = the applied torque, no actuator noise or ripple, no latency, RTB's
tanh-smoothed friction in the plant, no payload, and a-priori model errors on masses, inertias
and friction only; the learner's sample window is 10 ms (exact sensors need no averaging) and
its prior is the fixed a-priori model without the std guard (``learner.prior_adaptation:
none``, ``learner.sogp.std_guard: 0``).
``invdyn run --world NAME`` applies them (explicit ``--set`` wins), and
``config/ideal.yaml`` is the ideal world as a params file (`write_world_file`).
"""

from __future__ import annotations

from inverse_dynamics_learner.learner_config import PUMA_ARMATURE

WORLDS = ('realistic', 'ideal')

_IDEAL: dict[str, object] = {
    'puma_sim.friction_model': 'smooth',
    'learner.prior_adaptation': 'none',  # the learner of the earlier results: fixed prior,
    'learner.sogp.std_guard': 0.0,  # and no predictive-std guard
    'puma_sim.coulomb_scale': [1.0] * 6,
    'puma_sim.viscous_scale': [1.0] * 6,
    'puma_sim.payload_mass': 0.0,
    'puma_sim.encoder_counts': 0.0,
    'puma_sim.velocity_source': 'true',
    'puma_sim.torque_noise': [0.0] * 6,
    'puma_sim.torque_ripple': [0.0] * 6,
    'puma_sim.effort_source': 'applied',
    'puma_sim.measurement_latency': 0.0,
    'puma_sim.command_latency': 0.0,
    'puma_sim.stamp_jitter': 0.0,
    'puma_sim.drop_probability': 0.0,
    'controller.model_error_scope': 'paper',
    'learner.model_error_scope': 'paper',
    'learner.prior_armature': list(PUMA_ARMATURE),
    # Exact sensors need no wide sample window: the 80 ms default averages encoder quantisation
    # at the price of a bias from M(q) and the velocity terms changing within the window, and
    # with nothing to average only the bias is left (ideal world, seed 0, CT, 32 s: 0.142° with
    # 80 ms, 0.010° with 10 ms, 0.006° with the old 11-message velocity fit).
    'learner.sample_window': 0.01,
}


def world_overrides(name: str) -> dict[str, object]:
    """
    Return the overrides ``{'node.key': value}`` that turn the defaults into world ``name``.

    ``name`` is one of `WORLDS`; 'realistic' gives ``{}``. Raises ValueError otherwise.
    """
    if name not in WORLDS:
        raise ValueError(f'world must be one of {WORLDS}, got {name!r}')
    if name == 'realistic':
        return {}
    return {key: list(v) if isinstance(v, list) else v for key, v in _IDEAL.items()}


def override_strings(name: str) -> list[str]:
    """Return world ``name`` as ``--set`` strings ``'node.key=value'``."""
    return [f'{k}={_yaml_value(v)}' for k, v in world_overrides(name).items()]


def world_config(name: str, base: object = None) -> object:
    """Return the validated config of world ``name`` on top of ``base`` (default: defaults)."""
    from inverse_dynamics_learner.params import apply_overrides, load_config
    from sim_node.scenario import SCHEMAS

    config = load_config(None, SCHEMAS) if base is None else base
    overrides = override_strings(name)
    return apply_overrides(config, overrides) if overrides else config


def _yaml_value(value: object) -> str:
    """Return ``value`` in the YAML form ``--set`` parses (lists of floats, strings, floats)."""
    if isinstance(value, list):
        return '[' + ', '.join(repr(float(x)) for x in value) + ']'
    if isinstance(value, float):
        return repr(value)
    return str(value)


def world_name(config: object) -> str:
    """
    Return the world a validated config is in: 'realistic', 'ideal' or 'custom'.

    A config is in a world when every parameter the worlds set has that world's value (the
    other parameters, e.g. the learner's, do not matter); otherwise it is 'custom'.
    """
    from sim_node.scenario import SCHEMAS

    defaults = {s.node: s.defaults() for s in SCHEMAS}
    for name in WORLDS:
        wanted = world_overrides(name)
        if all(_same(config[k.split('.', 1)[0]][k.split('.', 1)[1]],
                     wanted.get(k, defaults[k.split('.', 1)[0]][k.split('.', 1)[1]]))
               for k in _IDEAL):
            return name
    return 'custom'


def _same(a: object, b: object) -> bool:
    """Compare two parameter values (lists element-wise, numbers as floats)."""
    if isinstance(a, list | tuple) or isinstance(b, list | tuple):
        return isinstance(a, list | tuple) and isinstance(b, list | tuple) and len(a) == len(b) \
            and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, int | float) and isinstance(b, int | float) \
            and not isinstance(a, bool) and not isinstance(b, bool):
        return float(a) == float(b)
    return a == b


def write_world_file(name: str, path: str) -> str:
    """Write world ``name`` as a ROS 2 params file (every parameter) to ``path``; return it."""
    from inverse_dynamics_learner.params import dump_config

    text = (f'# The {name!r} world (sim_node/worlds.py) as a params file: '
            f'invdyn run --config config/{name}.yaml\n'
            f'# Generated by: python -m sim_node.worlds {name} config/{name}.yaml '
            '(do not edit; test_worlds checks it).\n'
            + dump_config(world_config(name)))
    with open(path, 'w', encoding='utf-8') as f:
        f.write(text)
    return text


if __name__ == '__main__':  # pragma: no cover
    import sys

    write_world_file(sys.argv[1], sys.argv[2])
    print(f'wrote {sys.argv[2]}')
