"""The experiment engine: the reach task, sample construction, runner, results store, CLI.

Kept light on import: reports read ``testbed.records`` without pulling in Drake.
"""
