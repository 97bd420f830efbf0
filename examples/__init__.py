"""Worked examples of extending vlgrasp (tested by tests/agents/test_cli.py)."""
