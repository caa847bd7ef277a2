"""Baselines to compare tossopt against: the seed's planner, rebuilt faithfully (:mod:`.seed`)."""

from __future__ import annotations

from .seed import SEED_POST, SEED_PRE, SeedPlan, seed_cost, seed_plan, seed_stroke

__all__ = ["SEED_POST", "SEED_PRE", "SeedPlan", "seed_cost", "seed_plan", "seed_stroke"]
