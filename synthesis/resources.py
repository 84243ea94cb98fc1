"""Resource figures of this process (for reports and benchmarks)."""

from __future__ import annotations

import resource
import sys


def peak_rss_mib() -> float:
    """Peak resident set size of this process in MiB."""
    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r / 1024.0 if sys.platform != "darwin" else r / 2**20


# ---------------------------------------------------------------------------------------------
# Generic Buchi game solver on an explicit graph
# ---------------------------------------------------------------------------------------------
#
# Controller positions p own environment nodes pos_env[pos_ptr[p]:pos_ptr[p+1]] (one per input);
# environment node e has successor positions env_succ[env_ptr[e]:env_ptr[e+1]]. An environment
# node may be owned by several positions. The controller wins a play that visits acc positions
# infinitely often. forced_win positions are winning sinks (counted accepting), forced_lose
# positions never win.
