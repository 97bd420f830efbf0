"""Module-level helpers a spawned pool worker can import (a test's local functions do not pickle)."""

from __future__ import annotations

from typing import Any


def echo_child(channel: Any) -> None:
    """A training child in miniature: answer one message, as the actor answers the learner."""
    message = channel.recv()
    channel.send(("echo", message[1] * 2))


def job_with_a_training_child(value: int) -> int:
    """What a pooled training does: start its own (daemon) child process and talk to it."""
    from vlgrasp_agents.training.actor import Worker

    worker = Worker("echo", echo_child)
    try:
        worker.send(("ask", value))
        return int(worker.recv(timeout=60)[1])
    finally:
        worker.close()
