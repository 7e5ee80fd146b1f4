"""Whether a nested network's outputs are noisy: the check behind ``regime="auto"``.

The seed splits a subspace while its error is above the split threshold (1e-3 of the
output variance by default), so it assumes outputs whose noise is below that level: on
noise-free data (the reach task) some node soon fits to within a small multiple of it.
When the outputs carry noise far above the threshold (River's FriedmanDrift: about 4 % of
the output variance), no node ever does, every subspace's error stays "high", and the tree
spends its samples splitting noise. Those are the streams ``learners.nested.NOISY`` is for.

``NoiseFloor`` watches the path's prequential errors until it can tell:

- **seed**, as soon as a node visited ``VISITS`` times has a faded prequential squared
  error (over about ``MEMORY`` visits) below ``MARGIN`` x the split threshold;
- **noisy**, when ``samples`` samples have passed without one.

The decision is final, and the watch costs nothing afterwards. Measured with the defaults
(README, Nested network): every shipped suite's nested cells decide *seed* after 663-1,229
samples; the FriedmanDrift streams never have a node below 0.25 x their output variance,
40 x the margin.
"""

from __future__ import annotations

#: Visits a node needs before its error counts (a young node's error is a few samples').
VISITS = 50
#: Visits over which a node's squared error is faded (the first ones averaged evenly).
MEMORY = 200
#: A node fitting to within this multiple of the split threshold shows the noise is below it.
MARGIN = 10.0
#: Samples after which a stream with no such node is noisy (the default ``regime_samples``).
SAMPLES = 2000

UNDECIDED, SEED, NOISY = "undecided", "seed", "noisy"


class NoiseFloor:
    """Per-node faded prequential errors, until the regime is decided.

    Args:
        samples: samples after which, with no node fitted to within ``MARGIN`` x the
            split threshold, the outputs are taken to be noisy.
    """

    def __init__(self, samples: int = SAMPLES):
        if int(samples) != samples or samples < 1:
            raise ValueError(f"regime_samples must be an integer >= 1, got {samples!r}")
        self.samples = int(samples)
        self.decision = UNDECIDED
        self.decided_at = 0
        self._error: dict[int, float] = {}
        self._visits: dict[int, int] = {}

    @property
    def watching(self) -> bool:
        return self.decision == UNDECIDED

    def forget(self, node: int) -> None:
        """``node`` was (re)created: its id may be a chopped node's."""
        self._error.pop(node, None)
        self._visits.pop(node, None)

    def observe(self, nodes, squared_errors, threshold: float, time: int) -> str:
        """Count the path's squared errors (before the sample was learned); the decision
        after sample ``time`` (``threshold``: the split threshold then)."""
        level = MARGIN * threshold
        for node, error in zip(nodes, squared_errors, strict=True):
            visits = self._visits.get(node, 0) + 1
            self._visits[node] = visits
            mean = self._error.get(node, error)
            mean += (error - mean) / min(visits, MEMORY)
            self._error[node] = mean
            if visits >= VISITS and mean < level:
                return self._decide(SEED, time)
        if time >= self.samples:
            return self._decide(NOISY, time)
        return UNDECIDED

    def _decide(self, decision: str, time: int) -> str:
        self.decision, self.decided_at = decision, time
        self._error, self._visits = {}, {}
        return decision
