"""Agents for GentleDump: scripted dumping policies and learned ones.

Installed as ``hislo_env.agents`` (the code lives in the top-level ``agents/`` folder).
"""

from hislo_env.agents.scripted import POLICIES, Policy, make_policy

__all__ = ["POLICIES", "Policy", "make_policy"]
