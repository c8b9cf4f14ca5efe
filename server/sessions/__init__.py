"""One simulation per visitor: ``taskstack serve --sessions N`` (a front over child servers)."""

from taskstack.server.sessions.front import child_command, create_front, run_front
from taskstack.server.sessions.manager import Session, SessionManager, SessionsFull

__all__ = [
    "Session",
    "SessionManager",
    "SessionsFull",
    "child_command",
    "create_front",
    "run_front",
]
