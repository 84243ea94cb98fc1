"""Write the task automata that ``abocd_gym`` ships (``abocd_gym/automata/*.hoa``), with Spot.

The registered environments read these files instead of translating their formula, so
``gym.make`` needs no Spot. Run again after changing a layout's ``[task] spec`` or regions::

    python scripts/make_task_automata.py
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

import gymnasium as gym

import abocd_gym
from abocd_gym.task import AUTOMATA_DIR, normalise_spec
from synthesis.automata.hoa_text import write_dba_hoa
from synthesis.automata.monitor import monitor


def main() -> int:
    AUTOMATA_DIR.mkdir(exist_ok=True)
    written: set[Path] = set()
    for env_id in abocd_gym.ENV_IDS:
        env = gym.make(env_id)
        task = env.unwrapped.task
        spec = normalise_spec(task.spec)
        mon = monitor(spec, task.propositions)
        key = hashlib.sha256(f"{spec}|{','.join(task.propositions)}".encode()).hexdigest()[:12]
        path = AUTOMATA_DIR / f"task_{key}.hoa"
        path.write_text(write_dba_hoa(mon.automaton, spec))
        written.add(path)
        print(f"{env_id}: {path.name} ({mon.n_states} states, AP {task.propositions})")
        env.close()
    for stale in set(AUTOMATA_DIR.glob("*.hoa")) - written:
        stale.unlink()
    return 0


if __name__ == "__main__":
    sys.exit(main())
