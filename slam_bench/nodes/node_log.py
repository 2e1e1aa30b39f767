"""A node's log lines without rclpy's caller lookup, for the harness's own nodes.

rclpy's RcutilsLogger.log finds the calling frame with inspect.getframeinfo, whose first call
in a process reads and tokenises source files and walks every module in sys.modules, a
noticeable share of a player's CPU for the two lines it logs a run (docs/performance.md). This
hands the same message to the same C function rclpy ends with, naming the caller from
sys._getframe, so the line, its format and /rosout are what rclpy would have given. Where that
function is missing (another rclpy), the logger's own method is used.
"""

from __future__ import annotations

import sys

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.logging import LoggingSeverity
from rclpy.node import Node

__all__ = ["info", "warning"]

_C_LOG = getattr(_rclpy, "rclpy_logging_rcutils_log", None)


def _log(node: Node, severity: LoggingSeverity, message: str) -> None:
    logger = node.get_logger()
    if _C_LOG is None:
        logger.log(message, severity)
        return
    if not logger.is_enabled_for(severity):
        return
    caller = sys._getframe(2)  # the caller of info() / warning()
    _C_LOG(
        severity,
        logger.name,
        message,
        caller.f_code.co_name,
        caller.f_code.co_filename,
        caller.f_lineno,
    )


def info(node: Node, message: str) -> None:
    _log(node, LoggingSeverity.INFO, message)


def warning(node: Node, message: str) -> None:
    _log(node, LoggingSeverity.WARN, message)
