"""Errors a user can act on. The CLI prints them as one line (no traceback) and exits 2."""


class SlamBenchError(Exception):
    """Base class: the message must name the file or key and the problem, in one line."""


class InputError(SlamBenchError):
    """A dataset, map or trajectory file is missing, unreadable or malformed."""


class ConfigError(SlamBenchError):
    """The benchmark configuration is invalid (unknown key, wrong type, missing executable)."""


class RunError(SlamBenchError):
    """A single benchmark run failed (SLAM crashed, hung, never published)."""


class SlamOutputError(RunError):
    """The SLAM under test sent a message the harness cannot use: the run fails, and the
    message names the SLAM, the topic and the field (core/slam_output.py)."""
